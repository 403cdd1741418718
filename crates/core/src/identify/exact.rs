//! The exact methods: output-error least squares on the forward kinematics by
//! Levenberg-Marquardt (nonlinear, combined, fused).
//!
//! Residual per pose: measured pose - FK(params, q), FK seeded at the target; weights
//! 1/sigma_xy on x and y and 1/sigma_theta on theta, sigma from the tracker precision
//! (`PoseSigma::tracker_um(10, 28)`: 5 um and 42.5 arcsec; theta is thus weighted by what
//! it is actually measured to, not by a guessed lever arm). Sensitivity J = J1^-1 J2 at
//! the reached pose.
//!
//! - nonlinear: grid only; the parameters the grid cannot identify (rank test in the
//!   preferred order of `identifiability::preferred_order`) stay nominal and are named.
//! - combined: alpha, beta held at the assistant's values; the other five per chain
//!   re-identified from the grid with them fixed (those the grid cannot see stay nominal).
//! - fused: all 21, each assistant value a prior row (value - assistant)/sigma.

use super::covariance::{ParamCovariance, gauge_with_covariance};
use super::error::IdentifyError;
use super::identifiability::{self, Direction, preferred_order, select_free};
use super::identification::{HeldParam, Identification, Residuals, SolverReport};
use super::input::IdentifyInput;
use super::lm::{self, LmSettings};
use super::method::Method;
use super::observations::{Usable, grid_model, plan_model, residuals, weighted_residuals, weighted_sensitivity};
use super::prior::{AssistPrior, Correlations};
use super::uncertainty::{DataModel, predict};
use super::validation::ErrorStats;
use crate::model::kinematics::Prepared;
use crate::model::{N_PARAMS, PER_CHAIN, ParamKind, ParamVector, Params, Pose, param_label};
use nalgebra::{DMatrix, DVector};

/// What an exact fit produced, before any report: the fitted stage, which parameters were
/// fitted and which held, and the solver's outcome.
#[derive(Debug, Clone)]
pub struct ExactFit {
    /// Where the fit started (nominal, or with the assistant's values put in).
    pub base: Params,
    pub fitted: Params,
    /// Fitted parameters (indices into the 21), ascending.
    pub free: Vec<usize>,
    /// Candidates the rank test rejected (held at the start point). Held at nominal, the
    /// parameters they trade against absorb their error; measured against the simulated
    /// truth this beats settling them at the tolerance prior's most likely point (the
    /// truth in the measured frame carries the world frame's rotation in every A_i).
    pub rejected: Vec<usize>,
    /// Parameters taken from the assistant and held (combined's alpha, beta).
    pub from_assist: Vec<usize>,
    /// The assistant values that are prior rows of the fit (fused: every measured one,
    /// correlations kept; `None` for the others).
    pub prior: Option<AssistPrior>,
    /// What the fit used, in words (the identifiability report's heading).
    pub data: String,
    pub lm: lm::LmOutcome,
}

/// What an exact method fits, decided once per method: the start point, the parameters
/// taken from the assistant and held, the prior rows, the candidates of the rank test and
/// the data in words.
struct Setup {
    base: Params,
    from_assist: Vec<usize>,
    prior: Option<AssistPrior>,
    candidates: Vec<usize>,
    data: String,
    lm: LmSettings,
}

