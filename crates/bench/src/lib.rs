//! The bench: the one seam every step that moves or measures drives ([`Bench`], `seam`), the
//! one capture driver ([`driver`]), and the real hardware behind it: a Galil controller that
//! moves the stage over its own protocol ([`galil`], [`host_moves`], [`program_mode`]) and
//! the laser tracker's export file the readings come through ([`tracker_file`]), each reading
//! attributed to the stop it is of ([`pairing`]); [`GalilBench`] is both together. The
//! simulated stage ([`crate::sim::SimStage`]) sits behind the same seam.

#![forbid(unsafe_code)]

// The layers below, by the names the code has always used (`crate::model::Params`).
use prrcal_core::{export, files, measure, model};

pub mod driver;
pub mod emscon;
pub mod galil;
pub mod galil_bench;
pub mod host_moves;
pub mod pairing;
pub mod program_mode;
pub mod seam;
pub mod tracker_file;

pub use driver::{RunEnd, StopEvent, capture_stop, run_stops};
pub use galil_bench::GalilBench;
pub use host_moves::{BenchFault, HostMoves, MoveSettings, Moved, Safety, Stopped};
pub use pairing::{
    Dropped, Paired, Pairer, PairingCheck, PairingError, PairingEvidence, PairingRule, PointModel, StopMade,
    StoredPairing, verify,
};
pub use seam::{Bench, BenchError, LinkState, Stop, StopCapture};
pub use tracker_file::TrackerFile;
