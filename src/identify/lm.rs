//! Levenberg-Marquardt on nalgebra, written here rather than taken from the
//! `levenberg-marquardt` crate: that crate (0.15) is built on nalgebra 0.34 while prrcal
//! uses 0.35 (two incompatible matrix types), and calibration needs what it does not give:
//! parameters locked by the caller, priors as extra residual rows, and the final Jacobian
//! for the rank report and the covariance. The problem is small (at most 21 unknowns, a few
//! hundred residuals), so each step is solved from the QR of the scaled Jacobian (once per
//! iteration; each damping trial re-triangularises its small R by Givens rotations) instead
//! of normal equations: weak directions (alpha, model.md) stay accurate. The fit stops when a step
//! gains, or the linear model predicts it would gain, less than `cost_tol` of the cost: near
//! the minimum the cost's own rounding (FK to 1e-12 mm) is larger than such gains.
//!
//! Convention: the caller's function returns `r = data - model(x)` and `h = d model / dx`;
//! the step minimises `|r - h dx|^2 + lambda |D dx|^2`, D = diag of the column norms of h
//! (Marquardt's scaling, so that radians and millimetres are treated alike).

use super::qr::HouseholderQr;
use nalgebra::{DMatrix, DVector};

/// Stopping rules.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LmSettings {
    pub max_iterations: usize,
    /// Stop when a step lowers the cost by less than this fraction.
    pub cost_tol: f64,
    /// Stop when the scaled step is below this fraction of the scaled parameters.
    pub step_tol: f64,
    /// Initial damping (relative to the scaled problem).
    pub lambda0: f64,
}

impl Default for LmSettings {
    fn default() -> LmSettings {
        LmSettings { max_iterations: 100, cost_tol: 1e-14, step_tol: 1e-13, lambda0: 1e-4 }
    }
}

/// Where LM stopped.
#[derive(Debug, Clone)]
pub struct LmOutcome {
    pub x: DVector<f64>,
    /// Residual `data - model` at `x`.
    pub r: DVector<f64>,
    /// Sensitivity at `x`.
    pub h: DMatrix<f64>,
    /// `|r|^2`.
    pub cost: f64,
    pub iterations: usize,
    pub converged: bool,
    pub stop: String,
}

/// Minimise `|r(x)|^2` from `x0`; `f` gives the residual and the sensitivity at once.
pub fn solve<E>(
    x0: DVector<f64>,
    settings: &LmSettings,
    mut f: impl FnMut(&DVector<f64>) -> Result<(DVector<f64>, DMatrix<f64>), E>,
) -> Result<LmOutcome, E> {
    solve_lazy(x0, settings, &mut f, |_, h: &DMatrix<f64>| Ok(h.clone()))
}

/// Minimise `|r(x)|^2` from `x0`, with the sensitivity computed only where a step is
/// accepted: `residual` returns `r` and what `jacobian` needs to finish the job (for the
/// exact model: the reached poses), so a rejected trial costs a residual only. A failing
/// `jacobian` rejects the step, as a failing evaluation does.
pub fn solve_lazy<E, S>(
    x0: DVector<f64>,
    settings: &LmSettings,
    mut residual: impl FnMut(&DVector<f64>) -> Result<(DVector<f64>, S), E>,
    mut jacobian: impl FnMut(&DVector<f64>, &S) -> Result<DMatrix<f64>, E>,
) -> Result<LmOutcome, E> {
    let mut x = x0;
    let (mut r, s0) = residual(&x)?;
    let mut h = jacobian(&x, &s0)?;
    let mut cost = r.norm_squared();
    let mut lambda = settings.lambda0;
    let n = x.len();
    let mut stop = format!("iteration limit ({}) reached", settings.max_iterations);
    let mut converged = false;
    let mut it = 0;
    if n == 0 {
        return Ok(LmOutcome { x, r, h, cost, iterations: 0, converged: true, stop: "nothing to fit".into() });
    }
    let cost_floor = |cost: f64| settings.cost_tol * cost.max(f64::MIN_POSITIVE);
    while it < settings.max_iterations {
        it += 1;
        let d = column_norms(&h);
        // Scaled problem: columns of h divided by d, unknown y = D dx. Its QR does not
        // depend on lambda: one per iteration serves every damping trial.
        let hs = DMatrix::from_fn(h.nrows(), n, |i, j| h[(i, j)] / d[j]);
        let step = DampedStep::new(hs, &r);
        let mut accepted = false;
        for _ in 0..30 {
            // A step the linear model says lowers the cost by less than the gain tolerance
            // would end the fit if taken; near the minimum such steps are lost in the
            // rounding of the cost (FK to 1e-12 mm), so stop without trying them.
            let y = step.at(lambda);
            if step.predicted_decrease(&y) <= cost_floor(cost) {
                converged = true;
                stop = "predicted cost change below tolerance".into();
                break;
            }
            let dx = DVector::from_fn(n, |j, _| y[j] / d[j]);
            let xn = &x + &dx;
            if let Ok((rn, sn)) = residual(&xn)
                && rn.iter().all(|v| v.is_finite())
            {
                let cn = rn.norm_squared();
                if cn <= cost
                    && let Ok(hn) = jacobian(&xn, &sn)
                {
                    let gain = cost - cn;
                    let xs = DVector::from_fn(n, |j, _| x[j] * d[j]).norm();
                    x = xn;
                    r = rn;
                    h = hn;
                    let small_step = y.norm() <= settings.step_tol * (xs + settings.step_tol);
                    let small_gain = gain <= cost_floor(cost);
                    cost = cn;
                    lambda = (lambda / 10.0).max(1e-12);
                    accepted = true;
                    if small_step || small_gain {
                        converged = true;
                        stop = if small_step { "step below tolerance" } else { "cost change below tolerance" }.into();
                    }
                    break;
                }
            }
            // A failed evaluation (FK not converging far from the data) counts as a
            // rejected step: more damping, shorter step.
            lambda = (lambda * 10.0).max(1e-6);
        }
        if converged {
            break;
        }
        if !accepted {
            converged = true;
            stop = "no step lowers the cost (at the minimum to machine precision)".into();
            break;
        }
    }
    Ok(LmOutcome { x, r, h, cost, iterations: it, converged, stop })
}

