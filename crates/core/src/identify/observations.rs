//! The grid observations an identification can use, and the exact output-error model on
//! them: residual = measured pose - FK(params, q) (seeded at the target), sensitivity
//! J = J1^-1 J2 at the reached pose (core's `PoseModel`, checked against finite
//! differences in tests/kinematics.rs).

use super::error::IdentifyError;
use super::input::{MIN_POSES, PoseSigma};
use crate::measure::GridObservation;
use crate::model::kinematics::Prepared;
use crate::model::{KinError, N_PARAMS, Params, Pose, PoseModel};
use nalgebra::{DMatrix, DVector};

/// The poses kept, and those left out with why.
#[derive(Debug, Clone)]
pub struct Usable {
    pub obs: Vec<GridObservation>,
    pub skipped: Vec<String>,
    /// Distinct commanded orientations (to 0.01 deg).
    pub orientations: usize,
}

/// The pose the stage described by the prepared `k` reaches with the observation's joints.
pub fn reached_prepared(k: &Prepared, o: &GridObservation) -> Result<Pose, KinError> {
    match k.forward(&o.q, &o.target) {
        Ok(x) => Ok(x),
        Err(KinError::NonFinite { what }) => Err(KinError::NonFinite { what }),
        Err(_) => k.forward_robust(&o.q, &o.target),
    }
}

/// The weighted error transfer matrix `W J1^-1 J2` at `pose` (joints by IK with `k`).
fn weighted_jacobian(k: &Prepared, pose: &Pose, w: &[f64; 3]) -> Result<[[f64; N_PARAMS]; 3], KinError> {
    let j =
        PoseModel::error_jacobian_at(k, pose)?.ok_or(KinError::NearSingular { pose: *pose, cond: f64::INFINITY })?;
    Ok(std::array::from_fn(|c| std::array::from_fn(|col| w[c] * j[(c, col)])))
}

/// Keep the observations that are finite and whose joints the nominal stage can reach.
pub fn usable(nominal: &Params, grid: &[GridObservation]) -> Result<Usable, IdentifyError> {
    let mut obs = Vec::new();
    let mut skipped = Vec::new();
    let stage = Prepared::new(nominal);
    for (k, o) in grid.iter().enumerate() {
        match pose_problem(&stage, o) {
            Some(w) => skipped.push(format!("pose {} (target {}): {w}", k + 1, o.target)),
            None => obs.push(*o),
        }
    }
    if obs.len() < MIN_POSES {
        return Err(IdentifyError::TooFewPoses {
            usable: obs.len(),
            needed: MIN_POSES,
            why: "each chain has seven parameters, so Eq. 14 needs at least seven poses".into(),
            skipped,
        });
    }
    let mut thetas: Vec<i64> = obs.iter().map(|o| (o.target.theta_deg() * 100.0).round() as i64).collect();
    thetas.sort_unstable();
    thetas.dedup();
    Ok(Usable { obs, skipped, orientations: thetas.len() })
}

/// Why a pose cannot be used (non-finite, or the nominal stage's FK from its joints fails),
/// `None` if it can.
pub fn pose_problem(nominal: &Prepared, o: &GridObservation) -> Option<String> {
    if !o.target.is_finite() || !o.q.is_finite() || !o.measured.is_finite() {
        Some("non-finite target, joints or measured pose".to_string())
    } else {
        reached_prepared(nominal, o).err().map(|e| format!("nominal forward kinematics fails: {e}"))
    }
}

/// The weighted output-error model at `p`: `h = W J` (3N x 21), J the exact sensitivity of
/// the reached pose to the parameters, W the weights of `weighted_residuals` (x/sigma_xy,
/// y/sigma_xy, theta/sigma_theta), and the unweighted residuals.
#[derive(Debug, Clone)]
pub struct GridModel {
    pub h: DMatrix<f64>,
    /// Unweighted residuals per pose.
    pub residuals: Vec<[f64; 3]>,
}

/// Evaluate the output-error model.
pub fn grid_model(p: &Params, obs: &[GridObservation], sigma: &PoseSigma) -> Result<GridModel, KinError> {
    let stage = Prepared::new(p);
    let (_, reached) = weighted_residuals(&stage, obs, sigma)?;
    let residuals = obs.iter().zip(&reached).map(|(o, x)| o.measured.minus(x)).collect();
    let all: Vec<usize> = (0..N_PARAMS).collect();
    let h = weighted_sensitivity(&stage, &reached, sigma, &all)?;
    Ok(GridModel { h, residuals })
}

/// The weights of a pose's residual: 1/sigma_xy on x and y, 1/sigma_theta on theta.
fn weights(sigma: &PoseSigma) -> [f64; 3] {
    [1.0 / sigma.xy_mm, 1.0 / sigma.xy_mm, 1.0 / sigma.theta_rad]
}

/// `W (measured - FK(k, q))` (3 per pose) and the reached poses.
pub fn weighted_residuals(
    k: &Prepared,
    obs: &[GridObservation],
    sigma: &PoseSigma,
) -> Result<(DVector<f64>, Vec<Pose>), KinError> {
    let w = weights(sigma);
    let mut r = DVector::zeros(3 * obs.len());
    let mut reached = Vec::with_capacity(obs.len());
    for (n, o) in obs.iter().enumerate() {
        let x = reached_prepared(k, o)?;
        let d = o.measured.minus(&x);
        for c in 0..3 {
            r[3 * n + c] = w[c] * d[c];
        }
        reached.push(x);
    }
    Ok((r, reached))
}

/// `W J` at the given poses (3 rows per pose), columns `cols` of the 21.
pub fn weighted_sensitivity(
    k: &Prepared,
    poses: &[Pose],
    sigma: &PoseSigma,
    cols: &[usize],
) -> Result<DMatrix<f64>, KinError> {
    let w = weights(sigma);
    let mut h = DMatrix::zeros(3 * poses.len(), cols.len());
    for (n, x) in poses.iter().enumerate() {
        let j = weighted_jacobian(k, x, &w)?;
        for c in 0..3 {
            for (e, &col) in cols.iter().enumerate() {
                h[(3 * n + c, e)] = j[c][col];
            }
        }
    }
    Ok(h)
}

/// Unweighted residuals measured - FK(p, q) per pose.
pub fn residuals(p: &Params, obs: &[GridObservation]) -> Result<Vec<[f64; 3]>, KinError> {
    let stage = Prepared::new(p);
    obs.iter().map(|o| reached_prepared(&stage, o).map(|x| o.measured.minus(&x))).collect()
}

/// The weighted sensitivity (3N x 21) of the plan: J at the commanded poses (targets) with
/// parameters `p`. What the plan can identify is decided here: at the reached poses a
/// structural null (every pose at one orientation) is blurred by the errors themselves.
pub fn plan_model(p: &Params, obs: &[GridObservation], sigma: &PoseSigma) -> Result<DMatrix<f64>, KinError> {
    let targets: Vec<Pose> = obs.iter().map(|o| o.target).collect();
    let all: Vec<usize> = (0..N_PARAMS).collect();
    weighted_sensitivity(&Prepared::new(p), &targets, sigma, &all)
}
