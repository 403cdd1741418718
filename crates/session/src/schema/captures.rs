//! The raw captures, the source of truth: assistant points and joints, grid, validation
//! and ISO 9283 moves, what was withdrawn.

use super::pose::PoseDeg;
use crate::measure::TrackerPoint;
use crate::measure::approach::Approach;
use crate::timestamp::Timestamp;
use serde::{Deserialize, Serialize};

/// Every raw capture, by kind, each with its sequence number and time.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Captures {
    /// The sequence number the next capture gets (captures are numbered 1, 2, ... across kinds).
    pub next_seq: u64,
    /// Assistant points (paper Tables 3-5): tracker readings by label and round.
    #[serde(default)]
    pub assist_points: Vec<AssistPointCapture>,
    /// Joint readings at the assistant pose, per round (for d0).
    #[serde(default)]
    pub assist_joints: Vec<AssistJointsCapture>,
    /// Angles measured directly, per round (the paper's Table 7: alpha_i and the platform's
    /// internal angle beta_i), when the bench reports angles rather than points.
    #[serde(default)]
    pub assist_angles: Vec<AssistAnglesCapture>,
    /// Grid moves: target, joints commanded, what was measured.
    #[serde(default)]
    pub grid: Vec<PoseCapture>,
    /// Validation moves (with the calibrated parameters), same shape as grid moves.
    #[serde(default)]
    pub validation: Vec<PoseCapture>,
    /// ISO 9283 pose test (with the calibrated parameters): repeated cycles to a few poses.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub iso9283: Vec<IsoCapture>,
    /// Captures the operator undid: kept, never deleted.
    #[serde(default)]
    pub withdrawn: Vec<Withdrawn>,
}

/// One tracker reading of an assistant point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AssistPointCapture {
    pub seq: u64,
    /// When it was captured (`None` when the source had no times: imported files, version 1).
    pub at: Option<Timestamp>,
    /// Measurement round, 1-based.
    pub round: u32,
    pub point: TrackerPoint,
}

/// The joint readings (mm) when the assistant points of a round were measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AssistJointsCapture {
    pub seq: u64,
    pub at: Option<Timestamp>,
    pub round: u32,
    pub q_mm: [f64; 3],
}

/// One round of directly measured angles (deg), by name (`alpha_1_deg`, `beta_int_2_deg`, ...).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AssistAnglesCapture {
    pub seq: u64,
    pub at: Option<Timestamp>,
    pub round: u32,
    pub values_deg: Vec<(String, f64)>,
}

/// One move of the grid or validation set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseCapture {
    pub seq: u64,
    pub at: Option<Timestamp>,
    /// The pose asked for.
    pub target: PoseDeg,
    /// The joints of the move (mm): as the encoders read them when the bench reads them (a
    /// controller, an encoder log), else as commanded. Identification uses these.
    pub q_mm: [f64; 3],
    pub measured: Measured,
    /// The joints commanded (mm), when they differ from `q_mm` (read at the bench): the
    /// settle error is their difference.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub commanded_mm: Option<[f64; 3]>,
    /// The parameter set the joints were commanded with (`ParamSetId`: a digest of the
    /// set), for validation moves: a measured after belongs to that set.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub commanded_with: Option<String>,
    /// What proves the reading is this stop's, when it was paired from a tracker's file:
    /// per point its line, its distance from where the model puts it, the nearest other
    /// stop's distance (docs/galil.md, "A reading belongs to one stop").
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pairing: Option<crate::bench::PairingEvidence>,
    /// Per point, what a tracker measuring on request (emScon) said of it: its standard
    /// deviations, the air's temperature, pressure and humidity, the time.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub point_stats: Vec<crate::bench::emscon::PointStats>,
}

/// One stop of an ISO 9283 test: a pose of the test, in a cycle, approached from one side.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IsoCapture {
    pub seq: u64,
    pub at: Option<Timestamp>,
    /// Test pose, 1-based (P1 the centre, P2..P5 the diagonals).
    pub pose: u32,
    /// Cycle, 1-based.
    pub cycle: u32,
    /// The side every joint approached from (`FromBelow`, `FromAbove`).
    pub approach: Approach,
    pub target: PoseDeg,
    /// The joints the encoders read (mm).
    pub q_mm: [f64; 3],
    pub measured: Measured,
    /// The joints commanded (mm), when they differ from `q_mm` (read at the bench).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub commanded_mm: Option<[f64; 3]>,
    /// The parameter set the joints were commanded with (`ParamSetId`), as for validation
    /// moves: the test judges that set even where a controller read the joints a few counts off.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub commanded_with: Option<String>,
}

/// What the tracker gave at a move.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Measured {
    /// A pose, already fitted by the tracker software (world frame).
    Pose(PoseDeg),
    /// Platform points (`P`, `C1`..`C3`, at least two) in the tracker's frame; the pose is
    /// their rigid fit to the as-built platform (docs/model.md#measured-poses).
    Points(Vec<TrackerPoint>),
    /// Not measured yet: the move was made and its joints read, no tracker reading was paired
    /// with it (`prrcal run` without `--tracker`). Left out of every result, and named.
    Pending,
}

/// A capture the operator undid, with when.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Withdrawn {
    pub at: Option<Timestamp>,
    pub capture: Capture,
}

/// Any one capture.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Capture {
    AssistPoint(AssistPointCapture),
    AssistJoints(AssistJointsCapture),
    AssistAngles(AssistAnglesCapture),
    Grid(PoseCapture),
    Validation(PoseCapture),
    Iso9283(IsoCapture),
}

impl Capture {
    /// The same capture without its time (to compare what was measured, not when).
    pub fn untimed(&self) -> Capture {
        let mut c = self.clone();
        match &mut c {
            Capture::AssistPoint(x) => x.at = None,
            Capture::AssistJoints(x) => x.at = None,
            Capture::AssistAngles(x) => x.at = None,
            Capture::Grid(x) | Capture::Validation(x) => x.at = None,
            Capture::Iso9283(x) => x.at = None,
        }
        c
    }

    pub fn seq(&self) -> u64 {
        match self {
            Capture::AssistPoint(c) => c.seq,
            Capture::AssistJoints(c) => c.seq,
            Capture::AssistAngles(c) => c.seq,
            Capture::Grid(c) | Capture::Validation(c) => c.seq,
            Capture::Iso9283(c) => c.seq,
        }
    }
}
