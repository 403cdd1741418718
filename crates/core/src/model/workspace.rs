//! Reach and conditioning of poses: what may be commanded.

use super::jacobian::PoseModel;
use super::kinematics::{KinError, Prepared, cond3};
use super::params::Params;
#[cfg(test)]
use super::pose::home;
use super::pose::{Joints, Pose};

/// Default largest J1 condition number a plan accepts.
pub const DEFAULT_MAX_COND: f64 = 50.0;

/// How one pose stands with the stage.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseCheck {
    /// Condition number of J1.
    pub cond: f64,
    /// Smallest over the chains of `l2_i - (distance of C_i from guide i's line)` (mm):
    /// how far the pose is from the reach limit.
    pub reach_margin_mm: f64,
    /// Same sign of det J1 as at home: the working assembly mode.
    pub same_mode_as_home: bool,
}

impl PoseCheck {
    /// Commandable under a condition-number limit.
    pub fn ok(&self, max_cond: f64) -> bool {
        self.same_mode_as_home && self.cond <= max_cond && self.reach_margin_mm > 0.0
    }
}

/// Distance to the reach limit: `min_i (l2_i - |(C_i - A_i) x u(alpha_i)|)` (mm).
pub fn reach_margin_mm(p: &Params, pose: &Pose) -> f64 {
    Prepared::new(p).reach_margin_mm(pose)
}

/// Checks poses of one stage: its trigonometry and home's assembly mode computed once.
#[derive(Debug, Clone, Copy)]
pub struct Checker {
    kernel: Prepared,
    home_sign: Option<f64>,
}

impl Checker {
    pub fn new(p: &Params) -> Checker {
        let kernel = Prepared::new(p);
        Checker { kernel, home_sign: kernel.working_mode_sign() }
    }

    /// See [`check_pose`].
    pub fn check(&self, pose: &Pose) -> Result<PoseCheck, KinError> {
        self.check_with_model(pose).map(|(c, _)| c)
    }

    /// [`Checker::check`] and the error model at the pose (computed on the way).
    pub fn check_with_model(&self, pose: &Pose) -> Result<(PoseCheck, PoseModel), KinError> {
        let m = PoseModel::at_prepared(&self.kernel, pose)?;
        let check = PoseCheck {
            cond: cond3(&m.j1),
            reach_margin_mm: self.kernel.reach_margin_mm(pose),
            same_mode_as_home: Some(m.det_j1().signum()) == self.home_sign,
        };
        Ok((check, m))
    }

    /// See [`commandable`].
    pub fn commandable(&self, pose: &Pose, max_cond: f64) -> bool {
        self.check(pose).map(|c| c.ok(max_cond)).unwrap_or(false)
    }
}

/// Check a pose: reach (an error if out of reach), conditioning, assembly mode.
/// For many poses of one stage, build a [`Checker`] once.
pub fn check_pose(p: &Params, pose: &Pose) -> Result<PoseCheck, KinError> {
    Checker::new(p).check(pose)
}

/// Is the pose commandable (reachable, home's assembly mode, J1 condition within `max_cond`)?
pub fn commandable(p: &Params, pose: &Pose, max_cond: f64) -> bool {
    Checker::new(p).commandable(pose, max_cond)
}

/// How far a commanded joint may lie from the joint the nominal model's IK gives for its
/// target (mm). The model states no slider travel, so the travel a row may command is the
/// IK's joint for its target within this band: wider than any correction a calibration
/// makes (the design's parameters are known to a fraction of a millimetre), far narrower
/// than a slipped digit (q1 = 1196 mm for 119.6 mm).
pub const COMMAND_TRAVEL_MM: f64 = 5.0;

/// Why a commanded row (a target and the joints sent for it) may not be sent: the field
/// at fault (`target_x_mm`, `q2_mm`, ...) and what is wrong with it.
#[derive(Debug, Clone, PartialEq)]
pub struct CommandFault {
    pub field: &'static str,
    pub why: String,
}

impl std::fmt::Display for CommandFault {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.field, self.why)
    }
}

const TARGET_FIELDS: [&str; 3] = ["target_x_mm", "target_y_mm", "target_theta_deg"];
const JOINT_FIELDS: [&str; 3] = ["q1_mm", "q2_mm", "q3_mm"];

impl Checker {
    /// May `q` be sent for `target`? Every number finite, the target inside the model's
    /// reach, and each joint within [`COMMAND_TRAVEL_MM`] of the IK's joint for the target.
    pub fn check_command(&self, target: &Pose, q: &Joints) -> Result<PoseCheck, CommandFault> {
        let t = [target.x, target.y, target.theta.to_degrees()];
        if let Some(i) = t.iter().position(|v| !v.is_finite()) {
            return Err(CommandFault { field: TARGET_FIELDS[i], why: format!("{} is not a finite number", t[i]) });
        }
        if let Some(i) = q.0.iter().position(|v| !v.is_finite()) {
            return Err(CommandFault { field: JOINT_FIELDS[i], why: format!("{} is not a finite number", q.0[i]) });
        }
        let fault = |e: KinError| CommandFault {
            field: "target_x_mm/target_y_mm/target_theta_deg",
            why: format!("the target is outside the nominal model's reach: {e}"),
        };
        let check = self.check(target).map_err(fault)?;
        let ik = self.kernel.inverse(target).map_err(fault)?;
        for (i, field) in JOINT_FIELDS.into_iter().enumerate() {
            let off = q.0[i] - ik.0[i];
            if off.abs() > COMMAND_TRAVEL_MM {
                return Err(CommandFault {
                    field,
                    why: format!(
                        "{} mm is outside the slider's travel for this target: the nominal model puts slider {} at \
                         {:.3} mm there ({off:+.3} mm off; at most {COMMAND_TRAVEL_MM} mm is accepted)",
                        q.0[i],
                        i + 1,
                        ik.0[i]
                    ),
                });
            }
        }
        Ok(check)
    }
}

