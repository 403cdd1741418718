//! The direction a target is approached from. A stage with backlash or friction hysteresis
//! (`sim::imperfection`) stops in a different place depending on it, so a calibration grid
//! approaches every target from one side (unidirectional, as calibration practice does) and
//! an ISO 9283 test alternates the sides to show the reversal. The side is set by a short
//! move to a pre-position before the target, every joint on the same side.

use crate::model::Joints;
use serde::{Deserialize, Serialize};

/// How far before the target the pre-position lies, per joint (mm): far beyond any backlash
/// of a micron-grade stage, and unequal, so that the pre-position is a stop of its own to a
/// tracker that reads every stop it sees still: equal offsets would turn the platform about
/// P and leave P where the target puts it. With these, every platform point lies at least
/// [`PRE_POSITION_SEPARATION_MM`] from where the target puts it (checked over the reachable
/// workspace by a test), so that a reading of the pre-position can never be taken for the
/// target's (docs/galil.md, "A reading belongs to one stop"). The shape (one joint 0.05 mm, the
/// others 1.5 and 0.75 mm) is the one of those tried with the largest least separation per mm
/// of travel; the 1.5 mm leg back up at 2 mm/s takes 0.85 s where 0.05 mm took 0.1 s.
pub const APPROACH_MM: [f64; 3] = [0.075, 1.5, 0.75];

/// The least distance of any platform point (P, C1..C3) between a pre-position and its
/// target, over the workspace prrcal plans in (radius 15 mm, theta0 +- 5 deg).
pub const PRE_POSITION_SEPARATION_MM: f64 = 0.22;

/// The side every joint approaches its target from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Approach {
    /// Every slider moves up (increasing joint) into the target.
    FromBelow,
    /// Every slider moves down into the target.
    FromAbove,
}

impl Approach {
    /// +1 from below, -1 from above.
    pub fn sign(self) -> f64 {
        match self {
            Approach::FromBelow => 1.0,
            Approach::FromAbove => -1.0,
        }
    }

    /// `+` (from below) or `-` (from above), as tables show it.
    pub fn symbol(self) -> &'static str {
        match self {
            Approach::FromBelow => "+",
            Approach::FromAbove => "-",
        }
    }

    /// The pre-position: every joint [`APPROACH_MM`] short of the target on this side.
    pub fn pre_position(self, q: &Joints) -> Joints {
        Joints(std::array::from_fn(|k| q.0[k] - self.sign() * APPROACH_MM[k]))
    }

    /// Alternating sides, cycle by cycle (0-based): from below on even cycles.
    pub fn of_cycle(cycle: usize) -> Approach {
        if cycle.is_multiple_of(2) { Approach::FromBelow } else { Approach::FromAbove }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pre_positions_lie_on_the_side_of_approach() {
        let q = Joints([126.0, 126.5, 127.0]);
        let below = Approach::FromBelow.pre_position(&q);
        let above = Approach::FromAbove.pre_position(&q);
        for (i, d) in APPROACH_MM.iter().enumerate() {
            assert!((q.0[i] - below.0[i] - d).abs() < 1e-12);
            assert!((above.0[i] - q.0[i] - d).abs() < 1e-12);
        }
        assert_eq!(
            [0, 1, 2, 3].map(Approach::of_cycle),
            [Approach::FromBelow, Approach::FromAbove, Approach::FromBelow, Approach::FromAbove]
        );
        assert_eq!((Approach::FromBelow.symbol(), Approach::FromAbove.symbol()), ("+", "-"));
    }
}
