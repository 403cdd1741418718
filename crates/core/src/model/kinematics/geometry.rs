//! Loop geometry at a pose: the slider points, platform vertices and linkage directions of
//! the three chains, and J1 (Eq. 7) from them, for the error model and the checks.

use super::prepared::rotate;
use super::prepared::{Prepared, Trig};
use super::vec2::{dot, sub, u};
use crate::model::params::{Chain, N_CHAINS, Params};
use crate::model::pose::{Joints, Pose};
use nalgebra::Matrix3;

/// Per-chain geometry at a pose: the points and angles of the loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainState {
    /// Slider point B_i.
    pub b: [f64; 2],
    /// Platform vertex C_i.
    pub c: [f64; 2],
    /// Slider coordinate s_i = q_i + d0_i.
    pub s: f64,
    /// Linkage angle theta_i = atan2(C_i - B_i).
    pub theta_i: f64,
    /// gamma_i = beta_i + theta.
    pub gamma: f64,
}

/// Platform vertex C_i of a chain at a pose.
#[inline]
pub fn vertex(ch: &Chain, pose: &Pose) -> [f64; 2] {
    let g = u(ch.beta + pose.theta);
    [pose.x - ch.l3 * g[0], pose.y - ch.l3 * g[1]]
}

/// Per chain: slider coordinate s, B, C, d = C - B, u(theta_i) = d / |d|, u(gamma_i).
#[derive(Debug, Clone, Copy, Default)]
struct LoopVectors {
    s: [f64; N_CHAINS],
    b: [[f64; 2]; N_CHAINS],
    c: [[f64; 2]; N_CHAINS],
    d: [[f64; 2]; N_CHAINS],
    e: [[f64; 2]; N_CHAINS],
    ug: [[f64; 2]; N_CHAINS],
}

impl Prepared {
    /// Loop geometry at `pose` with joints `q` (see [`chain_states`]), with u(theta_i), the
    /// unit linkage vector, beside each state: the error model needs its components, taken
    /// from the vector rather than from theta_i.
    pub fn states(
        &self,
        pose: &Pose,
        q: &Joints,
    ) -> ([ChainState; N_CHAINS], [[f64; 2]; N_CHAINS], [[f64; 2]; N_CHAINS]) {
        let v = self.loop_vectors(pose, q);
        let states = std::array::from_fn(|i| {
            let (s, b, c, d) = (v.s[i], v.b[i], v.c[i], v.d[i]);
            ChainState { b, c, s, theta_i: d[1].atan2(d[0]), gamma: self.beta[i] + pose.theta }
        });
        (states, v.e, v.ug)
    }

    /// What Eq. 7's rows need at `pose` with joints `q`, the pose's trigonometry given
    /// (`trig` = [`Trig::of`] the pose): per chain the slider coordinate s_i, u(theta_i) and
    /// u(gamma_i) ([`Prepared::states`] without the atan2 of theta_i).
    #[allow(clippy::type_complexity)]
    pub fn units_at(
        &self,
        pose: &Pose,
        q: &Joints,
        trig: Trig,
    ) -> ([f64; N_CHAINS], [[f64; 2]; N_CHAINS], [[f64; 2]; N_CHAINS]) {
        let v = self.loop_vectors_at(pose, q, trig);
        (v.s, v.e, v.ug)
    }

    #[inline]
    fn loop_vectors(&self, pose: &Pose, q: &Joints) -> LoopVectors {
        self.loop_vectors_at(pose, q, Trig::of(pose))
    }

    #[inline]
    fn loop_vectors_at(&self, pose: &Pose, q: &Joints, trig: Trig) -> LoopVectors {
        let Trig { sin: st, cos: ct } = trig;
        let mut v = LoopVectors::default();
        for i in 0..N_CHAINS {
            let s = q.0[i] + self.d0[i];
            let b = [self.a[i][0] + s * self.ua[i][0], self.a[i][1] + s * self.ua[i][1]];
            let ug = rotate(self.ub[i], ct, st);
            let c = [pose.x - self.l3[i] * ug[0], pose.y - self.l3[i] * ug[1]];
            let d = sub(c, b);
            let n = dot(d, d).sqrt();
            (v.s[i], v.b[i], v.c[i], v.d[i], v.e[i], v.ug[i]) = (s, b, c, d, [d[0] / n, d[1] / n], ug);
        }
        v
    }

    /// Distance to the reach limit, `min_i (l2_i - |(C_i - A_i) x u(alpha_i)|)` (mm), with
    /// one sin_cos for the three chains.
    pub fn reach_margin_mm(&self, pose: &Pose) -> f64 {
        let (st, ct) = pose.theta.sin_cos();
        (0..N_CHAINS)
            .map(|i| {
                let w = sub(self.vertex(i, pose, ct, st), self.a[i]);
                self.l2[i] - (w[0] * self.ua[i][1] - w[1] * self.ua[i][0]).abs()
            })
            .fold(f64::INFINITY, f64::min)
    }
}

/// Per-chain loop geometry of every chain with the platform at `pose` and sliders at `q`.
pub fn chain_states(p: &Params, pose: &Pose, q: &Joints) -> [ChainState; N_CHAINS] {
    Prepared::new(p).states(pose, q).0
}

/// J1 (paper Eq. 7): rows `[cos theta_i, sin theta_i, l3_i sin(gamma_i - theta_i)]`.
pub fn j1_from_states(p: &Params, st: &[ChainState; N_CHAINS]) -> Matrix3<f64> {
    Matrix3::from_fn(|i, k| {
        let s = &st[i];
        match k {
            0 => s.theta_i.cos(),
            1 => s.theta_i.sin(),
            _ => p.chains[i].l3 * (s.gamma - s.theta_i).sin(),
        }
    })
}
