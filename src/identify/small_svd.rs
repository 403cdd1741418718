//! The SVD of a small square matrix of fixed size (Eq. 14's 7 x 7 triangular factors),
//! written out on plain arrays: Householder bidiagonalisation, then implicitly shifted QR
//! on the bidiagonal (Golub and Reinsch, "Singular value decomposition and least squares
//! solutions", Numer. Math. 14, 1970; the loop structure of their ALGOL procedure).
//! On Eq. 14's factors it takes about 60 % of nalgebra's general SVD, which is a third of
//! the whole Eq. 14 solve.
//!
//! Accuracy is the same kind as any backward-stable SVD: `A = U S V^T` to a few eps of
//! `|A|`, U and V orthonormal to a few eps, each singular value to a few eps of `|A|`.
//! Building U divides by the bidiagonal's diagonal, which overflows when the entries span
//! more than about 150 decades (Eq. 14's span 16); then nalgebra's SVD is used instead.

// The loops keep the subscripts of Golub and Reinsch, most of them over two columns at once.
#![allow(clippy::needless_range_loop)]

use nalgebra::SMatrix;

/// `A = U diag(s) V^T`, singular values non-negative and unordered.
#[derive(Debug, Clone)]
pub struct SmallSvd<const N: usize> {
    /// Columns of U (`u[j]` is the j-th left singular vector).
    pub u: [[f64; N]; N],
    pub s: [f64; N],
    /// Columns of V.
    pub v: [[f64; N]; N],
}

/// QR sweeps allowed per singular value (Golub-Reinsch typically need two).
const MAX_SWEEPS: usize = 75;
/// Below this (relative to the largest entry) a nonzero bidiagonal entry is left to
/// nalgebra: the reflections' `h`, about its square, would underflow. Eq. 14's smallest
/// entries are near 1e-17.
const TINY: f64 = 1e-100;

/// `sqrt(a^2 + b^2)` without `hypot`'s care for overflow, which cannot happen here: the
/// matrix is scaled to a largest entry near 1 first.
#[inline]
fn norm2(a: f64, b: f64) -> f64 {
    (a * a + b * b).sqrt()
}

/// `|a|` with the sign of `b`.
#[inline]
fn with_sign(a: f64, b: f64) -> f64 {
    if b >= 0.0 { a.abs() } else { -a.abs() }
}

/// The plane rotation `(c, s)` taking `(f, h)` to `(r, 0)`, and `r`.
#[inline]
fn rotation(f: f64, h: f64) -> (f64, f64, f64) {
    let r = norm2(f, h);
    if r == 0.0 { (1.0, 0.0, 0.0) } else { (f / r, h / r, r) }
}

/// Rotate columns `x` and `y`: `x <- c x + s y`, `y <- c y - s x`.
#[inline]
fn rotate<const N: usize>(m: &mut [[f64; N]; N], x: usize, y: usize, c: f64, s: f64) {
    for k in 0..N {
        let (a, b) = (m[x][k], m[y][k]);
        m[x][k] = a * c + b * s;
        m[y][k] = b * c - a * s;
    }
}

impl<const N: usize> SmallSvd<N> {
    /// The SVD of `a`, or `None` for a non-finite matrix (or one neither this code nor
    /// nalgebra's SVD decomposes).
    pub fn new(a: &SMatrix<f64, N, N>) -> Option<SmallSvd<N>> {
        if N == 0 || a.iter().any(|x| !x.is_finite()) {
            return None;
        }
        let svd = golub_reinsch(a).filter(SmallSvd::is_finite).or_else(|| SmallSvd::by_nalgebra(a))?;
        svd.is_finite().then_some(svd)
    }

    fn is_finite(&self) -> bool {
        self.s.iter().chain(self.u.iter().flatten()).chain(self.v.iter().flatten()).all(|x| x.is_finite())
    }

    /// The fallback: nalgebra's general SVD, in this layout.
    fn by_nalgebra(a: &SMatrix<f64, N, N>) -> Option<SmallSvd<N>> {
        // Dynamic, because nalgebra's SVD of a const-generic size needs bounds this code
        // does not carry; this path is rare.
        let d = nalgebra::DMatrix::from_fn(N, N, |i, j| a[(i, j)]);
        let svd = d.try_svd(true, true, 5.0 * f64::EPSILON, 10_000)?;
        let (u, vt) = (svd.u?, svd.v_t?);
        Some(SmallSvd {
            u: std::array::from_fn(|j| std::array::from_fn(|i| u[(i, j)])),
            s: std::array::from_fn(|k| svd.singular_values[k]),
            v: std::array::from_fn(|j| std::array::from_fn(|i| vt[(j, i)])),
        })
    }
}

