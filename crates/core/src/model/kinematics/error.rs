//! Why a kinematic computation failed.

use crate::model::pose::{Joints, Pose};
use thiserror::Error;

/// Kinematic failures. Every variant names the pose or joints involved.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum KinError {
    #[error(
        "pose {pose} is out of reach of chain {chain}: the linkage (l2 = {l2:.4} mm) is {short_mm:.4} mm too short"
    )]
    Unreachable { chain: usize, pose: Pose, l2: f64, short_mm: f64 },
    #[error(
        "forward kinematics did not converge for joints {joints} from seed {seed} ({iterations} iterations, residual {residual:.3e} mm)"
    )]
    NoConvergence { joints: Joints, seed: Pose, iterations: usize, residual: f64 },
    #[error("forward kinematics for joints {joints} left the seed's assembly mode: it reached {pose} ({why})")]
    ModeChange { joints: Joints, pose: Pose, why: String },
    #[error("pose {pose} is near a parallel singularity (J1 condition number {cond:.3e})")]
    NearSingular { pose: Pose, cond: f64 },
    #[error("non-finite input: {what}")]
    NonFinite { what: String },
}
