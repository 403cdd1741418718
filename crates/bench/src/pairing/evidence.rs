//! What a pairing found: which stop each candidate was, why a row was not taken, and the
//! evidence a session stores with each capture.

use crate::measure::TrackerPoint;
use serde::{Deserialize, Serialize};

/// The role of a candidate stop.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum StopRole {
    PreviousTarget,
    PrePosition,
    Target,
}

/// Why a row was not taken for the target.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Dropped {
    /// A reading of another stop (the pre-position, or the previous target).
    OtherStop(StopRole),
    /// Within the tolerance of two stops.
    Ambiguous,
    /// Farther than the tolerance from every candidate (mm from the nearest).
    Far(f64),
    /// Arrived while the stage still moved.
    WhileMoving,
    /// The same reading written again.
    Repeat,
    /// A second reading of a label already taken.
    Surplus,
}

impl std::fmt::Display for Dropped {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Dropped::OtherStop(StopRole::PrePosition) => write!(f, "the pre-position's"),
            Dropped::OtherStop(StopRole::PreviousTarget) => write!(f, "the previous move's"),
            Dropped::OtherStop(StopRole::Target) => write!(f, "this target's"),
            Dropped::Ambiguous => write!(f, "fits two stops"),
            Dropped::Far(mm) => write!(f, "{mm:.3} mm from every stop"),
            Dropped::WhileMoving => write!(f, "read while the stage moved"),
            Dropped::Repeat => write!(f, "written twice"),
            Dropped::Surplus => write!(f, "a second reading"),
        }
    }
}

/// What proves a capture's points are its stop's: per point (P, C1, C2, C3) the file's line,
/// its distance from where the target puts it and the nearest other candidate's distance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PairingEvidence {
    /// The joints read at the pre-position and, when it was a candidate, at the previous
    /// move's target (mm).
    pub pre_mm: [f64; 3],
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub previous_mm: Option<[f64; 3]>,
    /// The correction added to every prediction (the previous capture's residual, um in the
    /// world plane, per point), when one stood.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub correction_um: Option<[[f64; 2]; 4]>,
    pub lines: [usize; 4],
    pub off_um: [f64; 4],
    /// Distance to the nearest other candidate stop's prediction (um); infinite as 1e9.
    pub other_um: [f64; 4],
    pub tolerance_um: f64,
    /// Rows not taken, with their line and why.
    pub dropped: Vec<(usize, String, Dropped)>,
}

/// The reading paired with a move.
#[derive(Debug, Clone, PartialEq)]
pub struct Paired {
    pub points: Vec<TrackerPoint>,
    pub evidence: PairingEvidence,
}

/// The rows not taken, in words (`; not taken: P (line 12, the pre-position's), ...`).
pub fn describe_dropped(dropped: &[(usize, String, Dropped)]) -> String {
    if dropped.is_empty() {
        return String::new();
    }
    let list: Vec<String> = dropped.iter().take(12).map(|(n, l, why)| format!("{l} (line {n}, {why})")).collect();
    let more = if dropped.len() > 12 { format!(" and {} more", dropped.len() - 12) } else { String::new() };
    format!("; not taken: {}{more}", list.join(", "))
}
