//! The derived values' uncertainty, propagated from the noise of the mean points by central
//! differences: the point share, the world frame's share, and the 21 parameters' correlation.

use super::geometry::{Layout, derive, frame, world_xy};
use super::readings::Readings;
use super::summary::{Derived, N_DERIVED, PER_DERIVED};
use crate::model::{Joints, PER_CHAIN, ParamMatrix, ParamVector, Params};

/// Step of the central differences (mm), far above rounding and far below the noise.
const STEP_MM: f64 = 1e-4;

/// What the propagation gives, in [`Derived`]'s flat layout where not said otherwise.
pub(super) struct Propagated {
    /// From the noise of every point but the W points; infinite where not derived.
    pub(super) sigma_points: Vec<f64>,
    /// The W points' share: kept apart because the world frame is built once from them and
    /// every point and grid pose is measured in it, so its error is common to all of them.
    pub(super) sigma_world_frame: Vec<f64>,
    /// Covariance of the 21 parameters from the points' share (shared points correlate them).
    pub(super) covariance: ParamMatrix,
}

/// Move each coordinate of each mean point by +-[`STEP_MM`], derive again, and sum the
/// squared derivatives times the noise of that mean (`point_sd_um / sqrt(kept readings)`).
pub(super) fn propagate(
    readings: &Readings,
    layout: &Layout,
    derived: &Derived,
    joints: Option<Joints>,
    nominal: &Params,
    point_sd_um: f64,
) -> Propagated {
    let mut var = vec![0.0; N_DERIVED];
    let mut var_frame = vec![0.0; N_DERIVED];
    let mut covariance = ParamMatrix::zeros();
    let mut means = readings.means.clone();
    for (gk, g) in readings.groups.iter().enumerate() {
        let is_w = g.is_world_point();
        let s = readings.slot[gk];
        let n_kept = g.kept.iter().filter(|k| **k).count().max(1) as f64;
        let sd_mean = point_sd_um * 1e-3 / n_kept.sqrt();
        for k in 0..3 {
            let orig = means[s][k];
            // The frame is rebuilt from the moved points: a W point moves it, any other
            // leaves it as it was.
            let mut moved = |v: f64| -> Option<Derived> {
                means[s][k] = v;
                let (world, _) = frame(layout, &means).ok()?;
                Some(derive(layout, &world_xy(&world, &means), joints, nominal).0)
            };
            let (dp, dm) = (moved(orig + STEP_MM), moved(orig - STEP_MM));
            means[s][k] = orig;
            let (Some(dp), Some(dm)) = (dp, dm) else {
                continue;
            };
            let (fp, fm) = (dp.flat(), dm.flat());
            let mut grad = ParamVector::zeros();
            for j in 0..N_DERIVED {
                if let (Some(a), Some(b)) = (fp[j], fm[j]) {
                    let dj = (a - b) / (2.0 * STEP_MM);
                    let v = if is_w { &mut var_frame[j] } else { &mut var[j] };
                    *v += (dj * sd_mean).powi(2);
                    if j % PER_DERIVED < PER_CHAIN {
                        grad[j / PER_DERIVED * PER_CHAIN + j % PER_DERIVED] = dj * sd_mean;
                    }
                }
            }
            if !is_w {
                covariance += grad * grad.transpose();
            }
        }
    }
    let base = derived.flat();
    let sig = |v: &[f64]| -> Vec<f64> {
        (0..N_DERIVED).map(|j| if base[j].is_some() { v[j].sqrt() } else { f64::INFINITY }).collect()
    };
    Propagated { sigma_points: sig(&var), sigma_world_frame: sig(&var_frame), covariance }
}

/// The correlation of the propagated covariance, for the parameters that were measured:
/// the rounds' spread may raise a sigma (the combined sigma is the larger), the correlation
/// the shared points give stays.
pub(super) fn correlation_of(cov: &ParamMatrix, sigma: &ParamVector) -> ParamMatrix {
    let sd = ParamVector::from_fn(|j, _| cov[(j, j)].max(0.0).sqrt());
    ParamMatrix::from_fn(|i, j| {
        if i == j {
            1.0
        } else if sigma[i].is_finite() && sigma[j].is_finite() && sd[i] > 0.0 && sd[j] > 0.0 {
            (cov[(i, j)] / (sd[i] * sd[j])).clamp(-1.0, 1.0)
        } else {
            0.0
        }
    })
}

/// The frame's rotation shows in every alpha alike: how big it is next to the line fits'
/// own uncertainty, so that nobody mistakes it for a guide error.
pub(super) fn world_frame_note(p: &Propagated, w_axis_mm: f64) -> Option<String> {
    let (fr, fit) = (p.sigma_world_frame[0], p.sigma_points[0]);
    (fr.is_finite() && fit.is_finite()).then(|| {
        format!(
            "world frame from W points {:.0} mm apart: its rotation is uncertain by {:.4} deg ({:.0} arcsec), \
             against {:.4} deg for the alpha_1 line fit; it is common to every alpha and to every pose measured in this frame",
            w_axis_mm,
            fr.to_degrees(),
            fr.to_degrees() * 3600.0,
            fit.to_degrees()
        )
    })
}
