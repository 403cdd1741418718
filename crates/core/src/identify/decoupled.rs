//! The paper's decoupled identification (Eq. 14) and its re-linearised iteration.
//!
//! Per chain i, stack the rows `A_ii` (Eq. 7) of the N poses into an N x 7 matrix and the
//! right-hand side `J1 row i . dX_n`, dX_n the measured minus the modelled pose; solve by
//! the SVD pseudo-inverse. Singular values below [`DECOUPLED_RANK_TOL`] times the largest
//! are treated as zero, so in the unobservable directions the pseudo-inverse returns the
//! minimum-norm solution (docs/model.md#structural-facts: why the paper's Fig. 9 finds some errors "near 0").
//! The matrix is used in the paper's own units (rad, mm), as Eq. 14 has it.
//!
//! The ranks come from the matrices at the commanded poses (the plan decides what is
//! observable), the solve from those at the poses FK(p, q) reached with the observed joints.
//!
//! `decoupled-iterated` re-linearises at the estimate: the modelled pose is FK(estimate,
//! q), J1 and A_ii are evaluated there, and the step is added, until it is below 1e-10 mm
//! (angles times 100 mm). This is Gauss-Newton on the three loop-closure equations, and it
//! removes the floor the first-order model leaves at 0.1 deg angle errors.

use super::covariance::{ParamCovariance, gauge_with_covariance};
use super::error::IdentifyError;
use super::exact::residual_report;
use super::identifiability;
use super::identification::{ChainSolve, DecoupledReport, Identification, SolverReport, SolverStop};
use super::input::IdentifyInput;
use super::method::Method;
use super::observations::{Usable, grid_model, plan_model, reached_prepared};
use super::uncertainty::{DataModel, predict};
use crate::measure::GridObservation;
use crate::model::jacobian::j1_and_rows;
use crate::model::kinematics::{Prepared, Trig};
use crate::model::{
    Joints, KinError, N_CHAINS, N_PARAMS, PER_CHAIN, ParamKind, ParamVector, Params, Pose, param_label,
};
use nalgebra::{DMatrix, DVector, Matrix3, SVD};

/// Relative rank tolerance of the Eq. 14 pseudo-inverse (singular values below this
/// fraction of the largest are dropped). The structural nulls sit at 1e-16..1e-13 of the
/// largest; alpha, the weakest real direction, near 1e-4 on a 10 mm grid.
pub const DECOUPLED_RANK_TOL: f64 = 1e-9;
/// How often Eq. 14 is solved: once, linearised at nominal (the paper's `decoupled`), or
/// re-linearised at each estimate until the step is negligible (`decoupled-iterated`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Solves {
    Once,
    UntilConverged,
}

/// Iterations of decoupled-iterated before it gives up.
pub const MAX_ITERATIONS: usize = 50;

/// The three per-chain Eq. 14 matrices `A_ii` (Eq. 7, N x 7) at the poses `at` with their
/// joints, and J1 at each pose.
fn chain_matrices(stage: &Prepared, at: &[(Pose, Joints)]) -> ([DMatrix<f64>; N_CHAINS], Vec<Matrix3<f64>>) {
    let (j1s, rows): (Vec<_>, Vec<_>) = at
        .iter()
        .map(|(x, q)| {
            let (s, e, ug) = stage.units_at(x, q, Trig::of(x));
            j1_and_rows(stage, &s, &e, &ug)
        })
        .unzip();
    let a = std::array::from_fn(|i| DMatrix::from_fn(at.len(), PER_CHAIN, |k, c| rows[k][i][c]));
    (a, j1s)
}

/// The SVD of chain `chain`'s matrix; an error only for one that does not converge (the
/// observations are checked finite before).
fn chain_svd(a: DMatrix<f64>, chain: usize, vectors: bool) -> Result<SVD<f64, nalgebra::Dyn, nalgebra::Dyn>, KinError> {
    SVD::try_new(a, vectors, vectors, f64::EPSILON, 1000)
        .ok_or_else(|| KinError::NonFinite { what: format!("the Eq. 14 matrix of chain {} has no SVD", chain + 1) })
}

