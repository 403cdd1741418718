//! # prrcal
//!
//! Calibration workbench for a directly driven 3PRR planar parallel positioning stage.
//! The library is the pure core (no terminal code): the model, measurement, identification,
//! sessions and exports. The `prrcal` binary's TUI and headless CLI both drive it.
//!
//! Conventions (units, parameter order, working mode, gauges) are those of the project's
//! docs/model.md (docs/model.md#conventions): millimetres and radians inside, degrees in
//! files and on screen.

#![forbid(unsafe_code)]

pub mod analysis;
pub mod bench;
pub mod check;
pub mod export;
pub mod file_kind;
pub mod files;
#[cfg(feature = "soak")]
pub mod fuzz;
pub mod identify;
pub mod measure;
pub mod model;
pub mod rng;
pub mod session;
pub mod sim;
