//! Which parameter a check's shift points at: the barycentres' errors at the test poses
//! against the error model's columns (J = J1^-1 J2 of docs/model.md, at each pose commanded
//! with the checked parameters), one candidate change at a time (each chain's joint offset,
//! angles and lengths, and every linkage together as a drift grows them), weighed by the
//! barycentres' uncertainties; the candidate explaining most of the shift is named.

use super::schema::PointsAt;
use crate::iso9283::{Iso9283Summary, IsoRow};
use crate::model::{ParamKind, Params, Pose, PoseModel, param_index, param_label};

/// Candidate kinds, with their words.
const KINDS: [(ParamKind, &str); 5] = [
    (ParamKind::D0, "joint offset"),
    (ParamKind::Alpha, "guide angle"),
    (ParamKind::Beta, "platform angle"),
    (ParamKind::L2, "linkage length"),
    (ParamKind::L3, "platform length"),
];

/// Explanations within this share of the best are alike (the poses cannot tell them apart).
pub const ALIKE: f64 = 0.01;

/// The best single explanation of the shift, with the runner-up named; `None` when the
/// error model cannot be had at the poses or there is no shift.
pub fn points_at(
    p: &Params,
    iso: &Iso9283Summary,
    u_xy_um: impl Fn(&IsoRow) -> f64,
    u_th_arcsec: impl Fn(&IsoRow) -> f64,
) -> Option<PointsAt> {
    // Weighted shift s and weighted columns of J, three rows a pose (mm, mm, rad).
    let mut s = Vec::new();
    let mut rows: Vec<[f64; 21]> = Vec::new();
    for r in &iso.poses {
        let target = Pose::from_deg(r.target_x_mm, r.target_y_mm, r.target_theta_deg);
        let j = PoseModel::at(p, &target).ok()?.error_jacobian()?;
        let (uxy, uth) = (u_xy_um(r) * 1e-3, (u_th_arcsec(r) / 3600.0).to_radians());
        if !(uxy > 0.0 && uth > 0.0) {
            return None;
        }
        let e = [r.ap_dx_um * 1e-3, r.ap_dy_um * 1e-3, (r.ap_arcsec / 3600.0).to_radians()];
        for (a, w) in [(0, uxy), (1, uxy), (2, uth)] {
            s.push(e[a] / w);
            rows.push(std::array::from_fn(|c| j[(a, c)] / w));
        }
    }
    let ss: f64 = s.iter().map(|v| v * v).sum();
    if ss.is_nan() || ss <= 0.0 {
        return None;
    }
    // (label, kind words, chain 1-based or 0, is angle, column)
    let mut candidates: Vec<(String, &str, usize, bool, Vec<f64>)> = Vec::new();
    for chain in 0..3 {
        for (k, words) in KINDS {
            let j = param_index(chain, k);
            candidates.push((param_label(j), words, chain + 1, k.is_angle(), rows.iter().map(|r| r[j]).collect()));
        }
    }
    let all_l2: Vec<f64> = rows.iter().map(|r| (0..3).map(|c| r[param_index(c, ParamKind::L2)]).sum()).collect();
    candidates.push(("l2_all".into(), "linkage length", 0, false, all_l2));
    let mut fits: Vec<(f64, f64, f64, usize)> = candidates
        .iter()
        .enumerate()
        .filter_map(|(i, (_, _, _, _, c))| {
            let cc: f64 = c.iter().map(|v| v * v).sum();
            if cc.is_nan() || cc <= 0.0 {
                return None;
            }
            let cs: f64 = c.iter().zip(&s).map(|(a, b)| a * b).sum();
            Some((cs * cs / cc / ss, cs / cc, 1.0 / cc.sqrt(), i))
        })
        .collect();
    fits.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.3.cmp(&b.3)));
    let best = fits.first()?.0;
    // Candidates the test poses cannot tell apart (within 1 % of the best): named together,
    // the likelier event first (a joint offset slips, then an angle, then a length changes:
    // the order of KINDS).
    let alike: Vec<(f64, f64, f64, usize)> = fits.iter().copied().filter(|f| f.0 >= best - ALIKE).collect();
    let &(explained, change, u, i) = alike.iter().min_by_key(|f| f.3)?;
    let (label, kind, chain, angle, _) = &candidates[i];
    let others: Vec<String> = alike.iter().filter(|f| f.3 != i).map(|f| candidates[f.3].0.clone()).collect();
    let (scale, unit) = if *angle { (1.0f64.to_degrees() * 3600.0, "arcsec") } else { (1e3, "um") };
    let next = fits
        .iter()
        .find(|f| f.0 < best - ALIKE)
        .map_or(String::new(), |n| format!("{}: explains {:.2}", candidates[n.3].0, n.0.clamp(0.0, 1.0)));
    Some(PointsAt {
        param: label.clone(),
        kind: kind.to_string(),
        chain: *chain,
        change: change * scale,
        change_u: u * scale,
        unit: unit.to_string(),
        explained: explained.clamp(0.0, 1.0),
        alike: others,
        next,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::iso9283::IsoRow;
    use crate::measure::iso9283::IsoPlan;
    use crate::model::inverse;
    use crate::sim::later::{Knock, KnockKind};

    /// The rows of a noise-free check of stage `truth` commanded with `p` at the test poses.
    fn rows_of(p: &Params, truth: &Params) -> Iso9283Summary {
        let poses = IsoPlan::default().test_poses(10.0, 60.0);
        let rows = poses
            .iter()
            .enumerate()
            .map(|(k, t)| {
                let q = inverse(p, t).unwrap();
                let x = crate::model::forward_robust(truth, &q, t).unwrap();
                let e = x.minus(t);
                IsoRow {
                    label: format!("P{}", k + 1),
                    target_x_mm: t.x,
                    target_y_mm: t.y,
                    target_theta_deg: t.theta_deg(),
                    readings: 10,
                    ap_dx_um: e[0] * 1e3,
                    ap_dy_um: e[1] * 1e3,
                    ap_um: e[0].hypot(e[1]) * 1e3,
                    ap_arcsec: e[2].to_degrees() * 3600.0,
                    ..IsoRow::default()
                }
            })
            .collect();
        Iso9283Summary {
            plan: "5x10".into(),
            commanded_with: "x".into(),
            reading_sigma_um: 5.0,
            reading_sigma_arcsec: 40.0,
            poses: rows,
            overall: IsoRow::default(),
        }
    }

    #[test]
    fn a_knocked_joint_offset_is_named_with_its_chain_and_size() {
        let p = Params::nominal();
        for chain in 1..=3 {
            let k = Knock { kind: KnockKind::JointOffset, chain, amount: 20.0 };
            let iso = rows_of(&p, &k.apply(&p));
            let at = points_at(&p, &iso, |_| 1.5, |_| 13.0).unwrap();
            assert_eq!(at.param, format!("d0_{chain}"), "{at:?}");
            assert!(at.alike.iter().all(|a| a.ends_with(&chain.to_string())), "{at:?}");
            assert_eq!(at.kind, "joint offset");
            assert!((at.change - 20.0).abs() < 0.5 && at.explained > 0.99, "{at:?}");
        }
        let l = Knock { kind: KnockKind::Length, chain: 2, amount: 15.0 };
        let at = points_at(&p, &rows_of(&p, &l.apply(&p)), |_| 1.5, |_| 13.0).unwrap();
        assert_eq!(at.param, "l2_2", "{at:?}");
        let a = Knock { kind: KnockKind::Angle, chain: 3, amount: 60.0 };
        let at = points_at(&p, &rows_of(&p, &a.apply(&p)), |_| 1.5, |_| 13.0).unwrap();
        assert_eq!((at.param.as_str(), at.unit.as_str()), ("alpha_3", "arcsec"), "{at:?}");
        assert!((at.change - 60.0).abs() < 2.0, "{at:?}");
    }
}
