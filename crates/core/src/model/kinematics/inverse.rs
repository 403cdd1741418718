//! Inverse kinematics in closed form: the slider coordinate of each chain for a platform
//! pose (docs/model.md#inverse-kinematics), or how far out of reach the pose is.

use super::error::KinError;
use super::prepared::{Prepared, Trig};
use super::vec2::{dot, sub};
use crate::model::params::Params;
use crate::model::pose::{Joints, Pose};

/// Inverse kinematics: joint readings that put the platform at `pose`.
pub fn inverse(p: &Params, pose: &Pose) -> Result<Joints, KinError> {
    Prepared::new(p).inverse(pose)
}

impl Prepared {
    /// s_i = c - sqrt(c^2 - |w|^2 + l2^2), w = C_i - A_i, c = w . u(alpha_i) (docs/model.md#inverse-kinematics).
    #[inline]
    pub(super) fn slider(&self, i: usize, pose: &Pose, ct: f64, st: f64) -> Result<f64, f64> {
        let w = sub(self.vertex(i, pose, ct, st), self.a[i]);
        let along = dot(w, self.ua[i]);
        let ww = dot(w, w);
        let disc = along * along - ww + self.l2[i] * self.l2[i];
        if disc.is_nan() || disc < 0.0 {
            // |w x u| - l2: how much longer the linkage would have to be.
            return Err((ww - along * along).max(0.0).sqrt() - self.l2[i]);
        }
        Ok(along + self.root[i] * disc.sqrt())
    }

    /// Inverse kinematics (closed form).
    #[inline]
    pub fn inverse(&self, pose: &Pose) -> Result<Joints, KinError> {
        self.inverse_at(pose, Trig::of(pose))
    }

    /// [`Prepared::inverse`] with the pose's trigonometry given (`trig` = [`Trig::of`] the
    /// pose), for callers that start IK and FK from one pose ([`Prepared::round_trip_at`]).
    #[inline]
    pub fn inverse_at(&self, pose: &Pose, trig: Trig) -> Result<Joints, KinError> {
        if !pose.is_finite() {
            return Err(KinError::NonFinite { what: format!("pose {pose}") });
        }
        let Trig { sin: st, cos: ct } = trig;
        let mut q = [0.0; 3];
        for (i, qi) in q.iter_mut().enumerate() {
            let s = self.slider(i, pose, ct, st).map_err(|short_mm| KinError::Unreachable {
                chain: i + 1,
                pose: *pose,
                l2: self.l2[i],
                short_mm,
            })?;
            *qi = s - self.d0[i];
        }
        Ok(Joints(q))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::kinematics::assembly::mode_violation;
    use crate::model::kinematics::{chain_states, vertex};
    use crate::model::pose::home;

    fn nominal() -> Params {
        Params::nominal()
    }

    #[test]
    fn home_slider_coordinates_are_126_22() {
        let q = inverse(&nominal(), &home()).unwrap();
        for qi in q.0 {
            assert!((qi - 126.22).abs() < 0.005, "{qi}");
        }
        // All three equal by symmetry to rounding.
        assert!((q.0[0] - q.0[1]).abs() < 1e-9 && (q.0[1] - q.0[2]).abs() < 1e-9);
    }

    #[test]
    fn paper_table5_pose_gives_the_slider_coordinates_of_model_md() {
        // Table 5 (C3 x corrected to -27.29): P = (-0.94, 6.53), theta = angle of C1C2.
        let theta = (24.61f64 + 21.02).atan2(20.43 - 4.03);
        assert!((theta.to_degrees() - 70.23).abs() < 0.005, "{}", theta.to_degrees());
        let pose = Pose::new(-0.94, 6.53, theta);
        let p = nominal();
        let q = inverse(&p, &pose).unwrap();
        for (got, want) in q.0.iter().zip([141.47, 134.64, 121.30]) {
            assert!((got - want).abs() < 0.01, "s = {got}, paper {want}");
        }
        // and the model's vertices are the table's points to its rounding
        for (ch, want) in p.chains.iter().zip([[4.03, -21.02], [20.43, 24.61], [-27.29, 16.00]]) {
            let c = vertex(ch, &pose);
            assert!((c[0] - want[0]).abs() < 0.011 && (c[1] - want[1]).abs() < 0.011, "{c:?} vs {want:?}");
        }
        // Working mode: every chain trails its vertex.
        let st = chain_states(&p, &pose, &q);
        assert!(mode_violation(&p, &st).is_none());
    }

    #[test]
    fn home_c1_points_straight_down_at_guide_x() {
        let c1 = vertex(&nominal().chains[0], &home());
        assert!(c1[0].abs() < 1e-12 && (c1[1] + 28.0).abs() < 1e-12, "{c1:?}");
    }

    #[test]
    fn unreachable_is_an_error_not_nan() {
        let err = inverse(&nominal(), &Pose::from_deg(0.0, 10.0, 0.0)).unwrap_err();
        assert!(matches!(err, KinError::Unreachable { .. }), "{err}");
        assert!(err.to_string().contains("out of reach"));
    }

    #[test]
    fn non_finite_pose_is_an_error() {
        assert!(matches!(inverse(&nominal(), &Pose::new(f64::NAN, 0.0, 1.0)), Err(KinError::NonFinite { .. })));
    }
}
