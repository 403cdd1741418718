//! What the data can and cannot tell: numerical rank, condition, singular values of the
//! weighted sensitivity, and each unobservable or weak direction in words (model.md,
//! "Structural facts"). Directions are found from the SVD (null and small singular
//! vectors) and named by their dominant parameters; a direction that pairs one parameter
//! of a chain with that chain's guide origin A_i is worded with what it means physically
//! (the shift of A_i it is equivalent to, measured from the data's own null vector).
//!
//! Singular values are those of the sensitivity with unit-norm columns, so that radians
//! and millimetres are compared on an equal footing; the tolerances below are relative
//! to the largest one.

use super::covariance::ParamCovariance;
use crate::model::kinematics::u;
use crate::model::params::wrap_pi;
use crate::model::{N_CHAINS, N_PARAMS, PER_CHAIN, ParamKind, Params, param_index, param_label};
use nalgebra::{DMatrix, DVector};

/// Relative singular value below which a direction counts as unobservable (numerical
/// rank). Exact structural nulls (d0 vs A along the guide) sit at 1e-15 to 1e-13; the
/// weakest genuine direction on a 10 mm grid (alpha) near 1e-3.
pub const RANK_TOL: f64 = 1e-9;
/// Relative singular value below which an observable direction is reported as weak.
pub const WEAK_TOL: f64 = 2e-2;

/// Guide names of the paper (joints X, Y, Z).
pub const GUIDE: [&str; 3] = ["X", "Y", "Z"];

/// Unobservable or only weakly observable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DirectionKind {
    Unobservable,
    Weak,
}

/// One direction in parameter space the data hardly see.
#[derive(Debug, Clone, PartialEq)]
pub struct Direction {
    pub kind: DirectionKind,
    /// Singular value relative to the largest.
    pub relative_sv: f64,
    /// Dominant parameters and their weight in the (column-normalised) direction, largest first.
    pub dominant: Vec<(usize, f64)>,
    /// The direction in words.
    pub text: String,
}

/// An identified value outside what the stage can physically be.
#[derive(Debug, Clone, PartialEq)]
pub struct Implausible {
    pub index: usize,
    pub value: f64,
    pub nominal: f64,
    /// Limit on |value - nominal| that was exceeded (rad or mm).
    pub limit: f64,
    /// Parameters it trades against in the data (the likely source of the error it absorbed).
    pub absorbed_from: Vec<usize>,
    pub text: String,
}

/// The identifiability report.
#[derive(Debug, Clone, PartialEq)]
pub struct Identifiability {
    /// What the matrix holds (grid rows, priors).
    pub what: String,
    pub n_params: usize,
    pub rank: usize,
    pub rank_tol: f64,
    /// Largest over smallest retained singular value.
    pub condition: f64,
    /// Relative singular values, descending.
    pub singular_values: Vec<f64>,
    pub directions: Vec<Direction>,
    pub implausible: Vec<Implausible>,
    /// Marginal standard deviation of each parameter where a covariance is defined.
    pub sigma: Option<Vec<f64>>,
}

