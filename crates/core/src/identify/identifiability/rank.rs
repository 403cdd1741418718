//! The numerics of identifiability: column scaling, rank, the greedy choice of free
//! parameters, and the null space split into directions (words are in `wording`).

use super::types::RANK_TOL;
use crate::model::{N_CHAINS, N_PARAMS, ParamKind, param_index};
use nalgebra::{DMatrix, DVector};

/// Column-normalised copy of `h` and the column norms (floored).
pub(super) fn normalised(h: &DMatrix<f64>) -> (DMatrix<f64>, DVector<f64>) {
    let d = crate::identify::lm::column_norms(h);
    (DMatrix::from_fn(h.nrows(), h.ncols(), |i, j| h[(i, j)] / d[j]), d)
}

/// Relative singular values of the columns `cols` of `h` (column-normalised), descending.
pub fn relative_singular_values(h: &DMatrix<f64>, cols: &[usize]) -> Vec<f64> {
    if cols.is_empty() {
        return Vec::new();
    }
    let sub = h.select_columns(cols.iter());
    let (hs, _) = normalised(&sub);
    let mut sv: Vec<f64> = hs.singular_values().iter().copied().collect();
    sv.sort_by(|a, b| b.total_cmp(a));
    let mx = sv[0].max(f64::MIN_POSITIVE);
    sv.iter().map(|s| s / mx).collect()
}

/// The triangular factor R of `h = Q R` when h is tall, else h: every subset of its columns
/// has the singular values and right singular vectors of the same columns of h, in n rows
/// instead of hundreds.
pub fn triangular_factor(h: &DMatrix<f64>) -> DMatrix<f64> {
    if h.nrows() > h.ncols() { h.clone().qr().r() } else { h.clone() }
}

/// Greedy choice of the parameters the data identify: go through `candidates` in order
/// and keep each one that raises the numerical rank of the kept columns: the smallest
/// singular value of the column-normalised trial set above [`RANK_TOL`] times its largest
/// (one SVD per candidate). Returns (kept, rejected).
pub fn select_free(h: &DMatrix<f64>, candidates: &[usize]) -> (Vec<usize>, Vec<usize>) {
    let r = triangular_factor(h);
    let mut kept: Vec<usize> = Vec::new();
    let mut rejected = Vec::new();
    for &c in candidates {
        let mut trial = kept.clone();
        trial.push(c);
        let raises_rank = relative_singular_values(&r, &trial).last().is_some_and(|&s| s > RANK_TOL);
        if h.column(c).norm() > 0.0 && raises_rank {
            kept.push(c);
        } else {
            rejected.push(c);
        }
    }
    kept.sort_unstable();
    (kept, rejected)
}

/// Candidates in the order a fit should prefer them: per kind alpha, l2, xa, ya, beta, l3,
/// d0 (the A-pair parameters last, so that what is held is the parameter A absorbs), chains
/// interleaved; only those in `allowed`.
pub fn preferred_order(allowed: &[usize]) -> Vec<usize> {
    let kinds =
        [ParamKind::Alpha, ParamKind::L2, ParamKind::Xa, ParamKind::Ya, ParamKind::Beta, ParamKind::L3, ParamKind::D0];
    let mut out = Vec::new();
    for k in kinds {
        for i in 0..N_CHAINS {
            let j = param_index(i, k);
            if allowed.contains(&j) {
                out.push(j);
            }
        }
    }
    out
}

/// Right singular vectors ordered by descending singular value, completed to an
/// orthonormal basis of R^21 when the SVD returned fewer (wide matrices).
pub(super) fn complete_basis(vt: &DMatrix<f64>, order: &[usize]) -> Vec<DVector<f64>> {
    let mut basis: Vec<DVector<f64>> = order.iter().map(|&k| vt.row(k).transpose()).collect();
    for e in 0..N_PARAMS {
        if basis.len() == N_PARAMS {
            break;
        }
        let mut v = DVector::from_fn(N_PARAMS, |j, _| if j == e { 1.0 } else { 0.0 });
        for b in &basis {
            let c = b.dot(&v);
            v -= c * b;
        }
        if v.norm() > 1e-6 {
            basis.push(v.normalize());
        }
    }
    basis
}

