//! # prrcal
//!
//! Calibration workbench for a directly driven 3PRR planar parallel positioning stage.
//! This library holds no code of its own: it names the workspace's layers in one place for
//! the `prrcal` binary (the TUI, the headless CLI, the benchmarks) and the integration tests.
//! The layers and the rule each keeps are in README "Layout":
//!
//! - `prrcal-core`: model, measure, identify, iso9283, export, files (depends on no prrcal crate)
//! - `prrcal-bench`: the `Bench` seam, the capture driver, the Galil and emScon clients (core)
//! - `prrcal-sim`: the simulated stage behind the `Bench` seam (core, bench)
//! - `prrcal-session`: the session file and its replay (core, bench)
//! - `prrcal-analysis`: verdicts, reports, figures, checks, the advisor (all of the above)
//! - `prrcal-galil-emu`: the simulated stage served as a Galil controller and an emScon
//!   tracker, for `prrcal simulate-controller` (core, bench, sim)

#![forbid(unsafe_code)]

pub use prrcal_analysis as analysis;
pub use prrcal_analysis::check;
pub use prrcal_bench as bench;
pub use prrcal_core::{export, file_kind, files, identify, iso9283, measure, model, rng};
pub use prrcal_galil_emu as galil_emu;
pub use prrcal_session as session;
#[cfg(feature = "test-support")]
pub use prrcal_session::fuzz;
pub use prrcal_sim as sim;
