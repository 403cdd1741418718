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
    /// 3-D readings that are not in the world frame, and no W points to build it from.
    #[error(
        "the points are not in the world frame (out of its plane: rms {rms_mm:.3} mm, largest {max_mm:.3} mm at \
         {label}) and there are no W points (W_cso, W_csx, W_csy) to build it from; measure the three W points, or \
         export the points in the stage's world frame"
    )]
    NoWorldFrame { rms_mm: f64, max_mm: f64, label: String },
}
