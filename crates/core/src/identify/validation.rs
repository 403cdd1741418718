//! Validation on a held-out set of moves, with two figures that must never be confused
//! (docs/model.md#validation; the paper's Figs. 15-18 measure the stage driven with the calibrated
//! parameters):
//! - **measured after**: measured - target of moves commanded with the calibrated
//!   parameters. What the bench sees of the calibrated stage. Only defined when the moves'
//!   joints are the calibrated IK of their targets.
//! - **model residual**: measured - FK(calibrated, q), for any joints: how well the
//!   calibrated model explains these moves (a cross-check, never called "after").
//!
//! "Before" is measured - FK(nominal, q): the error of the uncalibrated stage at the
//! same moves (for nominally commanded moves it is measured - target).

use super::accuracy::AccuracyFigure;
use super::covariance::ParamCovariance;
use super::error::IdentifyError;
use super::input::PoseSigma;
use super::observations::{reached_prepared, usable};
use crate::measure::GridObservation;
use crate::model::kinematics::Prepared;
use crate::model::{Params, PoseModel};

/// Joints within this of the IK of the target (mm) count as commanded by those parameters:
/// a session's degree round trip and a CSV's 6 decimals stay far below it, a different
/// parameter set (microns) far above.
pub const COMMAND_TOL_MM: f64 = 1e-4;

/// Which parameters the validation moves were commanded with, told from their joints.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CommandedWith {
    /// The calibrated parameters: measured - target is the measured after.
    Calibrated,
    /// The nominal ones: measured - target is the uncalibrated error; no measured after.
    Nominal,
    /// Neither (joints read back, another parameter set): only the model residual.
    Other,
}

impl CommandedWith {
    pub fn name(self) -> &'static str {
        match self {
            CommandedWith::Calibrated => "calibrated",
            CommandedWith::Nominal => "nominal",
            CommandedWith::Other => "other",
        }
    }

    /// How the moves were commanded, in words.
    pub fn describe(self) -> &'static str {
        match self {
            CommandedWith::Calibrated => "moves commanded with the calibrated parameters",
            CommandedWith::Nominal => {
                "moves commanded with the NOMINAL parameters: no measured after; drive them with the calibrated parameters"
            }
            CommandedWith::Other => {
                "joints are neither the calibrated nor the nominal IK of the targets: no measured after, model residual only"
            }
        }
    }

    /// Told from the parameter set identifiers the bench recorded with each move
    /// ([`Params::set_id`]); `None` when a move has none (then told from the joints).
    pub fn of_ids(ids: &[Option<&str>], calibrated: &Params, nominal: &Params) -> Option<CommandedWith> {
        let ids: Vec<&str> = ids.iter().copied().collect::<Option<_>>()?;
        let first = *ids.first()?;
        Some(if ids.iter().any(|i| *i != first) {
            CommandedWith::Other
        } else if first == calibrated.set_id() {
            CommandedWith::Calibrated
        } else if first == nominal.set_id() {
            CommandedWith::Nominal
        } else {
            CommandedWith::Other
        })
    }

    /// Told from the joints: all within [`COMMAND_TOL_MM`] of one parameter set's IK.
    pub fn of(calibrated: &Prepared, nominal: &Prepared, set: &[GridObservation]) -> CommandedWith {
        let near = |k: &Prepared| {
            set.iter().all(|o| {
                k.inverse(&o.target).is_ok_and(|q| (0..3).all(|i| (q.0[i] - o.q.0[i]).abs() <= COMMAND_TOL_MM))
            })
        };
        if set.is_empty() {
            CommandedWith::Other
        } else if near(calibrated) {
            CommandedWith::Calibrated
        } else if near(nominal) {
            CommandedWith::Nominal
        } else {
            CommandedWith::Other
        }
    }
}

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

    /// The accuracy figure of these moves (|dp| and dtheta); its kind (before, measured
    /// after, model residual) is the field that holds these statistics.
    pub fn figure(&self) -> AccuracyFigure {
        AccuracyFigure {
            rms_um: self.dp.rms,
            max_um: self.dp.max,
            rms_arcsec: self.dtheta.rms,
            max_arcsec: self.dtheta.max,
        }
    }
}

