//! The assistant values as a prior on the parameters (fused, combined): which parameters,
//! their values, and the whitening W with `W C W^T = I`, C their covariance, so that a prior
//! row of the least squares is `W (value - x)` with unit white noise.
//!
//! The assistant derives all 21 values from shared points and rounds (A_i from two guide
//! fits, beta from C1, C2 and P): their errors are correlated, and the fused fit uses the
//! whole covariance. W comes from the eigen-decomposition of the correlation matrix R
//! (dimensionless, so one floor fits every unit): `W = Lambda^-1/2 V^T diag(1/sigma)` with
//! the eigenvalues floored at [`EIGEN_FLOOR`]: an exact constraint among the derived values
//! becomes a very strong prior row, never an infinite one.

use crate::measure::AssistParams;
use crate::model::ParamVector;
use nalgebra::{DMatrix, DVector};

/// Smallest eigenvalue of the correlation matrix kept in the whitening.
pub const EIGEN_FLOOR: f64 = 1e-10;

/// Whether the prior keeps the correlations of the assistant's errors.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Correlations {
    /// The full covariance `diag(sigma) R diag(sigma)`.
    Kept,
    /// Independent errors: `diag(sigma^2)` (combined takes alpha and beta one by one).
    Dropped,
}

/// Assistant values on the measured parameters as prior rows.
#[derive(Debug, Clone, PartialEq)]
pub struct AssistPrior {
    /// Parameter of each value (indices into the 21), ascending.
    pub index: Vec<usize>,
    /// The assistant's values (rad, mm).
    pub value: Vec<f64>,
    /// Their standard uncertainties.
    pub sigma: Vec<f64>,
    /// m x m whitening; diagonal `1/sigma` when the correlations are dropped.
    pub whitening: DMatrix<f64>,
}

impl AssistPrior {
    /// The prior on those of `index` that were measured (finite sigma).
    pub fn new(a: &AssistParams, index: &[usize], correlations: Correlations) -> AssistPrior {
        // A value without a finite, positive uncertainty cannot be a prior row of finite
        // weight (a zero sigma comes from readings repeated to the last digit).
        let index: Vec<usize> = index.iter().copied().filter(|&j| a.sigma[j].is_finite() && a.sigma[j] > 0.0).collect();
        let index = index.as_slice();
        let v = a.params.to_vector();
        let m = index.len();
        let sigma: Vec<f64> = index.iter().map(|&j| a.sigma[j]).collect();
        let whitening = match correlations {
            // No measured parameter among them (an assistant file of W points only): no rows.
            // The eigen-decomposition of a 0 x 0 matrix would panic.
            _ if m == 0 => DMatrix::zeros(0, 0),
            Correlations::Dropped => DMatrix::from_fn(m, m, |r, c| if r == c { 1.0 / sigma[r] } else { 0.0 }),
            Correlations::Kept => {
                let r = DMatrix::from_fn(m, m, |p, q| {
                    let c = a.correlation[(index[p], index[q])];
                    if p == q {
                        1.0
                    } else if c.is_finite() {
                        c
                    } else {
                        0.0
                    }
                });
                let eig = nalgebra::SymmetricEigen::new((&r + r.transpose()) * 0.5);
                let scale = eig.eigenvalues.map(|l| 1.0 / l.max(EIGEN_FLOOR).sqrt());
                let mut w = eig.eigenvectors.transpose();
                for (row, s) in scale.iter().enumerate() {
                    w.row_mut(row).scale_mut(*s);
                }
                for (col, s) in sigma.iter().enumerate() {
                    w.column_mut(col).scale_mut(1.0 / s);
                }
                w
            }
        };
        AssistPrior { index: index.to_vec(), value: index.iter().map(|&j| v[j]).collect(), sigma, whitening }
    }

    /// Every measured parameter.
    pub fn measured(a: &AssistParams, correlations: Correlations) -> AssistPrior {
        AssistPrior::new(a, &a.measured(), correlations)
    }

    /// Number of prior rows.
    pub fn len(&self) -> usize {
        self.index.len()
    }

    pub fn is_empty(&self) -> bool {
        self.index.is_empty()
    }