/// Per-chain rank of Eq. 14 for the plan: A_ii built at the commanded poses IK(p, target)
/// (at the reached poses a structural null is blurred by the errors themselves into a tiny
/// singular value that would amplify noise).
pub fn plan_ranks(p: &Params, obs: &[GridObservation]) -> Result<[usize; N_CHAINS], KinError> {
    let stage = Prepared::new(p);
    let plan = obs.iter().map(|o| Ok((o.target, stage.inverse(&o.target)?))).collect::<Result<Vec<_>, KinError>>()?;
    let (a, _) = chain_matrices(&stage, &plan);
    let mut ranks = [0; N_CHAINS];
    for (i, ai) in a.into_iter().enumerate() {
        let sv = chain_svd(ai, i, false)?.singular_values;
        let eps = sv.max() * DECOUPLED_RANK_TOL;
        ranks[i] = sv.iter().filter(|&&s| s > eps).count();
    }
    Ok(ranks)
}

/// One linearised Eq. 14 solve: the parameter step, what each chain's matrix showed, and
/// what is needed to write the step as a linear map of the pose residuals ([`Self::map`]).
pub struct LinearStep {
    pub delta: ParamVector,
    pub chains: Vec<ChainSolve>,
    /// Per chain the truncated pseudo-inverse `A_i^+` (7 x N).
    pinvs: Vec<DMatrix<f64>>,
    j1s: Vec<Matrix3<f64>>,
}

impl LinearStep {
    /// The linear map (21 x 3N) from the unweighted pose residuals to the step:
    /// `delta_i = A_i^+ (J1 row i . dX)`.
    pub fn map(&self) -> DMatrix<f64> {
        DMatrix::from_fn(N_PARAMS, 3 * self.j1s.len(), |row, col| {
            let (i, c, k, m) = (row / PER_CHAIN, row % PER_CHAIN, col / 3, col % 3);
            self.pinvs[i][(c, k)] * self.j1s[k][(i, m)]
        })
    }
}

/// The paper's Eq. 14 at `p`, the core of `decoupled`: per chain stack the rows `A_ii`
/// (Eq. 7) at the poses FK(p, q) reached with the observations' joints, and the
/// right-hand sides `J1 row i . dX_n` (dX the measured minus the modelled pose); solve by
/// the pseudo-inverse truncated to the plan's ranks ([`plan_ranks`]).
pub fn eq14(p: &Params, obs: &[GridObservation]) -> Result<LinearStep, KinError> {
    linear_step(p, obs, &plan_ranks(p, obs)?)
}

/// [`eq14`] with the plan's ranks given (decoupled-iterated re-linearises with the ranks
/// of the first solve).
pub fn linear_step(p: &Params, obs: &[GridObservation], ranks: &[usize; N_CHAINS]) -> Result<LinearStep, KinError> {
    let stage = Prepared::new(p);
    let reached = obs.iter().map(|o| Ok((reached_prepared(&stage, o)?, o.q))).collect::<Result<Vec<_>, KinError>>()?;
    let (a, j1s) = chain_matrices(&stage, &reached);
    let mut delta = ParamVector::zeros();
    let mut chains = Vec::with_capacity(N_CHAINS);
    let mut pinvs = Vec::with_capacity(N_CHAINS);
    for (i, ai) in a.into_iter().enumerate() {
        let b = DVector::from_fn(obs.len(), |k, _| {
            let dx = obs[k].measured.minus(&reached[k].0);
            (0..3).map(|m| j1s[k][(i, m)] * dx[m]).sum::<f64>()
        });
        let svd = chain_svd(ai, i, true)?;
        let rank = ranks[i].min(svd.singular_values.len());
        let pinv = truncated_pinv(&svd, rank);
        let d = &pinv * b;
        for c in 0..PER_CHAIN {
            delta[i * PER_CHAIN + c] = d[c];
        }
        chains.push(ChainSolve { chain: i + 1, rank, singular_values: svd.singular_values.iter().copied().collect() });
        pinvs.push(pinv);
    }
    Ok(LinearStep { delta, chains, pinvs, j1s })
}

