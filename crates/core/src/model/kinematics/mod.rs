//! The stage's kinematics (docs/model.md#geometry): the loop of chain i is `|C_i - B_i| = l2_i`
//! with `B_i = A_i + (q_i + d0_i) u(alpha_i)` and `C_i = P - l3_i u(beta_i + theta)` (Eq. 2).

mod assembly;
mod error;
mod geometry;
mod inverse;
mod matrix3;
mod newton;
mod prepared;
mod vec2;

pub use assembly::{SINGULAR_COND, forward_continuation, forward_robust, working_mode_sign};
pub use error::KinError;
pub use geometry::{ChainState, chain_states, j1_from_states, vertex};
pub use inverse::inverse;
pub use matrix3::{adj3, cond3, inv3};
pub use newton::{FK_TOL_MM, forward};
pub use prepared::{Prepared, Trig};
pub use vec2::u;
