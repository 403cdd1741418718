//! The simulated stage (the default bench) and what runs on it: the `Bench` abstraction,
//! the paper's error scenarios, whole simulated campaigns and the true residual error of a
//! calibration.

pub mod campaign;
pub mod evaluate;
pub mod scenario;
pub mod stage;

use crate::measure::TrackerPoint;
use crate::model::{Joints, KinError, Pose};
use thiserror::Error;

pub use campaign::{Campaign, CampaignConfig, simulate};
pub use evaluate::{Comparison, EvalSet, Evaluation, RegionError, evaluate, evaluate_against_nominal};
pub use scenario::Scenario;
pub use stage::SimStage;

/// What a bench can fail with.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum BenchError {
    #[error("the bench cannot measure a point labelled `{0}`")]
    UnknownLabel(String),
    #[error("the stage cannot move there: {0}")]
    Kinematics(#[from] KinError),
}

/// A stage with a tracker: what a calibration campaign needs from the hardware.
pub trait Bench {
    /// Command absolute joint positions (mm) and wait until the move is done. `expected` is
    /// where the plan expects the platform to be: a real bench ignores it, the simulation
    /// seeds its forward kinematics there. Returns the joint readings after the move.
    fn move_to(&mut self, q: &Joints, expected: &Pose) -> Result<Joints, BenchError>;
    /// Measure one labelled point with the tracker (model.md labels), in the tracker frame.
    fn measure(&mut self, label: &str) -> Result<TrackerPoint, BenchError>;
}

/// An independent seed for stream `stream` of a campaign seeded with `seed` (splitmix64),
/// so that adding draws to one stream never shifts another.
pub fn stream_seed(seed: u64, stream: u64) -> u64 {
    let mut z = seed.wrapping_add(stream.wrapping_mul(0x9E37_79B9_7F4A_7C15)).wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}