fn setup(input: &IdentifyInput, obs: &Usable, method: Method) -> Result<Setup, IdentifyError> {
    let mut base = input.nominal;
    let mut from_assist: Vec<usize> = Vec::new();
    let mut prior = None;
    let mut candidates: Vec<usize> = (0..N_PARAMS).collect();
    let mut lm = LmSettings::default();
    let (n, k) = (obs.obs.len(), obs.orientations);
    let data = match method {
        Method::Nonlinear => format!("grid only: {n} poses at {k} orientation(s)"),
        Method::Combined => {
            let a = input.assist.ok_or(IdentifyError::NeedsAssist { method })?;
            for j in 0..N_PARAMS {
                if ParamKind::ALL[j % PER_CHAIN].is_angle() {
                    if !a.sigma[j].is_finite() {
                        return Err(IdentifyError::BadInput {
                            what: format!(
                                "combined takes {} from the assistant measurements, but they do not give it",
                                param_label(j)
                            ),
                        });
                    }
                    from_assist.push(j);
                }
            }
            let v = a.params.to_vector();
            let mut bv = base.to_vector();
            for &j in &from_assist {
                bv[j] = v[j];
            }
            base = base.with_vector(&bv);
            candidates.retain(|j| !from_assist.contains(j));
            format!("grid ({n} poses at {k} orientation(s)) + assistant alpha, beta")
        }
        Method::Fused => {
            let a = input.assist.ok_or(IdentifyError::NeedsAssist { method })?;
            let p = AssistPrior::measured(a, Correlations::Kept);
            let v = a.params.to_vector();
            let mut bv = base.to_vector();
            for &j in &p.index {
                bv[j] = v[j];
            }
            // Start from the assistant's stage if it reaches every pose, else from nominal.
            let start = base.with_vector(&bv);
            let stage = Prepared::new(&start);
            if obs.obs.iter().all(|o| super::observations::reached_prepared(&stage, o).is_ok()) {
                base = start;
                // There the fit starts near its minimum: Gauss-Newton from the first step.
                // The strong prior rows leave the data's directions weak in the scaled
                // problem (singular values far below 1), and the default damping held
                // them back until it had decayed, a third per step: twice the iterations.
                lm.lambda0 = 0.0;
            }
            let data = format!("grid ({n} poses at {k} orientation(s)) + {} assistant priors (correlated)", p.len());
            prior = Some(p);
            data
        }
        _ => return Err(IdentifyError::Failed { method, why: "not an exact-model method".into() }),
    };
    Ok(Setup { base, from_assist, prior, candidates, data, lm })
}

/// The fit of nonlinear, combined or fused: start point, free-set selection (rank test on
/// the plan at the start point) and Levenberg-Marquardt over the free parameters.
pub fn fit(input: &IdentifyInput, obs: &Usable, method: Method) -> Result<ExactFit, IdentifyError> {
    let sigma = input.precision;
    let kinematic_error = IdentifyError::kinematics;
    let Setup { base, from_assist, prior, candidates, data, lm: settings } = setup(input, obs, method)?;

    // Which parameters the data identify, at the start point.
    let plan0 =
        plan_model(&base, &obs.obs, &sigma).map_err(kinematic_error("evaluating the plan at the start point"))?;
    let (free, rejected) = select_free(&stack_prior(&plan0, prior.as_ref()), &preferred_order(&candidates));
    let rows = 3 * obs.obs.len() + prior.as_ref().map_or(0, AssistPrior::len);
    if rows < free.len() {
        return Err(IdentifyError::TooFewPoses {
            usable: obs.obs.len(),
            needed: free.len().div_ceil(3),
            why: format!("{} parameters to fit, 3 equations per pose", free.len()),
            skipped: obs.skipped.clone(),
        });
    }

    let (fitted, outcome) = levenberg_marquardt(&base, &free, obs, &sigma, prior.as_ref(), &settings)?;
    Ok(ExactFit { base, fitted, free, rejected, from_assist, prior, data, lm: outcome })
}