/// `V S^+ U^T` with the `rank` largest singular values kept (nalgebra orders them).
fn truncated_pinv(svd: &SVD<f64, nalgebra::Dyn, nalgebra::Dyn>, rank: usize) -> DMatrix<f64> {
    let (u, v_t) = (svd.u.as_ref().expect("U requested"), svd.v_t.as_ref().expect("V requested"));
    let mut out = DMatrix::zeros(v_t.ncols(), u.nrows());
    for k in (0..rank).filter(|&k| svd.singular_values[k] > 0.0) {
        out += v_t.row(k).transpose() * u.column(k).transpose() / svd.singular_values[k];
    }
    out
}

/// Size of a parameter step in mm (angles times 100 mm).
fn step_mm(d: &ParamVector) -> f64 {
    (0..N_PARAMS)
        .map(|j| if ParamKind::ALL[j % PER_CHAIN].is_angle() { d[j].abs() * 100.0 } else { d[j].abs() })
        .fold(0.0, f64::max)
}

struct Fit {
    fitted: Params,
    /// Where the last step was linearised.
    at: Params,
    /// The last Eq. 14 solve (at `at`).
    step: LinearStep,
    iterations: usize,
    converged: bool,
    stop: SolverStop,
}

fn fit(input: &IdentifyInput, obs: &Usable, solves: Solves) -> Result<Fit, IdentifyError> {
    let iterate = solves == Solves::UntilConverged;
    let kinematic_error = |source| IdentifyError::Kinematics { during: "Eq. 14".into(), source };
    let mut p = input.nominal;
    let max = if iterate { MAX_ITERATIONS } else { 1 };
    let mut last = None;
    let mut converged = !iterate;
    let mut stop = if iterate { SolverStop::IterationLimit(MAX_ITERATIONS) } else { SolverStop::OneLinearSolve };
    let mut iterations = 0;
    let mut ranks = None;
    for _ in 0..max {
        iterations += 1;
        // The first solve is `eq14`; the re-linearised ones keep its (the plan's) ranks.
        let step = match ranks {
            None => eq14(&p, &obs.obs),
            Some(r) => linear_step(&p, &obs.obs, &r),
        }
        .map_err(kinematic_error)?;
        ranks = Some(std::array::from_fn(|i| step.chains[i].rank));
        let delta = step.delta;
        let at = p;
        let next = p.perturbed(&delta);
        // A step whose stage cannot reach every pose is a divergence, not a result.
        if iterate && {
            let kn = Prepared::new(&next);
            obs.obs.iter().any(|o| reached_prepared(&kn, o).is_err())
        } {
            stop = SolverStop::LeftReach;
            converged = false;
            last = Some((at, step, at));
            break;
        }
        p = next;
        let small = step_mm(&delta) < 1e-10;
        last = Some((at, step, p));
        if iterate && small {
            converged = true;
            stop = SolverStop::StepBelowTolerance(iterations);
            break;
        }
    }
    let (at, step, fitted) =
        last.ok_or(IdentifyError::Failed { method: Method::Decoupled, why: "no iteration ran".into() })?;
    Ok(Fit { fitted, at, step, iterations, converged, stop })
}

/// Run `decoupled` (one solve) or `decoupled-iterated`.
pub fn run(input: &IdentifyInput, obs: &Usable, solves: Solves) -> Result<Identification, IdentifyError> {
    let method = match solves {
        Solves::Once => Method::Decoupled,
        Solves::UntilConverged => Method::DecoupledIterated,
    };
    let f = fit(input, obs, solves)?;
    let floor = match solves {
        Solves::Once => Some(linearisation_floor(&f, obs)?),
        Solves::UntilConverged => None,
    };
    finish(input, obs, method, f, &[], floor)
}

/// One solve from nominal leaves an error its noise covariance does not hold (the model is
/// linearised once, at nominal, 0.1 deg and 0.1 mm away): the step a solve re-linearised at
/// the estimate would take measures it (at the least-squares optimum that step is zero,
/// whatever the noise, so what it holds is the linearisation's share alone).
fn linearisation_floor(f: &Fit, obs: &Usable) -> Result<ParamVector, IdentifyError> {
    let ranks = std::array::from_fn(|i| f.step.chains[i].rank);
    let step = linear_step(&f.fitted, &obs.obs, &ranks).map_err(|source| IdentifyError::Kinematics {
        during: "Eq. 14 re-linearised at the estimate".into(),
        source,
    })?;
    Ok(step.delta)
}

