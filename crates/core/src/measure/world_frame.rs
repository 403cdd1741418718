//! The world frame built from the three W points (docs/model.md#frames):
//! origin W_cso, x toward W_csx, y from W_csy by Gram-Schmidt, z = x cross y.

use nalgebra::{Matrix3, Vector3};
use thiserror::Error;

/// Why a world frame cannot be built.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum FrameError {
    #[error("W_csx coincides with W_cso ({dist_mm:.6} mm apart): no x axis")]
    NoXAxis { dist_mm: f64 },
    #[error("W_csy lies on the line W_cso-W_csx ({dist_mm:.6} mm off it): no y axis")]
    NoYAxis { dist_mm: f64 },
}

/// A rigid frame: `world = rot * (tracker - origin)`; the rows of `rot` are the world
/// axes expressed in the tracker frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorldFrame {
    pub origin: Vector3<f64>,
    pub rot: Matrix3<f64>,
}

/// Shortest distance (mm) a W point may be from the others' construction before the frame
/// is refused.
const MIN_AXIS_MM: f64 = 1e-6;

impl WorldFrame {
    /// The identity: points are already in the world frame.
    pub fn identity() -> WorldFrame {
        WorldFrame { origin: Vector3::zeros(), rot: Matrix3::identity() }
    }

    /// Gram-Schmidt on the (mean) W points.
    pub fn from_points(o: [f64; 3], x: [f64; 3], y: [f64; 3]) -> Result<WorldFrame, FrameError> {
        let (o, x, y) = (Vector3::from(o), Vector3::from(x), Vector3::from(y));
        let ex = x - o;
        if ex.norm() < MIN_AXIS_MM {
            return Err(FrameError::NoXAxis { dist_mm: ex.norm() });
        }
        let ex = ex.normalize();
        let wy = y - o;
        let ey = wy - ex * ex.dot(&wy);
        if ey.norm() < MIN_AXIS_MM {
            return Err(FrameError::NoYAxis { dist_mm: ey.norm() });
        }
        let ey = ey.normalize();
        let ez = ex.cross(&ey);
        Ok(WorldFrame { origin: o, rot: Matrix3::from_rows(&[ex.transpose(), ey.transpose(), ez.transpose()]) })
    }

    /// A tracker-frame point in world coordinates.
    pub fn to_world(&self, p: [f64; 3]) -> [f64; 3] {
        let w = self.rot * (Vector3::from(p) - self.origin);
        [w[0], w[1], w[2]]
    }

    /// A world point in tracker coordinates (the inverse of [`WorldFrame::to_world`]).
    pub fn to_tracker(&self, w: [f64; 3]) -> [f64; 3] {
        let p = self.rot.transpose() * Vector3::from(w) + self.origin;
        [p[0], p[1], p[2]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    #[test]
    fn recovers_a_turned_and_shifted_frame() {
        let r = Rotation3::from_euler_angles(0.3, -0.2, 1.1);
        let t = Vector3::new(1500.0, -300.0, 40.0);
        let to_tracker = |w: [f64; 3]| {
            let p = r * Vector3::from(w) + t;
            [p[0], p[1], p[2]]
        };
        // y point not orthogonal: Gram-Schmidt removes the x component.
        let f =
            WorldFrame::from_points(to_tracker([0.0; 3]), to_tracker([20.0, 0.0, 0.0]), to_tracker([3.0, 20.0, 0.0]))
                .unwrap();
        let w = f.to_world(to_tracker([12.5, -7.0, 2.0]));
        assert!((w[0] - 12.5).abs() < 1e-9 && (w[1] + 7.0).abs() < 1e-9 && (w[2] - 2.0).abs() < 1e-9, "{w:?}");
        let back = f.to_tracker(w);
        let p = to_tracker([12.5, -7.0, 2.0]);
        assert!((0..3).all(|k| (back[k] - p[k]).abs() < 1e-9));
    }

    #[test]
    fn degenerate_w_points_are_errors() {
        assert!(matches!(WorldFrame::from_points([1.0; 3], [1.0; 3], [0.0; 3]), Err(FrameError::NoXAxis { .. })));
        assert!(matches!(
            WorldFrame::from_points([0.0; 3], [20.0, 0.0, 0.0], [40.0, 0.0, 0.0]),
            Err(FrameError::NoYAxis { .. })
        ));
    }
}
