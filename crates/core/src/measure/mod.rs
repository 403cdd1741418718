//! The measurement side: what the tracker and the controller give us, and what the
//! identification stands on. Raw inputs are plain data types defined here so that the
//! readers, the simulated stage, the sessions and the identification share them.

pub mod approach;
pub mod assist;
pub mod grid_csv;
pub mod grid_plan;
pub mod iso9283;
pub mod labels;
pub mod platform_fit;
pub mod rounds;
pub mod tracker_csv;
pub mod world_frame;

use crate::model::{Joints, ParamVector, Params, Pose};
use serde::{Deserialize, Serialize};

/// One tracker reading of a labelled point (mm), in the tracker's own frame
/// (or already in the world frame when no W points are given).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrackerPoint {
    /// Label per docs/model.md#assistant-measurements: `W_cso`, `X_L`, `B1`, `C2`, `P`, ...
    pub label: String,
    pub x_mm: f64,
    pub y_mm: f64,
    /// 0 for a planar export.
    pub z_mm: f64,
}

/// One grid move: the target, the joints actually commanded, and the measured pose
/// (world frame).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GridObservation {
    pub target: Pose,
    pub q: Joints,
    pub measured: Pose,
}

impl GridObservation {
    /// Measured minus target: (dx mm, dy mm, dtheta rad).
    pub fn error(&self) -> [f64; 3] {
        self.measured.minus(&self.target)
    }
}

/// What the assistant measurements (paper Tables 3-5) say of the 21 parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AssistParams {
    /// Derived values; a parameter that was not measured keeps its nominal value.
    pub params: Params,
    /// Standard uncertainty of each parameter (rad, mm), propagated from the point noise
    /// and the spread over rounds; `f64::INFINITY` where the parameter was not measured.
    pub sigma: ParamVector,
    /// Correlation of the derived values' errors: all 21 come from shared points (A_i from
    /// two guide fits, beta from C1, C2 and P, ...). Unit diagonal; zero rows and columns
    /// for parameters not measured. The covariance is `diag(sigma) R diag(sigma)`.
    #[serde(default = "identity_correlation")]
    pub correlation: crate::model::ParamMatrix,
}

fn identity_correlation() -> crate::model::ParamMatrix {
    crate::model::ParamMatrix::identity()
}

impl AssistParams {
    /// Values with independent errors (a diagonal covariance).
    pub fn independent(params: Params, sigma: ParamVector) -> AssistParams {
        AssistParams { params, sigma, correlation: identity_correlation() }
    }

    /// Indices of the measured parameters (finite sigma), ascending.
    pub fn measured(&self) -> Vec<usize> {
        (0..crate::model::N_PARAMS).filter(|&j| self.sigma[j].is_finite()).collect()
    }
}
