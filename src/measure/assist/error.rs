//! Why the assistant points cannot be used at all.

use crate::measure::world_frame::FrameError;
use thiserror::Error;

/// Why the assistant points cannot be used at all.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum AssistError {
    #[error("world frame: {present} given but {missing} missing; give all three W points or none")]
    PartialWorld { present: String, missing: String },
    #[error("world frame: {0}")]
    Frame(#[from] FrameError),
}
