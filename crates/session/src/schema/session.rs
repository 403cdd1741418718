//! The session itself: its header, its bench, and the record a calibration appends to
//! (`Session::record_*`, `withdraw`).

use super::captures::{
    AssistAnglesCapture, AssistJointsCapture, AssistPointCapture, Capture, Captures, IsoCapture, Measured, PoseCapture,
    Withdrawn,
};
use super::choices::Choices;
use super::results::Results;
use crate::export::params_file::StageFile;
use crate::measure::TrackerPoint;
use crate::measure::approach::Approach;
use crate::model::nongeometric::Imperfections;
use crate::model::{Joints, Pose};
use crate::timestamp::Timestamp;
use serde::{Deserialize, Serialize};

/// The schema version this build writes. Older versions are migrated on load
/// (see `migrate.rs`); newer ones are refused.
pub const VERSION: u32 = 2;

/// One calibration session.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Session {
    /// Schema version ([`VERSION`] when written by this build).
    pub version: u32,
    /// When the session was started.
    pub created: Timestamp,
    /// The stage as designed: the nominal parameters everything is measured against.
    pub stage: StageFile,
    /// Where the captures come from.
    pub bench: Bench,
    /// Tracker precision: standard deviation per coordinate (um).
    pub tracker_sigma_um: f64,
    #[serde(default)]
    pub operator: String,
    #[serde(default)]
    pub notes: String,
    /// Raw captures, the source of truth.
    #[serde(default)]
    pub captures: Captures,
    /// The operator's choices.
    #[serde(default)]
    pub choices: Choices,
    /// Derived results (recomputable from `captures`, `stage` and `choices`).
    #[serde(default)]
    pub results: Results,
}

/// Where the captures come from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Bench {
    /// The built-in simulated stage: a paper scenario (`fig3`, `fig4`, `fig5`), its seed and
    /// its imperfections (`None`: the ideal stage, as in files written before they existed).
    Simulated {
        scenario: String,
        seed: u64,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        stage: Option<Imperfections>,
    },
    /// Numbers typed in by the operator.
    Manual,
    /// A tracker export file the tracker software appends to, watched for new rows;
    /// `rows_read`: the data rows the workbench has read of it (a resumed session reads on
    /// from there, not the captured rows again).
    TrackerFile {
        path: String,
        #[serde(default, skip_serializing_if = "is_zero")]
        rows_read: u64,
    },
    /// Files imported with `prrcal import` (paths as given on the command line).
    Imported { files: Vec<String> },
    /// A Galil controller over Ethernet (`HOST:PORT`), as its revision string named it when
    /// the session started, with the tracker export file its readings came through.
    Galil {
        address: String,
        revision: String,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        tracker_file: Option<String>,
        /// Axis letters of chains 1, 2, 3.
        #[serde(default = "default_axes")]
        axes: String,
        /// Encoder counts per mm.
        #[serde(default = "default_counts_per_mm")]
        counts_per_mm: f64,
        /// Rows of the tracker file the workbench had read (the W and assistant points come
        /// through it): a resumed session reads on from there.
        #[serde(default, skip_serializing_if = "is_zero")]
        rows_read: u64,
        /// The tracker driven over emScon instead of a file: its address and what its server
        /// said of itself (software, emScon version, serial number).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        emscon: Option<String>,
    },
}

fn default_axes() -> String {
    "ABC".into()
}

fn default_counts_per_mm() -> f64 {
    crate::export::galil::PAPER_COUNTS_PER_MM
}

fn is_zero(n: &u64) -> bool {
    *n == 0
}

/// Where a capture landed: its sequence number.
pub type Seq = u64;

impl Session {
    /// A new session with no captures.
    pub fn new(stage: StageFile, bench: Bench, tracker_sigma_um: f64, operator: &str, created: Timestamp) -> Session {
        Session {
            version: VERSION,
            created,
            stage,
            bench,
            tracker_sigma_um,
            operator: operator.to_string(),
            notes: String::new(),
            captures: Captures { next_seq: 1, ..Captures::default() },
            choices: Choices::default(),
            results: Results::default(),
        }
    }

    fn take_seq(&mut self) -> Seq {
        let s = self.captures.next_seq.max(1);
        self.captures.next_seq = s + 1;
        s
    }

    /// Record one tracker reading of an assistant point (label per docs/model.md#assistant-measurements) in a round.
    pub fn record_assist_point(&mut self, round: u32, point: TrackerPoint, at: impl Into<Option<Timestamp>>) -> Seq {
        let seq = self.take_seq();
        self.captures.assist_points.push(AssistPointCapture { seq, at: at.into(), round, point });
        seq
    }

    /// Record the joint readings of the assistant pose in a round.
    pub fn record_assist_joints(&mut self, round: u32, q: Joints, at: impl Into<Option<Timestamp>>) -> Seq {
        let seq = self.take_seq();
        self.captures.assist_joints.push(AssistJointsCapture { seq, at: at.into(), round, q_mm: q.0 });
        seq
    }

    /// Record one round of directly measured angles (deg), by name.
    pub fn record_assist_angles(
        &mut self,
        round: u32,
        values_deg: Vec<(String, f64)>,
        at: impl Into<Option<Timestamp>>,
    ) -> Seq {
        let seq = self.take_seq();
        self.captures.assist_angles.push(AssistAnglesCapture { seq, at: at.into(), round, values_deg });
        seq
    }

