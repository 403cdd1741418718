//! The 3PRR model of the paper as fixed by `shared/docs/model.md`: parameters,
//! kinematics, the first-order error model, gauges and reach.

pub mod gauge;
pub mod jacobian;
pub mod kinematics;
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
