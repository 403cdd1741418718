//! Inverse kinematics in closed form and forward kinematics by damped Newton
//! (model.md, "Geometry"). The loop of chain i: `|C_i - B_i| = l2_i` with
//! `B_i = A_i + (q_i + d0_i) u(alpha_i)` and `C_i = P - l3_i u(beta_i + theta)` (Eq. 2).

use super::params::{Chain, N_CHAINS, Params, SliderMode};
use super::pose::{Joints, Pose, home};
use nalgebra::Matrix3;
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

/// Largest J1 condition number FK accepts; beyond it the pose is treated as singular.
pub const SINGULAR_COND: f64 = 1e7;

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

/// Inverse kinematics: joint readings that put the platform at `pose`.
pub fn inverse(p: &Params, pose: &Pose) -> Result<Joints, KinError> {
    Prepared::new(p).inverse(pose)
}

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

/// Parameters with the trigonometry of the fixed angles done once: the fast path for
/// many poses of one stage (IK and FK in loops, maps, Monte Carlo).
#[derive(Debug, Clone, Copy)]
pub struct Prepared {
    alpha: [f64; N_CHAINS],
    beta: [f64; N_CHAINS],
    /// u(alpha_i)
    ua: [[f64; 2]; N_CHAINS],
    /// u(beta_i): rotated by theta it gives u(gamma_i) without another sin_cos.
    ub: [[f64; 2]; N_CHAINS],
    a: [[f64; 2]; N_CHAINS],
    l2: [f64; N_CHAINS],
    /// 1 / l2_i: the loop equations are scaled by it (see `loop_eval`).
    inv_l2: [f64; N_CHAINS],
    l3: [f64; N_CHAINS],
    d0: [f64; N_CHAINS],
    root: [f64; N_CHAINS],
    modes: [SliderMode; N_CHAINS],
    /// Sign of det J1 at home (the working assembly mode); `None` if home is out of reach.
    /// Computed once here: `forward_robust` compares every solution with it.
    home_sign: Option<f64>,
}

/// One evaluation of the three loop equations (see `Prepared::loop_eval`).
#[derive(Debug, Clone, Copy)]
struct LoopEval {
    r: V3,
    /// `G = diag(n_i / l2_i) J1` (rows): J1 at the solution.
    j1: M3,
    along: [f64; N_CHAINS],
    /// `l3_i u(gamma_i)` and `l3_i (C_i - B_i) . u(gamma_i)`: what the second-order terms
    /// of the loop equations need (see [`LoopEval::curvature`]).
    lg: [[f64; 2]; N_CHAINS],
    h: [f64; N_CHAINS],
}

impl LoopEval {
    /// The second-order part of the loop equations along a step `dx`:
    /// `r(x + dx) = r + G dx + Q(dx) + O(dx^3)`. With `d' = d + dp - l3 (u(gamma + dtheta) -
    /// u(gamma))` and `u(gamma + dtheta) - u(gamma) = u(gamma)^perp dtheta - u(gamma) dtheta^2
    /// / 2 + ...`, the term is `Q_i = (|dp - dtheta l3 u(gamma)^perp|^2 + dtheta^2 l3 d .
    /// u(gamma)) / (2 l2_i)`.
    #[inline]
    fn curvature(&self, dx: &V3, inv_l2: &[f64; N_CHAINS]) -> V3 {
        std::array::from_fn(|i| {
            let w0 = dx[0] + dx[2] * self.lg[i][1];
            let w1 = dx[1] - dx[2] * self.lg[i][0];
            (w0 * w0 + w1 * w1 + dx[2] * dx[2] * self.h[i]) * (0.5 * inv_l2[i])
        })
    }
}

/// Newton's small vectors and matrices as plain arrays (rows): the generic nalgebra
/// operations cost a third of an FK's instructions in this loop.
type V3 = [f64; 3];
type M3 = [[f64; 3]; 3];

/// Size of a pose step (mm) with theta weighted by 30 mm, about the platform's lever arm.
#[inline(always)]
fn step_size(v: &V3) -> f64 {
    v[0].abs().max(v[1].abs()).max(v[2].abs() * 30.0)
}

#[inline(always)]
fn amax3(v: &V3) -> f64 {
    v[0].abs().max(v[1].abs()).max(v[2].abs())
}

/// `m v * scale`.
#[inline(always)]
fn mul3(m: &M3, v: &V3, scale: f64) -> V3 {
    std::array::from_fn(|i| (m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2]) * scale)
}

#[inline(always)]
fn norm2_3(m: &M3) -> f64 {
    m.iter().flatten().map(|v| v * v).sum()
}

