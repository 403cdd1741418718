//! Platform pose and joint readings.

use serde::{Deserialize, Serialize};
use std::fmt;

/// Pose of the moving platform: P = (x, y) in mm, theta (rad) the angle of C1C2.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct Pose {
    pub x: f64,
    pub y: f64,
    pub theta: f64,
}

impl Pose {
    pub fn new(x: f64, y: f64, theta: f64) -> Pose {
        Pose { x, y, theta }
    }

    /// A pose from millimetres and degrees.
    pub fn from_deg(x_mm: f64, y_mm: f64, theta_deg: f64) -> Pose {
        Pose { x: x_mm, y: y_mm, theta: theta_deg.to_radians() }
    }

    pub fn theta_deg(&self) -> f64 {
        self.theta.to_degrees()
    }

    /// Componentwise difference `self - other` as (dx mm, dy mm, dtheta rad).
    pub fn minus(&self, other: &Pose) -> [f64; 3] {
        [self.x - other.x, self.y - other.y, self.theta - other.theta]
    }

    pub fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.theta.is_finite()
    }
}

impl fmt::Display for Pose {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "(x {:.4} mm, y {:.4} mm, theta {:.4} deg)", self.x, self.y, self.theta_deg())
    }
}

/// Joint readings q_i (mm): what the encoders report; slider coordinate = q_i + d0_i.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct Joints(pub [f64; 3]);

impl Joints {
    pub fn is_finite(&self) -> bool {
        self.0.iter().all(|v| v.is_finite())
    }
}

impl fmt::Display for Joints {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let [a, b, c] = self.0;
        write!(f, "(q1 {a:.4}, q2 {b:.4}, q3 {c:.4} mm)")
    }
}

/// The stage's operating orientation theta0 = 60 deg (docs/model.md#reach-and-singularity).
pub const THETA0_DEG: f64 = 60.0;

/// Home pose (0, 0, theta0).
pub fn home() -> Pose {
    Pose::from_deg(0.0, 0.0, THETA0_DEG)
}
