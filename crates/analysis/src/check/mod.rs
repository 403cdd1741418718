//! Is the stage still calibrated? A short re-measurement of a calibration (the ISO 9283
//! poses of its validated region), judged against its measured after, recorded as a check
//! file of its own; and the stage's history of calibrations and checks.
//!
//! - [`schema`]: the check file; [`judge`]: the answer; [`attribute`]: which parameter a
//!   shift points at; [`prepare`]: a check of a session (its plan, band, frame and the
//!   simulated stage later); [`history`]: every calibration and check of one stage.

pub mod attribute;
pub mod history;
pub mod history_page;
pub mod judge;
pub mod prepare;
pub mod schema;

pub use judge::{CheckError, judge};
pub use schema::{Band, CHECK_HEADER, CheckFile, CheckResult, PointsAt, Verdict};
