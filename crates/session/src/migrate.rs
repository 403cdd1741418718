//! Older schema versions and their migration to the current one. A file of an older version
//! is read with its own schema and converted field by field; nothing is dropped (what the
//! old version did not record is said in the session's notes).
//!
//! Version 1 (the first draft) had no capture times or sequence numbers, stored the tracker
//! precision in mm, the grid as flat rows like the grid CSV, and the method at top level.

use super::schema::{
    AssistJointsCapture, AssistPointCapture, Bench, Captures, Choices, Measured, PoseCapture, PoseDeg, Results,
    Session, VERSION,
};
use super::timestamp::Timestamp;
use crate::export::params_file::StageFile;
use crate::measure::TrackerPoint;
use serde::Deserialize;

/// Schema version 1.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SessionV1 {
    pub version: u32,
    /// When the session was started.
    pub date: Timestamp,
    pub stage: StageFile,
    pub bench: BenchV1,
    pub tracker_sigma_mm: f64,
    #[serde(default)]
    pub operator: String,
    #[serde(default)]
    pub notes: String,
    /// (round, point).
    #[serde(default)]
    pub assist_points: Vec<(u32, TrackerPoint)>,
    /// Joint readings at the assistant pose, one per round in round order.
    #[serde(default)]
    pub assist_joints: Vec<[f64; 3]>,
    #[serde(default)]
    pub grid: Vec<GridRowV1>,
    #[serde(default)]
    pub validation: Vec<GridRowV1>,
    #[serde(default)]
    pub method: Option<crate::identify::Method>,
}

/// Version 1's bench (no `Imported`).
#[derive(Debug, Clone, Deserialize)]
pub enum BenchV1 {
    Simulated { scenario: String, seed: u64 },
    Manual,
    TrackerFile { path: String },
}

/// Version 1's grid row: the columns of the grid CSV.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridRowV1 {
    pub target_x_mm: f64,
    pub target_y_mm: f64,
    pub target_theta_deg: f64,
    pub q1_mm: f64,
    pub q2_mm: f64,
    pub q3_mm: f64,
    pub meas_x_mm: f64,
    pub meas_y_mm: f64,
    pub meas_theta_deg: f64,
}

impl SessionV1 {
    /// The same session in the current schema.
    pub fn migrate(self) -> Session {
        let mut seq = 0u64;
        let mut next = || {
            seq += 1;
            seq
        };
        let assist_points = self
            .assist_points
            .into_iter()
            .map(|(round, point)| AssistPointCapture { seq: next(), at: None, round, point })
            .collect();
        let assist_joints = self
            .assist_joints
            .into_iter()
            .enumerate()
            .map(|(i, q)| AssistJointsCapture { seq: next(), at: None, round: i as u32 + 1, q_mm: q })
            .collect();
        let mut rows = |rows: Vec<GridRowV1>| -> Vec<PoseCapture> {
            rows.into_iter()
                .map(|r| PoseCapture {
                    seq: next(),
                    at: None,
                    target: PoseDeg { x_mm: r.target_x_mm, y_mm: r.target_y_mm, theta_deg: r.target_theta_deg },
                    q_mm: [r.q1_mm, r.q2_mm, r.q3_mm],
                    measured: Measured::Pose(PoseDeg {
                        x_mm: r.meas_x_mm,
                        y_mm: r.meas_y_mm,
                        theta_deg: r.meas_theta_deg,
                    }),
                    commanded_mm: None,
                    commanded_with: None,
                    pairing: None,
                    point_stats: Vec::new(),
                })
                .collect()
        };
        let grid = rows(self.grid);
        let validation = rows(self.validation);
        let mut notes = self.notes;
        if !notes.is_empty() {
            notes.push('\n');
        }
        notes += "Migrated from session schema version 1: version 1 recorded no capture times (`at: None`); \
                  captures are numbered in the order version 1 listed them.";
        Session {
            version: VERSION,
            created: self.date,
            stage: self.stage,
            bench: match self.bench {
                BenchV1::Simulated { scenario, seed } => Bench::Simulated { scenario, seed, stage: None },
                BenchV1::Manual => Bench::Manual,
                BenchV1::TrackerFile { path } => Bench::TrackerFile { path, rows_read: 0 },
            },
            tracker_sigma_um: self.tracker_sigma_mm * 1000.0,
            operator: self.operator,
            notes,
            captures: Captures {
                next_seq: seq + 1,
                assist_points,
                assist_joints,
                assist_angles: Vec::new(),
                grid,
                validation,
                iso9283: Vec::new(),
                withdrawn: Vec::new(),
            },
            choices: Choices { method: self.method, assist_params: Vec::new(), plan: None, rounds: None },
            results: Results::default(),
        }
    }
}