/// Determinant and adjugate of a 3x3 matrix given by rows (what [`adj3`] computes).
#[inline(always)]
fn adj3_rows(m: &M3) -> (f64, M3) {
    let c00 = m[1][1] * m[2][2] - m[1][2] * m[2][1];
    let c01 = m[1][2] * m[2][0] - m[1][0] * m[2][2];
    let c02 = m[1][0] * m[2][1] - m[1][1] * m[2][0];
    let det = m[0][0] * c00 + m[0][1] * c01 + m[0][2] * c02;
    let adj = [
        [c00, m[0][2] * m[2][1] - m[0][1] * m[2][2], m[0][1] * m[1][2] - m[0][2] * m[1][1]],
        [c01, m[0][0] * m[2][2] - m[0][2] * m[2][0], m[0][2] * m[1][0] - m[0][0] * m[1][2]],
        [c02, m[0][1] * m[2][0] - m[0][0] * m[2][1], m[0][0] * m[1][1] - m[0][1] * m[1][0]],
    ];
    (det, adj)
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

/// `(cos, sin)` of `theta + dt` from those of `theta` (`theta_new` = theta + dt): the angle
/// addition formulas with the Taylor series of a small `dt` (|dt| <= 0.05: the first
/// omitted terms, dt^9 / 9! and dt^10 / 10!, are below 6e-18), a `sin_cos` for a large one.
/// Newton's steps are small, so its iterations need no trigonometry.
#[inline]
fn turn(ct: f64, st: f64, dt: f64, theta_new: f64) -> (f64, f64) {
    if dt.abs() > 0.05 {
        let (s, c) = theta_new.sin_cos();
        return (c, s);
    }
    let d2 = dt * dt;
    if dt.abs() <= 1e-3 {
        // Newton's later steps: omitted terms below dt^5 / 120 and dt^6 / 720 (1e-17).
        let sd = dt + dt * d2 * (-1.0 / 6.0);
        let cd = 1.0 + d2 * (-0.5 + d2 * (1.0 / 24.0));
        return (ct * cd - st * sd, st * cd + ct * sd);
    }
    let sd = dt + dt * d2 * (-1.0 / 6.0 + d2 * (1.0 / 120.0 - d2 * (1.0 / 5040.0)));
    let cd = 1.0 + d2 * (-0.5 + d2 * (1.0 / 24.0 + d2 * (-1.0 / 720.0 + d2 * (1.0 / 40320.0))));
    (ct * cd - st * sd, st * cd + ct * sd)
}

/// `u(gamma) = R(theta) u(beta)` with (cos theta, sin theta) given.
#[inline]
fn rotate(v: [f64; 2], ct: f64, st: f64) -> [f64; 2] {
    [v[0] * ct - v[1] * st, v[0] * st + v[1] * ct]
}

impl Prepared {
    pub fn new(p: &Params) -> Prepared {
        let mut k = Prepared {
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
        k.home_sign = k.inverse(&h).ok().map(|q| k.det_sign(&h, &q));
        k
    }

    #[inline]
    fn vertex(&self, i: usize, pose: &Pose, ct: f64, st: f64) -> [f64; 2] {
        let g = rotate(self.ub[i], ct, st);
        [pose.x - self.l3[i] * g[0], pose.y - self.l3[i] * g[1]]
    }

    /// s_i = c - sqrt(c^2 - |w|^2 + l2^2), w = C_i - A_i, c = w . u(alpha_i) (model.md).
    #[inline]
    fn slider(&self, i: usize, pose: &Pose, ct: f64, st: f64) -> Result<f64, f64> {
        let w = sub(self.vertex(i, pose, ct, st), self.a[i]);
        let along = dot(w, self.ua[i]);
        let ww = dot(w, w);
        let disc = along * along - ww + self.l2[i] * self.l2[i];
        if disc.is_nan() || disc < 0.0 {
            // |w x u| - l2: how much longer the linkage would have to be.
            return Err((ww - along * along).max(0.0).sqrt() - self.l2[i]);
        }
        Ok(along + self.root[i] * disc.sqrt())
    }

    /// Inverse kinematics (closed form).
    #[inline]
    pub fn inverse(&self, pose: &Pose) -> Result<Joints, KinError> {
        self.inverse_at(pose, Trig::of(pose))
    }

    /// [`Prepared::inverse`] with the pose's trigonometry given (`trig` = [`Trig::of`] the
    /// pose), for callers that start IK and FK from one pose ([`Prepared::round_trip_at`]).
    #[inline]
    pub fn inverse_at(&self, pose: &Pose, trig: Trig) -> Result<Joints, KinError> {
        if !pose.is_finite() {
            return Err(KinError::NonFinite { what: format!("pose {pose}") });
        }
        let Trig { sin: st, cos: ct } = trig;
        let mut q = [0.0; 3];
        for (i, qi) in q.iter_mut().enumerate() {
            let s = self.slider(i, pose, ct, st).map_err(|short_mm| KinError::Unreachable {
                chain: i + 1,
                pose: *pose,
                l2: self.l2[i],
                short_mm,
            })?;
            *qi = s - self.d0[i];
        }
        Ok(Joints(q))
    }

    /// The loop equations in squared form, `r_i = (|C_i - B_i|^2 - l2_i^2) / (2 l2_i)` (mm),
    /// their derivative wrt the pose `G` and `(C_i - B_i) . u(alpha_i)`, with
    /// `(cos theta, sin theta)` of the pose given (Newton carries them from step to step).
    ///
    /// Why squared: `r_i = (n_i - l2_i)(1 + (n_i - l2_i) / 2 l2_i)` with `n_i = |C_i - B_i|`,
    /// so it has the same root and, near it, the same size as the linkage-length residual,
    /// and `G = diag(n_i / l2_i) J1` (rows `[d, l3 d x u(gamma_i)] / l2_i`, Eq. 7 scaled): equal
    /// to J1 at the solution to 1e-14, with the same det sign and condition. It needs no
    /// square root and no division, which would sit on Newton's critical path.
    #[inline(always)]
    fn loop_eval(&self, x: &Pose, ct: f64, st: f64, q: &Joints) -> LoopEval {
        let row = |i: usize| {
            let g = rotate(self.ub[i], ct, st);
            let s = q.0[i] + self.d0[i];
            let d0 = x.x - self.l3[i] * g[0] - self.a[i][0] - s * self.ua[i][0];
            let d1 = x.y - self.l3[i] * g[1] - self.a[i][1] - s * self.ua[i][1];
            let k = self.inv_l2[i];
            let r = (d0 * d0 + d1 * d1 - self.l2[i] * self.l2[i]) * (0.5 * k);
            // l3 (d x u(gamma)) = l3 n sin(gamma - theta_i)
            let lever = self.l3[i] * (d0 * g[1] - d1 * g[0]);
            let lg = [self.l3[i] * g[0], self.l3[i] * g[1]];
            let h = d0 * lg[0] + d1 * lg[1];
            (r, [d0 * k, d1 * k, lever * k], d0 * self.ua[i][0] + d1 * self.ua[i][1], lg, h)
        };
        let (r0, j0, a0, g0, h0) = row(0);
        let (r1, j1, a1, g1, h1) = row(1);
        let (r2, j2, a2, g2, h2) = row(2);
        LoopEval { r: [r0, r1, r2], j1: [j0, j1, j2], along: [a0, a1, a2], lg: [g0, g1, g2], h: [h0, h1, h2] }
    }

    /// Forward kinematics by damped Newton from `seed` (model.md). The result keeps the
    /// working modes and the seed's sign of det J1; J1 must stay well conditioned.
    pub fn forward(&self, q: &Joints, seed: &Pose) -> Result<Pose, KinError> {
        self.forward_with_det(q, seed).map(|(x, _)| x)
    }

    /// [`Prepared::forward`] with det J1 at the solution (its sign names the assembly mode).
    ///
    /// Per iteration: one loop evaluation (multiplications only: squared loop equations, and
    /// u(theta) rotated by the step, [`turn`]) and one closed-form 3x3 inverse (one
    /// division), reused by the acceptance checks, and near the root a second-order
    /// correction of the step with the same adjugate ([`LoopEval::curvature`]). From a seed
    /// at the target of a stage with 0.1 deg / 0.01 mm errors that is two of each (plain
    /// Newton needed three); from a seed microns off (evaluating a calibration) also two.
    pub fn forward_with_det(&self, q: &Joints, seed: &Pose) -> Result<(Pose, f64), KinError> {
        self.forward_with_det_at(q, seed, Trig::of(seed))
    }

    /// [`Prepared::forward_with_det`] with the seed's trigonometry given.
    fn forward_with_det_at(&self, q: &Joints, seed: &Pose, trig: Trig) -> Result<(Pose, f64), KinError> {
        if !q.is_finite() || !seed.is_finite() {
            return Err(KinError::NonFinite { what: format!("joints {q} / seed {seed}") });
        }
        let Trig { sin: mut st, cos: mut ct } = trig;
        let mut ev = self.loop_eval(seed, ct, st, q);
        let mut norm = amax3(&ev.r);
        let mut x = *seed;
        let mut seed_det = None;
        for _ in 0..FK_MAX_ITER {
            // 3x3 by cofactors: cheaper than a pivoted LU and as accurate here. The step is
            // adj(J1) r / det, so the division runs beside the product; the inverse itself is
            // never formed.
            let (det, adj) = adj3_rows(&ev.j1);
            if det == 0.0 || !det.is_finite() {
                return Err(KinError::NearSingular { pose: x, cond: f64::INFINITY });
            }
            let seed_det = *seed_det.get_or_insert(det);
            let inv_det = 1.0 / det;
            let newton = mul3(&adj, &ev.r, -inv_det);
            // Converged: the correction below would be O(step^2 / l2) < 1e-20 mm, under the
            // last bit of any coordinate here, so the Newton step is the last one. So it is
            // when the residual is already below FK_TOL_MM: the step from it costs nothing
            // and takes the residual to its rounding (about 1e-14 mm) rather than leaving it.
            if norm <= FK_TOL_MM || step_size(&newton) < FK_DONE_STEP_MM {
                let x = Pose::new(x.x + newton[0], x.y + newton[1], x.theta + newton[2]);
                return self.accept(q, x, &ev, det, &adj, seed_det);
            }
            // Second-order correction (a Chebyshev-type step): solve G dx = -(r + Q(newton))
            // with the same adjugate, so the residual after the step is O(dx^3), not O(dx^2),
            // and a seed 0.1 mm off converges in two evaluations instead of three. Only near
            // the root, where the correction is a small part of the step; far from it (a
            // continuation's first steps) plain Newton's larger basin is the safer one.
            let correction = mul3(&adj, &ev.curvature(&newton, &self.inv_l2), -inv_det);
            let corrected = amax3(&correction) <= 0.25 * amax3(&newton);
            let step: V3 = if corrected { std::array::from_fn(|i| newton[i] + correction[i]) } else { newton };
            // After a corrected step this small the residual is O(cond(J1) step^3 / l2^2):
            // below 1e-18 mm on this stage (cond < 10) and below FK_TOL_MM up to cond 1e6, so
            // take it without another evaluation. The mode and conditioning checks then use
            // J1 from up to 2e-5 mm / 7e-7 rad before the returned pose (a relative 1e-6),
            // which only matters at a singularity's or mode's very boundary.
            if corrected && step_size(&step) < FK_LAST_STEP_MM {
                let x = Pose::new(x.x + step[0], x.y + step[1], x.theta + step[2]);
                return self.accept(q, x, &ev, det, &adj, seed_det);
            }
            // Damping: halve the step until the residual decreases (or the step is tiny).
            let mut lambda = 1.0;
            loop {
                let dt = lambda * step[2];
                let xn = Pose::new(x.x + lambda * step[0], x.y + lambda * step[1], x.theta + dt);
                let (cn, sn) = turn(ct, st, dt, xn.theta);
                let en = self.loop_eval(&xn, cn, sn, q);
                let nn = amax3(&en.r);
                if nn < norm || lambda < 1e-4 || !nn.is_finite() {
                    (x, ev, ct, st, norm) = (xn, en, cn, sn, nn);
                    break;
                }
                lambda *= 0.5;
            }
            if !norm.is_finite() {
                break;
            }
        }
        Err(KinError::NoConvergence { joints: *q, seed: *seed, iterations: FK_MAX_ITER, residual: norm })
    }

    /// The assembly-mode and conditioning checks on a converged pose (`ev`: the loop
    /// evaluation at or next to it; `det`, `adj`: the determinant and adjugate of `ev.j1`).
    fn accept(
        &self,
        q: &Joints,
        x: Pose,
        ev: &LoopEval,
        det: f64,
        adj: &M3,
        seed_det: f64,
    ) -> Result<(Pose, f64), KinError> {
        if det.signum() != seed_det.signum() {
            return Err(KinError::ModeChange {
                joints: *q,
                pose: x,
                why: format!("det J1 changed sign ({seed_det:.3e} at the seed, {det:.3e} here)"),
            });
        }
        for (i, (mode, along)) in self.modes.iter().zip(&ev.along).enumerate() {
            let ok = match mode {
                SliderMode::Trailing => *along > 0.0,
                SliderMode::Leading => *along < 0.0,
            };
            if !ok {
                let why = format!("chain {} left its {mode:?} working mode", i + 1);
                return Err(KinError::ModeChange { joints: *q, pose: x, why });
            }
        }
        // Frobenius condition estimate (within a factor 3 of the 2-norm one): cheap, and only
        // compared with a far threshold here.
        // Squared, so that the square roots are only taken for the error message.
        let cond2 = norm2_3(&ev.j1) * norm2_3(adj) / (det * det);
        if cond2.is_nan() || cond2 > SINGULAR_COND * SINGULAR_COND {
            return Err(KinError::NearSingular { pose: x, cond: cond2.sqrt() });
        }
        Ok((x, det))
    }

    /// Loop geometry at `pose` with joints `q` (see [`chain_states`]), with u(theta_i), the
    /// unit linkage vector, beside each state: the error model needs its components, and
    /// computing them from the vector saves the trigonometry of theta_i.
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

    /// Sign of det J1 at a pose with joints q.
    pub fn det_sign(&self, x: &Pose, q: &Joints) -> f64 {
        let (st, ct) = x.theta.sin_cos();
        adj3_rows(&self.loop_eval(x, ct, st, q).j1).0.signum()
    }
}

/// Determinant and adjugate (transposed cofactors) of a 3x3 matrix: `inverse = adj / det`.
#[inline]
pub fn adj3(m: &Matrix3<f64>) -> (f64, Matrix3<f64>) {
    let (det, adj) = adj3_rows(&std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)])));
    (det, Matrix3::from_fn(|i, j| adj[i][j]))
}

