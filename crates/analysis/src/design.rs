//! Plan design: what a set of grid poses can tell about the 21 parameters, before any
//! measurement. The first-order output-error model (measured pose = target + J dq + noise,
//! linearised at the nominal stage) gives the information matrix `F = sum J^T W J` of a
//! plan; with the manufacturing tolerance as a prior, `(F + T^-1)^-1` is the parameter
//! covariance an exact-model calibration reaches, and `J (F + T^-1)^-1 J^T` the predicted
//! pose uncertainty anywhere. D-optimal selection adds, one at a time, the candidate pose
//! that most increases `log det (F + T^-1)`.

use super::error::AnalysisError;
use crate::identify::PoseSigma;
use crate::model::ParamMatrix;
use crate::model::{ErrorJacobian, N_PARAMS, ParamVector, Params, Pose, PoseModel};
use nalgebra::Matrix3;

/// Uncertainty of one measured pose: the identification's own type, so that the advisor
/// and `identify` weigh poses alike.
pub type PoseNoise = PoseSigma;

/// [`PoseSigma::tracker_um`] for a rigid fit of P, C1..C3 (circumradius `l3_mm`) each read
/// with `sigma_um` per coordinate, with the inputs checked.
pub fn pose_noise(sigma_um: f64, l3_mm: f64) -> Result<PoseNoise, AnalysisError> {
    if !(sigma_um.is_finite() && sigma_um > 0.0 && l3_mm.is_finite() && l3_mm > 0.0) {
        return Err(AnalysisError::BadRegion(format!(
            "tracker precision {sigma_um} um on a {l3_mm} mm platform; expected positive numbers"
        )));
    }
    Ok(PoseSigma::tracker_um(sigma_um, l3_mm))
}

/// Least-squares weights (1 / sigma^2) of x, y and theta.
fn weights(noise: &PoseNoise) -> [f64; 3] {
    [noise.xy_mm.powi(-2), noise.xy_mm.powi(-2), noise.theta_rad.powi(-2)]
}

/// The error Jacobian at a pose (`None` if out of reach or singular).
pub fn jacobian(p: &Params, pose: &Pose) -> Option<ErrorJacobian> {
    PoseModel::at(p, pose).ok()?.error_jacobian()
}

/// `J^T W J` of one pose.
pub fn pose_information(j: &ErrorJacobian, noise: &PoseNoise) -> ParamMatrix {
    let mut f = ParamMatrix::zeros();
    for (r, w) in weights(noise).iter().enumerate() {
        let row = j.row(r);
        f += *w * row.transpose() * row;
    }
    f
}

/// The information matrix of a plan; targets out of reach are an error naming the pose.
pub fn information(p: &Params, plan: &[Pose], noise: &PoseNoise) -> Result<ParamMatrix, AnalysisError> {
    let mut f = ParamMatrix::zeros();
    for pose in plan {
        let j = PoseModel::at(p, pose)?
            .error_jacobian()
            .ok_or(crate::model::KinError::NearSingular { pose: *pose, cond: f64::INFINITY })?;
        f += pose_information(&j, noise);
    }
    Ok(f)
}

/// Information of the prior: the 1-sigma manufacturing tolerance of each parameter.
pub fn tolerance_prior(tolerance: &ParamVector) -> ParamMatrix {
    ParamMatrix::from_diagonal(&tolerance.map(|t| t.powi(-2)))
}

/// `(F + prior)^-1`, or `None` if it is not positive definite.
pub fn posterior(f: &ParamMatrix, prior: &ParamMatrix) -> Option<ParamMatrix> {
    (f + prior).cholesky().map(|c| c.inverse())
}

/// RMS over a set of Jacobians of the predicted position uncertainty
/// `sqrt(var dx + var dy)` (um), and the largest value (um).
pub fn predicted_dp_um(js: &[ErrorJacobian], cov: &ParamMatrix) -> (f64, f64) {
    let v: Vec<f64> = js
        .iter()
        .map(|j| {
            let c = j * cov * j.transpose();
            1000.0 * (c[(0, 0)] + c[(1, 1)]).max(0.0).sqrt()
        })
        .collect();
    let rms = (v.iter().map(|a| a * a).sum::<f64>() / v.len().max(1) as f64).sqrt();
    (rms, v.iter().fold(0.0, |m, a| m.max(*a)))
}

/// Predicted RMS of dtheta (arcsec) over the poses of `js` for the parameter covariance.
pub fn predicted_dtheta_arcsec(js: &[ErrorJacobian], cov: &ParamMatrix) -> f64 {
    let s: f64 = js.iter().map(|j| (j * cov * j.transpose())[(2, 2)].max(0.0)).sum();
    (s / js.len().max(1) as f64).sqrt().to_degrees() * 3600.0
}

