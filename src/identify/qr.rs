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
        for (k, t) in tau.iter_mut().enumerate() {
            if let Some((beta, tk)) = householder_step(d, m, k) {
                d[k * m + k] = beta;
                *t = tk;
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

/// `|r_kk|` of the Householder QR with column pivoting (at each step the remaining column
/// of largest norm), in pivot order: non-increasing, and bounds on the singular values
/// ([`rank_from_pivots`]) without an SVD.
pub fn pivoted_diagonal(mut a: DMatrix<f64>) -> Vec<f64> {
    let (m, n) = a.shape();
    let steps = n.min(m);
    let mut diag = Vec::with_capacity(steps);
    let d = a.as_mut_slice();
    for k in 0..steps {
        // Pivot: the column with the largest norm below row k (recomputed, not downdated:
        // the small ones are the point).
        let norm2 = |j: usize, d: &[f64]| dot(&d[j * m + k..(j + 1) * m], &d[j * m + k..(j + 1) * m]);
        let p = (k..n).max_by(|&x, &y| norm2(x, d).total_cmp(&norm2(y, d))).unwrap_or(k);
        if p != k {
            for i in 0..m {
                d.swap(k * m + i, p * m + i);
            }
        }
        let r_kk = householder_step(d, m, k).map_or(d[k * m + k], |(beta, _)| beta);
        diag.push(r_kk.abs());
    }
    diag
}

/// One step of Householder QR on the column-major m-row matrix `d`: the reflection that
/// zeroes column k below row k, stored below the diagonal (first entry 1, implicit, as
/// LAPACK's dgeqr2 keeps it) and applied to the columns after k. Returns `(r_kk, tau)`, or
/// `None` when the column is zero below the diagonal already (no reflection). The caller
/// writes r_kk where it wants it.
fn householder_step(d: &mut [f64], m: usize, k: usize) -> Option<(f64, f64)> {
    let (head, rest) = d.split_at_mut((k + 1) * m);
    let col = &mut head[k * m..];
    let alpha = col[k];
    let xnorm2 = dot(&col[k + 1..], &col[k + 1..]);
    if xnorm2 == 0.0 {
        return None;
    }
    let beta = -alpha.signum() * (alpha * alpha + xnorm2).sqrt();
    let tau = (beta - alpha) / beta;
    let scale = 1.0 / (alpha - beta);
    col[k + 1..].iter_mut().for_each(|v| *v *= scale);
    let v = &col[k + 1..];
    // Two columns at a time: one pass over v serves both, and their two dot products are
    // independent chains of additions. Each column's arithmetic is the one-column order.
    let mut pairs = rest.chunks_exact_mut(2 * m);
    for pair in &mut pairs {
        let (a, b) = pair.split_at_mut(m);
        let (da, db) = dot2(v, &a[k + 1..], &b[k + 1..]);
        let (wa, wb) = (tau * (a[k] + da), tau * (b[k] + db));
        a[k] -= wa;
        b[k] -= wb;
        for ((x, y), v) in a[k + 1..].iter_mut().zip(&mut b[k + 1..]).zip(v) {
            *x -= wa * v;
            *y -= wb * v;
        }
    }
    let last = pairs.into_remainder();
    if !last.is_empty() {
        let w = tau * (last[k] + dot(v, &last[k + 1..]));
        last[k] -= w;
        last[k + 1..].iter_mut().zip(v).for_each(|(c, v)| *c -= w * v);
    }
    Some((beta, tau))
}

/// The number of singular values above `tol` times the largest, from the pivoted QR's
/// `|r_kk|` ([`pivoted_diagonal`]), or `None` when the bounds cannot decide (then an SVD
/// must). With n columns and column pivoting (Higham, "Accuracy and Stability of Numerical
/// Algorithms", 2nd ed., sec. 20.4; the bound on R11^-1 is Faddeev, Kublanovskaya and
/// Faddeeva's):
/// - `|r_11| <= s_1 <= sqrt(n) |r_11|` (r_11 is the largest column norm);
/// - `s_k <= sqrt(n - k + 1) |r_kk|` (every column of the trailing block is at most |r_kk|);
/// - `s_k >= s_min(R11) >= 3 |r_kk| / sqrt(4^k + 6k - 1)`.
///
/// So `s_k > tol s_1` for sure when `3 |r_kk| / sqrt(4^k + 6k - 1) > tol sqrt(n) |r_11|`, and
/// `s_k <= tol s_1` for sure when `sqrt(n - k + 1) |r_kk| <= tol |r_11|`; each side keeps a
/// factor 2 more for the rounding of r_kk (about n eps |r_11|).
pub fn rank_from_pivots(diag: &[f64], cols: usize, tol: f64) -> Option<usize> {
    // The bounds are in the number of columns; a wide matrix's missing r_kk are zeros.
    let n = cols.max(diag.len());
    if diag.iter().any(|r| !r.is_finite()) {
        return None;
    }
    let Some(&r11) = diag.first() else { return Some(0) };
    if r11 == 0.0 {
        return Some(0);
    }
    let mut rank = 0;
    for (i, &r) in diag.iter().enumerate() {
        let k = (i + 1) as f64;
        let low = 3.0 * r / (4f64.powf(k) + 6.0 * k - 1.0).sqrt();
        let high = (n as f64 - k + 1.0).sqrt() * r;
        if low > 2.0 * tol * (n as f64).sqrt() * r11 {
            // Kept: only before every dropped one.
            if rank != i {
                return None;
            }
            rank += 1;
        } else if 2.0 * high > tol * r11 {
            return None;
        }
    }
    Some(rank)
}

/// Dot product with four partial sums (so that it vectorises).
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let (ca, cb) = (a.as_chunks::<4>(), b.as_chunks::<4>());
    let tail: f64 = ca.1.iter().zip(cb.1).map(|(x, y)| x * y).sum();
    // Fixed-size chunks: the four partial sums live in one vector register.
    let mut acc = [0.0; 4];
    for (x, y) in ca.0.iter().zip(cb.0) {
        for k in 0..4 {
            acc[k] += x[k] * y[k];
        }
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// `(dot(v, a), dot(v, b))` in one pass, each summed exactly as [`dot`] sums it.
fn dot2(v: &[f64], a: &[f64], b: &[f64]) -> (f64, f64) {
    let n = v.len().min(a.len()).min(b.len());
    let (v, a, b) = (&v[..n], &a[..n], &b[..n]);
    let (cv, ca, cb) = (v.as_chunks::<4>(), a.as_chunks::<4>(), b.as_chunks::<4>());
    let (mut sa, mut sb) = ([0.0; 4], [0.0; 4]);
    for ((x, y), z) in cv.0.iter().zip(ca.0).zip(cb.0) {
        for k in 0..4 {
            sa[k] += x[k] * y[k];
            sb[k] += x[k] * z[k];
        }
    }
    let ta: f64 = cv.1.iter().zip(ca.1).map(|(x, y)| x * y).sum();
    let tb: f64 = cv.1.iter().zip(cb.1).map(|(x, z)| x * z).sum();
    ((sa[0] + sa[1]) + (sa[2] + sa[3]) + ta, (sb[0] + sb[1]) + (sb[2] + sb[3]) + tb)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DVector;

    #[test]
    fn pivoted_diagonal_bounds_decide_the_svd_rank() {
        let mut rng = crate::rng::seeded(9);
        for case in 0..200 {
            // Graded columns, some exactly dependent, singular values spread over 1e-16..1.
            let mut a = DMatrix::from_fn(30, 7, |_, _| crate::rng::normal(&mut rng));
            for j in 0..7 {
                let g = 10f64.powf(-crate::rng::uniform(&mut rng, 0.0, 8.0));
                a.column_mut(j).scale_mut(g);
            }
            if case % 3 == 0 {
                let c = a.column(0) * 2.0 - a.column(3) * 0.5;
                a.set_column(5, &c);
            }
            if case % 5 == 0 {
                a.column_mut(6).fill(0.0);
            }
            let sv = a.singular_values();
            let tol = 1e-9;
            let svd_rank = sv.iter().filter(|&&s| s > tol * sv.max()).count();
            let diag = pivoted_diagonal(a.clone());
            assert!(diag.windows(2).all(|w| w[1] <= w[0] * (1.0 + 1e-12)), "{diag:?}");
            if let Some(r) = rank_from_pivots(&diag, 7, tol) {
                assert_eq!(r, svd_rank, "case {case}: {diag:?} vs {sv}");
            }
        }
        // the decisive cases: a clear gap either side of the tolerance
        let mut a = DMatrix::from_fn(20, 4, |i, j| ((i * 7 + j * 3) % 11) as f64 - 5.0);
        let c = a.column(0) + a.column(1);
        a.set_column(3, &c);
        assert_eq!(rank_from_pivots(&pivoted_diagonal(a), 4, 1e-9), Some(3));
        assert_eq!(rank_from_pivots(&[0.0, 0.0], 2, 1e-9), Some(0));
        assert_eq!(rank_from_pivots(&[1.0, 1e-8], 2, 1e-9), Some(2));
        assert_eq!(rank_from_pivots(&[1.0, 1e-9], 2, 1e-9), None);
        assert_eq!(rank_from_pivots(&[1.0, 1e-11], 2, 1e-9), Some(1));
        assert_eq!(rank_from_pivots(&[1.0, 1e-11, 1e-3], 3, 1e-9), None);
        assert_eq!(rank_from_pivots(&[f64::NAN, 1.0], 2, 1e-9), None);
        assert_eq!(rank_from_pivots(&[1.0, -f64::NAN], 2, 1e-9), None);
        // wide: 2 rows of 5 columns, the bounds counted in columns
        assert_eq!(rank_from_pivots(&[1.0, 1e-3], 5, 1e-9), Some(2));
    }

    #[test]
    fn dot2_sums_each_product_as_dot_does() {
        let mut rng = crate::rng::seeded(3);
        for n in 0..23 {
            let x: Vec<f64> = (0..n).map(|_| crate::rng::normal(&mut rng)).collect();
            let y: Vec<f64> = (0..n).map(|_| crate::rng::normal(&mut rng) * 1e8).collect();
            let z: Vec<f64> = (0..n + 2).map(|_| crate::rng::normal(&mut rng) * 1e-8).collect();
            let (a, b) = dot2(&x, &y, &z);
            assert_eq!((a.to_bits(), b.to_bits()), (dot(&x, &y).to_bits(), dot(&x, &z[..n]).to_bits()), "n = {n}");
        }
    }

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
