//! The session schema (version [`VERSION`]): everything a calibration produced, as RON a person
//! can read. Raw captures are the source of truth; `results` are derived summaries that
//! `prrcal replay` recomputes from the captures. `docs/session.md` documents every field.
//!
//! Numbers are stored in the units a person reads (mm, degrees, um), exactly as captured:
//! RON writes floats in their shortest round-trip form, so nothing is lost on save and load.

mod captures;
mod choices;
mod pose;
mod results;
mod session;
#[cfg(test)]
mod tests;

pub use captures::{
    AssistAnglesCapture, AssistJointsCapture, AssistPointCapture, Capture, Captures, IsoCapture, Measured, PoseCapture,
    Withdrawn,
};
pub use choices::{Choices, PlanChoice};
pub use pose::{PoseDeg, exact_degrees};
pub use results::{
    AngleRoundStat, AssistSummary, ChainSigma, ErrorSummary, IdentifiabilitySummary, IdentificationSummary, ParamTable,
    PredictedSummary, Results, ValidationSummary,
};
pub use session::{Bench, Seq, Session, VERSION};