/// The Golub-Reinsch SVD of a finite `a`; `None` if the bidiagonal has an entry below
/// [`TINY`] of the largest (building U and V then divides by it) or does not converge.
fn golub_reinsch<const N: usize>(a: &SMatrix<f64, N, N>) -> Option<SmallSvd<N>> {
    // Scale by a power of two (exact) so that the largest entry is in [1, 2), or as near
    // as 2^1023 takes a subnormal one.
    let amax = a.amax();
    if amax == 0.0 {
        let mut e = [[0.0; N]; N];
        (0..N).for_each(|i| e[i][i] = 1.0);
        return Some(SmallSvd { u: e, s: [0.0; N], v: e });
    }
    let scale = 2f64.powi((-amax.log2().floor() as i32).min(1023));
    let mut u: [[f64; N]; N] = std::array::from_fn(|j| std::array::from_fn(|i| a[(i, j)] * scale));
    let (mut s, mut e, mut v, anorm) = bidiagonalise(&mut u);
    if s.iter().chain(&e).any(|&x| x != 0.0 && x.abs() < TINY) {
        return None;
    }
    let small = f64::EPSILON * anorm;
    // Diagonalise the bidiagonal (s on the diagonal, e[k] above it in column k), from
    // the bottom: each sweep chases a shifted rotation down the unreduced block l..=k.
    for k in (0..N).rev() {
        let mut sweeps = 0;
        loop {
            // The block's top: e[l] negligible (l = 0 always qualifies), or s[l - 1]
            // negligible, which calls for cancelling e[l] first.
            let mut l = k;
            let mut cancel = false;
            while l > 0 && e[l].abs() > small {
                if s[l - 1].abs() <= small {
                    cancel = true;
                    break;
                }
                l -= 1;
            }
            if cancel {
                // s[l-1] is zero: rotate e[l..=k] away against row l-1 (from the left).
                let nm = l - 1;
                let (mut c, mut sn) = (0.0, 1.0);
                for i in l..=k {
                    let f = sn * e[i];
                    e[i] *= c;
                    if f.abs() <= small {
                        break;
                    }
                    let (ci, si, h) = rotation(s[i], -f);
                    s[i] = h;
                    (c, sn) = (ci, si);
                    rotate(&mut u, nm, i, c, sn);
                }
            }
            let z = s[k];
            if l == k {
                if z < 0.0 {
                    s[k] = -z;
                    v[k].iter_mut().for_each(|x| *x = -*x);
                }
                break;
            }
            sweeps += 1;
            if sweeps > MAX_SWEEPS {
                return None;
            }
            // Wilkinson-type shift from the trailing 2 x 2 of B^T B.
            let mut x = s[l];
            let nm = k - 1;
            let mut y = s[nm];
            let mut g = e[nm];
            let mut h = e[k];
            let mut f = ((y - z) * (y + z) + (g - h) * (g + h)) / (2.0 * h * y);
            g = norm2(f, 1.0);
            f = ((x - z) * (x + z) + h * ((y / (f + with_sign(g, f))) - h)) / x;
            let (mut c, mut sn) = (1.0, 1.0);
            for j in l..=nm {
                let i = j + 1;
                g = e[i];
                y = s[i];
                h = sn * g;
                g *= c;
                let (cr, sr, r) = rotation(f, h);
                (c, sn) = (cr, sr);
                e[j] = r;
                f = x * c + g * sn;
                g = g * c - x * sn;
                h = y * sn;
                y *= c;
                rotate(&mut v, j, i, c, sn);
                let (cl, sl, r) = rotation(f, h);
                if r != 0.0 {
                    (c, sn) = (cl, sl);
                }
                s[j] = r;
                f = c * g + sn * y;
                x = c * y - sn * g;
                rotate(&mut u, j, i, c, sn);
            }
            e[l] = 0.0;
            e[k] = f;
            s[k] = x;
        }
    }
    s.iter_mut().for_each(|x| *x /= scale);
    Some(SmallSvd { u, s, v })
}