/// The paper's literal procedure: a decoupled result with alpha and beta replaced by the
/// assistant's values, nothing re-solved. Kept as a labelled reproduction.
pub fn paper_replace(input: &IdentifyInput, obs: &Usable) -> Result<Identification, IdentifyError> {
    let a = input.assist.ok_or(IdentifyError::NeedsAssist { method: Method::PaperReplace })?;
    let angles: Vec<usize> = (0..N_PARAMS).filter(|&j| ParamKind::ALL[j % PER_CHAIN].is_angle()).collect();
    if let Some(&j) = angles.iter().find(|&&j| !a.sigma[j].is_finite()) {
        return Err(IdentifyError::BadInput {
            what: format!(
                "paper-replace takes {} from the assistant measurements, but they do not give it",
                param_label(j)
            ),
        });
    }
    let mut f = fit(input, obs, Solves::Once)?;
    let decoupled_after = super::observations::residuals(&f.fitted, &obs.obs)
        .map_err(|source| IdentifyError::Kinematics { during: "decoupled residuals".into(), source })?;
    let before = super::validation::ErrorStats::from_errors(&decoupled_after);
    let (mut v, av) = (f.fitted.to_vector(), a.params.to_vector());
    for &j in &angles {
        v[j] = av[j];
    }
    f.fitted = f.fitted.with_vector(&v);
    let mut id = finish(input, obs, Method::PaperReplace, f, &angles, None)?;
    let after = &id.residuals.after_stats;
    id.notes.insert(
        0,
        format!(
            "REPRODUCTION of the paper's literal procedure (section 4.2): alpha and beta of the Eq. 14 result replaced by the assistant's values without re-solving. Grid residual |dp| RMS {:.2} um with the Eq. 14 values, {:.2} um after the replacement ({:.1}x): during the fit the other parameters absorbed the angle errors, and taking the angles away leaves them wrong.",
            before.dp.rms,
            after.dp.rms,
            after.dp.rms / before.dp.rms.max(1e-12)
        ),
    );
    Ok(id)
}

/// The estimate's covariance: K = map * diag(sigma) on the grid rows (the data are weighted
/// by 1/sigma), replaced rows taking the assistant value as it is; with the linearisation's
/// floor as a bias of its size when given.
fn covariance(
    input: &IdentifyInput,
    obs: &Usable,
    f: &Fit,
    replaced: &[usize],
    floor: Option<&ParamVector>,
) -> Result<ParamCovariance, IdentifyError> {
    let sigma = input.precision;
    let kinematic_error = IdentifyError::kinematics;
    let gm_at = grid_model(&f.at, &obs.obs, &sigma).map_err(kinematic_error("linearising at the estimate"))?;
    let replaced_prior = input
        .assist
        .filter(|_| !replaced.is_empty())
        .map(|a| super::prior::AssistPrior::new(a, replaced, super::prior::Correlations::Dropped));
    let dm = DataModel::new(&gm_at.h, replaced_prior.as_ref());
    let w = [sigma.xy_mm, sigma.xy_mm, sigma.theta_rad];
    let map = f.step.map();
    let mut estimator = DMatrix::zeros(N_PARAMS, dm.rows());
    for r in 0..N_PARAMS {
        for c in 0..dm.grid_rows {
            estimator[(r, c)] = map[(r, c)] * w[c % 3];
        }
    }
    for &j in replaced {
        estimator.row_mut(j).fill(0.0);
        if let Some(row) = dm.prior_row(j) {
            estimator[(j, row)] = dm.priors[row - dm.grid_rows].sigma;
        }
    }
    let mut cov = dm.error_covariance(&estimator, &super::uncertainty::gauge_prior(&input.nominal, &input.tolerance));
    // The linearisation's error, a bias of the size the next step shows (its second moment).
    if let Some(d) = floor {
        cov += d * d.transpose();
    }
    Ok(cov)
}