/// Levenberg-Marquardt over `free`, the other parameters held at their values in `start`.
fn levenberg_marquardt(
    start: &Params,
    free: &[usize],
    obs: &Usable,
    sigma: &super::input::PoseSigma,
    prior: Option<&AssistPrior>,
    settings: &LmSettings,
) -> Result<(Params, lm::LmOutcome), IdentifyError> {
    let v0 = start.to_vector();
    let x0 = DVector::from_iterator(free.len(), free.iter().map(|&j| v0[j]));
    let set = |x: &DVector<f64>| {
        let mut v = v0;
        for (k, &j) in free.iter().enumerate() {
            v[j] = x[k];
        }
        v
    };
    let prior_rows = prior.map(|p| p.rows(free));
    let n_prior = prior.map_or(0, AssistPrior::len);
    // The residual evaluation keeps the reached poses: the sensitivity is only needed where
    // a step is accepted.
    let residual = |x: &DVector<f64>| {
        let v = set(x);
        let stage = Prepared::new(&start.with_vector(&v));
        let (gr, reached) = weighted_residuals(&stage, &obs.obs, sigma)?;
        let g = gr.len();
        let mut r = DVector::zeros(g + n_prior);
        r.rows_mut(0, g).copy_from(&gr);
        if let Some(p) = prior {
            r.rows_mut(g, n_prior).copy_from(&p.residuals(&v));
        }
        Ok::<_, crate::model::KinError>((r, (stage, reached)))
    };
    let jacobian = |_: &DVector<f64>, (stage, reached): &(Prepared, Vec<Pose>)| {
        let gh = weighted_sensitivity(stage, reached, sigma, free)?;
        let g = gh.nrows();
        let mut h = DMatrix::zeros(g + n_prior, free.len());
        h.view_mut((0, 0), (g, free.len())).copy_from(&gh);
        if let Some(rows) = &prior_rows {
            h.view_mut((g, 0), (n_prior, free.len())).copy_from(rows);
        }
        Ok(h)
    };
    let out =
        lm::solve_lazy(x0, settings, residual, jacobian).map_err(IdentifyError::kinematics("Levenberg-Marquardt"))?;
    Ok((start.with_vector(&set(&out.x)), out))
}

/// Run nonlinear, combined or fused: [`fit`], then the covariance, the identifiability and
/// the residual reports at the solution.
pub fn run(input: &IdentifyInput, obs: &Usable, method: Method) -> Result<Identification, IdentifyError> {
    let nominal = input.nominal;
    let sigma = input.precision;
    let assist = input.assist;
    let kinematic_error = IdentifyError::kinematics;
    let ExactFit { base, fitted, free, rejected, from_assist, prior, data, lm: out } = fit(input, obs, method)?;

    // Covariance and prediction at the solution. The data model's prior rows are the fit's
    // (fused), else the held angles (combined), which are not fitted.
    let gm = grid_model(&fitted, &obs.obs, &sigma).map_err(kinematic_error("evaluating the model at the solution"))?;
    let held_prior =
        assist.filter(|_| !from_assist.is_empty()).map(|a| AssistPrior::new(a, &from_assist, Correlations::Dropped));
    let model_prior = prior.as_ref().or(held_prior.as_ref());
    let dm = DataModel::new(&gm.h, model_prior);
    let mut fit_rows: Vec<usize> = (0..dm.grid_rows).collect();
    if prior.is_some() {
        fit_rows.extend(dm.prior_rows());
    }
    let estimator = dm.exact_estimator(&free, &fit_rows, &from_assist);
    let cov = dm.error_covariance(&estimator, &super::uncertainty::gauge_prior(&input.nominal, &input.tolerance));
    let predicted = input.regions.iter().map(|r| predict(&fitted, &cov, r)).collect();

    // Identifiability of what this method uses (the plan, at the solution).
    let plan = plan_model(&fitted, &obs.obs, &sigma).map_err(kinematic_error("evaluating the plan at the solution"))?;
    let used = stack_prior(&plan, model_prior);
    let (params, cov_g) = gauge_with_covariance(&fitted, Some(&cov));
    let held_indices: Vec<usize> = from_assist.iter().chain(&rejected).copied().collect();
    let ident = identifiability::analyse(&data, &used, &params, &nominal, cov_g.as_ref(), assist, &held_indices);
    let held = held_params(&base, &from_assist, &rejected, &ident.directions, method);
    let prior_chi2 = prior.as_ref().map(|p| p.chi2(&fitted.to_vector()));
    let prior_rows = prior.as_ref().map_or(0, AssistPrior::len);
    let residuals = residual_report(
        &nominal,
        obs,
        &gm.residuals,
        &sigma,
        Chi2Terms { fitted: free.len(), prior_rows, prior_chi2: prior_chi2.unwrap_or(0.0) },
    )?;
    // Values far off nominal that the assistant measured too: said, not flagged.
    let mut notes = ident.confirmed.clone();
    if !out.converged() {
        notes.push(format!("Levenberg-Marquardt did not converge: {}", out.stop));
    }
    Ok(Identification {
        method,
        platform_axis: super::identification::PlatformAxis::of(&params, cov_g.as_ref()),
        params,
        fitted,
        covariance: cov_g,
        free,
        held,
        residuals,
        identifiability: ident,
        predicted,
        solver: SolverReport {
            iterations: out.iterations,
            converged: out.converged(),
            stop: super::identification::SolverStop::Lm(out.stop),
        },
        decoupled: None,
        skipped: Vec::new(),
        notes,
    })
}

