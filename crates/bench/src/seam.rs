//! The one seam between prrcal and a bench: a stage with a tracker, whichever it is (the
//! simulated stage in process, a Galil controller with the tracker's export file, ...).
//! Every step that moves or measures drives a [`Bench`] through [`super::driver`].

use super::host_moves::{Safety, Stopped};
use super::pairing::{PairingEvidence, PointModel};
use crate::measure::TrackerPoint;
use crate::measure::approach::Approach;
use crate::measure::labels::PLATFORM_LABELS;
use crate::model::{Joints, KinError, Pose};
use thiserror::Error;

/// What a bench can fail with.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum BenchError {
    #[error("the bench cannot measure a point labelled `{0}`")]
    UnknownLabel(String),
    #[error("the stage cannot move there: {0}")]
    Kinematics(#[from] KinError),
    /// The stage stopped on a fault and was made safe as it says.
    #[error(transparent)]
    Stopped(#[from] Stopped),
    /// The move was made, but no reading of that stop could be taken. `missing`: the
    /// reading did not come (approaching again may bring it); else it cannot be taken
    /// at all (no world frame, a file that cannot be read).
    #[error("tracker: {text}")]
    Reading { missing: bool, text: String },
    /// This bench does not do that (the words say what it does instead).
    #[error("{0}")]
    Unsupported(String),
}

impl BenchError {
    /// A fault that leaves the stage stopped: the run cannot go on by itself.
    pub fn stops_the_run(&self) -> bool {
        matches!(self, BenchError::Stopped(_) | BenchError::Reading { missing: false, .. })
    }
}

/// One stop of a capture: a target, its joint command, the side it is approached from, and
/// how many readings of each platform point are taken there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stop {
    pub target: Pose,
    pub q: Joints,
    pub approach: Approach,
    pub readings: usize,
}

impl Stop {
    pub fn new(target: Pose, q: Joints, approach: Approach) -> Stop {
        Stop { target, q, approach, readings: 1 }
    }
}

/// What a stop gave: the joints the encoders read and the tracker's readings of P, C1, C2,
/// C3 there (tracker frame), with what proves they are this stop's when the bench had to
/// tell (a tracker file).
#[derive(Debug, Clone, PartialEq)]
pub struct StopCapture {
    pub q_read: Joints,
    /// The joints read at the pre-position.
    pub pre_read: Joints,
    pub points: Vec<TrackerPoint>,
    pub evidence: Option<PairingEvidence>,
    /// Per point, what a tracker that measures on request said of it (its standard deviations,
    /// the air); empty for a bench that does not say.
    pub stats: Vec<super::emscon::PointStats>,
}

/// The state of a bench's link, as the workbench's title shows it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LinkState {
    pub connected: bool,
    pub text: String,
}

/// A stage with a tracker: what a calibration needs from the hardware.
pub trait Bench {
    /// Command absolute joint positions (mm) and wait until the stage stands still. `expected`
    /// is where the plan expects the platform to be: a real bench ignores it, the simulation
    /// seeds its forward kinematics there. Returns the joint readings after the move.
    fn move_to(&mut self, q: &Joints, expected: &Pose) -> Result<Joints, BenchError>;

    /// Measure one labelled point with the tracker (labels of
    /// docs/model.md#assistant-measurements), in the tracker frame.
    fn measure(&mut self, label: &str) -> Result<TrackerPoint, BenchError>;

    /// Approach `stop` through its pre-position, read the joints and the platform there.
    /// A bench whose tracker measures on request (the simulated stage) measures each point
    /// itself; a bench that follows a tracker's file pairs the file's rows with the stop.
    fn capture(&mut self, stop: &Stop) -> Result<StopCapture, BenchError> {
        let pre_read = self.move_to(&stop.approach.pre_position(&stop.q), &stop.target)?;
        let q_read = self.move_to(&stop.q, &stop.target)?;
        let mut points = Vec::with_capacity(4 * stop.readings.max(1));
        for _ in 0..stop.readings.max(1) {
            for l in PLATFORM_LABELS {
                points.push(self.measure(l)?);
            }
        }
        Ok(StopCapture { q_read, pre_read, points, evidence: None, stats: Vec::new() })
    }

    /// Before a run: the joints it will visit (a controller checks its encoders read within
    /// their span, servos the axes and sets speeds).
    fn prepare(&mut self, _plan: &[Joints]) -> Result<(), BenchError> {
        Ok(())
    }

    /// Where the model puts the platform's points (the measured world frame and as-built
    /// platform), once known: a bench that pairs readings checks each against it.
    fn set_model(&mut self, _model: Option<PointModel>) {}

    /// A step that reads the tracker begins: readings from before it are not its own.
    fn begin_step(&mut self) -> Result<(), BenchError> {
        Ok(())
    }

    /// The flag that, set (Ctrl-C, the workbench quitting), interrupts a move or a wait for a
    /// reading in progress and leaves the stage safe.
    fn set_cancel(&mut self, _flag: std::sync::Arc<std::sync::atomic::AtomicBool>) {}

    /// Stop every axis and turn the motors off (Ctrl-C, a fault elsewhere). `None`: nothing
    /// moves on this bench.
    fn make_safe(&mut self) -> Option<Safety> {
        None
    }

    /// A failure stops the run (a controller's fault leaves the motors off): no next target.
    fn stops_on_failure(&self) -> bool {
        false
    }

    /// The link's state, for a bench that has one.
    fn link(&self) -> Option<LinkState> {
        None
    }
}
