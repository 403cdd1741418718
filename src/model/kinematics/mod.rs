//! The stage's kinematics (model.md, "Geometry"): the loop of chain i is `|C_i - B_i| = l2_i`
//! with `B_i = A_i + (q_i + d0_i) u(alpha_i)` and `C_i = P - l3_i u(beta_i + theta)` (Eq. 2).

mod assembly;
mod geometry;
mod inverse;
mod matrix3;
mod newton;
mod prepared;

pub use assembly::{SINGULAR_COND, forward_continuation, forward_robust, working_mode_sign};
pub use geometry::{ChainState, chain_states, j1_from_states, vertex};
pub use inverse::inverse;
pub use matrix3::{adj3, cond3, inv3};
pub use newton::{FK_TOL_MM, forward};
pub use prepared::{Prepared, Trig};

use crate::model::pose::{Joints, Pose};
use thiserror::Error;

/// `u(phi) = (cos phi, sin phi)`.
#[inline]
pub fn u(phi: f64) -> [f64; 2] {
    let (s, c) = phi.sin_cos();
    [c, s]
}

#[inline]
fn dot(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

#[inline]
fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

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
