//! Levenberg-Marquardt on nalgebra's SVD. Not the `levenberg-marquardt` crate: its 0.15 is
//! built on nalgebra 0.34 and prrcal on 0.35, and two nalgebra versions in one tree are two
//! incompatible matrix types.
//!
//! The caller's functions return `r = data - model(x)` and `h = d model / dx`. A step
//! minimises `|r - h dx|^2 + mu |D dx|^2`, D the largest column norms of h met so far
//! (Moré 1978), so that radians and millimetres are treated alike. It is solved from the SVD
//! of `h D^-1` (no normal equations: weak directions such as alpha keep their accuracy); one
//! SVD serves every damping trial of an iteration. Damping by Nielsen (1999): after an
//! accepted step of gain ratio rho, `mu *= max(1/3, 1 - (2 rho - 1)^3)`; after a rejected
//! one `mu *= nu`, `nu *= 2`.

use nalgebra::{DMatrix, DVector, SVD};
use std::fmt;

/// Stopping rules.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LmSettings {
    pub max_iterations: usize,
    /// Stop when a step lowers the cost, or the linear model predicts it would, by less than
    /// this fraction (near the minimum the cost's own rounding is larger than such gains).
    pub cost_tol: f64,
    /// Stop when the scaled step is below this fraction of the scaled parameters.
    pub step_tol: f64,
    /// Initial damping, relative to the scaled `h^T h` (whose largest diagonal entry is 1).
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
    pub stop: LmStop,
}

impl LmOutcome {
    /// Did it stop at a minimum (not at the iteration limit or a failed decomposition)?
    pub fn converged(&self) -> bool {
        self.stop.converged()
    }
}

/// Why Levenberg-Marquardt stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LmStop {
    /// `max_iterations` reached (not converged).
    IterationLimit(usize),
    /// The SVD of the scaled Jacobian did not converge (not converged).
    SvdFailed,
    ZeroResidual,
    /// The linear model predicts a cost decrease below `cost_tol`.
    PredictedCostChange,
    /// The scaled step is below `step_tol`.
    StepTolerance,
    /// An accepted step lowered the cost by less than `cost_tol`.
    CostChange,
    /// The damping overflowed without a step that lowers the cost.
    NoDescent,
    /// No parameter to fit.
    NothingToFit,
}

impl LmStop {
    pub fn converged(self) -> bool {
        !matches!(self, LmStop::IterationLimit(_) | LmStop::SvdFailed)
    }
}

impl fmt::Display for LmStop {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LmStop::IterationLimit(n) => write!(f, "iteration limit ({n}) reached"),
            LmStop::SvdFailed => f.write_str("the SVD of the Jacobian did not converge"),
            LmStop::ZeroResidual => f.write_str("zero residual"),
            LmStop::PredictedCostChange => f.write_str("predicted cost change below tolerance"),
            LmStop::StepTolerance => f.write_str("step below tolerance"),
            LmStop::CostChange => f.write_str("cost change below tolerance"),
            LmStop::NoDescent => f.write_str("no step lowers the cost (at the minimum to machine precision)"),
            LmStop::NothingToFit => f.write_str("nothing to fit"),
        }
    }
}

/// Minimise `|r(x)|^2` from `x0`; `f` gives the residual and the sensitivity at once (the
/// tests' form; the exact fit uses [`solve_lazy`]).
#[cfg(test)]
pub fn solve<E>(
    x0: DVector<f64>,
    settings: &LmSettings,
    mut f: impl FnMut(&DVector<f64>) -> Result<(DVector<f64>, DMatrix<f64>), E>,
) -> Result<LmOutcome, E> {
    solve_lazy(x0, settings, &mut f, |_, h: &DMatrix<f64>| Ok(h.clone()))
}