/// Largest radius r (to `tol_mm`) such that every sampled point of the disc of radius r
/// centred on the origin is reachable at orientation `theta` (IK only, sampled on a
/// polar lattice fine enough for a 0.1 mm answer).
pub fn reachable_radius(p: &Params, theta: f64, tol_mm: f64) -> f64 {
    let disc_ok = |r: f64| {
        let rings = 24;
        (0..=rings).all(|k| {
            let rr = r * k as f64 / rings as f64;
            let n = (8.0 * rr).ceil().max(1.0) as usize * 8;
            (0..n).all(|j| {
                let a = 2.0 * std::f64::consts::PI * j as f64 / n as f64;
                reach_margin_mm(p, &Pose::new(rr * a.cos(), rr * a.sin(), theta)) > 0.0
            })
        })
    };
    if !disc_ok(0.0) {
        return 0.0;
    }
    let (mut lo, mut hi) = (0.0, 100.0);
    while hi - lo > tol_mm {
        let mid = 0.5 * (lo + hi);
        if disc_ok(mid) { lo = mid } else { hi = mid }
    }
    lo
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::kinematics::inverse;

    #[test]
    fn reach_margin_agrees_with_ik() {
        let p = Params::nominal();
        for (x, y, t) in [(0.0, 0.0, 60.0), (17.0, 0.0, 60.0), (0.0, 10.0, 0.0), (19.0, 5.0, 60.0)] {
            let pose = Pose::from_deg(x, y, t);
            assert_eq!(reach_margin_mm(&p, &pose) > 0.0, inverse(&p, &pose).is_ok(), "{pose}");
        }
    }

    #[test]
    fn a_slipped_digit_an_unreachable_target_and_a_nan_are_refused_naming_the_field() {
        let p = Params::nominal();
        let c = Checker::new(&p);
        let t = Pose::from_deg(2.5, -5.0, 60.0);
        let q = inverse(&p, &t).unwrap();
        assert!(c.check_command(&t, &q).is_ok());
        // A calibration's correction (a fraction of a millimetre) is still this target's.
        assert!(c.check_command(&t, &Joints([q.0[0] + 0.4, q.0[1] - 0.3, q.0[2]])).is_ok());
        let slipped = Joints([q.0[0] * 10.0, q.0[1], q.0[2]]);
        let e = c.check_command(&t, &slipped).unwrap_err();
        assert_eq!(e.field, "q1_mm");
        assert!(e.why.contains("outside the slider's travel") && e.why.contains("slider 1"), "{e}");
        let e = c.check_command(&t, &Joints([q.0[0], f64::NAN, q.0[2]])).unwrap_err();
        assert_eq!(e.field, "q2_mm");
        let far = Pose::from_deg(60.0, 0.0, 60.0);
        let e = c.check_command(&far, &q).unwrap_err();
        assert!(e.to_string().contains("outside the nominal model's reach"), "{e}");
        let e = c.check_command(&Pose::from_deg(f64::INFINITY, 0.0, 60.0), &q).unwrap_err();
        assert_eq!(e.field, "target_x_mm");
    }

    #[test]
    fn home_is_commandable() {
        let c = check_pose(&Params::nominal(), &home()).unwrap();
        assert!(c.ok(DEFAULT_MAX_COND), "{c:?}");
    }
}

#[cfg(test)]
mod model_md_claims {
    use super::*;

    fn radius_deg(theta_deg: f64) -> f64 {
        reachable_radius(&Params::nominal(), theta_deg.to_radians(), 0.01)
    }

    #[test]
    fn largest_circle_is_18_mm_at_theta0_and_4_mm_at_zero() {
        assert!((radius_deg(60.0) - 18.0).abs() < 0.05, "{}", radius_deg(60.0));
        assert!((radius_deg(0.0) - 4.0).abs() < 0.05, "{}", radius_deg(0.0));
        // No orientation reaches a 20 mm circle.
        assert!((0..360).all(|t| radius_deg(t as f64) < 20.0));
    }

    #[test]
    fn ten_mm_circle_needs_theta_between_15_6_and_104_4() {
        assert!(radius_deg(15.7) >= 10.0 && radius_deg(104.3) >= 10.0);
        assert!(radius_deg(15.5) < 10.0 && radius_deg(104.5) < 10.0);
    }

    #[test]
    fn only_13_of_49_grid_points_reachable_at_theta_zero() {
        let p = Params::nominal();
        let mut n = 0;
        for i in -4..=4 {
            for j in -4..=4 {
                let (x, y) = (i as f64 * 2.5, j as f64 * 2.5);
                if x * x + y * y <= 100.0 + 1e-9 && reach_margin_mm(&p, &Pose::from_deg(x, y, 0.0)) > 0.0 {
                    n += 1;
                }
            }
        }
        assert_eq!(n, 13);
    }
}
