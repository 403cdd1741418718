//! `prrcal run --controller ADDR[:PORT] --plan JOINTS.csv [--tracker FILE | --tracker
//! emscon:HOST[:PORT]] --session S.ron`:
//! the bench without the workbench. Commands every move of the plan on a Galil controller
//! (host-driven, [`prrcal::bench::host_moves`]), reads the encoders, pairs each move with the
//! tracker's reading when a tracker file is given, and records each capture into the
//! session the moment it is made, as the TUI does. A session that exists is continued (the
//! plan's targets it holds already are not moved to again), so the same command run again
//! after a fault resumes at the move that failed.
//!
//! Exit codes: 0 the plan done, 2 bad input, 3 the bench stopped (a fault, named with its
//! move; the motors made safe), 1 otherwise.
//!
//! The files: the command's arguments (`args`), the run from start to end (`moves`), the
//! captures recorded (`record`), the program mode's moves (`program`).

mod args;
mod moves;
mod program;
mod record;

pub use args::{BenchStopped, RunArgs};
pub use moves::run;