/// A validation set's figures (see the module doc for what each one is).
#[derive(Debug, Clone, PartialEq)]
pub struct Validation {
    pub commanded_with: CommandedWith,
    /// measured - FK(nominal, q): the uncalibrated stage at these moves.
    pub before: ErrorStats,
    /// measured - target; the measured after when `commanded_with` is `Calibrated`.
    pub measured: ErrorStats,
    /// measured - FK(calibrated, q): the calibrated model's residual.
    pub model_residual: ErrorStats,
    /// Predicted RMS of |dp| after calibration at these poses (um): the parameter covariance
    /// propagated through J, plus the tracker's own noise on a measured |dp|.
    pub predicted_dp_rms_um: Option<f64>,
    /// The same for dtheta (arcsec).
    pub predicted_dtheta_rms_arcsec: Option<f64>,
    /// The tracker's contribution alone (um): sqrt(2) sigma_xy.
    pub noise_dp_rms_um: f64,
    /// Poses left out, with why.
    pub skipped: Vec<String>,
}

impl Validation {
    /// The measured after, when the moves were commanded with the calibrated parameters.
    pub fn measured_after(&self) -> Option<&ErrorStats> {
        (self.commanded_with == CommandedWith::Calibrated).then_some(&self.measured)
    }
}

/// Validate the `calibrated` parameters (with their covariance, for the prediction) on `set`.
pub fn validate(
    calibrated: &Params,
    covariance: Option<&ParamCovariance>,
    nominal: &Params,
    set: &[GridObservation],
    precision: &PoseSigma,
) -> Result<Validation, IdentifyError> {
    let u = usable(nominal, set)?;
    let (mut before, mut measured, mut residual) = (Vec::new(), Vec::new(), Vec::new());
    let mut skipped = u.skipped.clone();
    let (mut tr_xy, mut tr_theta, mut n_tr) = (0.0, 0.0, 0usize);
    let (k0, k) = (Prepared::new(nominal), Prepared::new(calibrated));
    for o in &u.obs {
        let b = reached_prepared(&k0, o).map(|x| o.measured.minus(&x));
        let a = reached_prepared(&k, o).map(|x| (x, o.measured.minus(&x)));
        match (b, a) {
            (Ok(b), Ok((x, a))) => {
                before.push(b);
                residual.push(a);
                measured.push(o.measured.minus(&o.target));
                if let (Some(c), Some(j)) =
                    (covariance, PoseModel::at_prepared(&k, &x).ok().and_then(|m| m.error_jacobian()))
                {
                    let s = j * c * j.transpose();
                    tr_xy += s[(0, 0)] + s[(1, 1)];
                    tr_theta += s[(2, 2)];
                    n_tr += 1;
                }
            }
            (_, Err(e)) | (Err(e), _) => skipped.push(format!("validation pose (target {}): {e}", o.target)),
        }
    }
    let noise2 = 2.0 * precision.xy_mm * precision.xy_mm;
    let n = n_tr.max(1) as f64;
    let arcsec = |rad: f64| rad.to_degrees() * 3600.0;
    Ok(Validation {
        commanded_with: CommandedWith::of(&k, &k0, &u.obs),
        before: ErrorStats::from_errors(&before),
        measured: ErrorStats::from_errors(&measured),
        model_residual: ErrorStats::from_errors(&residual),
        predicted_dp_rms_um: (n_tr > 0).then(|| ((tr_xy / n) + noise2).sqrt() * 1e3),
        predicted_dtheta_rms_arcsec: (n_tr > 0)
            .then(|| arcsec((tr_theta / n + precision.theta_rad * precision.theta_rad).sqrt())),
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
    fn the_set_a_move_was_commanded_with_is_told_from_its_identifier_not_the_joints() {
        let nominal = Params::nominal();
        let mut calibrated = nominal;
        calibrated.chains[1].d0 += 0.004;
        let (c, n) = (calibrated.set_id(), nominal.set_id());
        assert_ne!(c, n);
        // The same set recomputed to the last digits (another build) keeps its identifier.
        let mut again = calibrated;
        again.chains[0].l2 *= 1.0 + 1e-13;
        assert_eq!(again.set_id(), c);
        let of = |ids: &[Option<&str>]| CommandedWith::of_ids(ids, &calibrated, &nominal);
        assert_eq!(of(&[Some(&c), Some(&c)]), Some(CommandedWith::Calibrated));
        assert_eq!(of(&[Some(&n)]), Some(CommandedWith::Nominal));
        assert_eq!(of(&[Some(&c), Some(&n)]), Some(CommandedWith::Other));
        assert_eq!(of(&[Some("p0")]), Some(CommandedWith::Other));
        assert_eq!(of(&[Some(&c), None]), None, "a move without one: told from the joints");
        assert_eq!(of(&[]), None);
    }

    #[test]
    fn stats_in_micrometres_and_arcseconds() {
        let s = ErrorStats::from_errors(&[[0.003, 0.004, 1e-5], [-0.003, -0.004, -1e-5]]);
        assert_eq!(s.n, 2);
        assert!((s.dp.rms - 5.0).abs() < 1e-9 && (s.dp.max - 5.0).abs() < 1e-9);
        assert!(s.dx.mean.abs() < 1e-12 && (s.dx.max - 3.0).abs() < 1e-9);
        assert!((s.dtheta.rms - 1e-5f64.to_degrees() * 3600.0).abs() < 1e-9);
    }

    #[test]
    fn measured_after_of_calibrated_moves_is_at_the_prediction_and_the_truth() {
        let mut c = Campaign::new(21, 0.01, 0.05);
        let obs = c.grid_obs();
        let assist = c.assist();
        let plan = crate::identify::testdata::grid_plan(&[58.0, 62.0]);
        let input = IdentifyInput::new(Params::nominal(), &obs, Some(&assist), c.sigma);
        let id = identify(&input, Method::Fused).unwrap();
        let nominal = Params::nominal();
        // Driven with the calibrated parameters: the measured after exists.
        let driven = c.observe_commanded(&id.params, &plan);
        let v = validate(&id.params, id.covariance.as_ref(), &nominal, &driven, &c.sigma).unwrap();
        assert_eq!(v.commanded_with, CommandedWith::Calibrated);
        let after = v.measured_after().expect("commanded with the calibrated parameters");
        assert_eq!(after.n, 98);
        // The truth of the same moves (no tracker noise): what the measured after estimates.
        let true_err: Vec<[f64; 3]> = plan
            .iter()
            .map(|t| {
                let q = crate::model::inverse(&id.params, t).unwrap();
                crate::model::forward_robust(&c.truth, &q, t).unwrap().minus(t)
            })
            .collect();
        let truth = ErrorStats::from_errors(&true_err);
        let noise = v.noise_dp_rms_um;
        // measured^2 = true^2 + noise^2, within sampling error
        let expect = truth.dp.rms.hypot(noise);
        assert!(
            (after.dp.rms / expect - 1.0).abs() < 0.2,
            "measured after {} um, truth+noise {expect} um",
            after.dp.rms
        );
        assert!(v.before.dp.rms > 5.0 * after.dp.rms, "{:?} vs {:?}", v.before.dp, after.dp);
        let pred = v.predicted_dp_rms_um.unwrap();
        assert!(pred >= v.noise_dp_rms_um);
        assert!((after.dp.rms / pred - 1.0).abs() < 0.3, "measured {} um, predicted {pred} um", after.dp.rms);
        let pred_t = v.predicted_dtheta_rms_arcsec.unwrap();
        assert!((after.dtheta.rms / pred_t - 1.0).abs() < 0.3, "{} vs {pred_t} arcsec", after.dtheta.rms);
        // Driven with the nominal parameters: no measured after, only the model residual;
        // its measured - target is the uncalibrated error, and it equals "before".
        let nominal_moves = c.observe(&plan);
        let w = validate(&id.params, id.covariance.as_ref(), &nominal, &nominal_moves, &c.sigma).unwrap();
        assert_eq!(w.commanded_with, CommandedWith::Nominal);
        assert!(w.measured_after().is_none());
        assert!((w.measured.dp.rms - w.before.dp.rms).abs() < 1e-9, "{:?} {:?}", w.measured.dp, w.before.dp);
        assert!((w.model_residual.dp.rms / pred - 1.0).abs() < 0.3, "{} vs {pred}", w.model_residual.dp.rms);
    }
}
