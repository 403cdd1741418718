//! Poses as the file holds them: degrees, exactly as captured.

use crate::model::Pose;
use serde::{Deserialize, Serialize};

/// A pose as a person reads it (mm, degrees).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PoseDeg {
    pub x_mm: f64,
    pub y_mm: f64,
    pub theta_deg: f64,
}

impl From<Pose> for PoseDeg {
    fn from(p: Pose) -> PoseDeg {
        PoseDeg { x_mm: p.x, y_mm: p.y, theta_deg: exact_degrees(p.theta) }
    }
}

/// The degree value a person would write for `rad` (60.0, not 59.99999999999999) when one
/// converts back to exactly the same radians, else a degree value within a few ulps that
/// does; else plain conversion (degrees are coarser than radians: not every radian value
/// has an exact twin, and then the stored value is off by at most an ulp). Replay reads the
/// stored degrees, so its results never depend on the lost ulp.
pub fn exact_degrees(rad: f64) -> f64 {
    let d = rad.to_degrees();
    if !d.is_finite() {
        return d;
    }
    let rounded = (0..=12).map(|k| {
        let f = 10f64.powi(k);
        (d * f).round() / f
    });
    let near = (1..=4u64).flat_map(|k| [f64::from_bits(d.to_bits() + k), f64::from_bits(d.to_bits().wrapping_sub(k))]);
    rounded.chain(std::iter::once(d)).chain(near).find(|c| c.to_radians().to_bits() == rad.to_bits()).unwrap_or(d)
}

impl From<PoseDeg> for Pose {
    fn from(p: PoseDeg) -> Pose {
        Pose::from_deg(p.x_mm, p.y_mm, p.theta_deg)
    }
}