/// Minimise `|r(x)|^2` from `x0`, the sensitivity computed only where a step is accepted:
/// `residual` returns `r` and what `jacobian` needs to finish the job (for the exact model:
/// the reached poses). A failing evaluation, or a non-finite residual, rejects the step.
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
    let mut d = column_norms(&h);
    let (mut mu, mut nu, mut iterations) = (settings.lambda0, 2.0, 0);
    let stop = 'iterate: loop {
        if x.is_empty() {
            break LmStop::NothingToFit;
        } else if iterations == settings.max_iterations {
            break LmStop::IterationLimit(iterations);
        } else if cost == 0.0 {
            break LmStop::ZeroResidual;
        }
        iterations += 1;
        let Some(step) = damped_steps(&h, &d, &r) else { break LmStop::SvdFailed };
        // Damping trials on the one decomposition until a step lowers the cost.
        loop {
            let (y, predicted) = step(mu);
            if predicted <= settings.cost_tol * cost {
                break 'iterate LmStop::PredictedCostChange;
            } else if y.norm() <= settings.step_tol * (x.component_mul(&d).norm() + settings.step_tol) {
                break 'iterate LmStop::StepTolerance;
            }
            let xn = &x + y.component_div(&d);
            let trial = residual(&xn).ok().filter(|(rn, _)| rn.iter().all(|v| v.is_finite()));
            if let Some((rn, sn)) = trial
                && rn.norm_squared() < cost
                && let Ok(hn) = jacobian(&xn, &sn)
            {
                let gain = cost - rn.norm_squared();
                mu *= (1.0 / 3.0f64).max(1.0 - (2.0 * gain / predicted - 1.0).powi(3));
                nu = 2.0;
                (x, r, h, cost) = (xn, rn, hn, cost - gain);
                d = d.zip_map(&column_norms(&h), f64::max);
                if gain <= settings.cost_tol * (cost + gain) {
                    break 'iterate LmStop::CostChange;
                }
                break;
            }
            mu = mu.max(f64::EPSILON) * nu; // from mu = 0 too
            nu *= 2.0;
            if !mu.is_finite() {
                break 'iterate LmStop::NoDescent;
            }
        }
    };
    Ok(LmOutcome { x, r, h, cost, iterations, stop })
}

/// Column 2-norms, floored so that a zero column does not divide by zero.
pub fn column_norms(h: &DMatrix<f64>) -> DVector<f64> {
    let d = DVector::from_fn(h.ncols(), |j, _| h.column(j).norm());
    let floor = d.max() * 1e-12 + f64::MIN_POSITIVE;
    d.map(|v| v.max(floor))
}

/// The damped steps of one iteration. With `h D^-1 = U S V^T` and `c = U^T r`, the scaled
/// step (y = D dx) at damping mu is `y = V diag(s / (s^2 + mu)) c`, and the linear model's
/// cost decrease `|r|^2 - |r - h dx|^2 = sum (2 c_k s_k w_k - (s_k w_k)^2)`, w = V^T y;
/// the returned function gives both for a mu.
fn damped_steps(
    h: &DMatrix<f64>,
    d: &DVector<f64>,
    r: &DVector<f64>,
) -> Option<impl Fn(f64) -> (DVector<f64>, f64) + use<>> {
    let n = h.ncols();
    let hs = DMatrix::from_fn(h.nrows(), n, |i, j| h[(i, j)] / d[j]);
    // A tall hs = Q R: the n x n factor R has the same S and V, and U_R^T (Q^T r)[..n]
    // is U^T r (the decomposition of a few hundred rows is a QR, not an SVD).
    let (a, b) = if hs.nrows() > n {
        let qr = hs.qr();
        let mut qtr = r.clone();
        qr.q_tr_mul(&mut qtr);
        (qr.r(), qtr.rows(0, n).into_owned())
    } else {
        (hs, r.clone())
    };
    let svd = SVD::try_new(a, true, true, f64::EPSILON, 1000)?;
    // Singular values at the rounding of the largest carry no direction.
    let cut = svd.singular_values.max() * n as f64 * f64::EPSILON;
    let s = svd.singular_values.map(|s| if s > cut { s } else { 0.0 });
    let (c, v_t) = (svd.u?.tr_mul(&b), svd.v_t?);
    Some(move |mu: f64| {
        let w = DVector::from_fn(s.len(), |k, _| if s[k] > 0.0 { s[k] * c[k] / (s[k] * s[k] + mu) } else { 0.0 });
        let predicted = (0..w.len()).map(|k| (s[k] * w[k]) * (2.0 * c[k] - s[k] * w[k])).sum();
        (v_t.tr_mul(&w), predicted)
    })
}

#[cfg(test)]
mod tests;
