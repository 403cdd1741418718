//! Assembly and working modes: the checks a converged FK pose must pass, and the robust
//! FK that stays in home's assembly mode (continuation from home when Newton jumps).

use super::error::KinError;
use super::matrix3::{M3, adj3_rows, norm2_3};
use super::newton::LoopEval;
use super::prepared::{Prepared, Trig};
use crate::model::params::{Params, SliderMode};
use crate::model::pose::{Joints, Pose, home};

/// Largest J1 condition number FK accepts; beyond it the pose is treated as singular.
pub const SINGULAR_COND: f64 = 1e7;

impl Prepared {
    /// The assembly-mode and conditioning checks on a converged pose (`ev`: the loop
    /// evaluation at or next to it; `det`, `adj`: the determinant and adjugate of `ev.j1`).
    pub(super) fn accept(
        &self,
        q: &Joints,
        x: Pose,
        ev: &LoopEval,
        det: f64,
        adj: &M3,
        seed_det: f64,
    ) -> Result<(Pose, f64), KinError> {
        if det.signum() != seed_det.signum() {
            return Err(KinError::ModeChange {
                joints: *q,
                pose: x,
                why: format!("det J1 changed sign ({seed_det:.3e} at the seed, {det:.3e} here)"),
            });
        }
        for (i, (mode, along)) in self.modes.iter().zip(&ev.along).enumerate() {
            if !in_working_mode(*mode, *along) {
                let why = format!("chain {} left its {mode:?} working mode", i + 1);
                return Err(KinError::ModeChange { joints: *q, pose: x, why });
            }
        }
        // Frobenius condition estimate (within a factor 3 of the 2-norm one), good enough for
        // a far threshold; squared, so that the square root is taken for the message only.
        let cond2 = norm2_3(&ev.j1) * norm2_3(adj) / (det * det);
        if cond2.is_nan() || cond2 > SINGULAR_COND * SINGULAR_COND {
            return Err(KinError::NearSingular { pose: x, cond: cond2.sqrt() });
        }
        Ok((x, det))
    }

    /// Sign of det J1 at a pose with joints q.
    pub fn det_sign(&self, x: &Pose, q: &Joints) -> f64 {
        let (st, ct) = x.theta.sin_cos();
        adj3_rows(&self.loop_eval(x, ct, st, q).j1).0.signum()
    }
}

/// A chain with `along = (C_i - B_i) . u(alpha_i)` is in its working mode: trailing slider,
/// `along > 0`; leading, `along < 0`.
fn in_working_mode(mode: SliderMode, along: f64) -> bool {
    match mode {
        SliderMode::Trailing => along > 0.0,
        SliderMode::Leading => along < 0.0,
    }
}

/// Does the configuration satisfy each chain's working mode?
/// Trailing: `(C_i - B_i) . u(alpha_i) > 0`.
#[cfg(test)]
pub(super) fn mode_violation(
    p: &Params,
    st: &[super::geometry::ChainState; crate::model::params::N_CHAINS],
) -> Option<String> {
    use super::vec2::{dot, sub, u};
    for (i, (ch, s)) in p.chains.iter().zip(st).enumerate() {
        if !in_working_mode(ch.mode, dot(sub(s.c, s.b), u(ch.alpha))) {
            return Some(format!("chain {} left its {:?} working mode", i + 1, ch.mode));
        }
    }
    None
}

/// Forward kinematics by continuation: walk the joints from `start_q` (where the platform
/// is at `start`) to `q` in steps, solving each from the previous pose. Reaches far targets
/// without jumping assembly modes.
pub fn forward_continuation(p: &Params, q: &Joints, start: &Pose, start_q: &Joints) -> Result<Pose, KinError> {
    Prepared::new(p).forward_continuation(q, start, start_q)
}

impl Prepared {
    /// See [`forward_continuation`].
    pub fn forward_continuation(&self, q: &Joints, start: &Pose, start_q: &Joints) -> Result<Pose, KinError> {
        let dist = (0..3).map(|i| (q.0[i] - start_q.0[i]).abs()).fold(0.0, f64::max);
        let steps = ((dist / 2.0).ceil() as usize).clamp(1, 10_000);
        let mut x = *start;
        for step in 1..=steps {
            let t = step as f64 / steps as f64;
            let q_step = Joints(std::array::from_fn(|i| start_q.0[i] + t * (q.0[i] - start_q.0[i])));
            x = self.forward(&q_step, &x)?;
        }
        Ok(x)
    }

    /// Sign of det J1 at home: the working assembly mode.
    pub fn working_mode_sign(&self) -> Option<f64> {
        self.home_sign
    }