    /// A grid or validation move's capture under the next sequence number.
    fn pose_capture(&mut self, target: Pose, q: Joints, measured: Measured, at: Option<Timestamp>) -> PoseCapture {
        PoseCapture {
            seq: self.take_seq(),
            at,
            target: target.into(),
            q_mm: q.0,
            measured,
            commanded_mm: None,
            commanded_with: None,
            pairing: None,
            point_stats: Vec::new(),
        }
    }

    /// Record a grid move: the target, the joints actually commanded, what was measured.
    pub fn record_grid(
        &mut self,
        target: Pose,
        q: Joints,
        measured: Measured,
        at: impl Into<Option<Timestamp>>,
    ) -> Seq {
        let c = self.pose_capture(target, q, measured, at.into());
        let seq = c.seq;
        self.captures.grid.push(c);
        seq
    }

    /// Record one stop of an ISO 9283 test (pose and cycle 1-based).
    #[allow(clippy::too_many_arguments)]
    pub fn record_iso(
        &mut self,
        pose: u32,
        cycle: u32,
        approach: Approach,
        target: Pose,
        q: Joints,
        measured: Measured,
        at: impl Into<Option<Timestamp>>,
    ) -> Seq {
        let seq = self.take_seq();
        self.captures.iso9283.push(IsoCapture {
            seq,
            at: at.into(),
            pose,
            cycle,
            approach,
            target: target.into(),
            q_mm: q.0,
            measured,
            commanded_mm: None,
            commanded_with: None,
        });
        seq
    }

    /// Record a validation move.
    pub fn record_validation(
        &mut self,
        target: Pose,
        q: Joints,
        measured: Measured,
        at: impl Into<Option<Timestamp>>,
    ) -> Seq {
        let c = self.pose_capture(target, q, measured, at.into());
        let seq = c.seq;
        self.captures.validation.push(c);
        seq
    }

    /// Undo the most recent capture (of any kind): it moves to `captures.withdrawn`, never
    /// deleted. Returns it, or `None` when there is nothing to undo.
    pub fn withdraw_last(&mut self, at: impl Into<Option<Timestamp>>) -> Option<Capture> {
        let c = &self.captures;
        let last = [
            c.assist_points.last().map(|x| x.seq),
            c.assist_joints.last().map(|x| x.seq),
            c.assist_angles.last().map(|x| x.seq),
            c.grid.last().map(|x| x.seq),
            c.validation.last().map(|x| x.seq),
            c.iso9283.last().map(|x| x.seq),
        ];
        let (kind, _) = last.iter().enumerate().filter_map(|(k, s)| s.map(|s| (k, s))).max_by_key(|&(_, s)| s)?;
        let c = &mut self.captures;
        let capture = match kind {
            0 => Capture::AssistPoint(c.assist_points.pop()?),
            1 => Capture::AssistJoints(c.assist_joints.pop()?),
            2 => Capture::AssistAngles(c.assist_angles.pop()?),
            3 => Capture::Grid(c.grid.pop()?),
            4 => Capture::Validation(c.validation.pop()?),
            _ => Capture::Iso9283(c.iso9283.pop()?),
        };
        c.withdrawn.push(Withdrawn { at: at.into(), capture: capture.clone() });
        Some(capture)
    }

    /// Undo the live capture numbered `seq` (the workbench undoes any one of its captures,
    /// not only the latest): it moves to `captures.withdrawn`, never deleted. Returns it, or
    /// `None` when no live capture has that number.
    pub fn withdraw(&mut self, seq: Seq, at: impl Into<Option<Timestamp>>) -> Option<Capture> {
        fn take<T>(v: &mut Vec<T>, seq: Seq, of: impl Fn(&T) -> Seq) -> Option<T> {
            v.iter().position(|x| of(x) == seq).map(|i| v.remove(i))
        }
        let c = &mut self.captures;
        let capture = take(&mut c.assist_points, seq, |x| x.seq)
            .map(Capture::AssistPoint)
            .or_else(|| take(&mut c.assist_joints, seq, |x| x.seq).map(Capture::AssistJoints))
            .or_else(|| take(&mut c.assist_angles, seq, |x| x.seq).map(Capture::AssistAngles))
            .or_else(|| take(&mut c.grid, seq, |x| x.seq).map(Capture::Grid))
            .or_else(|| take(&mut c.validation, seq, |x| x.seq).map(Capture::Validation))
            .or_else(|| take(&mut c.iso9283, seq, |x| x.seq).map(Capture::Iso9283))?;
        c.withdrawn.push(Withdrawn { at: at.into(), capture: capture.clone() });
        Some(capture)
    }

    /// Number of live captures (withdrawn ones not counted).
    pub fn capture_count(&self) -> usize {
        let c = &self.captures;
        c.assist_points.len()
            + c.assist_joints.len()
            + c.assist_angles.len()
            + c.grid.len()
            + c.validation.len()
            + c.iso9283.len()
    }

    /// Every live capture, in sequence order.
    pub fn all_captures(&self) -> Vec<Capture> {
        let c = &self.captures;
        let mut v: Vec<Capture> = c
            .assist_points
            .iter()
            .cloned()
            .map(Capture::AssistPoint)
            .chain(c.assist_joints.iter().cloned().map(Capture::AssistJoints))
            .chain(c.assist_angles.iter().cloned().map(Capture::AssistAngles))
            .chain(c.grid.iter().cloned().map(Capture::Grid))
            .chain(c.validation.iter().cloned().map(Capture::Validation))
            .chain(c.iso9283.iter().cloned().map(Capture::Iso9283))
            .collect();
        v.sort_by_key(Capture::seq);
        v
    }
}
