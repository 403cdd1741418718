//! # prrcal-core
//!
//! The 3PRR stage's model and what is computed from measurements of it: kinematics and the
//! error model (`model`), readings and their checks (`measure`), identification (`identify`),
//! ISO 9283 statistics (`iso9283`), the file formats prrcal writes for the controller
//! (`export`) and the helpers every layer shares (`files`, `file_kind`, `rng`).
//!
//! Rule: the core depends on no other prrcal crate. It knows nothing of a bench, a session
//! file, the simulator or a terminal; everything above it is built from these types.
//!
//! Conventions (units, parameter order, working mode, gauges) are those of docs/model.md
//! (docs/model.md#conventions): millimetres and radians inside, degrees in files and on screen.

#![forbid(unsafe_code)]

pub mod export;
pub mod file_kind;
pub mod files;
pub mod identify;
pub mod iso9283;
pub mod measure;
pub mod model;
pub mod rng;