/// Column 2-norms, floored so that a zero column does not divide by zero.
pub fn column_norms(h: &DMatrix<f64>) -> DVector<f64> {
    let d = DVector::from_fn(h.ncols(), |j, _| h.column(j).norm());
    let floor = d.max() * 1e-12 + f64::MIN_POSITIVE;
    d.map(|v| v.max(floor))
}

/// argmin |r - hs y|^2 + lambda |y|^2 for any lambda, from one QR of `hs` per iteration:
/// with hs = Q R and c = (Q^T r)[..n] the problem is min |R y - c|^2 + lambda |y|^2, and
/// each lambda re-triangularises [R; sqrt(lambda) I] by Givens rotations (MINPACK's
/// `qrsolv`): O(n^3 / 3) per trial, no normal equations (so weak directions keep their
/// accuracy) and no SVD (an n x n SVD per iteration cost ten times as much).
struct DampedStep {
    /// R (n x n, upper triangular) and c = (Q^T r)[..n].
    r: DMatrix<f64>,
    c: Vec<f64>,
    /// Floor of the damping: `(1e-14 |R|_F)^2`. It keeps a rank-deficient R solvable at
    /// lambda = 0, steering the exactly null directions to zero; beside the smallest
    /// damping LM uses (1e-12) it is negligible.
    lambda_floor: f64,
}

impl DampedStep {
    fn new(hs: DMatrix<f64>, r: &DVector<f64>) -> DampedStep {
        let n = hs.ncols();
        // A wide system (fewer residuals than unknowns) is padded with zero rows: the same
        // least-squares problem, and R then has zero rows that the damping fills.
        let (hs, r) = if hs.nrows() >= n {
            (hs, r.clone())
        } else {
            (hs.resize_vertically(n, 0.0), r.clone().resize_vertically(n, 0.0))
        };
        let qr = HouseholderQr::new(hs);
        let mut qtr = r;
        qr.apply_qt(qtr.as_mut_slice());
        let r = qr.r();
        let lambda_floor = (1e-14 * r.norm()).powi(2);
        DampedStep { r, c: qtr.as_slice()[..n].to_vec(), lambda_floor }
    }

    /// The step at `lambda`.
    fn at(&self, lambda: f64) -> DVector<f64> {
        let n = self.r.ncols();
        let delta = lambda.max(self.lambda_floor).sqrt();
        // s: the working triangle, row-major upper part; z: its right-hand side.
        let mut s = vec![0.0; n * n];
        for i in 0..n {
            for j in i..n {
                s[i * n + j] = self.r[(i, j)];
            }
        }
        let mut z = self.c.clone();
        let mut w = vec![0.0; n];
        for j in 0..n {
            // Row j of sqrt(lambda) I, rotated into the triangle from column j on; its
            // right-hand side is zero.
            w[j..].iter_mut().for_each(|v| *v = 0.0);
            w[j] = delta;
            let mut t = 0.0;
            for k in j..n {
                if w[k] == 0.0 {
                    continue;
                }
                let (a, b) = (s[k * n + k], w[k]);
                // a, b are O(1) in the scaled problem: no need for hypot's overflow care.
                let rho = (a * a + b * b).sqrt();
                let (cs, sn) = (a / rho, b / rho);
                s[k * n + k] = rho;
                w[k] = 0.0;
                for l in k + 1..n {
                    let (x, y) = (s[k * n + l], w[l]);
                    s[k * n + l] = cs * x + sn * y;
                    w[l] = cs * y - sn * x;
                }
                let (x, y) = (z[k], t);
                z[k] = cs * x + sn * y;
                t = cs * y - sn * x;
            }
        }
        // Back substitution.
        let mut y = DVector::zeros(n);
        for i in (0..n).rev() {
            let mut acc = z[i];
            for l in i + 1..n {
                acc -= s[i * n + l] * y[l];
            }
            y[i] = acc / s[i * n + i];
        }
        y
    }