/// Column-normalised copy of `h` and the column norms (floored).
fn normalised(h: &DMatrix<f64>) -> (DMatrix<f64>, DVector<f64>) {
    let d = super::lm::column_norms(h);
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

/// Analyse the weighted sensitivity `h` (rows: data, columns: the 21 parameters) at
/// parameters `p`. `cov` (if any) gives the marginal sigmas; `assist` (if any) is quoted
/// beside implausible values.
pub fn analyse(
    what: &str,
    h: &DMatrix<f64>,
    p: &Params,
    nominal: &Params,
    cov: Option<&ParamCovariance>,
    assist: Option<&Params>,
    held: &[usize],
) -> Identifiability {
    let (hs, d) = normalised(h);
    let hs = triangular_factor(&hs);
    let svd = hs.clone().svd(false, true);
    let vt = svd.v_t.as_ref().expect("v_t requested");
    let mut order: Vec<usize> = (0..svd.singular_values.len()).collect();
    order.sort_by(|&a, &b| svd.singular_values[b].total_cmp(&svd.singular_values[a]));
    let smax = svd.singular_values[order[0]].max(f64::MIN_POSITIVE);
    let rel: Vec<f64> = order.iter().map(|&k| svd.singular_values[k] / smax).collect();
    // A wide matrix has fewer singular values than columns: the missing ones are zero.
    let mut singular_values = rel.clone();
    singular_values.resize(N_PARAMS, 0.0);
    let rank = rel.iter().filter(|&&s| s > RANK_TOL).count();
    let condition = rel.iter().copied().filter(|&s| s > RANK_TOL).fold(f64::INFINITY, f64::min).recip();

    // Null space basis (scaled coordinates): right singular vectors with s <= tol, plus a
    // completion when h has fewer rows than columns.
    let full_v = complete_basis(vt, &order);
    let null: Vec<DVector<f64>> = full_v[rank..].to_vec();
    let weak: Vec<(DVector<f64>, f64)> =
        (0..rank).filter(|&k| rel[k] <= WEAK_TOL).map(|k| (vt.row(order[k]).transpose(), rel[k])).collect();

    let mut directions = explain_null(&hs, &d, &null, p);
    for (v, s) in weak {
        let dominant = dominant(&v);
        let text = describe_weak(&dominant, s, cov);
        directions.push(Direction { kind: DirectionKind::Weak, relative_sv: s, dominant, text });
    }
    let implausible = implausible_values(p, nominal, &directions, assist, held);
    let sigma = cov.map(|c| (0..N_PARAMS).map(|j| c[(j, j)].max(0.0).sqrt()).collect());
    Identifiability {
        what: what.to_string(),
        n_params: N_PARAMS,
        rank,
        rank_tol: RANK_TOL,
        condition,
        singular_values,
        directions,
        implausible,
        sigma,
    }
}

/// Right singular vectors ordered by descending singular value, completed to an
/// orthonormal basis of R^21 when the SVD returned fewer (wide matrices).
fn complete_basis(vt: &DMatrix<f64>, order: &[usize]) -> Vec<DVector<f64>> {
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
fn dominant(v: &DVector<f64>) -> Vec<(usize, f64)> {
    let m = v.amax().max(f64::MIN_POSITIVE);
    let mut out: Vec<(usize, f64)> = (0..v.len()).filter(|&j| v[j].abs() >= 0.2 * m).map(|j| (j, v[j] / m)).collect();
    out.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
    out
}

fn labels(ix: &[(usize, f64)]) -> String {
    ix.iter().map(|(j, _)| param_label(*j)).collect::<Vec<_>>().join(", ")
}

/// Explain the null space: first every direction that pairs one parameter of a chain with
/// that chain's A_i (found by testing the null space of those three columns), then what
/// is left by its dominant parameters.
fn explain_null(hs: &DMatrix<f64>, d: &DVector<f64>, null: &[DVector<f64>], p: &Params) -> Vec<Direction> {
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
            let text = describe_pair(i, kind, shift, p);
            out.push(Direction {
                kind: DirectionKind::Unobservable,
                relative_sv: smin / smax,
                dominant: dominant(&v),
                text,
            });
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
        let dom = dominant(&w);
        out.push(Direction {
            kind: DirectionKind::Unobservable,
            relative_sv: 0.0,
            text: format!("the combination of {} is not seen by the data at all", labels(&dom)),
            dominant: dom,
        });
    }
    out
}

/// Words for a pair (parameter of chain i, A_i) that the data cannot separate. `shift` is
/// the move of A_i (mm per unit of the parameter: mm/mm or mm/rad) that the data confuse
/// with it.
fn describe_pair(i: usize, kind: ParamKind, shift: [f64; 2], p: &Params) -> String {
    let ch = &p.chains[i];
    let g = GUIDE[i];
    let n = i + 1;
    let ua = u(ch.alpha);
    let norm = shift[0].hypot(shift[1]);
    let along = norm > 0.0 && (shift[0] * ua[1] - shift[1] * ua[0]).abs() < 1e-3 * norm;
    match kind {
        ParamKind::D0 if along => format!(
            "d0_{n} and A_{n} along guide {g} cannot be told apart: +1 mm of d0_{n} is A_{n} moved ({:+.3}, {:+.3}) mm along the guide; the gauge (A_{n} on the guide intersection) fixes it",
            shift[0], shift[1]
        ),
        ParamKind::Beta => format!(
            "beta_{n} cannot be told from a shift of A_{n} (+0.01 deg of beta_{n} = A_{n} moved ({:+.4}, {:+.4}) mm, {:.2} um): at one orientation the vertex offset l3 u(beta + theta) is a constant vector; beta_{n} needs poses at a second orientation or the assistant points C{n}, P",
            shift[0] * 1e-2f64.to_radians(),
            shift[1] * 1e-2f64.to_radians(),
            norm * 1e-2f64.to_radians() * 1e3
        ),
        ParamKind::L3 => format!(
            "l3_{n} cannot be told from a shift of A_{n} (+1 mm of l3_{n} = A_{n} moved ({:+.3}, {:+.3}) mm): at one orientation the vertex offset is constant; l3_{n} needs poses at a second orientation or the assistant points C{n}, P",
            shift[0], shift[1]
        ),
        _ => format!(
            "{}_{n} cannot be told from a shift of A_{n} by ({:+.4}, {:+.4}) {} per {}{}",
            kind.name(),
            shift[0],
            shift[1],
            "mm",
            kind.display_unit(),
            if kind == ParamKind::Alpha {
                " (the alpha column is collinear with the A columns: s_i constant over the poses)"
            } else {
                ""
            }
        ),
    }
}

fn describe_weak(dom: &[(usize, f64)], s: f64, cov: Option<&ParamCovariance>) -> String {
    let lead = dom[0].0;
    let kind = ParamKind::ALL[lead % PER_CHAIN];
    let n = lead / PER_CHAIN + 1;
    // The four strongest partners say enough.
    let others: Vec<(usize, f64)> = dom[1..].iter().take(4).copied().collect();
    let with = if others.is_empty() { String::new() } else { format!(" against {}", labels(&others)) };
    let sig = cov
        .map(|c| {
            let sd = c[(lead, lead)].max(0.0).sqrt();
            format!("; {} known to +-{:.4} {}", param_label(lead), kind.to_display(sd), kind.display_unit())
        })
        .unwrap_or_default();
    let why = if kind == ParamKind::Alpha {
        format!(
            " (over the grid s_{n} hardly varies, so the alpha_{n} column is close to the A_{n} columns; the assistant's line fit of guide {} pins it)",
            GUIDE[n - 1]
        )
    } else {
        String::new()
    };
    format!("{} is weak{with} (relative singular value {s:.1e}){why}{sig}", param_label(lead))
}

/// Largest credible |identified - nominal| per kind (rad, mm): beyond it a value is what
/// a manufacturing error cannot be (the paper's Table 8 has l2_1 = 92.07 mm, 2.9 mm off).
/// d0 is the encoder zero (arbitrary by design) and is not checked.
pub fn plausible_limit(kind: ParamKind) -> f64 {
    match kind {
        ParamKind::Alpha | ParamKind::Beta => 0.5f64.to_radians(),
        ParamKind::L2 | ParamKind::L3 => 0.5,
        ParamKind::Xa | ParamKind::Ya => 1.0,
        ParamKind::D0 => f64::INFINITY,
    }
}

fn implausible_values(
    p: &Params,
    nominal: &Params,
    dirs: &[Direction],
    assist: Option<&Params>,
    held: &[usize],
) -> Vec<Implausible> {
    let (v, v0) = (p.to_vector(), nominal.to_vector());
    let mut out = Vec::new();
    for j in 0..N_PARAMS {
        let kind = ParamKind::ALL[j % PER_CHAIN];
        let dev = if kind.is_angle() { wrap_pi(v[j] - v0[j]) } else { v[j] - v0[j] };
        let limit = plausible_limit(kind);
        if dev.abs() <= limit {
            continue;
        }
        // The parameters it trades against: the others in the weakest direction it is part of.
        let absorbed_from: Vec<usize> = dirs
            .iter()
            .filter(|d| d.dominant.iter().any(|(k, _)| *k == j))
            .min_by(|a, b| a.relative_sv.total_cmp(&b.relative_sv))
            .map(|d| d.dominant.iter().map(|(k, _)| *k).filter(|k| *k != j).collect())
            .unwrap_or_default();
        let held_names = || held.iter().map(|k| param_label(*k)).collect::<Vec<_>>().join(", ");
        let from = if absorbed_from.is_empty() && !held.is_empty() {
            format!(
                "no weak direction of the data contains it: it absorbed the error of what the method held fixed ({})",
                held_names()
            )
        } else if absorbed_from.is_empty() {
            "no weak direction of the data contains it and the method held nothing fixed: the data put it there (check the nominal stage file against the stage, and the assistant points that locate it)".to_string()
        } else {
            format!(
                "it trades against {} in a weak direction of the data and absorbed their error",
                absorbed_from.iter().map(|k| param_label(*k)).collect::<Vec<_>>().join(", ")
            )
        };
        let a = assist
            .map(|a| {
                format!("; the assistant measured {:.4} {}", kind.to_display(a.to_vector()[j]), kind.display_unit())
            })
            .unwrap_or_default();
        out.push(Implausible {
            index: j,
            value: v[j],
            nominal: v0[j],
            limit,
            text: format!(
                "{} = {:.4} {} is {:.3} {} off nominal (more than the {:.2} {} a manufacturing error can be): physically implausible; {from}{a}",
                param_label(j),
                kind.to_display(v[j]),
                kind.display_unit(),
                kind.to_display(dev.abs()),
                kind.display_unit(),
                kind.to_display(limit),
                kind.display_unit()
            ),
            absorbed_from,
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::PoseSigma;
    use crate::identify::observations::plan_model;
    use crate::identify::testdata::{Campaign, grid_plan};
    use crate::measure::GridObservation;
    use crate::model::{THETA0_DEG, inverse};

    fn plan_obs(thetas: &[f64]) -> Vec<GridObservation> {
        let p = Params::nominal();
        grid_plan(thetas)
            .into_iter()
            .map(|t| GridObservation { target: t, q: inverse(&p, &t).unwrap(), measured: t })
            .collect()
    }

    fn report(thetas: &[f64]) -> Identifiability {
        let p = Params::nominal();
        let h = plan_model(&p, &plan_obs(thetas), &PoseSigma::tracker_um(10.0, 28.0)).unwrap();
        analyse("test", &h, &p, &p, None, None, &[])
    }

    #[test]
    fn rank_12_at_one_orientation_and_18_at_three() {
        // model.md: each chain rank 4 at one orientation (12 of 21); 18 with three.
        let one = report(&[THETA0_DEG]);
        assert_eq!(one.rank, 12, "{:?}", one.singular_values);
        let three = report(&[THETA0_DEG - 3.0, THETA0_DEG, THETA0_DEG + 3.0]);
        assert_eq!(three.rank, 18, "{:?}", three.singular_values);
        assert_eq!(one.singular_values.len(), 21);
        assert!(one.condition.is_finite() && one.condition > 1.0);
        // nine unobservable directions at one orientation, three at three, all explained
        let unobs = |r: &Identifiability| r.directions.iter().filter(|d| d.kind == DirectionKind::Unobservable).count();
        assert_eq!(unobs(&one), 9);
        assert_eq!(unobs(&three), 3);
    }

    fn shift_in(text: &str) -> [f64; 2] {
        // "... moved (+a, +b) mm ..." : the first parenthesised pair
        let start = text.find("moved (").unwrap() + 7;
        let end = start + text[start..].find(')').unwrap();
        let v: Vec<f64> = text[start..end].split(',').map(|t| t.trim().parse().unwrap()).collect();
        [v[0], v[1]]
    }

    #[test]
    fn null_directions_are_the_ones_model_md_names_with_the_data_s_shifts() {
        let p = Params::nominal();
        let one = report(&[THETA0_DEG]);
        for (i, ch) in p.chains.iter().enumerate() {
            let n = i + 1;
            let find = |prefix: &str| {
                one.directions
                    .iter()
                    .find(|d| d.text.starts_with(prefix))
                    .unwrap_or_else(|| panic!("{prefix}: {:?}", one.directions))
            };
            // d0_i against A_i along its guide: +1 mm of d0 = A moved by u(alpha_i)
            let d0 = find(&format!("d0_{n} and A_{n} along guide {}", GUIDE[i]));
            let s = shift_in(&d0.text);
            assert!((s[0] - ch.alpha.cos()).abs() < 2e-3 && (s[1] - ch.alpha.sin()).abs() < 2e-3, "{}", d0.text);
            // model.md's null direction: beta_i +1 with A_i shifted by l3 (sin gamma, -cos gamma)
            // leaves the data unchanged, so +1 rad of beta_i is A_i moved by minus that
            // (the text quotes it per 0.01 deg).
            let g = ch.beta + THETA0_DEG.to_radians();
            let b = find(&format!("beta_{n} cannot be told from a shift of A_{n}"));
            let s = shift_in(&b.text);
            let k = 1e-2f64.to_radians() * ch.l3;
            assert!((s[0] + k * g.sin()).abs() < 2e-4 && (s[1] - k * g.cos()).abs() < 2e-4, "{}", b.text);
            assert!(b.text.contains(&format!("C{n}, P")), "{}", b.text);
            // null direction l3_i +1 with A_i shifted by -u(gamma): +1 mm of l3_i is A_i moved by +u(gamma)
            let l = find(&format!("l3_{n} cannot be told from a shift of A_{n}"));
            let s = shift_in(&l.text);
            assert!((s[0] - g.cos()).abs() < 2e-3 && (s[1] - g.sin()).abs() < 2e-3, "{}", l.text);
        }
        // with three orientations only the d0-A directions remain
        let three = report(&[THETA0_DEG - 3.0, THETA0_DEG, THETA0_DEG + 3.0]);
        let unobs: Vec<&Direction> =
            three.directions.iter().filter(|d| d.kind == DirectionKind::Unobservable).collect();
        assert!(unobs.iter().all(|d| d.text.starts_with("d0_")), "{unobs:?}");
    }

    #[test]
    fn alpha_is_reported_weak_on_the_grid_alone() {
        let one = report(&[THETA0_DEG]);
        let weak: Vec<&Direction> = one.directions.iter().filter(|d| d.kind == DirectionKind::Weak).collect();
        assert!(!weak.is_empty(), "{:?}", one.singular_values);
        assert!(weak.iter().any(|d| d.text.starts_with("alpha_") && d.text.contains("line fit")), "{weak:?}");
    }

    #[test]
    fn an_l2_three_mm_off_is_flagged_with_what_it_trades_against() {
        // The paper's Table 8: l2_1 = 92.07 mm.
        let p = Params::nominal();
        let mut bad = p;
        bad.chains[0].l2 = 92.07273;
        let h = plan_model(&p, &plan_obs(&[THETA0_DEG]), &PoseSigma::tracker_um(10.0, 28.0)).unwrap();
        let r = analyse("test", &h, &bad, &p, None, Some(&p), &[]);
        assert_eq!(r.implausible.len(), 1, "{:?}", r.implausible);
        let f = &r.implausible[0];
        assert_eq!(f.index, param_index(0, ParamKind::L2));
        assert!(f.text.starts_with("l2_1 = 92.0727 mm is 2.927 mm off nominal"), "{}", f.text);
        assert!(
            f.text.contains("physically implausible") && f.text.contains("assistant measured 95.0000"),
            "{}",
            f.text
        );
        // Only a method that held something is said to have absorbed what it held.
        assert!(!f.text.contains("what the method held fixed"), "{}", f.text);
        let held = [param_index(0, ParamKind::Beta)];
        let r = analyse("test", &h, &bad, &p, None, Some(&p), &held);
        assert!(
            r.implausible[0].text.contains("absorbed") || r.implausible[0].text.contains("trades against"),
            "{}",
            f.text
        );
        // nothing flagged on a campaign's truth
        let c = Campaign::new(1, 0.1, 0.1);
        assert!(analyse("t", &h, &c.truth, &p, None, None, &[]).implausible.is_empty());
        // In no weak direction: a method that held nothing (fused) is never said to have
        // absorbed what it held; one that held beta_1 names it.
        let fused = &implausible_values(&bad, &p, &[], None, &[])[0].text;
        assert!(fused.contains("the method held nothing fixed") && !fused.contains("absorbed"), "{fused}");
        let nonlinear = &implausible_values(&bad, &p, &[], None, &held)[0].text;
        assert!(nonlinear.contains("absorbed the error of what the method held fixed (beta_1)"), "{nonlinear}");
    }

    #[test]
    fn selection_drops_dependent_columns_and_keeps_near_dependent_ones() {
        // A duplicate, a combination, a zero column, and columns a relative 1e-12 and
        // 1e-7 off another (either side of the tolerance).
        let mut rng = crate::rng::seeded(77);
        let mut m = DMatrix::from_fn(60, N_PARAMS, |_, _| crate::rng::normal(&mut rng));
        let noise = DMatrix::from_fn(60, 1, |_, _| crate::rng::normal(&mut rng));
        let col = |m: &DMatrix<f64>, j: usize| m.column(j).into_owned();
        m.set_column(5, &col(&m, 2));
        let comb = col(&m, 1) * 0.3 - col(&m, 4) * 2.0;
        m.set_column(9, &comb);
        m.column_mut(12).fill(0.0);
        for (j, from, eps) in [(14, 0, 1e-12), (19, 7, 1e-7)] {
            let c = col(&m, from) + noise.column(0) * eps;
            m.set_column(j, &c);
        }
        let all: Vec<usize> = (0..N_PARAMS).collect();
        let (kept, rejected) = select_free(&m, &all);
        assert_eq!(rejected, vec![5, 9, 12, 14], "{kept:?}");
        assert!(kept.contains(&19));
        // A repeated candidate is rejected the second time.
        assert_eq!(select_free(&m, &[3, 3, 8]), (vec![3, 8], vec![3]));
    }

    #[test]
    fn greedy_selection_keeps_the_identifiable_parameters() {
        let p = Params::nominal();
        let h = plan_model(&p, &plan_obs(&[THETA0_DEG]), &PoseSigma::tracker_um(10.0, 28.0)).unwrap();
        let all: Vec<usize> = (0..N_PARAMS).collect();
        let (kept, rejected) = select_free(&h, &preferred_order(&all));
        assert_eq!(kept.len(), 12);
        let kinds: Vec<ParamKind> = rejected.iter().map(|&j| ParamKind::ALL[j % PER_CHAIN]).collect();
        assert!(kinds.iter().all(|k| matches!(k, ParamKind::Beta | ParamKind::L3 | ParamKind::D0)), "{kinds:?}");
    }
}
