//! Calibration sessions: the record of a calibration, saved after every capture so that
//! nothing is lost, and replayable by a machine.
//!
//! - [`schema`]: what a session holds (documented for people in `docs/session.md`)
//! - [`store`]: atomic saves, the previous version kept, broken files never overwritten
//! - [`codec`]: RON text in and out, version check and migration ([`migrate`])
//! - [`lock`]: one prrcal per session file (a lock file beside it)
//!
//! The capture API for the TUI: open or create a [`Store`], call `Session::record_*` for each
//! capture and `Store::save` right after it.

#![forbid(unsafe_code)]

// The layers below, by the names the code has always used (`crate::model::Params`).
use prrcal_bench as bench;
use prrcal_core::{export, file_kind, files, identify, iso9283, measure, model};

pub mod codec;
pub mod derive;
pub mod error;
#[cfg(feature = "test-support")]
pub mod fuzz;
pub mod lock;
pub mod migrate;
pub mod pairing_check;
pub mod record;
pub mod remake;
pub mod replay;
pub mod schema;
#[cfg(feature = "test-support")]
pub mod soak;
pub mod store;
pub mod timestamp;

pub use codec::{parse_session, read_session, session_ron};
pub use error::SessionError;
pub use lock::SessionLock;
pub use schema::{
    AssistPointCapture, Bench, Capture, Captures, Choices, Measured, PoseCapture, PoseDeg, Results, Seq, Session,
    VERSION,
};
pub use store::Store;
pub use timestamp::Timestamp;
