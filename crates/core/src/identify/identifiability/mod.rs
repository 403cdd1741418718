//! What the data can and cannot tell: numerical rank, condition, singular values of the
//! weighted sensitivity, and each unobservable or weak direction in words
//! (docs/model.md#structural-facts). Directions are found from the SVD (null and small singular
//! vectors) and named by their dominant parameters; a direction that pairs one parameter
//! of a chain with that chain's guide origin A_i is worded with what it means physically
//! (the shift of A_i it is equivalent to, measured from the data's own null vector).
//!
//! Singular values are those of the sensitivity with unit-norm columns, so that radians
//! and millimetres are compared on an equal footing; the tolerances below are relative
//! to the largest one.
//!
//! `rank` holds the numerics (scaling, rank, free-parameter choice, the null space split into
//! directions); `wording` turns each direction and implausible value into words.

mod rank;
mod types;
mod wording;

#[cfg(test)]
pub(crate) use rank::relative_singular_values;
pub use rank::{preferred_order, select_free, triangular_factor};
#[cfg(test)]
use types::GUIDE;
pub use types::{CONFIRM_K, Direction, DirectionKind, Identifiability, Implausible, RANK_TOL, WEAK_TOL};

use super::covariance::ParamCovariance;
use crate::measure::AssistParams;
use crate::model::params::wrap_pi;
use crate::model::{N_PARAMS, PER_CHAIN, ParamKind, Params};
use nalgebra::{DMatrix, DVector};
use rank::{complete_basis, dominant, normalised, null_directions};

/// Analyse the weighted sensitivity `h` (rows: data, columns: the 21 parameters) at
/// parameters `p`. `cov` (if any) gives the marginal sigmas; `assist` (if any) is quoted
/// beside implausible values, and an assistant measurement that agrees with a value far off
/// nominal confirms it (see [`CONFIRM_K`]).
pub fn analyse(
    what: &str,
    h: &DMatrix<f64>,
    p: &Params,
    nominal: &Params,
    cov: Option<&ParamCovariance>,
    assist: Option<&AssistParams>,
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

    let mut directions: Vec<Direction> =
        null_directions(&hs, &d, &null).into_iter().map(|n| wording::null_direction(n, p)).collect();
    for (v, s) in weak {
        let dominant = dominant(&v);
        let text = wording::describe_weak(&dominant, s, cov);
        directions.push(Direction { kind: DirectionKind::Weak, relative_sv: s, dominant, text });
    }
    let sigma: Option<Vec<f64>> = cov.map(|c| (0..N_PARAMS).map(|j| c[(j, j)].max(0.0).sqrt()).collect());
    let far = implausible_values(p, nominal, &directions, assist.map(|a| &a.params), held);
    let (confirmed, implausible): (Vec<Implausible>, Vec<Implausible>) =
        far.into_iter().partition(|f| confirmation(f, sigma.as_deref(), assist).is_some());
    let confirmed = confirmed
        .iter()
        .filter_map(|f| confirmation(f, sigma.as_deref(), assist).map(|(a, d, c)| wording::confirmed(f, a, d, c)))
        .collect();
    Identifiability {
        what: what.to_string(),
        n_params: N_PARAMS,
        rank,
        rank_tol: RANK_TOL,
        condition,
        singular_values,
        directions,
        implausible,
        confirmed,
        sigma,
    }
}

/// (assistant value, |identified - assistant|, combined sigma) when the assistant's own
/// measurement agrees with the flagged value; `None` when it does not or cannot say.
fn confirmation(f: &Implausible, sigma: Option<&[f64]>, assist: Option<&AssistParams>) -> Option<(f64, f64, f64)> {
    let a = assist?;
    let (sa, si) = (a.sigma[f.index], sigma.map_or(0.0, |s| s[f.index]));
    if !(sa.is_finite() && si.is_finite()) {
        return None;
    }
    let av = a.params.to_vector()[f.index];
    let kind = ParamKind::ALL[f.index % PER_CHAIN];
    let d = if kind.is_angle() { wrap_pi(f.value - av) } else { f.value - av }.abs();
    let combined = sa.hypot(si);
    (d <= CONFIRM_K * combined).then_some((av, d, combined))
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
        let text = wording::implausible(j, v[j], dev, limit, &absorbed_from, held, assist);
        out.push(Implausible { index: j, value: v[j], nominal: v0[j], limit, absorbed_from, text });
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
    use crate::model::param_index;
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
        // docs/model.md#structural-facts: each chain rank 4 at one orientation (12 of 21); 18 with three.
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
            // The null direction of docs/model.md#structural-facts: beta_i +1 with A_i shifted by
            // l3 (sin gamma, -cos gamma)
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
        let nominal_assist = AssistParams::independent(p, crate::model::ParamVector::repeat(1e-3));
        let r = analyse("test", &h, &bad, &p, None, Some(&nominal_assist), &[]);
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
        let r = analyse("test", &h, &bad, &p, None, Some(&nominal_assist), &held);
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

    /// A value far off nominal that the assistant points measured as well is no check: the
    /// limit assumes the design frame, the assistant measures the stage in the world frame.
    /// Its uncertainty decides: the same value 3 sigma further away is a check again.
    #[test]
    fn a_value_far_off_nominal_that_the_assistant_measured_too_is_no_check() {
        let p = Params::nominal();
        let j = param_index(0, ParamKind::Xa);
        let mut off = p;
        off.chains[0].xa += 1.031;
        let h = plan_model(&p, &plan_obs(&[THETA0_DEG]), &PoseSigma::tracker_um(10.0, 28.0)).unwrap();
        let sigma = crate::model::ParamVector::repeat(0.001);
        let mut measured = off;
        measured.chains[0].xa += 0.0016;
        let agrees = AssistParams::independent(measured, sigma);
        let r = analyse("t", &h, &off, &p, None, Some(&agrees), &[]);
        assert!(r.implausible.is_empty(), "{:?}", r.implausible);
        assert_eq!(r.confirmed.len(), 1, "{:?}", r.confirmed);
        let c = &r.confirmed[0];
        assert!(c.starts_with("xa_1 = ") && c.contains("1.031 mm off nominal"), "{c}");
        assert!(c.contains("1.6 um apart") && c.contains("no check"), "{c}");
        // 1.6 um apart with a 0.1 um uncertainty is beyond 3 combined sigma: the check stands.
        let precise = AssistParams::independent(measured, crate::model::ParamVector::repeat(1e-4));
        let r = analyse("t", &h, &off, &p, None, Some(&precise), &[]);
        assert_eq!(r.implausible.iter().map(|f| f.index).collect::<Vec<_>>(), vec![j]);
        assert!(r.confirmed.is_empty());
        // Not measured by the assistant (infinite sigma): no confirmation either.
        let mut unmeasured = agrees.clone();
        unmeasured.sigma[j] = f64::INFINITY;
        assert_eq!(analyse("t", &h, &off, &p, None, Some(&unmeasured), &[]).implausible.len(), 1);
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