    /// See [`forward_robust`].
    pub fn forward_robust(&self, q: &Joints, seed: &Pose) -> Result<Pose, KinError> {
        self.forward_robust_at(q, seed, Trig::of(seed))
    }

    /// The pose `truth` reaches when commanded to `target` with the joints of `self`'s IK:
    /// IK here, then [`forward_robust`] on `truth` seeded at the target, with the target's
    /// sin_cos (`trig`) shared by both (what evaluating a calibration does per target).
    #[inline]
    pub fn round_trip_at(&self, truth: &Prepared, target: &Pose, trig: Trig) -> Result<Pose, KinError> {
        let q = self.inverse_at(target, trig)?;
        truth.forward_robust_at(&q, target, trig)
    }

    fn forward_robust_at(&self, q: &Joints, seed: &Pose, trig: Trig) -> Result<Pose, KinError> {
        match self.forward_with_det_at(q, seed, trig) {
            Ok((x, det)) if Some(det.signum()) == self.home_sign => Ok(x),
            Err(KinError::NonFinite { what }) => Err(KinError::NonFinite { what }),
            first => {
                let first = first.map(|(x, _)| x);
                let h = home();
                let hq = self.inverse(&h).map_err(|e| first.clone().err().unwrap_or(e))?;
                self.forward_continuation(q, &h, &hq).map_err(|e| first.err().unwrap_or(e))
            }
        }
    }
}

/// Sign of det J1 at home: the working assembly mode of these parameters.
pub fn working_mode_sign(p: &Params) -> Option<f64> {
    Prepared::new(p).working_mode_sign()
}

/// Forward kinematics in the working assembly mode (home's sign of det J1), from `seed`,
/// falling back to continuation from home when Newton from the seed fails or lands in
/// another assembly mode (a seed on the far side of the singularity, say).
pub fn forward_robust(p: &Params, q: &Joints, seed: &Pose) -> Result<Pose, KinError> {
    Prepared::new(p).forward_robust(q, seed)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::kinematics::{chain_states, forward, inverse, j1_from_states};
    use crate::model::pose::THETA0_DEG;

    fn nominal() -> Params {
        Params::nominal()
    }

    #[test]
    fn seed_on_the_far_side_is_caught() {
        // docs/model.md#forward-kinematics: Newton from (0,0,0) for a target at 62 deg lands on a genuine solution
        // at 3 deg, in the seed's assembly mode (det J1 = 0 at 28.6 deg lies between).
        let p = nominal();
        let target = Pose::from_deg(0.0, 0.0, 62.0);
        let q = inverse(&p, &target).unwrap();
        let x = forward(&p, &q, &Pose::default()).unwrap();
        assert!((x.theta_deg() - 3.0).abs() < 0.1, "{x}");
        let back = inverse(&p, &x).unwrap();
        assert!((0..3).all(|k| (back.0[k] - q.0[k]).abs() < 1e-9), "a genuine solution");
        // The robust solver insists on the working mode and reaches the target.
        let x = forward_robust(&p, &q, &Pose::default()).unwrap();
        assert!((x.theta - target.theta).abs() < 1e-9, "{x}");
    }

    #[test]
    fn newton_never_silently_changes_assembly_mode() {
        // Joints of a pose beyond the singularity, solved from home: either an error
        // or a solution in home's mode, never the far-side pose.
        let p = nominal();
        let far = Pose::from_deg(0.0, 0.0, 10.0);
        let q = inverse(&p, &far).unwrap();
        match forward(&p, &q, &home()) {
            Ok(x) => {
                let st = chain_states(&p, &x, &q);
                assert_eq!(Some(j1_from_states(&p, &st).determinant().signum()), working_mode_sign(&p), "{x}");
                assert!((x.theta - far.theta).abs() > 0.1);
            }
            Err(e) => assert!(
                matches!(
                    e,
                    KinError::ModeChange { .. } | KinError::NoConvergence { .. } | KinError::NearSingular { .. }
                ),
                "{e}"
            ),
        }
    }

    #[test]
    fn continuation_reaches_far_targets() {
        let p = nominal();
        let target = Pose::from_deg(14.0, -8.0, THETA0_DEG + 3.0);
        let q = inverse(&p, &target).unwrap();
        let h = home();
        let x = forward_continuation(&p, &q, &h, &inverse(&p, &h).unwrap()).unwrap();
        assert!((x.x - target.x).abs() < 1e-9 && (x.theta - target.theta).abs() < 1e-9);
    }
}
