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

use super::identifiability::{self, Direction, preferred_order, select_free};
use super::lm::{self, LmSettings};
use super::observations::{Usable, grid_model, plan_model, residuals, weighted_residuals, weighted_sensitivity};
use super::uncertainty::{DataModel, predict};
use super::validation::ErrorStats;
use super::{
    HeldParam, Identification, IdentifyError, IdentifyInput, Method, ParamCovariance, Residuals, SolverReport,
    gauge_with_covariance,
};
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
    /// Candidates the rank test rejected (held at the start point).
    pub rejected: Vec<usize>,
    /// Parameters taken from the assistant and held (combined's alpha, beta).
    pub z: Vec<usize>,
    /// Assistant values used as priors: (index, value, sigma).
    pub priors: Vec<(usize, f64, f64)>,
    pub lm: lm::LmOutcome,
}

/// The fit of nonlinear, combined or fused: start point, free-set selection (rank test on
/// the plan at the start point) and Levenberg-Marquardt over the free parameters.
pub fn fit(input: &IdentifyInput, obs: &Usable, method: Method) -> Result<ExactFit, IdentifyError> {
    let nominal = input.nominal;
    let sigma = input.precision;
    let assist = input.assist;
    let kin = IdentifyError::kinematics;
    // Start point, parameters taken from the assistant (z), priors, candidates.
    let mut base = nominal;
    let mut z: Vec<usize> = Vec::new();
    let mut priors: Vec<(usize, f64, f64)> = Vec::new(); // (index, value, sigma)
    let mut candidates: Vec<usize> = (0..N_PARAMS).collect();
    match method {
        Method::Nonlinear => {}
        Method::Combined => {
            let a = assist.ok_or(IdentifyError::NeedsAssist { method })?;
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
                    z.push(j);
                }
            }
            let v = a.params.to_vector();
            let mut bv = base.to_vector();
            for &j in &z {
                bv[j] = v[j];
            }
            base = base.with_vector(&bv);
            candidates.retain(|j| !z.contains(j));
        }
        Method::Fused => {
            let a = assist.ok_or(IdentifyError::NeedsAssist { method })?;
            let v = a.params.to_vector();
            let mut bv = base.to_vector();
            for j in 0..N_PARAMS {
                if a.sigma[j].is_finite() {
                    priors.push((j, v[j], a.sigma[j]));
                    bv[j] = v[j];
                }
            }
            // Start from the assistant's stage if it reaches every pose, else from nominal.
            let start = base.with_vector(&bv);
            let k = Prepared::new(&start);
            if obs.obs.iter().all(|o| super::observations::reached_prepared(&k, o).is_ok()) {
                base = start;
            }
        }
        _ => return Err(IdentifyError::Failed { method, why: "not an exact-model method".into() }),
    }

    // Which parameters the data identify, at the start point.
    let plan0 = plan_model(&base, &obs.obs, &sigma).map_err(kin("evaluating the plan at the start point"))?;
    let with_priors = stack_priors(&plan0, &priors, N_PARAMS);
    let (free, rejected) = select_free(&with_priors, &preferred_order(&candidates));
    let min_rows = free.len();
    if 3 * obs.obs.len() + priors.len() < min_rows {
        return Err(IdentifyError::TooFewPoses {
            usable: obs.obs.len(),
            needed: min_rows.div_ceil(3),
            why: format!("{} parameters to fit, 3 equations per pose", free.len()),
            skipped: obs.skipped.clone(),
        });
    }

    // LM over the free parameters.
    let v0 = base.to_vector();
    let x0 = DVector::from_iterator(free.len(), free.iter().map(|&j| v0[j]));
    let set = |x: &DVector<f64>| {
        let mut v = v0;
        for (k, &j) in free.iter().enumerate() {
            v[j] = x[k];
        }
        base.with_vector(&v)
    };
    let free_priors: Vec<(usize, usize, f64, f64)> =
        priors.iter().filter_map(|&(j, val, s)| free.iter().position(|&f| f == j).map(|k| (k, j, val, s))).collect();
    // The residual evaluation keeps the reached poses: the sensitivity is only needed where
    // a step is accepted.
    let residual = |x: &DVector<f64>| {
        let k = Prepared::new(&set(x));
        let (gr, reached) = weighted_residuals(&k, &obs.obs, &sigma)?;
        let g = gr.len();
        let mut r = DVector::zeros(g + free_priors.len());
        r.rows_mut(0, g).copy_from(&gr);
        for (row, &(k, _, val, s)) in free_priors.iter().enumerate() {
            r[g + row] = (val - x[k]) / s;
        }
        Ok::<_, crate::model::KinError>((r, (k, reached)))
    };
    let jacobian = |_: &DVector<f64>, (k, reached): &(Prepared, Vec<Pose>)| {
        let gh = weighted_sensitivity(k, reached, &sigma, &free)?;
        let g = gh.nrows();
        let mut h = DMatrix::zeros(g + free_priors.len(), free.len());
        h.view_mut((0, 0), (g, free.len())).copy_from(&gh);
        for (row, &(k, _, _, s)) in free_priors.iter().enumerate() {
            h[(g + row, k)] = 1.0 / s;
        }
        Ok(h)
    };
    let out = lm::solve_lazy(x0, &LmSettings::default(), residual, jacobian).map_err(kin("Levenberg-Marquardt"))?;
    let fitted = set(&out.x);
    Ok(ExactFit { base, fitted, free, rejected, z, priors, lm: out })
}