    /// Decrease of the linearised cost for the step `y`: |r|^2 - |r - hs y|^2 =
    /// |c|^2 - |c - R y|^2 = (R y) . (2 c - R y).
    fn predicted_decrease(&self, y: &DVector<f64>) -> f64 {
        let n = self.r.ncols();
        (0..n)
            .map(|i| {
                let ry: f64 = (i..n).map(|j| self.r[(i, j)] * y[j]).sum();
                ry * (2.0 * self.c[i] - ry)
            })
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// argmin |r - hs y|^2 + lambda |y|^2 directly: the augmented system [hs; sqrt(lambda) I]
    /// by nalgebra's SVD.
    fn reference_step(hs: &DMatrix<f64>, r: &DVector<f64>, lambda: f64) -> DVector<f64> {
        let (m, n) = hs.shape();
        let mut a = DMatrix::zeros(m + n, n);
        a.view_mut((0, 0), (m, n)).copy_from(hs);
        for j in 0..n {
            a[(m + j, j)] = lambda.sqrt();
        }
        let mut b = DVector::zeros(m + n);
        b.rows_mut(0, m).copy_from(r);
        a.svd(true, true).solve(&b, 1e-300).unwrap()
    }

    #[test]
    fn damped_step_matches_the_augmented_least_squares_solution() {
        let mut rng = crate::rng::seeded(8);
        // tall, tall with a dependent column (rank-deficient R), and wide (padded)
        for (m, n, dependent) in [(30, 6, false), (30, 6, true), (4, 6, false)] {
            let mut hs = DMatrix::from_fn(m, n, |_, _| crate::rng::normal(&mut rng));
            if dependent {
                let c = hs.column(1) * 2.0 - hs.column(3);
                hs.set_column(5, &c);
            }
            let r = DVector::from_fn(m, |_, _| crate::rng::normal(&mut rng));
            let step = DampedStep::new(hs.clone(), &r);
            for lambda in [1e-6, 1e-3, 1.0, 1e3] {
                let y = step.at(lambda);
                let want = reference_step(&hs, &r, lambda);
                let err = (&y - &want).amax() / want.amax();
                assert!(err < 1e-9, "m {m} n {n} lambda {lambda}: {err:e}");
                // the predicted decrease is |r|^2 - |r - hs y|^2
                let direct = r.norm_squared() - (&r - &hs * &y).norm_squared();
                let pred = step.predicted_decrease(&y);
                assert!((pred - direct).abs() <= 1e-10 * direct.abs().max(1.0), "{pred} vs {direct}");
            }
        }
    }

    #[test]
    fn fits_an_exponential_exactly() {
        // y = a exp(b t), a = 2, b = -0.7: LM from far away reaches the truth.
        let t: Vec<f64> = (0..20).map(|k| k as f64 * 0.25).collect();
        let data: Vec<f64> = t.iter().map(|t| 2.0 * (-0.7 * t).exp()).collect();
        let out = solve(DVector::from_vec(vec![0.5, 0.3]), &LmSettings::default(), |x| {
            let r = DVector::from_fn(t.len(), |i, _| data[i] - x[0] * (x[1] * t[i]).exp());
            let h = DMatrix::from_fn(t.len(), 2, |i, j| {
                let e = (x[1] * t[i]).exp();
                if j == 0 { e } else { x[0] * t[i] * e }
            });
            Ok::<_, ()>((r, h))
        })
        .unwrap();
        assert!(out.converged, "{}", out.stop);
        assert!((out.x[0] - 2.0).abs() < 1e-9 && (out.x[1] + 0.7).abs() < 1e-9, "{:?}", out.x);
        assert!(out.cost < 1e-20);
    }

    #[test]
    fn rejects_failed_evaluations_and_shortens_the_step() {
        // The model fails for x > 1.5: LM must still reach x = 1 from 0.
        let out = solve(DVector::from_vec(vec![0.0]), &LmSettings { lambda0: 0.0, ..LmSettings::default() }, |x| {
            if x[0] > 1.5 {
                return Err("out of range");
            }
            Ok((DVector::from_vec(vec![1.0 - x[0] * x[0]]), DMatrix::from_vec(1, 1, vec![2.0 * x[0] + 1e-3])))
        });
        // first evaluation is fine; a step to >1.5 fails and is damped
        let out = out.unwrap();
        assert!((out.x[0] - 1.0).abs() < 1e-6, "{:?} {}", out.x, out.stop);
    }
}