/// Determinant and inverse of a 3x3 matrix by cofactors; `None` when singular.
#[inline]
pub fn inv3(m: &Matrix3<f64>) -> Option<(f64, Matrix3<f64>)> {
    let (det, adj) = adj3(m);
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    Some((det, adj * (1.0 / det)))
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

/// Condition number (2-norm) of a 3x3 matrix: the square root of the eigenvalue ratio of
/// the symmetric `M^T M`, in closed form (trigonometric solution of its characteristic
/// cubic); an SVD only when that ratio is too small for the closed form to be accurate.
pub fn cond3(m: &Matrix3<f64>) -> f64 {
    let a = m.transpose() * m;
    let p1 = a[(0, 1)].powi(2) + a[(0, 2)].powi(2) + a[(1, 2)].powi(2);
    let q = a.trace() / 3.0;
    let p2 = (a[(0, 0)] - q).powi(2) + (a[(1, 1)] - q).powi(2) + (a[(2, 2)] - q).powi(2) + 2.0 * p1;
    let p = (p2 / 6.0).sqrt();
    if !(p.is_finite() && q.is_finite()) {
        return f64::INFINITY;
    }
    if p <= 1e-300 {
        return if q > 0.0 { 1.0 } else { f64::INFINITY };
    }
    let b = (a - Matrix3::identity() * q) / p;
    let r = (b.determinant() / 2.0).clamp(-1.0, 1.0);
    let phi = r.acos() / 3.0;
    let l_max = q + 2.0 * p * phi.cos();
    let l_min = q + 2.0 * p * (phi + 2.0 * std::f64::consts::FRAC_PI_3).cos();
    if l_min > 1e-8 * l_max {
        return (l_max / l_min).sqrt();
    }
    let sv = m.singular_values();
    let (mx, mn) = (sv.max(), sv.min());
    if mn <= 0.0 { f64::INFINITY } else { mx / mn }
}

/// Does the configuration satisfy each chain's working mode?
/// Trailing: `(C_i - B_i) . u(alpha_i) > 0`.
#[cfg(test)]
fn mode_violation(p: &Params, st: &[ChainState; N_CHAINS]) -> Option<String> {
    for (i, (ch, s)) in p.chains.iter().zip(st).enumerate() {
        let along = dot(sub(s.c, s.b), u(ch.alpha));
        let ok = match ch.mode {
            SliderMode::Trailing => along > 0.0,
            SliderMode::Leading => along < 0.0,
        };
        if !ok {
            return Some(format!("chain {} left its {:?} working mode", i + 1, ch.mode));
        }
    }
    None
}

/// Tolerance of FK on the loop residual (mm).
pub const FK_TOL_MM: f64 = 1e-12;
/// A corrected Newton step below this is taken as the last (see `forward_with_det`).
const FK_LAST_STEP_MM: f64 = 2e-5;
/// A plain Newton step below this needs no correction and is taken as the last.
const FK_DONE_STEP_MM: f64 = 1e-9;
const FK_MAX_ITER: usize = 60;

/// Forward kinematics: the pose reached with joints `q`, by damped Newton from `seed`
/// (model.md). The result must keep the working modes and the sign of det J1 of the seed.
pub fn forward(p: &Params, q: &Joints, seed: &Pose) -> Result<Pose, KinError> {
    Prepared::new(p).forward(q, seed)
}

/// Forward kinematics by continuation: walk the joints from `start_q` (where the platform
/// is at `start`) to `q` in steps, solving each from the previous pose. Reaches far targets
/// without jumping assembly modes.
pub fn forward_continuation(p: &Params, q: &Joints, start: &Pose, start_q: &Joints) -> Result<Pose, KinError> {
    Prepared::new(p).forward_continuation(q, start, start_q)
}

impl Prepared {
    /// See [`forward_continuation`].
    pub fn forward_continuation(&self, q: &Joints, start: &Pose, start_q: &Joints) -> Result<Pose, KinError> {
        let dist = (0..3).map(|i| (q.0[i] - start_q.0[i]).abs()).fold(0.0, f64::max);
        let steps = ((dist / 2.0).ceil() as usize).clamp(1, 10_000);
        let mut x = *start;
        for k in 1..=steps {
            let t = k as f64 / steps as f64;
            let qk = Joints(std::array::from_fn(|i| start_q.0[i] + t * (q.0[i] - start_q.0[i])));
            x = self.forward(&qk, &x)?;
        }
        Ok(x)
    }

    /// Sign of det J1 at home: the working assembly mode.
    pub fn working_mode_sign(&self) -> Option<f64> {
        self.home_sign
    }

    /// See [`forward_robust`].
    pub fn forward_robust(&self, q: &Joints, seed: &Pose) -> Result<Pose, KinError> {
        self.forward_robust_at(q, seed, Trig::of(seed))
    }

    /// The pose `truth` reaches when commanded to `target` with the joints of `self`'s IK:
    /// IK here, then [`forward_robust`] on `truth` seeded at the target, with the target's
    /// sin_cos (`trig`) shared by both (what evaluating a calibration does per target).
    #[inline]
    pub fn round_trip_at(&self, truth: &Prepared, target: &Pose, trig: Trig) -> Result<Pose, KinError> {
        let q = self.inverse_at(target, trig)?;
        truth.forward_robust_at(&q, target, trig)
    }

    fn forward_robust_at(&self, q: &Joints, seed: &Pose, trig: Trig) -> Result<Pose, KinError> {
        match self.forward_with_det_at(q, seed, trig) {
            Ok((x, det)) if Some(det.signum()) == self.home_sign => Ok(x),
            Err(KinError::NonFinite { what }) => Err(KinError::NonFinite { what }),
            first => {
                let first = first.map(|(x, _)| x);
                let h = home();
                let hq = self.inverse(&h).map_err(|e| first.clone().err().unwrap_or(e))?;
                self.forward_continuation(q, &h, &hq).map_err(|e| first.err().unwrap_or(e))
            }
        }
    }
}

/// Sign of det J1 at home: the working assembly mode of these parameters.
pub fn working_mode_sign(p: &Params) -> Option<f64> {
    Prepared::new(p).working_mode_sign()
}

/// Forward kinematics in the working assembly mode (home's sign of det J1), from `seed`,
/// falling back to continuation from home when Newton from the seed fails or lands in
/// another assembly mode (a seed on the far side of the singularity, say).
pub fn forward_robust(p: &Params, q: &Joints, seed: &Pose) -> Result<Pose, KinError> {
    Prepared::new(p).forward_robust(q, seed)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::pose::THETA0_DEG;

    #[test]
    fn cond3_matches_svd() {
        for m in [
            Matrix3::new(0.3, -1.2, 4.0, 2.0, 0.5, -0.7, 1.1, 0.9, 3.3),
            Matrix3::identity(),
            Matrix3::new(1.0, 0.0, 0.0, 0.0, 1e-5, 0.0, 0.0, 0.0, 2.0),
            Matrix3::new(1.0, 2.0, 3.0, 2.0, 4.0, 6.0000001, 0.5, 0.1, 0.2),
        ] {
            let sv = m.singular_values();
            let want = sv.max() / sv.min();
            assert!((cond3(&m) - want).abs() <= 1e-6 * want, "{} vs {want}", cond3(&m));
        }
        assert_eq!(cond3(&Matrix3::zeros()), f64::INFINITY);
    }

    #[test]
    fn squared_loop_equations_have_j1_as_derivative_at_the_solution() {
        // loop_eval's G = diag(n_i / l2_i) J1: at a solved pose n_i = l2_i, so G is Eq. 7's J1.
        let mut dq = crate::model::ParamVector::zeros();
        for (j, v) in dq.iter_mut().enumerate() {
            *v = 1e-3 * ((j as f64) * 0.7).sin();
        }
        let p = nominal().perturbed(&dq);
        let k = Prepared::new(&p);
        for pose in [home(), Pose::from_deg(7.0, -4.0, THETA0_DEG + 3.0), Pose::from_deg(-9.0, 2.0, THETA0_DEG - 3.0)] {
            let q = k.inverse(&pose).unwrap();
            let (st, ct) = pose.theta.sin_cos();
            let ev = k.loop_eval(&pose, ct, st, &q);
            let j1 = crate::model::PoseModel::at_prepared(&k, &pose).unwrap().j1;
            let g = Matrix3::from_fn(|i, c| ev.j1[i][c]);
            assert!((g - j1).amax() < 1e-12, "{pose}: {g} vs {j1}");
            assert!(amax3(&ev.r) < 1e-12, "{pose}: residual {:?}", ev.r);
        }
    }

    #[test]
    fn curvature_is_the_second_order_term_of_the_loop_equations() {
        // r(x + dx) - r(x) - G dx = Q(dx) + O(dx^3): halving dx must cut the remainder 8-fold.
        let p = nominal();
        let k = Prepared::new(&p);
        let x = Pose::from_deg(3.0, -2.0, THETA0_DEG + 1.0);
        let q = k.inverse(&Pose::from_deg(3.01, -2.02, THETA0_DEG + 1.01)).unwrap();
        let ev = k.loop_eval(&x, x.theta.cos(), x.theta.sin(), &q);
        let remainder = |h: f64| {
            let dx = [0.7 * h, -0.4 * h, 0.01 * h];
            let xn = Pose::new(x.x + dx[0], x.y + dx[1], x.theta + dx[2]);
            let en = k.loop_eval(&xn, xn.theta.cos(), xn.theta.sin(), &q);
            let g = mul3(&ev.j1, &dx, 1.0);
            let c = ev.curvature(&dx, &k.inv_l2);
            let lin: V3 = std::array::from_fn(|i| en.r[i] - ev.r[i] - g[i]);
            (amax3(&lin), amax3(&std::array::from_fn(|i| lin[i] - c[i])))
        };
        for h in [1e-1, 5e-2, 2.5e-2] {
            let (second, third) = remainder(h);
            let (second2, third2) = remainder(h / 2.0);
            assert!((second / second2 - 4.0).abs() < 0.2, "second order: {second} {second2}");
            assert!((third / third2 - 8.0).abs() < 0.8, "third order: {third} {third2}");
            assert!(third < 1e-3 * second, "Q leaves {third} of {second}");
        }
    }

    #[test]
    fn turn_matches_sin_cos() {
        for theta in [-3.0f64, -0.4, 0.0, 1.2254, 2.9] {
            for dt in [0.0, 1e-9, -3e-5, 2e-3, -0.049, 0.05, 0.07, -1.3] {
                let (c, s) = turn(theta.cos(), theta.sin(), dt, theta + dt);
                let (ws, wc) = (theta + dt).sin_cos();
                assert!((c - wc).abs() < 4e-16 && (s - ws).abs() < 4e-16, "{theta} {dt}: {c} {s} vs {wc} {ws}");
            }
        }
    }

    #[test]
    fn inv3_matches_nalgebra() {
        let m = Matrix3::new(0.3, -1.2, 4.0, 2.0, 0.5, -0.7, 1.1, 0.9, 3.3);
        let (det, inv) = inv3(&m).unwrap();
        assert!((det - m.determinant()).abs() < 1e-12);
        assert!((inv - m.try_inverse().unwrap()).amax() < 1e-12);
        assert!(inv3(&Matrix3::zeros()).is_none());
    }

    fn nominal() -> Params {
        Params::nominal()
    }

    #[test]
    fn home_slider_coordinates_are_126_22() {
        let q = inverse(&nominal(), &home()).unwrap();
        for qi in q.0 {
            assert!((qi - 126.22).abs() < 0.005, "{qi}");
        }
        // All three equal by symmetry to rounding.
        assert!((q.0[0] - q.0[1]).abs() < 1e-9 && (q.0[1] - q.0[2]).abs() < 1e-9);
    }

    #[test]
    fn paper_table5_pose_gives_the_slider_coordinates_of_model_md() {
        // Table 5 (C3 x corrected to -27.29): P = (-0.94, 6.53), theta = angle of C1C2.
        let theta = (24.61f64 + 21.02).atan2(20.43 - 4.03);
        assert!((theta.to_degrees() - 70.23).abs() < 0.005, "{}", theta.to_degrees());
        let pose = Pose::new(-0.94, 6.53, theta);
        let p = nominal();
        let q = inverse(&p, &pose).unwrap();
        for (got, want) in q.0.iter().zip([141.47, 134.64, 121.30]) {
            assert!((got - want).abs() < 0.01, "s = {got}, paper {want}");
        }
        // and the model's vertices are the table's points to its rounding
        for (ch, want) in p.chains.iter().zip([[4.03, -21.02], [20.43, 24.61], [-27.29, 16.00]]) {
            let c = vertex(ch, &pose);
            assert!((c[0] - want[0]).abs() < 0.011 && (c[1] - want[1]).abs() < 0.011, "{c:?} vs {want:?}");
        }
        // Working mode: every chain trails its vertex.
        let st = chain_states(&p, &pose, &q);
        assert!(mode_violation(&p, &st).is_none());
    }

    #[test]
    fn home_c1_points_straight_down_at_guide_x() {
        let c1 = vertex(&nominal().chains[0], &home());
        assert!(c1[0].abs() < 1e-12 && (c1[1] + 28.0).abs() < 1e-12, "{c1:?}");
    }

    #[test]
    fn ik_fk_round_trip_at_home_neighbourhood() {
        let p = nominal();
        for (x, y, t) in [(0.0, 0.0, 60.0), (5.0, -3.0, 58.0), (-9.0, 4.0, 63.0), (12.0, 10.0, 60.0)] {
            let pose = Pose::from_deg(x, y, t);
            let q = inverse(&p, &pose).unwrap();
            let back = forward(&p, &q, &home()).unwrap();
            assert!((back.x - pose.x).abs() < 1e-9 && (back.y - pose.y).abs() < 1e-9);
            assert!((back.theta - pose.theta).abs() < 1e-9);
        }
    }

    #[test]
    fn fk_reaches_the_rounding_floor_from_far_and_near_seeds() {
        // The corrected Newton and its early stops must not trade accuracy: from a seed at
        // the target of a stage with 0.1 deg / 0.01 mm errors (the reached pose 0.05-0.3 mm
        // away) and from one a micron off, the pose FK returns puts the loop on its joints
        // to the rounding of the loop equations (|d|^2 ~ l2^2 to 1e-16: about 1e-14 mm).
        let mut rng = crate::rng::seeded(21);
        let mut dq = crate::model::ParamVector::zeros();
        for (j, v) in dq.iter_mut().enumerate() {
            let sd = if crate::model::ParamKind::ALL[j % 7].is_angle() { 0.1f64.to_radians() } else { 0.01 };
            *v = sd * crate::rng::normal(&mut rng);
        }
        let truth = Prepared::new(&nominal().perturbed(&dq));
        let nominal_k = Prepared::new(&nominal());
        let mut worst: f64 = 0.0;
        for _ in 0..300 {
            let (r, a) =
                (15.0 * crate::rng::uniform(&mut rng, 0.0, 1.0).sqrt(), crate::rng::uniform(&mut rng, 0.0, 6.3));
            let target =
                Pose::from_deg(r * a.cos(), r * a.sin(), THETA0_DEG + crate::rng::uniform(&mut rng, -3.0, 3.0));
            let q = nominal_k.inverse(&target).unwrap();
            let far = truth.forward(&q, &target).unwrap();
            let near_seed = Pose::new(far.x + 1e-3, far.y - 7e-4, far.theta + 2e-5);
            let near = truth.forward(&q, &near_seed).unwrap();
            for x in [far, near] {
                let (st, ct) = x.theta.sin_cos();
                let ev = truth.loop_eval(&x, ct, st, &q);
                worst = worst.max(amax3(&ev.r));
            }
            // both seeds land on the same pose, to cond(J1) times that rounding
            let apart = (far.x - near.x).abs().max((far.y - near.y).abs());
            assert!(apart < 1e-12, "{far} vs {near}: {apart:e} mm apart");
        }
        assert!(worst < 5e-14, "largest loop residual {worst:e} mm");
    }

    #[test]
    fn unreachable_is_an_error_not_nan() {
        let err = inverse(&nominal(), &Pose::from_deg(0.0, 10.0, 0.0)).unwrap_err();
        assert!(matches!(err, KinError::Unreachable { .. }), "{err}");
        assert!(err.to_string().contains("out of reach"));
    }

    #[test]
    fn seed_on_the_far_side_is_caught() {
        // model.md: Newton from (0,0,0) for a target at 62 deg lands on a genuine solution
        // at 3 deg, in the seed's assembly mode (det J1 = 0 at 28.6 deg lies between).
        let p = nominal();
        let target = Pose::from_deg(0.0, 0.0, 62.0);
        let q = inverse(&p, &target).unwrap();
        let x = forward(&p, &q, &Pose::default()).unwrap();
        assert!((x.theta_deg() - 3.0).abs() < 0.1, "{x}");
        let back = inverse(&p, &x).unwrap();
        assert!((0..3).all(|k| (back.0[k] - q.0[k]).abs() < 1e-9), "a genuine solution");
        // The robust solver insists on the working mode and reaches the target.
        let x = forward_robust(&p, &q, &Pose::default()).unwrap();
        assert!((x.theta - target.theta).abs() < 1e-9, "{x}");
    }

    #[test]
    fn newton_never_silently_changes_assembly_mode() {
        // Joints of a pose beyond the singularity, solved from home: either an error
        // or a solution in home's mode, never the far-side pose.
        let p = nominal();
        let far = Pose::from_deg(0.0, 0.0, 10.0);
        let q = inverse(&p, &far).unwrap();
        match forward(&p, &q, &home()) {
            Ok(x) => {
                let st = chain_states(&p, &x, &q);
                assert_eq!(Some(j1_from_states(&p, &st).determinant().signum()), working_mode_sign(&p), "{x}");
                assert!((x.theta - far.theta).abs() > 0.1);
            }
            Err(e) => assert!(
                matches!(
                    e,
                    KinError::ModeChange { .. } | KinError::NoConvergence { .. } | KinError::NearSingular { .. }
                ),
                "{e}"
            ),
        }
    }

    #[test]
    fn continuation_reaches_far_targets() {
        let p = nominal();
        let target = Pose::from_deg(14.0, -8.0, THETA0_DEG + 3.0);
        let q = inverse(&p, &target).unwrap();
        let h = home();
        let x = forward_continuation(&p, &q, &h, &inverse(&p, &h).unwrap()).unwrap();
        assert!((x.x - target.x).abs() < 1e-9 && (x.theta - target.theta).abs() < 1e-9);
    }

    #[test]
    fn non_finite_inputs_are_errors() {
        let p = nominal();
        assert!(matches!(inverse(&p, &Pose::new(f64::NAN, 0.0, 1.0)), Err(KinError::NonFinite { .. })));
        assert!(matches!(forward(&p, &Joints([f64::INFINITY, 0.0, 0.0]), &home()), Err(KinError::NonFinite { .. })));
    }
}