/// Parameters the plan leaves at their prior: posterior sd above `fraction` of the prior sd.
/// Returns `(index, posterior sd / prior sd)`.
pub fn unobservable(cov: &ParamMatrix, tolerance: &ParamVector, fraction: f64) -> Vec<(usize, f64)> {
    (0..N_PARAMS).map(|j| (j, cov[(j, j)].max(0.0).sqrt() / tolerance[j])).filter(|(_, r)| *r > fraction).collect()
}

/// Directions of the parameter space the plan constrains less than the prior does:
/// eigenvalues of `T^1/2 F T^1/2` below 1 (data information under prior information),
/// counted; exact null directions (rank deficiency) included.
pub fn weak_directions(f: &ParamMatrix, tolerance: &ParamVector) -> usize {
    let t = ParamMatrix::from_diagonal(tolerance);
    (t * f * t).symmetric_eigenvalues().iter().filter(|v| **v < 1.0).count()
}

/// One step of a D-optimal selection.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignStep {
    /// The pose added.
    pub pose: Pose,
    /// Increase of `log det (F + prior)` it brought.
    pub log_det_gain: f64,
    /// Predicted RMS and largest position uncertainty (um) over the evaluation set after it.
    pub rms_dp_um: f64,
    pub max_dp_um: f64,
}

/// The outcome of a D-optimal selection.
#[derive(Debug, Clone, PartialEq)]
pub struct Design {
    /// Predicted RMS and largest position uncertainty (um) of the starting plan.
    pub start_rms_dp_um: f64,
    pub start_max_dp_um: f64,
    pub steps: Vec<DesignStep>,
    /// Steps until the last one that improved the RMS by at least `enough` (relative):
    /// beyond it more poses buy little.
    pub enough_after: usize,
}

/// Greedy D-optimal selection: starting from `plan`, add up to `max_add` poses from
/// `candidates` (each at most once), each time the one with the largest
/// `log det(I + W^1/2 J C J^T W^1/2)` (matrix determinant lemma, C the current posterior).
/// `eval` are the Jacobians where the predicted uncertainty is scored; `enough` the relative
/// RMS improvement below which a step is not worth it (0.01: one percent).
#[allow(clippy::too_many_arguments)]
pub fn d_optimal(
    p: &Params,
    plan: &[Pose],
    candidates: &[Pose],
    noise: &PoseNoise,
    tolerance: &ParamVector,
    eval: &[ErrorJacobian],
    max_add: usize,
    enough: f64,
) -> Result<Design, AnalysisError> {
    let prior = tolerance_prior(tolerance);
    let mut f = information(p, plan, noise)? + prior;
    let not_pd = || AnalysisError::BadRegion("the information matrix is not positive definite".into());
    let mut cov = f.cholesky().ok_or_else(not_pd)?.inverse();
    let (start_rms, start_max) = predicted_dp_um(eval, &cov);
    let cands: Vec<(Pose, ErrorJacobian)> = candidates.iter().filter_map(|c| jacobian(p, c).map(|j| (*c, j))).collect();
    let mut used = vec![false; cands.len()];
    let w = weights(noise).map(f64::sqrt);
    let mut steps = Vec::new();
    let mut prev_rms = start_rms;
    let mut enough_after = 0;
    for _ in 0..max_add {
        let mut best: Option<(usize, f64)> = None;
        for (k, (_, j)) in cands.iter().enumerate() {
            if used[k] {
                continue;
            }
            let m = j * cov * j.transpose();
            let s = Matrix3::from_fn(|a, b| w[a] * m[(a, b)] * w[b]) + Matrix3::identity();
            let gain = s.determinant().max(f64::MIN_POSITIVE).ln();
            // Ties broken by candidate order: the result does not depend on anything else.
            if best.is_none_or(|(_, g)| gain > g) {
                best = Some((k, gain));
            }
        }
        let Some((k, gain)) = best else { break };
        used[k] = true;
        f += pose_information(&cands[k].1, noise);
        cov = f.cholesky().ok_or_else(not_pd)?.inverse();
        let (rms, max) = predicted_dp_um(eval, &cov);
        if prev_rms - rms >= enough * prev_rms {
            enough_after = steps.len() + 1;
        }
        prev_rms = rms;
        steps.push(DesignStep { pose: cands[k].0, log_det_gain: gain, rms_dp_um: rms, max_dp_um: max });
    }
    Ok(Design { start_rms_dp_um: start_rms, start_max_dp_um: start_max, steps, enough_after })
}

