//! Measured poses (docs/model.md#measured-poses): the 2D rigid fit of the measured P and
//! C1..C3 to the as-built platform template from the assistant measurement.

use crate::model::Pose;
use crate::model::params::wrap_pi;
use thiserror::Error;

use crate::measure::labels::PLATFORM_LABELS;

/// Why a pose cannot be fitted.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum FitError {
    #[error("{found} platform point(s) given ({labels}); the rigid fit needs at least two of P, C1, C2, C3")]
    TooFewPoints { found: usize, labels: String },
    #[error("the template needs P, C1 and C2 (P is the origin, C1 -> C2 the x axis); {missing} is missing")]
    TemplateIncomplete { missing: &'static str },
    #[error("the template's C1 and C2 coincide: no x axis")]
    DegenerateTemplate,
    #[error("the given platform points coincide: their orientation is undefined")]
    DegeneratePoints,
}

/// The as-built platform: P, C1..C3 in the platform frame (origin P, x axis C1 -> C2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlatformTemplate {
    /// Template coordinates of P, C1, C2, C3 (P is the origin); `None` for a vertex that
    /// was not measured (C3 may be).
    pub points: [Option<[f64; 2]>; 4],
}

impl PlatformTemplate {
    /// From world-frame (x, y) of P, C1, C2 and optionally C3 measured at one pose.
    pub fn from_world(points: [Option<[f64; 2]>; 4]) -> Result<PlatformTemplate, FitError> {
        let get = |k: usize| points[k].ok_or(FitError::TemplateIncomplete { missing: PLATFORM_LABELS[k] });
        let (p, c1, c2) = (get(0)?, get(1)?, get(2)?);
        let ax = [c2[0] - c1[0], c2[1] - c1[1]];
        if ax[0].hypot(ax[1]) < 1e-9 {
            return Err(FitError::DegenerateTemplate);
        }
        let th = ax[1].atan2(ax[0]);
        let (s, c) = th.sin_cos();
        let local = |w: [f64; 2]| {
            let d = [w[0] - p[0], w[1] - p[1]];
            [c * d[0] + s * d[1], -s * d[0] + c * d[1]]
        };
        Ok(PlatformTemplate { points: std::array::from_fn(|k| points[k].map(local)) })
    }

    /// The template of a nominal platform: C_i = -l3 u(beta_i) from P.
    pub fn from_params(p: &crate::model::Params) -> PlatformTemplate {
        let c = |i: usize| {
            let ch = &p.chains[i];
            let (s, co) = ch.beta.sin_cos();
            Some([-ch.l3 * co, -ch.l3 * s])
        };
        PlatformTemplate { points: [Some([0.0, 0.0]), c(0), c(1), c(2)] }
    }

    /// Least-squares rigid fit (rotation + translation, no scale) of the template to the
    /// measured world (x, y) of any two or more platform points. The pose is the image of
    /// the template's origin (P) and the rotation angle (the angle of C1 -> C2).
    pub fn fit(&self, measured: [Option<[f64; 2]>; 4]) -> Result<Pose, FitError> {
        let pairs: Vec<([f64; 2], [f64; 2])> = (0..4).filter_map(|k| Some((self.points[k]?, measured[k]?))).collect();
        if pairs.len() < 2 {
            let labels: Vec<&str> = (0..4).filter(|&k| measured[k].is_some()).map(|k| PLATFORM_LABELS[k]).collect();
            return Err(FitError::TooFewPoints { found: pairs.len(), labels: labels.join(", ") });
        }
        let n = pairs.len() as f64;
        let (mut tm, mut mm) = ([0.0; 2], [0.0; 2]);
        for (t, m) in &pairs {
            for k in 0..2 {
                tm[k] += t[k] / n;
                mm[k] += m[k] / n;
            }
        }
        let (mut sdot, mut scross) = (0.0, 0.0);
        for (t, m) in &pairs {
            let a = [t[0] - tm[0], t[1] - tm[1]];
            let b = [m[0] - mm[0], m[1] - mm[1]];
            sdot += a[0] * b[0] + a[1] * b[1];
            scross += a[0] * b[1] - a[1] * b[0];
        }
        if sdot.hypot(scross) < 1e-12 {
            return Err(FitError::DegeneratePoints);
        }
        let phi = scross.atan2(sdot);
        let (s, c) = phi.sin_cos();
        // translation: image of the template origin (P) = mm - R tm
        let x = mm[0] - (c * tm[0] - s * tm[1]);
        let y = mm[1] - (s * tm[0] + c * tm[1]);
        Ok(Pose::new(x, y, phi))
    }

    /// Like [`PlatformTemplate::fit`] with theta unwrapped to the branch nearest `near` (rad).
    pub fn fit_near(&self, measured: [Option<[f64; 2]>; 4], near: f64) -> Result<Pose, FitError> {
        let mut pose = self.fit(measured)?;
        pose.theta = near + wrap_pi(pose.theta - near);
        Ok(pose)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::kinematics::vertex;
    use crate::model::{Params, Pose};

    fn world_points(p: &Params, pose: &Pose) -> [Option<[f64; 2]>; 4] {
        let c = |i: usize| Some(vertex(&p.chains[i], pose));
        [Some([pose.x, pose.y]), c(0), c(1), c(2)]
    }

    #[test]
    fn fit_recovers_the_pose_from_any_two_points() {
        let p = Params::nominal();
        let assist = Pose::from_deg(-0.94, 6.53, 70.23);
        let tpl = PlatformTemplate::from_world(world_points(&p, &assist)).unwrap();
        let target = Pose::from_deg(4.0, -7.5, 62.5);
        let all = world_points(&p, &target);
        let x = tpl.fit(all).unwrap();
        assert!((x.x - 4.0).abs() < 1e-12 && (x.y + 7.5).abs() < 1e-12 && (x.theta - target.theta).abs() < 1e-12);
        let two = [None, all[1], None, all[3]];
        let x = tpl.fit(two).unwrap();
        assert!((x.x - 4.0).abs() < 1e-9 && (x.theta - target.theta).abs() < 1e-12, "{x}");
    }

    #[test]
    fn template_from_params_matches_measured_template() {
        let p = Params::nominal();
        let a = PlatformTemplate::from_world(world_points(&p, &Pose::from_deg(1.0, 2.0, 60.0))).unwrap();
        let b = PlatformTemplate::from_params(&p);
        for k in 0..4 {
            let (u, v) = (a.points[k].unwrap(), b.points[k].unwrap());
            assert!((u[0] - v[0]).abs() < 1e-12 && (u[1] - v[1]).abs() < 1e-12, "{k}: {u:?} {v:?}");
        }
    }

    #[test]
    fn one_point_is_an_error_naming_it() {
        let tpl = PlatformTemplate::from_params(&Params::nominal());
        let e = tpl.fit([Some([0.0, 0.0]), None, None, None]).unwrap_err();
        assert!(e.to_string().contains("1 platform point(s) given (P)"), "{e}");
        let e = PlatformTemplate::from_world([Some([0.0, 0.0]), None, Some([1.0, 0.0]), None]).unwrap_err();
        assert!(e.to_string().contains("C1 is missing"), "{e}");
    }
}