/// Householder bidiagonalisation of `a` (columns), in place: returns the diagonal, the
/// superdiagonal (`e[k]` above the diagonal in column k, `e[0] = 0`), V, and the norm
/// bound `max |s_k| + |e_k|`; `a` becomes U.
fn bidiagonalise<const N: usize>(a: &mut [[f64; N]; N]) -> ([f64; N], [f64; N], [[f64; N]; N], f64) {
    let mut s = [0.0; N];
    let mut e = [0.0; N];
    let mut v = [[0.0; N]; N];
    let (mut g, mut scale, mut anorm) = (0.0f64, 0.0f64, 0.0f64);
    for i in 0..N {
        let l = i + 1;
        e[i] = scale * g;
        // Left reflection: zero column i below the diagonal.
        (g, scale) = (0.0, 0.0);
        (i..N).for_each(|k| scale += a[i][k].abs());
        if scale != 0.0 {
            let mut ss = 0.0;
            for k in i..N {
                a[i][k] /= scale;
                ss += a[i][k] * a[i][k];
            }
            let f = a[i][i];
            g = -with_sign(ss.sqrt(), f);
            let h = f * g - ss;
            a[i][i] = f - g;
            for j in l..N {
                let t: f64 = (i..N).map(|k| a[i][k] * a[j][k]).sum();
                let f = t / h;
                for k in i..N {
                    a[j][k] += f * a[i][k];
                }
            }
            (i..N).for_each(|k| a[i][k] *= scale);
        }
        s[i] = scale * g;
        // Right reflection: zero row i right of the superdiagonal.
        (g, scale) = (0.0, 0.0);
        if l < N {
            (l..N).for_each(|k| scale += a[k][i].abs());
            if scale != 0.0 {
                let mut ss = 0.0;
                for k in l..N {
                    a[k][i] /= scale;
                    ss += a[k][i] * a[k][i];
                }
                let f = a[l][i];
                g = -with_sign(ss.sqrt(), f);
                let h = f * g - ss;
                a[l][i] = f - g;
                let mut r = [0.0; N];
                (l..N).for_each(|k| r[k] = a[k][i] / h);
                for j in l..N {
                    let t: f64 = (l..N).map(|k| a[k][j] * a[k][i]).sum();
                    for k in l..N {
                        a[k][j] += t * r[k];
                    }
                }
                (l..N).for_each(|k| a[k][i] *= scale);
            }
        }
        anorm = anorm.max(s[i].abs() + e[i].abs());
    }
    // V from the right reflections, last first (g is the one of row i, e[i + 1] / scale).
    for i in (0..N).rev() {
        let l = i + 1;
        if l < N {
            let g = e[l];
            if g != 0.0 {
                // The double division avoids an underflow (Golub-Reinsch).
                (l..N).for_each(|j| v[i][j] = (a[j][i] / a[l][i]) / g);
                for j in l..N {
                    let t: f64 = (l..N).map(|k| a[k][i] * v[j][k]).sum();
                    for k in l..N {
                        v[j][k] += t * v[i][k];
                    }
                }
            }
            for j in l..N {
                v[j][i] = 0.0;
                v[i][j] = 0.0;
            }
        }
        v[i][i] = 1.0;
    }
    // U from the left reflections, in place.
    for i in (0..N).rev() {
        let l = i + 1;
        (l..N).for_each(|j| a[j][i] = 0.0);
        if s[i] != 0.0 {
            let g = 1.0 / s[i];
            for j in l..N {
                let t: f64 = (l..N).map(|k| a[i][k] * a[j][k]).sum();
                let f = (t / a[i][i]) * g;
                for k in i..N {
                    a[j][k] += f * a[i][k];
                }
            }
            (i..N).for_each(|j| a[i][j] *= g);
        } else {
            (i..N).for_each(|j| a[i][j] = 0.0);
        }
        a[i][i] += 1.0;
    }
    (s, e, v, anorm)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::SVector;

    type M7 = SMatrix<f64, 7, 7>;

    fn check(a: &M7) {
        check_to(a, 1e-14);
    }

    /// `A = U S V^T` to `tol` of the largest entry, U and V orthonormal, the singular
    /// values nalgebra's.
    fn check_to(a: &M7, tol: f64) {
        let svd = SmallSvd::new(a).expect("finite");
        let u = M7::from_fn(|i, j| svd.u[j][i]);
        let v = M7::from_fn(|i, j| svd.v[j][i]);
        let s = SVector::<f64, 7>::from_column_slice(&svd.s);
        let amax = a.amax().max(f64::MIN_POSITIVE);
        let back = u * M7::from_diagonal(&s) * v.transpose();
        assert!((back - a).amax() <= tol * amax, "U S V^T - A = {:e}", (back - a).amax() / amax);
        assert!((u.transpose() * u - M7::identity()).amax() < tol);
        assert!((v.transpose() * v - M7::identity()).amax() < tol);
        assert!(svd.s.iter().all(|&x| x >= 0.0));
        let mut mine: Vec<f64> = svd.s.to_vec();
        let mut theirs: Vec<f64> = a.svd(false, false).singular_values.iter().copied().collect();
        mine.sort_by(f64::total_cmp);
        theirs.sort_by(f64::total_cmp);
        for (x, y) in mine.iter().zip(&theirs) {
            assert!((x - y).abs() <= tol * amax, "{mine:?} vs nalgebra {theirs:?}");
        }
    }

    #[test]
    fn decomposes_graded_triangular_and_rank_deficient_matrices_like_nalgebra() {
        let mut rng = crate::rng::seeded(21);
        for case in 0..300 {
            let triangular = case % 2 == 0;
            let mut a = M7::from_fn(|i, j| if triangular && i > j { 0.0 } else { crate::rng::normal(&mut rng) });
            // Columns graded over 1e-8..1 and exact dependences, as Eq. 14's factors have.
            for j in 0..7 {
                let g = 10f64.powf(-crate::rng::uniform(&mut rng, 0.0, 8.0) * f64::from((case % 3) as u8));
                a.column_mut(j).scale_mut(g);
            }
            if case % 4 == 1 {
                let c = a.column(0) * 2.0 - a.column(3) * 0.5;
                a.set_column(6, &c);
            }
            if case % 5 == 2 {
                a.row_mut(2).fill(0.0);
                a.column_mut(4).fill(0.0);
            }
            a *= 10f64.powi(case % 7 - 3);
            check(&a);
        }
    }

    #[test]
    fn hands_entries_spread_over_300_decades_to_nalgebra() {
        let mut rng = crate::rng::seeded(22);
        let (mut ours, mut theirs) = (0, 0);
        for _ in 0..200 {
            let a = M7::from_fn(|_, _| {
                crate::rng::normal(&mut rng) * 10f64.powf(-crate::rng::uniform(&mut rng, 0.0, 300.0))
            });
            if golub_reinsch(&a).filter(SmallSvd::is_finite).is_some() {
                ours += 1;
                check(&a);
            } else {
                // nalgebra itself reconstructs some of these only to about 1e-8 of the
                // largest entry (this test's worst); they never occur in Eq. 14.
                theirs += 1;
                check_to(&a, 1e-6);
            }
        }
        assert!(ours > 0 && theirs > 0, "{ours} by Golub-Reinsch, {theirs} by nalgebra");
    }

    #[test]
    fn handles_diagonal_zero_and_non_finite_matrices() {
        let d = M7::from_diagonal(&SVector::from_column_slice(&[3.0, -1.0, 0.0, 2.0, 1e-90, 5.0, 0.5]));
        check(&d);
        let svd = SmallSvd::new(&d).unwrap();
        let mut s = svd.s.to_vec();
        s.sort_by(f64::total_cmp);
        assert_eq!(s, vec![0.0, 1e-90, 0.5, 1.0, 2.0, 3.0, 5.0]);
        check(&M7::zeros());
        // a subnormal largest entry (the scale stops at 2^1023)
        check(&(M7::identity() * 1e-310));
        check(&(M7::identity() * 5e-324));
        assert!(SmallSvd::new(&M7::zeros()).unwrap().s.iter().all(|&x| x == 0.0));
        let mut bad = M7::identity();
        bad[(3, 4)] = f64::NAN;
        assert!(SmallSvd::new(&bad).is_none());
        bad[(3, 4)] = f64::INFINITY;
        assert!(SmallSvd::new(&bad).is_none());
    }
}
