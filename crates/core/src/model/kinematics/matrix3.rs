//! Small 3x3 linear algebra for the kinematics: Newton's vectors and matrices as plain
//! arrays, the adjugate, inverse and condition number of a 3x3 matrix.

use nalgebra::Matrix3;

/// Newton's small vectors and matrices as plain arrays (rows), so that its inner loop
/// reads as the formulas it computes.
pub(super) type V3 = [f64; 3];
pub(super) type M3 = [[f64; 3]; 3];

#[inline(always)]
pub(super) fn amax3(v: &V3) -> f64 {
    v[0].abs().max(v[1].abs()).max(v[2].abs())
}

/// `m v * scale`.
#[inline(always)]
pub(super) fn mul3(m: &M3, v: &V3, scale: f64) -> V3 {
    std::array::from_fn(|i| (m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2]) * scale)
}

#[inline(always)]
pub(super) fn norm2_3(m: &M3) -> f64 {
    m.iter().flatten().map(|v| v * v).sum()
}

/// Determinant and adjugate of a 3x3 matrix given by rows (what [`adj3`] computes).
#[inline(always)]
pub(super) fn adj3_rows(m: &M3) -> (f64, M3) {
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

#[cfg(test)]
mod tests {
    use super::*;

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
    fn inv3_matches_nalgebra() {
        let m = Matrix3::new(0.3, -1.2, 4.0, 2.0, 0.5, -0.7, 1.1, 0.9, 3.3);
        let (det, inv) = inv3(&m).unwrap();
        assert!((det - m.determinant()).abs() < 1e-12);
        assert!((inv - m.try_inverse().unwrap()).amax() < 1e-12);
        assert!(inv3(&Matrix3::zeros()).is_none());
    }
}
