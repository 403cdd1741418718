//! Forward kinematics by damped Newton on the squared loop equations, with a second-order
//! correction near the root and the seed's assembly mode kept (docs/model.md#forward-kinematics).

use super::error::KinError;
use super::matrix3::{M3, V3, adj3_rows, amax3, mul3};
use super::prepared::rotate;
use super::prepared::{Prepared, Trig};
use crate::model::params::{N_CHAINS, Params};
use crate::model::pose::{Joints, Pose};

/// Tolerance of FK on the loop residual (mm).
pub const FK_TOL_MM: f64 = 1e-12;
/// A corrected Newton step below this is taken as the last (see `forward_with_det`).
const FK_LAST_STEP_MM: f64 = 2e-5;
/// A plain Newton step below this needs no correction and is taken as the last.
const FK_DONE_STEP_MM: f64 = 1e-9;
const FK_MAX_ITER: usize = 60;

/// Forward kinematics: the pose reached with joints `q`, by damped Newton from `seed`
/// (docs/model.md#forward-kinematics). The result must keep the working modes and the sign of det J1 of the seed.
pub fn forward(p: &Params, q: &Joints, seed: &Pose) -> Result<Pose, KinError> {
    Prepared::new(p).forward(q, seed)
}

/// One evaluation of the three loop equations (see `Prepared::loop_eval`).
#[derive(Debug, Clone, Copy)]
pub(super) struct LoopEval {
    r: V3,
    /// `G = diag(n_i / l2_i) J1` (rows): J1 at the solution.
    pub(super) j1: M3,
    pub(super) along: [f64; N_CHAINS],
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

/// Size of a pose step (mm) with theta weighted by 30 mm, about the platform's lever arm.
#[inline(always)]
fn step_size(v: &V3) -> f64 {
    v[0].abs().max(v[1].abs()).max(v[2].abs() * 30.0)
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

impl Prepared {
    /// The loop equations in squared form, `r_i = (|C_i - B_i|^2 - l2_i^2) / (2 l2_i)` (mm),
    /// their derivative wrt the pose `G` and `(C_i - B_i) . u(alpha_i)`, with
    /// `(cos theta, sin theta)` of the pose given (Newton carries them from step to step).
    ///
    /// Why squared: `r_i = (n_i - l2_i)(1 + (n_i - l2_i) / 2 l2_i)` with `n_i = |C_i - B_i|`,
    /// so it has the same root and, near it, the same size as the linkage-length residual,
    /// and `G = diag(n_i / l2_i) J1` (rows `[d, l3 d x u(gamma_i)] / l2_i`, Eq. 7 scaled): equal
    /// to J1 at the solution to 1e-14, with the same det sign and condition, and no square
    /// root or division is needed.
    #[inline(always)]
    pub(super) fn loop_eval(&self, x: &Pose, ct: f64, st: f64, q: &Joints) -> LoopEval {
        let row = |i: usize| {
            let g = rotate(self.ub[i], ct, st);
            let s = q.0[i] + self.d0[i];
            let d0 = x.x - self.l3[i] * g[0] - self.a[i][0] - s * self.ua[i][0];
            let d1 = x.y - self.l3[i] * g[1] - self.a[i][1] - s * self.ua[i][1];
            let inv_l2 = self.inv_l2[i];
            let r = (d0 * d0 + d1 * d1 - self.l2[i] * self.l2[i]) * (0.5 * inv_l2);
            // l3 (d x u(gamma)) = l3 n sin(gamma - theta_i)
            let lever = self.l3[i] * (d0 * g[1] - d1 * g[0]);
            let lg = [self.l3[i] * g[0], self.l3[i] * g[1]];
            let h = d0 * lg[0] + d1 * lg[1];
            (r, [d0 * inv_l2, d1 * inv_l2, lever * inv_l2], d0 * self.ua[i][0] + d1 * self.ua[i][1], lg, h)
        };
        let (r0, j0, a0, g0, h0) = row(0);
        let (r1, j1, a1, g1, h1) = row(1);
        let (r2, j2, a2, g2, h2) = row(2);
        LoopEval { r: [r0, r1, r2], j1: [j0, j1, j2], along: [a0, a1, a2], lg: [g0, g1, g2], h: [h0, h1, h2] }
    }

    /// Forward kinematics by damped Newton from `seed` (docs/model.md#forward-kinematics). The result keeps the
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
    /// at the target of a stage with 0.1 deg / 0.01 mm errors, or microns off, that is two
    /// iterations.
    pub fn forward_with_det(&self, q: &Joints, seed: &Pose) -> Result<(Pose, f64), KinError> {
        self.forward_with_det_at(q, seed, Trig::of(seed))
    }

    /// [`Prepared::forward_with_det`] with the seed's trigonometry given.
    pub(super) fn forward_with_det_at(&self, q: &Joints, seed: &Pose, trig: Trig) -> Result<(Pose, f64), KinError> {
        if !q.is_finite() || !seed.is_finite() {
            return Err(KinError::NonFinite { what: format!("joints {q} / seed {seed}") });
        }
        let Trig { sin: mut st, cos: mut ct } = trig;
        let mut ev = self.loop_eval(seed, ct, st, q);
        let mut norm = amax3(&ev.r);
        let mut x = *seed;
        let mut seed_det = None;
        for _ in 0..FK_MAX_ITER {
            // 3x3 by cofactors, as accurate as a pivoted LU here: the step is adj(J1) r / det and
            // the adjugate serves the acceptance checks too.
            let (det, adj) = adj3_rows(&ev.j1);
            if det == 0.0 || !det.is_finite() {
                return Err(KinError::NearSingular { pose: x, cond: f64::INFINITY });
            }
            let seed_det = *seed_det.get_or_insert(det);
            let inv_det = 1.0 / det;
            let newton = mul3(&adj, &ev.r, -inv_det);
            // Converged: the correction below would be O(step^2 / l2) < 1e-20 mm, under the
            // last bit of any coordinate here, so the Newton step is the last one. So it is
            // when the residual is already below FK_TOL_MM: the step from it takes the
            // residual to its rounding (about 1e-14 mm) rather than leaving it.
            if norm <= FK_TOL_MM || step_size(&newton) < FK_DONE_STEP_MM {
                let x = Pose::new(x.x + newton[0], x.y + newton[1], x.theta + newton[2]);
                return self.accept(q, x, &ev, det, &adj, seed_det);
            }
            // Second-order correction (a Chebyshev-type step): solve G dx = -(r + Q(newton))
            // with the same adjugate, so the residual after the step is O(dx^3), not O(dx^2).
            // Only near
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
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::kinematics::inverse;
    use crate::model::pose::{THETA0_DEG, home};
    use nalgebra::Matrix3;

    fn nominal() -> Params {
        Params::nominal()
    }

    #[test]
    fn squared_loop_equations_have_j1_as_derivative_at_the_solution() {
        // loop_eval's G = diag(n_i / l2_i) J1: at a solved pose n_i = l2_i, so G is Eq. 7's J1.
        let mut dq = crate::model::ParamVector::zeros();
        for (j, v) in dq.iter_mut().enumerate() {
            *v = 1e-3 * ((j as f64) * 0.7).sin();
        }
        let p = nominal().perturbed(&dq);
        let kernel = Prepared::new(&p);
        for pose in [home(), Pose::from_deg(7.0, -4.0, THETA0_DEG + 3.0), Pose::from_deg(-9.0, 2.0, THETA0_DEG - 3.0)] {
            let q = kernel.inverse(&pose).unwrap();
            let (st, ct) = pose.theta.sin_cos();
            let ev = kernel.loop_eval(&pose, ct, st, &q);
            let j1 = crate::model::PoseModel::at_prepared(&kernel, &pose).unwrap().j1;
            let g = Matrix3::from_fn(|i, c| ev.j1[i][c]);
            assert!((g - j1).amax() < 1e-12, "{pose}: {g} vs {j1}");
            assert!(amax3(&ev.r) < 1e-12, "{pose}: residual {:?}", ev.r);
        }
    }

    #[test]
    fn curvature_is_the_second_order_term_of_the_loop_equations() {
        // r(x + dx) - r(x) - G dx = Q(dx) + O(dx^3): halving dx must cut the remainder 8-fold.
        let p = nominal();
        let kernel = Prepared::new(&p);
        let x = Pose::from_deg(3.0, -2.0, THETA0_DEG + 1.0);
        let q = kernel.inverse(&Pose::from_deg(3.01, -2.02, THETA0_DEG + 1.01)).unwrap();
        let ev = kernel.loop_eval(&x, x.theta.cos(), x.theta.sin(), &q);
        let remainder = |h: f64| {
            let dx = [0.7 * h, -0.4 * h, 0.01 * h];
            let xn = Pose::new(x.x + dx[0], x.y + dx[1], x.theta + dx[2]);
            let en = kernel.loop_eval(&xn, xn.theta.cos(), xn.theta.sin(), &q);
            let g = mul3(&ev.j1, &dx, 1.0);
            let c = ev.curvature(&dx, &kernel.inv_l2);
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
        let nominal_kernel = Prepared::new(&nominal());
        let mut worst: f64 = 0.0;
        for _ in 0..300 {
            let (r, a) =
                (15.0 * crate::rng::uniform(&mut rng, 0.0, 1.0).sqrt(), crate::rng::uniform(&mut rng, 0.0, 6.3));
            let target =
                Pose::from_deg(r * a.cos(), r * a.sin(), THETA0_DEG + crate::rng::uniform(&mut rng, -3.0, 3.0));
            let q = nominal_kernel.inverse(&target).unwrap();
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
    fn non_finite_joints_are_an_error() {
        let q = Joints([f64::INFINITY, 0.0, 0.0]);
        assert!(matches!(forward(&nominal(), &q, &home()), Err(KinError::NonFinite { .. })));
    }
}