/// Run nonlinear, combined or fused: [`fit`], then the covariance, the identifiability and
/// the residual reports at the solution.
pub fn run(input: &IdentifyInput, obs: &Usable, method: Method) -> Result<Identification, IdentifyError> {
    let nominal = input.nominal;
    let sigma = input.precision;
    let assist = input.assist;
    let kin = IdentifyError::kinematics;
    let ExactFit { base, fitted, free, rejected, z, priors, lm: out } = fit(input, obs, method)?;

    // Covariance and prediction at the solution.
    let gm = grid_model(&fitted, &obs.obs, &sigma).map_err(kin("evaluating the model at the solution"))?;
    let assist_sigma = assist.map(|a| &a.sigma);
    let dm = DataModel::new(&gm.h, if method == Method::Nonlinear { None } else { assist_sigma });
    let mut fit_rows: Vec<usize> = (0..dm.grid_rows).collect();
    if method == Method::Fused {
        fit_rows.extend(free.iter().filter_map(|&j| dm.prior_row(j)));
    }
    let k = dm.exact_estimator(&free, &fit_rows, &z);
    let cov = dm.error_covariance(&k, &super::uncertainty::gauge_prior(&input.nominal, &input.tolerance));
    let predicted = input.regions.iter().map(|r| predict(&fitted, &cov, r)).collect();

    // Identifiability of what this method uses (the plan, at the solution).
    let plan = plan_model(&fitted, &obs.obs, &sigma).map_err(kin("evaluating the plan at the solution"))?;
    let used = match method {
        Method::Nonlinear => stack_priors(&plan, &[], N_PARAMS),
        Method::Combined => stack_priors(&plan, &priors_of(assist, &z), N_PARAMS),
        _ => stack_priors(&plan, &priors, N_PARAMS),
    };
    let what = match method {
        Method::Nonlinear => format!("grid only: {} poses at {} orientation(s)", obs.obs.len(), obs.orientations),
        Method::Combined => {
            format!("grid ({} poses at {} orientation(s)) + assistant alpha, beta", obs.obs.len(), obs.orientations)
        }
        _ => format!(
            "grid ({} poses at {} orientation(s)) + {} assistant priors",
            obs.obs.len(),
            obs.orientations,
            priors.len()
        ),
    };
    let (params, cov_g) = gauge_with_covariance(&fitted, Some(&cov));
    let ident = identifiability::analyse(&what, &used, &params, &nominal, cov_g.as_ref(), assist.map(|a| &a.params));
    let held = held_params(&base, &z, &rejected, &ident.directions, method);
    let residuals = residual_report(&nominal, obs, &gm.residuals, &sigma, free.len())?;
    let mut notes = Vec::new();
    if !out.converged {
        notes.push(format!("Levenberg-Marquardt did not converge: {}", out.stop));
    }
    Ok(Identification {
        method,
        params,
        fitted,
        covariance: cov_g,
        free,
        held,
        residuals,
        identifiability: ident,
        predicted,
        solver: SolverReport { iterations: out.iterations, converged: out.converged, stop: out.stop },
        decoupled: None,
        skipped: Vec::new(),
        notes,
    })
}

fn priors_of(assist: Option<&crate::measure::AssistParams>, z: &[usize]) -> Vec<(usize, f64, f64)> {
    match assist {
        Some(a) => {
            let v = a.params.to_vector();
            z.iter().map(|&j| (j, v[j], a.sigma[j])).collect()
        }
        None => Vec::new(),
    }
}

/// Grid sensitivity with one row e_j / sigma per prior appended.
pub fn stack_priors(h: &DMatrix<f64>, priors: &[(usize, f64, f64)], n: usize) -> DMatrix<f64> {
    let g = h.nrows();
    let mut out = DMatrix::zeros(g + priors.len(), n);
    out.view_mut((0, 0), (g, n)).copy_from(h);
    for (k, &(j, _, s)) in priors.iter().enumerate() {
        out[(g + k, j)] = 1.0 / s;
    }
    out
}

/// What was held, at which value and why (the reason from the identifiability report).
pub fn held_params(
    base: &Params,
    z: &[usize],
    rejected: &[usize],
    dirs: &[Direction],
    method: Method,
) -> Vec<HeldParam> {
    let v = base.to_vector();
    let mut held: Vec<HeldParam> = z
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

/// Residuals before (nominal) and after (fitted), weighted chi^2 per degree of freedom.
pub fn residual_report(
    nominal: &Params,
    obs: &Usable,
    after: &[[f64; 3]],
    sigma: &super::PoseSigma,
    n_fitted: usize,
) -> Result<Residuals, IdentifyError> {
    let before = residuals(nominal, &obs.obs)
        .map_err(|source| IdentifyError::Kinematics { during: "residuals at nominal".into(), source })?;
    let after = after.to_vec();
    let chi2: f64 = after
        .iter()
        .map(|d| (d[0] / sigma.xy_mm).powi(2) + (d[1] / sigma.xy_mm).powi(2) + (d[2] / sigma.theta_rad).powi(2))
        .sum();
    let dof = (3 * after.len()).saturating_sub(n_fitted).max(1);
    Ok(Residuals {
        before_stats: ErrorStats::from_errors(&before),
        after_stats: ErrorStats::from_errors(&after),
        before,
        after,
        chi2_per_dof: chi2 / dof as f64,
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
        let before = c.true_max_error_mm(&crate::model::Params::nominal(), 10.0, &[57.0, 60.0, 63.0]);
        let after = c.true_max_error_mm(&id.params, 10.0, &[57.0, 60.0, 63.0]);
        let predicted_max_mm = id.predicted[0].max_um * 1e-3;
        assert!(before > 0.05, "uncalibrated {before}");
        assert!(
            after < 3.0 * predicted_max_mm && after < 0.006,
            "after {after} mm, predicted max {predicted_max_mm} mm"
        );
        assert!((id.residuals.chi2_per_dof - 1.0).abs() < 0.35, "{}", id.residuals.chi2_per_dof);
    }
}