/// A Monte Carlo of the linearised calibration: the outcome and the prediction it checks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MonteCarlo {
    pub trials: usize,
    /// RMS over trials and the evaluation set of the position error left after calibration (um).
    pub rms_dp_um: f64,
    /// The covariance propagation's prediction of the same (um).
    pub predicted_rms_dp_um: f64,
}

/// `trials` simulated calibrations of the linearised model: true errors drawn from the
/// tolerance, measured poses `J dq + noise` at the plan's targets, the estimate
/// `(F + T^-1)^-1 sum J^T W y`, and its error propagated to `eval`. One seeded stream per
/// trial (`stream_seed(seed, trial)`), results reduced in trial order: the outcome is
/// bit-identical whatever the number of threads.
pub fn monte_carlo(
    p: &Params,
    plan: &[Pose],
    noise: &PoseNoise,
    tolerance: &ParamVector,
    eval: &[ErrorJacobian],
    trials: usize,
    seed: u64,
) -> Result<MonteCarlo, AnalysisError> {
    use crate::rng::{normal, seeded};
    use rayon::prelude::*;
    let js: Vec<ErrorJacobian> = plan
        .iter()
        .map(|pose| jacobian(p, pose).ok_or(crate::model::KinError::NearSingular { pose: *pose, cond: f64::INFINITY }))
        .collect::<Result<_, _>>()?;
    let f = information(p, plan, noise)?;
    let cov = posterior(&f, &tolerance_prior(tolerance))
        .ok_or_else(|| AnalysisError::BadRegion("the information matrix is not positive definite".into()))?;
    let (predicted, _) = predicted_dp_um(eval, &cov);
    let w = weights(noise);
    let sd = [noise.xy_mm, noise.xy_mm, noise.theta_rad];
    let trial = |t: usize| -> f64 {
        let mut rng = seeded(crate::sim::stream_seed(seed, t as u64));
        let dq = ParamVector::from_fn(|j, _| tolerance[j] * normal(&mut rng));
        let mut b = ParamVector::zeros();
        for j in &js {
            let y = j * dq;
            for r in 0..3 {
                let meas = y[r] + sd[r] * normal(&mut rng);
                b += j.row(r).transpose() * (w[r] * meas);
            }
        }
        let err = cov * b - dq;
        // Mean over the evaluation set of |dp|^2 (mm^2).
        eval.iter().map(|j| (j * err).fixed_rows::<2>(0).norm_squared()).sum::<f64>() / eval.len().max(1) as f64
    };
    let per_trial: Vec<f64> = (0..trials).into_par_iter().map(trial).collect();
    let mean_sq = per_trial.iter().sum::<f64>() / trials.max(1) as f64;
    Ok(MonteCarlo { trials, rms_dp_um: 1000.0 * mean_sq.sqrt(), predicted_rms_dp_um: predicted })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{PER_CHAIN, ParamKind, THETA0_DEG};
    use crate::region::MapArea;

    fn tol() -> ParamVector {
        ParamVector::from_fn(|j, _| if ParamKind::ALL[j % PER_CHAIN].is_angle() { 0.1f64.to_radians() } else { 0.1 })
    }

    fn grid(theta_deg: &[f64]) -> Vec<Pose> {
        let mut v = Vec::new();
        for t in theta_deg {
            for (_, _, p) in MapArea::circle(10.0, 2.5, t.to_radians()).unwrap().nodes(&Params::nominal()) {
                v.push(p);
            }
        }
        v
    }

    fn eval() -> Vec<ErrorJacobian> {
        let p = Params::nominal();
        MapArea::workspace_with_step(THETA0_DEG.to_radians(), 4.0)
            .unwrap()
            .nodes(&p)
            .iter()
            .filter_map(|(_, _, q)| jacobian(&p, q))
            .collect()
    }

    #[test]
    fn one_orientation_has_rank_12_three_have_18() {
        // docs/model.md#structural-facts: with every pose at one orientation the model has rank 12 of 21; with
        // three orientations 18 (the three d0-A directions remain).
        let p = Params::nominal();
        let noise = pose_noise(10.0, 28.0).unwrap();
        let rank = |f: ParamMatrix| {
            let sv = f.symmetric_eigenvalues();
            let max = sv.max();
            sv.iter().filter(|v| **v > 1e-10 * max).count()
        };
        assert_eq!(rank(information(&p, &grid(&[60.0]), &noise).unwrap()), 12);
        assert_eq!(rank(information(&p, &grid(&[57.0, 60.0, 63.0]), &noise).unwrap()), 18);
    }

    #[test]
    fn weak_directions_count_the_rank_deficiency() {
        let p = Params::nominal();
        let noise = pose_noise(10.0, 28.0).unwrap();
        // One orientation: rank 12, so at least the 9 null directions are weak; with more
        // orientations fewer, wider ones fewer still, never under the 3 gauge directions.
        let w = |t: &[f64]| weak_directions(&information(&p, &grid(t), &noise).unwrap(), &tol());
        let (one, three, wide) = (w(&[60.0]), w(&[57.0, 60.0, 63.0]), w(&[54.0, 60.0, 66.0]));
        assert!(one >= 9, "{one}");
        assert!(one > three && three > wide && wide >= 3, "{one} {three} {wide}");
    }

    #[test]
    fn paper_noise_is_5_um_and_42_5_arcsec() {
        let n = pose_noise(10.0, 28.0).unwrap();
        assert!((n.xy_mm - 0.005).abs() < 1e-15);
        assert!((n.theta_rad.to_degrees() * 3600.0 - 42.5).abs() < 0.05);
        assert!(pose_noise(0.0, 28.0).is_err());
    }

    #[test]
    fn more_orientations_predict_better_and_beta_l3_become_observable() {
        let p = Params::nominal();
        let noise = pose_noise(10.0, 28.0).unwrap();
        let prior = tolerance_prior(&tol());
        let c1 = posterior(&information(&p, &grid(&[60.0]), &noise).unwrap(), &prior).unwrap();
        let c3 = posterior(&information(&p, &grid(&[57.0, 60.0, 63.0]), &noise).unwrap(), &prior).unwrap();
        let e = eval();
        let (r1, _) = predicted_dp_um(&e, &c1);
        let (r3, _) = predicted_dp_um(&e, &c3);
        assert!(r3 < r1, "{r3} vs {r1}");
        let beta_l3 = |u: &[(usize, f64)]| {
            u.iter().filter(|(j, _)| matches!(ParamKind::ALL[j % PER_CHAIN], ParamKind::Beta | ParamKind::L3)).count()
        };
        let u1 = unobservable(&c1, &tol(), 0.5);
        let u3 = unobservable(&c3, &tol(), 0.5);
        assert!(beta_l3(&u1) > beta_l3(&u3), "{u1:?} vs {u3:?}");
    }

    #[test]
    fn monte_carlo_confirms_the_prediction_and_ignores_thread_count() {
        let p = Params::nominal();
        let noise = pose_noise(10.0, 28.0).unwrap();
        let plan = grid(&[57.0, 60.0, 63.0]);
        let e = eval();
        let run = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| monte_carlo(&p, &plan, &noise, &tol(), &e, 200, 7).unwrap())
        };
        let (a, b) = (run(1), run(2));
        assert_eq!(a.rms_dp_um.to_bits(), b.rms_dp_um.to_bits());
        // 200 trials of a mean square of at least two degrees of freedom: relative sd of the
        // RMS at most 1/sqrt(2 x 200) = 5 %; 12 % is beyond two of them.
        let rel = (a.rms_dp_um - a.predicted_rms_dp_um).abs() / a.predicted_rms_dp_um;
        println!("MC {} vs predicted {} ({rel})", a.rms_dp_um, a.predicted_rms_dp_um);
        assert!(rel < 0.12, "MC {} vs predicted {}", a.rms_dp_um, a.predicted_rms_dp_um);
    }

    #[test]
    fn d_optimal_gains_shrink_and_the_rms_falls() {
        let p = Params::nominal();
        let noise = pose_noise(10.0, 28.0).unwrap();
        let cands = grid(&[57.0, 63.0]);
        let d = d_optimal(&p, &grid(&[60.0]), &cands, &noise, &tol(), &eval(), 12, 0.01).unwrap();
        assert_eq!(d.steps.len(), 12);
        assert!(d.steps[0].rms_dp_um < d.start_rms_dp_um);
        for w in d.steps.windows(2) {
            // Greedy gains never grow (submodularity of log det) and the RMS never rises.
            assert!(w[1].log_det_gain <= w[0].log_det_gain + 1e-9);
            assert!(w[1].rms_dp_um <= w[0].rms_dp_um + 1e-12);
        }
        assert!(d.enough_after >= 1 && d.enough_after <= 12);
        // The first pose leaves theta0: it brings the new information (beta, l3).
        assert!((d.steps[0].pose.theta_deg() - 60.0).abs() > 1.0);
    }
}
