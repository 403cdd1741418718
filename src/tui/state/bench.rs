//! The bench the TUI drives: the simulated stage, manual entry, a watched tracker file, or a
//! Galil controller with the tracker file. The simulated stage moves and measures by itself;
//! the Galil controller moves the stage (steps 3's assistant pose, 5 and 7) and the tracker
//! file brings the readings; manual entry and the watched file are fed by the operator and
//! the tracker software.

use prrcal::bench::Bench;
use std::sync::{Arc, Mutex};

/// Which bench a session uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BenchKind {
    /// The built-in simulated stage (hidden errors of a paper scenario, tracker noise).
    Simulated,
    /// The operator types each reading.
    Manual,
    /// A tracker CSV file (`label,x_mm,y_mm,z_mm`) the tracker software appends to.
    Watched,
    /// A Galil controller over Ethernet that moves the stage and reads its encoders, and the
    /// tracker file for the readings.
    Galil,
}

impl BenchKind {
    pub const ALL: [BenchKind; 4] = [BenchKind::Simulated, BenchKind::Manual, BenchKind::Watched, BenchKind::Galil];

    pub fn name(self) -> &'static str {
        match self {
            BenchKind::Simulated => "simulated stage",
            BenchKind::Manual => "manual entry",
            BenchKind::Watched => "watched tracker file",
            BenchKind::Galil => "Galil controller",
        }
    }
}

/// The state of a controller's link, as the title shows it.
pub type BenchLink = prrcal::bench::LinkState;

/// A bench shared with the worker thread that drives it: the core's one seam,
/// `prrcal::bench::Bench` (the simulated stage, or a Galil controller with the tracker file).
pub type SharedBench = Arc<Mutex<Box<dyn Bench + Send>>>;