/// Dominant entries of a direction: those at least 20 % of the largest, largest first.
pub(super) fn dominant(v: &DVector<f64>) -> Vec<(usize, f64)> {
    let m = v.amax().max(f64::MIN_POSITIVE);
    let mut out: Vec<(usize, f64)> = (0..v.len()).filter(|&j| v[j].abs() >= 0.2 * m).map(|j| (j, v[j] / m)).collect();
    out.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
    out
}

/// A direction of the null space, found but not yet worded.
pub(super) enum NullDirection {
    /// One parameter of chain `chain` that the data cannot tell from a shift of A_i: `shift`
    /// is that move of A_i (mm per unit of the parameter, mm/mm or mm/rad).
    Pair { chain: usize, kind: ParamKind, shift: [f64; 2], relative_sv: f64, direction: DVector<f64> },
    /// What the pairs leave (unit vector, column-normalised coordinates).
    Combination { direction: DVector<f64> },
}

/// The null space split into directions: first every one that pairs one parameter of a
/// chain with that chain's A_i (found by testing the null space of those three columns),
/// then what is left.
pub(super) fn null_directions(hs: &DMatrix<f64>, d: &DVector<f64>, null: &[DVector<f64>]) -> Vec<NullDirection> {
    let mut out = Vec::new();
    let mut explained: Vec<DVector<f64>> = Vec::new();
    if null.is_empty() {
        return out;
    }
    for i in 0..N_CHAINS {
        for kind in [ParamKind::D0, ParamKind::Beta, ParamKind::L3, ParamKind::Alpha, ParamKind::L2] {
            let cols = [param_index(i, kind), param_index(i, ParamKind::Xa), param_index(i, ParamKind::Ya)];
            let sub = hs.select_columns(cols.iter());
            let svd = sub.svd(false, true);
            let vt = svd.v_t.as_ref().expect("v_t requested");
            let (kmin, smin) = svd
                .singular_values
                .iter()
                .enumerate()
                .fold((0, f64::INFINITY), |a, (k, &s)| if s < a.1 { (k, s) } else { a });
            let smax = svd.singular_values.max().max(f64::MIN_POSITIVE);
            if smin / smax > RANK_TOL || svd.singular_values.len() < 3 {
                continue;
            }
            let v3 = vt.row(kmin).transpose();
            let mut v = DVector::zeros(N_PARAMS);
            for (c, &col) in cols.iter().enumerate() {
                v[col] = v3[c];
            }
            // Keep it only if it adds to what is explained (the null space is a subspace).
            let mut w = v.clone();
            for e in &explained {
                let c = e.dot(&w);
                w -= c * e;
            }
            if w.norm() < 1e-6 {
                continue;
            }
            explained.push(w.normalize());
            // Physical units: change of the parameter by one unit <-> shift of A_i.
            let phys: Vec<f64> = (0..3).map(|c| v3[c] / d[cols[c]]).collect();
            if phys[0].abs() < f64::MIN_POSITIVE {
                continue;
            }
            let shift = [-phys[1] / phys[0], -phys[2] / phys[0]];
            out.push(NullDirection::Pair { chain: i, kind, shift, relative_sv: smin / smax, direction: v });
        }
    }
    // What the pairs do not cover: describe by dominant parameters.
    for n in null {
        let mut w = n.clone();
        for e in &explained {
            let c = e.dot(&w);
            w -= c * e;
        }
        if w.norm() < 1e-6 {
            continue;
        }
        let w = w.normalize();
        explained.push(w.clone());
        out.push(NullDirection::Combination { direction: w });
    }
    out
}