fn finish(
    input: &IdentifyInput,
    obs: &Usable,
    method: Method,
    f: Fit,
    replaced: &[usize],
    floor: Option<ParamVector>,
) -> Result<Identification, IdentifyError> {
    let sigma = input.precision;
    let kinematic_error = IdentifyError::kinematics;
    let cov = covariance(input, obs, &f, replaced, floor.as_ref())?;
    let predicted = input.regions.iter().map(|r| predict(&f.fitted, &cov, r)).collect();
    let gm = grid_model(&f.fitted, &obs.obs, &sigma).map_err(kinematic_error("residuals at the estimate"))?;
    let (params, cov_g) = gauge_with_covariance(&f.fitted, Some(&cov));
    let what = format!("grid only: {} poses at {} orientation(s)", obs.obs.len(), obs.orientations);
    let plan =
        plan_model(&f.fitted, &obs.obs, &sigma).map_err(kinematic_error("evaluating the plan at the estimate"))?;
    let ident = identifiability::analyse(&what, &plan, &params, &input.nominal, cov_g.as_ref(), input.assist, replaced);
    let terms = super::exact::Chi2Terms { fitted: N_PARAMS - nullity(&f.step.chains), ..Default::default() };
    let residuals = residual_report(&input.nominal, obs, &gm.residuals, &sigma, terms)?;
    let mut notes = vec![format!(
        "pseudo-inverse with relative rank tolerance {DECOUPLED_RANK_TOL:.0e}: ranks {} of 7 per chain; in the {} unobservable directions it returns the minimum-norm solution",
        f.step.chains.iter().map(|c| c.rank.to_string()).collect::<Vec<_>>().join(", "),
        nullity(&f.step.chains)
    )];
    notes.extend(ident.confirmed.iter().cloned());
    if method == Method::Decoupled {
        notes.push(format!(
            "first-order model linearised once at nominal: with 0.1 deg angle errors it leaves a floor that decoupled-iterated removes (a solve at the estimate would move it {:.2} um; the predicted error holds that)",
            floor.as_ref().map_or(0.0, step_mm) * 1e3
        ));
    }
    if !f.converged {
        notes.push(format!("decoupled-iterated did not converge: {}", f.stop));
    }
    let held = replaced
        .iter()
        .map(|&j| super::identification::HeldParam {
            index: j,
            value: f.fitted.to_vector()[j],
            why: "replaced by the assistant's value after the Eq. 14 solve (paper section 4.2)".into(),
        })
        .collect();
    Ok(Identification {
        method,
        platform_axis: super::identification::PlatformAxis::of(&params, cov_g.as_ref()),
        params,
        fitted: f.fitted,
        covariance: cov_g,
        free: (0..N_PARAMS).filter(|j| !replaced.contains(j)).collect(),
        held,
        residuals,
        identifiability: ident,
        predicted,
        solver: SolverReport { iterations: f.iterations, converged: f.converged, stop: f.stop },
        decoupled: Some(DecoupledReport {
            rank_tol: DECOUPLED_RANK_TOL,
            chains: f.step.chains,
            iterations: f.iterations,
        }),
        skipped: Vec::new(),
        notes,
    })
}