    /// `W (value - x)`: the whitened prior residuals at the full parameter vector `x`.
    pub fn residuals(&self, x: &ParamVector) -> DVector<f64> {
        let d = DVector::from_iterator(self.len(), self.index.iter().zip(&self.value).map(|(&j, v)| v - x[j]));
        &self.whitening * d
    }

    /// The prior rows' sensitivity to the columns `columns` (indices into the 21): the
    /// whitening's column for each prior parameter among them, zero for the others.
    pub fn rows(&self, columns: &[usize]) -> DMatrix<f64> {
        let mut h = DMatrix::zeros(self.len(), columns.len());
        for (c, &j) in columns.iter().enumerate() {
            if let Some(k) = self.index.iter().position(|&i| i == j) {
                h.set_column(c, &self.whitening.column(k));
            }
        }
        h
    }

    /// Squared norm of the whitened residuals (the prior's share of chi^2).
    pub fn chi2(&self, x: &ParamVector) -> f64 {
        self.residuals(x).norm_squared()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{N_PARAMS, ParamMatrix, Params};

    fn correlated() -> AssistParams {
        let sigma = ParamVector::from_fn(|j, _| if j < 3 { [0.01, 0.02, 0.04][j] } else { f64::INFINITY });
        let mut r = ParamMatrix::identity();
        r[(0, 1)] = 0.6;
        r[(1, 0)] = 0.6;
        r[(1, 2)] = -0.3;
        r[(2, 1)] = -0.3;
        AssistParams { params: Params::nominal(), sigma, correlation: r }
    }

    #[test]
    fn whitening_whitens_the_covariance() {
        // W C W^T = I for C = diag(sigma) R diag(sigma), computed here independently.
        let a = correlated();
        let p = AssistPrior::measured(&a, Correlations::Kept);
        assert_eq!(p.index, vec![0, 1, 2]);
        let c = DMatrix::from_fn(3, 3, |i, j| a.sigma[i] * a.correlation[(i, j)] * a.sigma[j]);
        let w = &p.whitening;
        let white = w * c * w.transpose();
        assert!((white - DMatrix::identity(3, 3)).amax() < 1e-12, "{}", w);
    }

    #[test]
    fn dropped_correlations_are_one_over_sigma() {
        let a = correlated();
        let p = AssistPrior::measured(&a, Correlations::Dropped);
        assert_eq!(p.whitening, DMatrix::from_diagonal(&DVector::from_vec(vec![100.0, 50.0, 25.0])));
        let mut x = a.params.to_vector();
        x[1] += 0.02;
        // one sigma off on parameter 1: residual -1 there
        let r = p.residuals(&x);
        assert!((r[1] + 1.0).abs() < 1e-12 && r[0] == 0.0 && r[2] == 0.0, "{r}");
        assert!((p.chi2(&x) - 1.0).abs() < 1e-12);
        let h = p.rows(&[1, 5]);
        assert_eq!((h[(1, 0)], h[(1, 1)]), (50.0, 0.0));
    }

    #[test]
    fn no_measured_parameter_gives_no_rows() {
        // The assistant points of a file with only the three W points determine nothing.
        let a = AssistParams::independent(Params::nominal(), ParamVector::from_element(f64::INFINITY));
        for c in [Correlations::Kept, Correlations::Dropped] {
            let p = AssistPrior::measured(&a, c);
            assert!(p.is_empty() && p.whitening.is_empty());
            assert_eq!(p.rows(&[0, 1]).shape(), (0, 2));
            assert_eq!(p.chi2(&a.params.to_vector()), 0.0);
        }
    }

    #[test]
    fn an_exact_constraint_is_floored_not_infinite() {
        // Two values with correlation 1 (one derived from the other): a finite, strong row.
        let mut a = correlated();
        a.correlation[(0, 1)] = 1.0;
        a.correlation[(1, 0)] = 1.0;
        a.correlation[(1, 2)] = 0.0;
        a.correlation[(2, 1)] = 0.0;
        let p = AssistPrior::measured(&a, Correlations::Kept);
        assert!(p.whitening.iter().all(|v| v.is_finite()));
        let strongest = p.whitening.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(strongest > 1e5 / 0.02, "{strongest}");
        assert_eq!(p.rows(&(0..N_PARAMS).collect::<Vec<_>>()).ncols(), N_PARAMS);
    }
}
