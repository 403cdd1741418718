//! Validation on a held-out set of grid moves: the error before calibration (measured
//! minus what the nominal stage reaches with the commanded joints) and after (measured
//! minus what the identified stage reaches), and the predicted figure beside the measured.
//!
//! Both use FK of the joints actually commanded, so the set may have been driven with the
//! nominal parameters (the usual case: then "before" is measured - target) or with the
//! calibrated ones (then "after" is measured - target).

use super::observations::{reached_prepared, usable};
use super::{Identification, IdentifyError, PoseSigma};
use crate::measure::GridObservation;
use crate::model::kinematics::Prepared;
use crate::model::{Params, PoseModel};

/// Mean, RMS and largest absolute value of one error component.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Stat {
    pub mean: f64,
    pub rms: f64,
    pub max: f64,
}

impl Stat {
    fn of(v: &[f64]) -> Stat {
        if v.is_empty() {
            return Stat::default();
        }
        let n = v.len() as f64;
        Stat {
            mean: v.iter().sum::<f64>() / n,
            rms: (v.iter().map(|x| x * x).sum::<f64>() / n).sqrt(),
            max: v.iter().fold(0.0f64, |m, x| m.max(x.abs())),
        }
    }
}

/// Statistics of a set of pose errors: dx, dy, |dp| in um and dtheta in arcsec.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ErrorStats {
    pub n: usize,
    pub dx: Stat,
    pub dy: Stat,
    pub dp: Stat,
    pub dtheta: Stat,
}

impl ErrorStats {
    /// From (dx mm, dy mm, dtheta rad) errors.
    pub fn from_errors(e: &[[f64; 3]]) -> ErrorStats {
        let col = |f: &dyn Fn(&[f64; 3]) -> f64| e.iter().map(f).collect::<Vec<f64>>();
        ErrorStats {
            n: e.len(),
            dx: Stat::of(&col(&|d| d[0] * 1e3)),
            dy: Stat::of(&col(&|d| d[1] * 1e3)),
            dp: Stat::of(&col(&|d| d[0].hypot(d[1]) * 1e3)),
            dtheta: Stat::of(&col(&|d| d[2].to_degrees() * 3600.0)),
        }
    }
}

/// Before/after on a validation set.
#[derive(Debug, Clone, PartialEq)]
pub struct Validation {
    pub before: ErrorStats,
    pub after: ErrorStats,
    /// Predicted RMS of |dp| after calibration at these poses (um): the parameter covariance
    /// propagated through J, plus the tracker's own noise on a measured |dp|.
    pub predicted_dp_rms_um: Option<f64>,
    /// The tracker's contribution alone (um): sqrt(2) sigma_xy.
    pub noise_dp_rms_um: f64,
    /// Poses left out, with why.
    pub skipped: Vec<String>,
}

/// Validate an identification on `set`.
pub fn validate(
    id: &Identification,
    nominal: &Params,
    set: &[GridObservation],
    precision: &PoseSigma,
) -> Result<Validation, IdentifyError> {
    let u = usable(nominal, set)?;
    let mut before = Vec::new();
    let mut after = Vec::new();
    let mut skipped = u.skipped.clone();
    let mut tr = 0.0;
    let mut n_tr = 0usize;
    let (k0, k) = (Prepared::new(nominal), Prepared::new(&id.params));
    for o in &u.obs {
        let b = reached_prepared(&k0, o).map(|x| o.measured.minus(&x));
        let a = reached_prepared(&k, o).map(|x| (x, o.measured.minus(&x)));
        match (b, a) {
            (Ok(b), Ok((x, a))) => {
                before.push(b);
                after.push(a);
                if let (Some(c), Some(j)) =
                    (id.covariance.as_ref(), PoseModel::at_prepared(&k, &x).ok().and_then(|m| m.error_jacobian()))
                {
                    let s = j * c * j.transpose();
                    tr += s[(0, 0)] + s[(1, 1)];
                    n_tr += 1;
                }
            }
            (_, Err(e)) | (Err(e), _) => skipped.push(format!("validation pose (target {}): {e}", o.target)),
        }
    }
    let noise2 = 2.0 * precision.xy_mm * precision.xy_mm;
    let predicted_dp_rms_um = (n_tr > 0).then(|| ((tr / n_tr as f64) + noise2).sqrt() * 1e3);
    Ok(Validation {
        before: ErrorStats::from_errors(&before),
        after: ErrorStats::from_errors(&after),
        predicted_dp_rms_um,
        noise_dp_rms_um: noise2.sqrt() * 1e3,
        skipped,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::testdata::Campaign;
    use crate::identify::{IdentifyInput, Method, identify};

    #[test]
    fn stats_in_micrometres_and_arcseconds() {
        let s = ErrorStats::from_errors(&[[0.003, 0.004, 1e-5], [-0.003, -0.004, -1e-5]]);
        assert_eq!(s.n, 2);
        assert!((s.dp.rms - 5.0).abs() < 1e-9 && (s.dp.max - 5.0).abs() < 1e-9);
        assert!(s.dx.mean.abs() < 1e-12 && (s.dx.max - 3.0).abs() < 1e-9);
        assert!((s.dtheta.rms - 1e-5f64.to_degrees() * 3600.0).abs() < 1e-9);
    }

    #[test]
    fn validation_after_fused_is_at_the_prediction() {
        let mut c = Campaign::new(21, 0.01, 0.05);
        let obs = c.grid_obs();
        let assist = c.assist();
        let val = c.observe(&crate::identify::testdata::grid_plan(&[58.0, 62.0]));
        let input = IdentifyInput::new(Params::nominal(), &obs, Some(&assist), c.sigma);
        let id = identify(&input, Method::Fused).unwrap();
        let v = validate(&id, &Params::nominal(), &val, &c.sigma).unwrap();
        assert_eq!(v.before.n, 98);
        assert!(v.before.dp.rms > 5.0 * v.after.dp.rms, "{:?} vs {:?}", v.before.dp, v.after.dp);
        let pred = v.predicted_dp_rms_um.unwrap();
        assert!(pred >= v.noise_dp_rms_um);
        assert!((v.after.dp.rms / pred - 1.0).abs() < 0.3, "measured {} um, predicted {pred} um", v.after.dp.rms);
    }
}