/// Grid sensitivity (rows over the 21) with the prior's whitened rows below it.
pub fn stack_prior(h: &DMatrix<f64>, prior: Option<&AssistPrior>) -> DMatrix<f64> {
    let Some(p) = prior else { return h.clone() };
    let (g, n) = (h.nrows(), h.ncols());
    let all: Vec<usize> = (0..n).collect();
    let mut out = DMatrix::zeros(g + p.len(), n);
    out.view_mut((0, 0), (g, n)).copy_from(h);
    out.view_mut((g, 0), (p.len(), n)).copy_from(&p.rows(&all));
    out
}

/// What was held, at which value and why (the reason from the identifiability report).
pub fn held_params(
    base: &Params,
    from_assist: &[usize],
    rejected: &[usize],
    dirs: &[Direction],
    method: Method,
) -> Vec<HeldParam> {
    let v = base.to_vector();
    let mut held: Vec<HeldParam> = from_assist
        .iter()
        .map(|&j| HeldParam {
            index: j,
            value: v[j],
            why: format!("taken from the assistant measurements and held ({method})"),
        })
        .collect();
    for &j in rejected {
        let reason = dirs
            .iter()
            .find(|d| d.kind == identifiability::DirectionKind::Unobservable && d.dominant.iter().any(|(k, _)| *k == j))
            .map(|d| d.text.clone())
            .unwrap_or_else(|| "adds no independent information to the data (rank test)".into());
        held.push(HeldParam { index: j, value: v[j], why: format!("held at nominal: {reason}") });
    }
    held.sort_by_key(|h| h.index);
    held
}

/// What a chi^2 per degree of freedom counts beside the grid residuals.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Chi2Terms {
    /// Parameters estimated (the rank the fit used).
    pub fitted: usize,
    /// Prior rows in the fit (fused: one per assistant value).
    pub prior_rows: usize,
    /// Their whitened squared residual.
    pub prior_chi2: f64,
}

/// Residuals before (nominal) and after (fitted), weighted chi^2 per degree of freedom:
/// (grid chi^2 + prior chi^2) / (3 N + prior rows - fitted parameters).
pub fn residual_report(
    nominal: &Params,
    obs: &Usable,
    after: &[[f64; 3]],
    sigma: &super::input::PoseSigma,
    terms: Chi2Terms,
) -> Result<Residuals, IdentifyError> {
    let before = residuals(nominal, &obs.obs)
        .map_err(|source| IdentifyError::Kinematics { during: "residuals at nominal".into(), source })?;
    let after = after.to_vec();
    let grid_chi2: f64 = after
        .iter()
        .map(|d| (d[0] / sigma.xy_mm).powi(2) + (d[1] / sigma.xy_mm).powi(2) + (d[2] / sigma.theta_rad).powi(2))
        .sum();
    let dof = (3 * after.len() + terms.prior_rows).saturating_sub(terms.fitted).max(1);
    Ok(Residuals {
        before_stats: ErrorStats::from_errors(&before),
        after_stats: ErrorStats::from_errors(&after),
        before,
        after,
        chi2_per_dof: (grid_chi2 + terms.prior_chi2) / dof as f64,
        dof,
    })
}

/// Covariance of a parameter vector's deviation, for tests and reports.
pub fn marginal_sigma(cov: &ParamCovariance) -> ParamVector {
    ParamVector::from_fn(|j, _| cov[(j, j)].max(0.0).sqrt())
}

#[cfg(test)]
mod tests {
    use super::super::testdata::Campaign;
    use super::super::{IdentifyInput, Method, identify};
    use crate::model::{N_PARAMS, ParamKind, param_index};

