//! The kinematics kernel: one stage's parameters with the trigonometry of the fixed angles
//! done once, shared by IK, FK and the error model over many poses.

use super::vec2::u;
use crate::model::params::{N_CHAINS, Params, SliderMode};
use crate::model::pose::{Pose, home};

/// `sin` and `cos` of a pose's theta: computed once where IK and FK start from one pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trig {
    pub sin: f64,
    pub cos: f64,
}

impl Trig {
    #[inline]
    pub fn of(pose: &Pose) -> Trig {
        let (sin, cos) = pose.theta.sin_cos();
        Trig { sin, cos }
    }
}

/// Parameters with the trigonometry of the fixed angles done once, for many poses of one
/// stage (IK and FK in loops, maps, Monte Carlo).
#[derive(Debug, Clone, Copy)]
pub struct Prepared {
    pub(super) alpha: [f64; N_CHAINS],
    pub(super) beta: [f64; N_CHAINS],
    /// u(alpha_i)
    pub(super) ua: [[f64; 2]; N_CHAINS],
    /// u(beta_i): rotated by theta it gives u(gamma_i) without another sin_cos.
    pub(super) ub: [[f64; 2]; N_CHAINS],
    pub(super) a: [[f64; 2]; N_CHAINS],
    pub(super) l2: [f64; N_CHAINS],
    /// 1 / l2_i: the loop equations are scaled by it (see `loop_eval`).
    pub(super) inv_l2: [f64; N_CHAINS],
    pub(super) l3: [f64; N_CHAINS],
    pub(super) d0: [f64; N_CHAINS],
    pub(super) root: [f64; N_CHAINS],
    pub(super) modes: [SliderMode; N_CHAINS],
    /// Sign of det J1 at home (the working assembly mode); `None` if home is out of reach.
    pub(super) home_sign: Option<f64>,
}

/// `u(gamma) = R(theta) u(beta)` with (cos theta, sin theta) given.
#[inline]
pub(super) fn rotate(v: [f64; 2], ct: f64, st: f64) -> [f64; 2] {
    [v[0] * ct - v[1] * st, v[0] * st + v[1] * ct]
}

impl Prepared {
    pub fn new(p: &Params) -> Prepared {
        let mut kernel = Prepared {
            alpha: p.chains.map(|c| c.alpha),
            beta: p.chains.map(|c| c.beta),
            ua: p.chains.map(|c| u(c.alpha)),
            ub: p.chains.map(|c| u(c.beta)),
            a: p.chains.map(|c| c.a()),
            l2: p.chains.map(|c| c.l2),
            inv_l2: p.chains.map(|c| 1.0 / c.l2),
            l3: p.chains.map(|c| c.l3),
            d0: p.chains.map(|c| c.d0),
            root: p.chains.map(|c| c.mode.root_sign()),
            modes: p.chains.map(|c| c.mode),
            home_sign: None,
        };
        let h = home();
        kernel.home_sign = kernel.inverse(&h).ok().map(|q| kernel.det_sign(&h, &q));
        kernel
    }

    /// Platform vertex C_i at a pose with (cos theta, sin theta) given.
    #[inline]
    pub(super) fn vertex(&self, i: usize, pose: &Pose, ct: f64, st: f64) -> [f64; 2] {
        let g = rotate(self.ub[i], ct, st);
        [pose.x - self.l3[i] * g[0], pose.y - self.l3[i] * g[1]]
    }

    /// u(alpha_i).
    pub fn guide_dir(&self, i: usize) -> [f64; 2] {
        self.ua[i]
    }

    pub fn alpha(&self, i: usize) -> f64 {
        self.alpha[i]
    }

    pub fn l3(&self, i: usize) -> f64 {
        self.l3[i]
    }
}