fn nullity(chains: &[ChainSolve]) -> usize {
    chains.iter().map(|c| PER_CHAIN - c.rank).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::testdata::{Campaign, grid_plan};
    use crate::identify::{IdentifyInput, PoseSigma, identify};
    use crate::model::jacobian::chain_row;
    use crate::model::kinematics::chain_states;
    use crate::model::{THETA0_DEG, param_index};

    fn input(obs: &[GridObservation]) -> IdentifyInput<'_> {
        let mut i = IdentifyInput::new(Params::nominal(), obs, None, PoseSigma::tracker_um(10.0, 28.0));
        i.regions.clear();
        i
    }

    #[test]
    fn rank_is_4_per_chain_at_one_orientation_and_6_at_three() {
        let mut c = Campaign::new(11, 0.01, 0.01);
        let p = Params::nominal();
        let one = c.grid_obs();
        assert_eq!(plan_ranks(&p, &one).unwrap(), [4, 4, 4]);
        let three = c.grid_obs3();
        assert_eq!(plan_ranks(&p, &three).unwrap(), [6, 6, 6]);
        let chains = linear_step(&p, &three, &[6, 6, 6]).unwrap().chains;
        assert!(chains.iter().all(|ch| ch.rank == 6 && ch.singular_values.len() == 7), "{chains:?}");
    }

    #[test]
    fn eq14_solves_the_least_squares_problem_at_the_plan_s_ranks() {
        // Three orientations: rank 6 per chain (the d0-A null); the step is the map of the
        // pose residuals.
        let mut c = Campaign::new(15, 0.05, 0.05);
        let p = Params::nominal();
        let obs = c.grid_obs3();
        let step = eq14(&p, &obs).unwrap();
        assert_eq!(step.chains.iter().map(|ch| ch.rank).collect::<Vec<_>>(), vec![6, 6, 6]);
        // The map applied to the pose residuals gives the step.
        let stage = Prepared::new(&p);
        let dx = DVector::from_iterator(
            3 * obs.len(),
            obs.iter().flat_map(|o| o.measured.minus(&reached_prepared(&stage, o).unwrap())),
        );
        let from_map = step.map() * dx;
        let d = DVector::from_column_slice(step.delta.as_slice());
        assert!((&from_map - &d).amax() < 1e-12 * d.amax(), "{:e}", (&from_map - &d).amax());
    }

    #[test]
    fn alpha_column_is_collinear_with_a_when_built_with_constant_d() {
        // docs/model.md#structural-facts: with one constant d_i (Table 6's 131.81 mm) instead of each pose's s_i,
        // the alpha column is exactly a combination of the xa, ya columns; with s_i it is not.
        let p = Params::nominal();
        let poses = grid_plan(&[THETA0_DEG]);
        for (d_const, collinear) in [(Some(131.81), true), (None, false)] {
            let mut m = DMatrix::<f64>::zeros(poses.len(), 3);
            for (k, x) in poses.iter().enumerate() {
                let q = crate::model::inverse(&p, x).unwrap();
                let mut st = chain_states(&p, x, &q)[0];
                if let Some(d) = d_const {
                    st.s = d;
                }
                let row = chain_row(p.chains[0].alpha, p.chains[0].l3, &st);
                m[(k, 0)] = row[0];
                m[(k, 1)] = row[4];
                m[(k, 2)] = row[5];
            }
            let rel = identifiability::relative_singular_values(&m, &[0, 1, 2]);
            if collinear {
                assert!(rel[2] < 1e-12, "constant d: {rel:?}");
            } else {
                assert!(rel[2] > 1e-6, "own s_i: {rel:?}");
            }
        }
    }

    #[test]
    fn decoupled_predicts_the_floor_its_one_linearisation_leaves() {
        // Noise-free data weighed as a 0.5 um tracker's: nearly all of decoupled's error is
        // the one linearisation's, which a noise covariance alone does not predict. Judged
        // against the truth on its own lattice (IK with the estimate, FK with the truth).
        let mut c = Campaign::new(12, 0.1, 0.1).noiseless();
        let obs = c.grid_obs();
        let mut i = input(&obs);
        i.precision = PoseSigma::tracker_um(0.5, 28.0);
        i.regions = vec![crate::identify::Region { step_mm: 1.0, ..crate::identify::Region::disc_at_theta0(10.0) }];
        let one = identify(&i, Method::Decoupled).unwrap();
        let (mut s2, mut s2t, mut n) = (0.0, 0.0, 0.0);
        for (i, j) in (-10..=10).flat_map(|i| (-10..=10).map(move |j| (i, j))).filter(|(i, j)| i * i + j * j <= 100) {
            let target = Pose::from_deg(i as f64, j as f64, THETA0_DEG);
            let q = crate::model::inverse(&one.params, &target).unwrap();
            let reached = crate::model::forward(&c.truth, &q, &target).unwrap();
            let d = reached.minus(&target);
            (s2, s2t, n) = (s2 + d[0] * d[0] + d[1] * d[1], s2t + d[2] * d[2], n + 1.0);
        }
        let (um, arcsec) = ((s2 / n).sqrt() * 1e3, crate::model::arcsec((s2t / n).sqrt()));
        let p = &one.predicted[0];
        assert!(um > 0.05, "a floor to predict: {um} um");
        assert!(um <= p.rms_upper95_um && arcsec <= p.theta_rms_upper95_arcsec, "truth {um} um {arcsec}\" vs {p:?}");
        // ... and not by predicting everything: within 3x of the truth.
        assert!(p.figure.rms_um < 3.0 * um, "{} um predicted, {um} um true", p.figure.rms_um);
    }

    #[test]
    fn decoupled_leaves_a_first_order_floor_that_iterating_removes() {
        let mut c = Campaign::new(12, 0.1, 0.1).noiseless();
        let obs = c.grid_obs();
        let one = identify(&input(&obs), Method::Decoupled).unwrap();
        let it = identify(&input(&obs), Method::DecoupledIterated).unwrap();
        assert!(it.solver.converged, "{}", it.solver.stop);
        let (r1, r2) = (one.residuals.after_stats.dp.rms, it.residuals.after_stats.dp.rms);
        assert!(r1 > 0.05, "first-order floor {r1} um");
        // what is left is the part of the loop residual in the plan's dropped (structurally
        // unobservable) directions, blurred to nanometres by the errors themselves
        assert!(r2 < 0.02 && r2 < r1 / 40.0, "iterated {r2} um vs {r1} um");
        // The true error over r10 at theta0 does not grow; what is left (under a micrometre)
        // comes from beta, l3 being only blurred-observable at one orientation.
        let e_it = c.true_max_error_mm(&it.params, 10.0, &[THETA0_DEG]);
        let e_one = c.true_max_error_mm(&one.params, 10.0, &[THETA0_DEG]);
        // (equal within 5 %: on noise-free data both sit at that blur, 0.9 um here)
        assert!(e_it < 1.5e-3 && e_it <= 1.05 * e_one, "iterated {e_it} mm, one solve {e_one} mm");
    }

    #[test]
    fn decoupled_recovers_small_errors_to_the_noise() {
        let mut c = Campaign::new(13, 0.01, 0.01);
        let obs = c.grid_obs();
        let id = identify(&input(&obs), Method::Decoupled).unwrap();
        let (before, before_theta) = c.true_max_errors(&Params::nominal(), 10.0, &[THETA0_DEG]);
        let (after, after_theta) = c.true_max_errors(&id.params, 10.0, &[THETA0_DEG]);
        assert!(after < before / 2.0 && after < 0.008, "before {before} mm, after {after} mm");
        // and the orientation: the fitted beta are kept as fitted (no platform gauge on a fit)
        assert!(after_theta < before_theta, "before {before_theta} rad, after {after_theta} rad");
        let d = id.decoupled.as_ref().unwrap();
        assert_eq!(d.chains.len(), 3);
        assert!(d.chains.iter().all(|c| c.singular_values.len() == 7));
        // alpha is identified (not in the null space): it moved off nominal
        let a = param_index(0, ParamKind::Alpha);
        assert!(id.params.to_vector()[a] != 0.0);
    }

    #[test]
    fn paper_replace_is_worse_than_the_decoupled_fit() {
        let mut c = Campaign::new(14, 0.1, 0.1);
        let obs = c.grid_obs();
        let assist = c.assist();
        let mut inp = input(&obs);
        inp.assist = Some(&assist);
        let dec = identify(&inp, Method::Decoupled).unwrap();
        let rep = identify(&inp, Method::PaperReplace).unwrap();
        assert!(
            rep.residuals.after_stats.dp.rms > 3.0 * dec.residuals.after_stats.dp.rms,
            "replace {} um vs decoupled {} um",
            rep.residuals.after_stats.dp.rms,
            dec.residuals.after_stats.dp.rms
        );
        assert!(rep.notes[0].starts_with("REPRODUCTION"), "{}", rep.notes[0]);
        let t = [THETA0_DEG - 3.0, THETA0_DEG, THETA0_DEG + 3.0];
        assert!(c.true_max_error_mm(&rep.params, 10.0, &t) > c.true_max_error_mm(&dec.params, 10.0, &t));
    }
}