    #[test]
    fn nonlinear_recovers_noise_free_errors_at_three_orientations() {
        // Three orientations: rank 18; the map is recovered exactly (residuals at 1e-9 mm).
        let mut c = Campaign::new(3, 0.1, 0.1).noiseless();
        let obs = c.grid_obs3();
        let mut input = IdentifyInput::new(
            crate::model::Params::nominal(),
            &obs,
            None,
            super::super::PoseSigma::tracker_um(10.0, 28.0),
        );
        input.regions.clear();
        let id = identify(&input, Method::Nonlinear).unwrap();
        assert_eq!(id.free.len(), 18, "{:?}", id.free);
        assert_eq!(id.identifiability.rank, 18);
        assert!(id.residuals.after_stats.dp.max < 1e-6, "{:?}", id.residuals.after_stats);
        // In the gauge the parameters are the truth (d0/A fixed by the gauge).
        let (got, want) = (id.params.to_vector(), c.truth.to_vector());
        for j in 0..N_PARAMS {
            assert!((got[j] - want[j]).abs() < 1e-6, "{}: {} vs {}", crate::model::param_label(j), got[j], want[j]);
        }
    }

    #[test]
    fn nonlinear_at_one_orientation_holds_beta_l3_d0_and_names_them() {
        let mut c = Campaign::new(4, 0.01, 0.01);
        let obs = c.grid_obs();
        let input = IdentifyInput::new(crate::model::Params::nominal(), &obs, None, c.sigma);
        let id = identify(&input, Method::Nonlinear).unwrap();
        assert_eq!(id.identifiability.rank, 12);
        assert_eq!(id.free.len(), 12);
        for i in 0..3 {
            for k in [ParamKind::Beta, ParamKind::L3, ParamKind::D0] {
                let h = id.held.iter().find(|h| h.index == param_index(i, k)).expect("held");
                assert!(h.why.contains("held at nominal") && h.why.contains(&format!("A_{}", i + 1)), "{}", h.why);
            }
        }
        // the fit reaches the noise: chi^2 per dof near 1
        assert!((id.residuals.chi2_per_dof - 1.0).abs() < 0.35, "{}", id.residuals.chi2_per_dof);
    }

    #[test]
    fn fused_reaches_the_noise_floor() {
        // 0.1 deg / 0.1 mm errors, 49 poses at theta0, assistant priors: the true error
        // left over r10 at theta0 +- 3 is a few um, as the posterior predicts.
        let mut c = Campaign::new(5, 0.1, 0.1);
        let obs = c.grid_obs();
        let assist = c.assist();
        let input = IdentifyInput::new(crate::model::Params::nominal(), &obs, Some(&assist), c.sigma);
        let id = identify(&input, Method::Fused).unwrap();
        assert_eq!(id.free.len(), 21);
        assert_eq!(id.identifiability.rank, 21);
        let (before, before_theta) = c.true_max_errors(&crate::model::Params::nominal(), 10.0, &[57.0, 60.0, 63.0]);
        let (after, after_theta) = c.true_max_errors(&id.params, 10.0, &[57.0, 60.0, 63.0]);
        // orientation too: below the uncalibrated stage's and at the prediction's scale
        let predicted_theta_rad = (id.predicted[0].figure.rms_arcsec / 3600.0).to_radians();
        assert!(after_theta < before_theta / 5.0, "theta after {after_theta} rad, before {before_theta} rad");
        assert!(
            after_theta < 5.0 * predicted_theta_rad,
            "theta max {after_theta} rad, predicted rms {predicted_theta_rad}"
        );
        let predicted_max_mm = id.predicted[0].figure.max_um * 1e-3;
        assert!(before > 0.05, "uncalibrated {before}");
        assert!(
            after < 3.0 * predicted_max_mm && after < 0.006,
            "after {after} mm, predicted max {predicted_max_mm} mm"
        );
        assert!((id.residuals.chi2_per_dof - 1.0).abs() < 0.35, "{}", id.residuals.chi2_per_dof);
    }
}
