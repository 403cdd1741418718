//! The 3PRR model of the paper as the project's docs/model.md states it: parameters
//! (docs/model.md#parameters), kinematics (docs/model.md#geometry), the first-order error
//! model (docs/model.md#error-model), gauges (docs/model.md#gauges) and reach
//! (docs/model.md#reach-and-singularity).

pub mod gauge;
pub mod jacobian;
pub mod kinematics;
pub mod nongeometric;
pub mod params;
pub mod pose;
pub mod workspace;

pub use jacobian::{ErrorJacobian, PoseModel};
pub use kinematics::{KinError, forward, forward_continuation, forward_robust, inverse};
pub use params::{
    Chain, Design, N_CHAINS, N_PARAMS, PER_CHAIN, ParamKind, ParamMatrix, ParamVector, Params, SliderMode, param_index,
    param_label,
};
pub use pose::{Joints, Pose, THETA0_DEG, home};

/// Radians to arcseconds (orientation errors are stated in arcsec on screen and in files).
pub fn arcsec(rad: f64) -> f64 {
    rad.to_degrees() * 3600.0
}
