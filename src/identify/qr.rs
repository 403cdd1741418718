//! Householder QR of a tall matrix, written out: the identification's least-squares
//! systems (Eq. 14's N x 7, the Levenberg-Marquardt Jacobian, the rank test's 3N x 21)
//! are reduced to their small triangular factor R before an SVD, whose singular values
//! and right vectors are those of the tall matrix. nalgebra's general QR takes about three
//! times as long on these shapes.

use nalgebra::DMatrix;

/// `A = Q R` of an m x n matrix (m >= n), in place: R on and above the diagonal, the
/// reflection vectors (first entry 1, implicit) below it, as LAPACK's dgeqr2 keeps them.
#[derive(Debug, Clone)]
pub struct HouseholderQr {
    a: DMatrix<f64>,
    tau: Vec<f64>,
}

impl HouseholderQr {
    pub fn new(mut a: DMatrix<f64>) -> HouseholderQr {
        let (m, n) = a.shape();
        let steps = n.min(m);
        let mut tau = vec![0.0; steps];
        let d = a.as_mut_slice();
        for k in 0..steps {
            let (head, rest) = d.split_at_mut((k + 1) * m);
            let col = &mut head[k * m..];
            let alpha = col[k];
            let xnorm2 = dot(&col[k + 1..], &col[k + 1..]);
            if xnorm2 == 0.0 {
                continue;
            }
            let beta = -alpha.signum() * (alpha * alpha + xnorm2).sqrt();
            tau[k] = (beta - alpha) / beta;
            let scale = 1.0 / (alpha - beta);
            col[k + 1..].iter_mut().for_each(|v| *v *= scale);
            col[k] = beta;
            for cj in rest.chunks_exact_mut(m) {
                let w = tau[k] * (cj[k] + dot(&col[k + 1..], &cj[k + 1..]));
                cj[k] -= w;
                cj[k + 1..].iter_mut().zip(&col[k + 1..]).for_each(|(c, v)| *c -= w * v);
            }
        }
        HouseholderQr { a, tau }
    }

    /// R, n x n (upper triangular).
    pub fn r(&self) -> DMatrix<f64> {
        let n = self.a.ncols();
        DMatrix::from_fn(n, n, |i, j| if j >= i { self.a[(i, j)] } else { 0.0 })
    }

    /// `x <- H_k x` for one reflection.
    fn reflect(&self, k: usize, x: &mut [f64]) {
        if self.tau[k] == 0.0 {
            return;
        }
        let m = self.a.nrows();
        let v = &self.a.as_slice()[k * m + k + 1..(k + 1) * m];
        let w = self.tau[k] * (x[k] + dot(v, &x[k + 1..]));
        x[k] -= w;
        x[k + 1..].iter_mut().zip(v).for_each(|(c, v)| *c -= w * v);
    }

    /// `b <- Q^T b` (b of length m; its first n entries are then the ones R sees).
    pub fn apply_qt(&self, b: &mut [f64]) {
        for k in 0..self.tau.len() {
            self.reflect(k, b);
        }
    }

    /// The thin Q (m x n).
    pub fn q(&self) -> DMatrix<f64> {
        let (m, n) = self.a.shape();
        let mut q = DMatrix::zeros(m, n);
        for (j, col) in q.as_mut_slice().chunks_exact_mut(m).enumerate() {
            col[j] = 1.0;
            for k in (0..self.tau.len()).rev() {
                self.reflect(k, col);
            }
        }
        q
    }
}

/// Dot product with four partial sums (so that it vectorises).
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = ca.remainder().iter().zip(cb.remainder()).map(|(x, y)| x * y).sum();
    for (x, y) in ca.zip(cb) {
        for k in 0..4 {
            acc[k] += x[k] * y[k];
        }
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DVector;

    #[test]
    fn householder_qr_reproduces_the_matrix_with_orthonormal_q() {
        let mut rng = crate::rng::seeded(5);
        let mut a = DMatrix::from_fn(20, 7, |_, _| crate::rng::normal(&mut rng));
        // a zero column below the diagonal and a dependent column
        for i in 3..20 {
            a[(i, 3)] = 0.0;
        }
        let c = a.column(1) * 2.0;
        a.set_column(6, &c);
        let qr = HouseholderQr::new(a.clone());
        let (q, r) = (qr.q(), qr.r());
        assert!((&q * &r - &a).amax() < 1e-13, "{}", (&q * &r - &a).amax());
        assert!((q.transpose() * &q - DMatrix::<f64>::identity(7, 7)).amax() < 1e-14);
        let b = DVector::from_fn(20, |_, _| crate::rng::normal(&mut rng));
        let mut qtb = b.clone();
        qr.apply_qt(qtb.as_mut_slice());
        assert!((qtb.rows(0, 7) - q.transpose() * &b).amax() < 1e-13);
        // singular values of R are those of A
        let (sa, sr) = (a.singular_values(), r.singular_values());
        let (mut sa, mut sr): (Vec<f64>, Vec<f64>) = (sa.iter().copied().collect(), sr.iter().copied().collect());
        sa.sort_by(f64::total_cmp);
        sr.sort_by(f64::total_cmp);
        assert!(sa.iter().zip(&sr).all(|(x, y)| (x - y).abs() < 1e-12), "{sa:?} {sr:?}");
    }
}
