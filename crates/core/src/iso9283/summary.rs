//! A test's rows from its readings: AP, RP, reversal and drift per pose, the overall row, the clouds.

use super::scatter::{Scatter, arcsec, iso_rp_um, scatter, side_index};
use super::statistics::{rp_of_covariance, rp_of_isotropic, rp_of_trace_worst_shape, stage_variance};
use super::types::{Iso9283Summary, IsoReading, IsoRow};
use crate::identify::PoseSigma;
use crate::measure::approach::Approach;

/// The stage's RP from a within-side scatter, the tracker's per-axis variance `t2` (mm^2) and
/// theta variance `t2_theta` (rad^2) taken out: (rp um, resolved, bound um, rp arcsec,
/// resolved, bound arcsec), resolved over a `family` of poses.
pub(super) fn stage_rp(s: &Scatter, t2: f64, t2_theta: f64, family: usize) -> (f64, bool, f64, f64, bool, f64) {
    if s.dof == 0 {
        return (0.0, false, 0.0, 0.0, false, 0.0);
    }
    let k = s.dof as f64;
    let c = s.cov_sum.map(|row| row.map(|v| v / k));
    // Position: the trace of the sum of squares, k x trace(Sigma) on average, is chi-square
    // with Satterthwaite's dof k (trace Sigma)^2 / trace(Sigma^2), from k (along a line) to 2k.
    let trace = c[0][0] + c[1][1];
    let trace_sq = c[0][0] * c[0][0] + c[1][1] * c[1][1] + 2.0 * c[0][1] * c[0][1];
    let nu = if trace_sq > 0.0 { (k * trace * trace / trace_sq).clamp(k, 2.0 * k) } else { 2.0 * k };
    let ss = trace * k;
    // Per axis: ss / (k / nu x 2) has expectation nu x (stage + tracker) per axis.
    let scale = nu / (2.0 * k);
    let (_, resolved, bound) = stage_variance(ss * scale, nu, t2, family);
    let stage = [[c[0][0] - t2, c[0][1]], [c[1][0], c[1][1] - t2]];
    let rp = rp_of_covariance(stage) * 1e3;
    let bound_um = (rp_of_trace_worst_shape(2.0 * bound) * 1e3).max(rp);
    // Orientation: theta's sum of squares is chi-square with k dof exactly.
    let (est_t, resolved_t, bound_t) = stage_variance(s.theta_ss, k, t2_theta, family);
    (rp, resolved, bound_um, arcsec(3.0 * est_t.sqrt()), resolved_t, arcsec(3.0 * bound_t.sqrt()))
}

/// The drift of a pose's readings over the test, in reading order (cycle by cycle): the
/// common slope of x, y, theta over the cycle index, each side about its own mean, and its
/// standard error from the larger of the tracker's variance and the residual scatter: ((um
/// magnitude over the cycles spanned, se um), (arcsec signed, se arcsec)). `None` under 3
/// readings a side. Last, the slope per reading (mm, mm, rad).
type Drift = ((f64, f64), (f64, f64), [f64; 3]);
pub(super) fn drift(errors: &[(Approach, [f64; 3])], t2: f64, t2t: f64) -> Option<Drift> {
    let mut by_side: [Vec<(f64, [f64; 3])>; 2] = [Vec::new(), Vec::new()];
    for (i, (a, e)) in errors.iter().enumerate() {
        by_side[side_index(*a)].push((i as f64, *e));
    }
    if by_side.iter().any(|v| !v.is_empty() && v.len() < 3) || errors.len() < 3 {
        return None;
    }
    let (mut sxx, mut sxy) = (0.0, [0.0; 3]);
    for side in by_side.iter().filter(|v| !v.is_empty()) {
        let n = side.len() as f64;
        let cm = side.iter().map(|(c, _)| c).sum::<f64>() / n;
        let em: [f64; 3] = std::array::from_fn(|k| side.iter().map(|(_, e)| e[k]).sum::<f64>() / n);
        for (c, e) in side {
            sxx += (c - cm) * (c - cm);
            for k in 0..3 {
                sxy[k] += (c - cm) * (e[k] - em[k]);
            }
        }
    }
    if sxx <= 0.0 {
        return None;
    }
    let b = sxy.map(|v| v / sxx);
    // Residual variance about the fitted lines, dof n - sides - 1.
    let mut rss = [0.0; 3];
    for side in by_side.iter().filter(|v| !v.is_empty()) {
        let n = side.len() as f64;
        let cm = side.iter().map(|(c, _)| c).sum::<f64>() / n;
        let em: [f64; 3] = std::array::from_fn(|k| side.iter().map(|(_, e)| e[k]).sum::<f64>() / n);
        for (c, e) in side {
            for k in 0..3 {
                rss[k] += (e[k] - em[k] - b[k] * (c - cm)).powi(2);
            }
        }
    }
    let sides = by_side.iter().filter(|v| !v.is_empty()).count();
    let dof = (errors.len() - sides - 1).max(1) as f64;
    // Cycles spanned: readings of one pose are one a cycle.
    let span = (errors.len() - 1) as f64;
    let var_xy = (0.5 * (rss[0] + rss[1]) / dof).max(t2);
    let var_t = (rss[2] / dof).max(t2t);
    let um = (b[0].hypot(b[1]) * span * 1e3, (2.0 * var_xy / sxx).sqrt() * span * 1e3);
    let arc = (arcsec(b[2] * span), arcsec((var_t / sxx).sqrt() * span));
    Some((um, arc, b))
}

/// The tracker's variance of one reading (per axis mm^2, theta rad^2), averaged over the
/// readings: a reading fitted from the mean of n tracker readings carries sigma^2 / n.
pub(super) fn tracker_variance(readings: &[&IsoReading], sigma: &PoseSigma) -> (f64, f64) {
    let n = readings.len().max(1) as f64;
    let inv: f64 = readings.iter().map(|r| 1.0 / r.tracker_readings.max(1) as f64).sum::<f64>() / n;
    (sigma.xy_mm * sigma.xy_mm * inv, sigma.theta_rad * sigma.theta_rad * inv)
}

/// Fill a row's tracker shares of RP and the stage's own RP from a within-side scatter, with
/// the tracker's variances `t2`, `t2t` of one reading.
pub(super) fn set_repeatability(row: &mut IsoRow, sc: &Scatter, t2: f64, t2t: f64, family: usize) {
    let (rp_s, res, bound, rp_st, res_t, bound_t) = stage_rp(sc, t2, t2t, family);
    row.rp_tracker_um = rp_of_isotropic(t2.sqrt()) * 1e3;
    row.rp_tracker_arcsec = arcsec(3.0 * t2t.sqrt());
    row.rp_stage_um = rp_s;
    row.rp_stage_arcsec = rp_st;
    row.rp_stage_resolved = res;
    row.rp_stage_bound_um = bound;
    row.rp_stage_arcsec_resolved = res_t;
    row.rp_stage_bound_arcsec = bound_t;
    row.rp_stage_dof = sc.dof;
}

/// The figures of the readings of one pose (errors measured - command, mm and rad), with the
/// tracker's variances `t2`, `t2t` of one reading, one of a test of `family` poses.
pub(super) fn pose_row(
    label: String,
    target: &crate::model::Pose,
    errors: &[(Approach, [f64; 3])],
    (t2, t2t): (f64, f64),
    family: usize,
) -> IsoRow {
    let n = errors.len().max(1) as f64;
    let mean: [f64; 3] = std::array::from_fn(|k| errors.iter().map(|(_, e)| e[k]).sum::<f64>() / n);
    let mut sc = Scatter::default();
    let sides = scatter(errors, &mut sc);
    let theta_sd = if sc.dof > 0 { (sc.theta_ss / sc.dof as f64).sqrt() } else { 0.0 };
    let both = sides[0].n > 0 && sides[1].n > 0;
    let (b, a) = (sides[0].mean(), sides[1].mean());
    let inv_n = 1.0 / sides[0].n.max(1) as f64 + 1.0 / sides[1].n.max(1) as f64;
    let drift = drift(errors, t2, t2t);
    // The stage's own scatter is about each side's trend: a drift is not repeatability.
    let mut own = Scatter::default();
    match &drift {
        Some((_, _, slope)) => {
            let detrended: Vec<(Approach, [f64; 3])> = errors
                .iter()
                .enumerate()
                .map(|(i, (a, e))| (*a, std::array::from_fn(|k| e[k] - slope[k] * i as f64)))
                .collect();
            scatter(&detrended, &mut own);
            own.dof = own.dof.saturating_sub(1);
        }
        None => own = sc.clone(),
    }
    let own_var = |ss: f64| if own.dof > 0 { ss / own.dof as f64 } else { 0.0 };
    let xy_var = own_var(0.5 * (own.cov_sum[0][0] + own.cov_sum[1][1]));
    let theta_var = own_var(own.theta_ss);
    let mut row = IsoRow {
        label,
        target_x_mm: target.x,
        target_y_mm: target.y,
        target_theta_deg: target.theta_deg(),
        readings: errors.len(),
        ap_um: mean[0].hypot(mean[1]) * 1e3,
        ap_dx_um: mean[0] * 1e3,
        ap_dy_um: mean[1] * 1e3,
        ap_arcsec: arcsec(mean[2]),
        ap_tracker_um: (2.0 * t2 / n).sqrt() * 1e3,
        ap_tracker_arcsec: arcsec((t2t / n).sqrt()),
        ap_se_um: sc.barycentre_se_mm(n) * 1e3,
        ap_se_arcsec: arcsec(theta_sd / n.sqrt()),
        rp_um: iso_rp_um(&sc.l),
        rp_arcsec: arcsec(3.0 * theta_sd),
        reversal_um: both.then(|| (b[0] - a[0]).hypot(b[1] - a[1]) * 1e3),
        reversal_arcsec: both.then(|| arcsec(b[2] - a[2])),
        reversal_tracker_um: both.then(|| (2.0 * t2 * inv_n).sqrt() * 1e3),
        reversal_tracker_arcsec: both.then(|| arcsec((t2t * inv_n).sqrt())),
        reversal_se_um: both.then(|| (2.0 * xy_var.max(t2) * inv_n).sqrt() * 1e3),
        reversal_se_arcsec: both.then(|| arcsec((theta_var.max(t2t) * inv_n).sqrt())),
        drift_um: drift.map(|d| d.0.0),
        drift_se_um: drift.map(|d| d.0.1),
        drift_arcsec: drift.map(|d| d.1.0),
        drift_se_arcsec: drift.map(|d| d.1.1),
        ..IsoRow::default()
    };
    set_repeatability(&mut row, &own, t2, t2t, family);
    row
}

/// The ISO 9283 figures of a test's readings, with `sigma` the noise of one reading. `None`
/// without readings.
pub fn summarize(
    plan: &str,
    commanded_with: &str,
    readings: &[IsoReading],
    sigma: &PoseSigma,
) -> Option<Iso9283Summary> {
    let mut poses: Vec<usize> = readings.iter().map(|r| r.pose).collect();
    poses.sort_unstable();
    poses.dedup();
    if poses.is_empty() {
        return None;
    }
    let mut rows = Vec::with_capacity(poses.len());
    for &p in &poses {
        let of_pose: Vec<&IsoReading> = readings.iter().filter(|r| r.pose == p).collect();
        let errors: Vec<(Approach, [f64; 3])> = of_pose.iter().map(|r| (r.approach, r.obs.error())).collect();
        let (t2, t2t) = tracker_variance(&of_pose, sigma);
        rows.push(pose_row(format!("P{}", p + 1), &of_pose[0].obs.target, &errors, (t2, t2t), poses.len()));
    }
    let worst = |f: &dyn Fn(&IsoRow) -> f64| rows.iter().map(f).fold(0.0f64, f64::max);
    let worst_opt = |f: &dyn Fn(&IsoRow) -> Option<f64>| {
        rows.iter().filter_map(f).fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.max(v))))
    };
    let at_worst_ap = rows.iter().max_by(|a, b| a.ap_um.total_cmp(&b.ap_um)).expect("a pose");
    let all: Vec<&IsoReading> = readings.iter().collect();
    let (t2, t2t) = tracker_variance(&all, sigma);
    let mut overall = IsoRow {
        label: "all".into(),
        target_x_mm: 0.0,
        target_y_mm: 0.0,
        target_theta_deg: at_worst_ap.target_theta_deg,
        readings: readings.len(),
        ap_um: at_worst_ap.ap_um,
        ap_dx_um: at_worst_ap.ap_dx_um,
        ap_dy_um: at_worst_ap.ap_dy_um,
        ap_arcsec: rows.iter().map(|r| r.ap_arcsec).fold(0.0f64, |m, v| if v.abs() > m.abs() { v } else { m }),
        ap_tracker_um: at_worst_ap.ap_tracker_um,
        ap_tracker_arcsec: at_worst_ap.ap_tracker_arcsec,
        ap_se_um: at_worst_ap.ap_se_um,
        ap_se_arcsec: at_worst_ap.ap_se_arcsec,
        rp_um: worst(&|r| r.rp_um),
        rp_arcsec: worst(&|r| r.rp_arcsec),
        reversal_tracker_um: worst_opt(&|r| r.reversal_tracker_um),
        reversal_tracker_arcsec: worst_opt(&|r| r.reversal_tracker_arcsec),
        ..IsoRow::default()
    };
    // The stage's repeatability, reversal and drift: the worst pose's (a pooled figure would
    // be tighter than the poses allow when they differ), each value with its own pose's error.
    let o = &mut overall;
    o.rp_tracker_um = worst(&|r| r.rp_tracker_um);
    o.rp_tracker_arcsec = worst(&|r| r.rp_tracker_arcsec);
    o.rp_stage_dof = rows.iter().map(|r| r.rp_stage_dof).min().unwrap_or(0);
    o.rp_stage_resolved = rows.iter().any(|r| r.rp_stage_resolved);
    o.rp_stage_um = worst(&|r| if r.rp_stage_resolved { r.rp_stage_um } else { 0.0 });
    o.rp_stage_bound_um = worst(&|r| r.rp_stage_bound_um);
    o.rp_stage_arcsec_resolved = rows.iter().any(|r| r.rp_stage_arcsec_resolved);
    o.rp_stage_arcsec = worst(&|r| if r.rp_stage_arcsec_resolved { r.rp_stage_arcsec } else { 0.0 });
    o.rp_stage_bound_arcsec = worst(&|r| r.rp_stage_bound_arcsec);
    // Position's reversal and drift differ in direction from pose to pose (magnitudes: no
    // mean); orientation's are one rotation (signed: their mean too).
    (o.reversal_um, o.reversal_se_um) = most_significant(&rows, false, |r| (r.reversal_um, r.reversal_se_um));
    (o.reversal_arcsec, o.reversal_se_arcsec) =
        most_significant(&rows, true, |r| (r.reversal_arcsec, r.reversal_se_arcsec));
    (o.drift_um, o.drift_se_um) = most_significant(&rows, false, |r| (r.drift_um, r.drift_se_um));
    (o.drift_arcsec, o.drift_se_arcsec) = most_significant(&rows, true, |r| (r.drift_arcsec, r.drift_se_arcsec));
    Some(Iso9283Summary {
        plan: plan.to_string(),
        commanded_with: commanded_with.to_string(),
        reading_sigma_um: t2.sqrt() * 1e3,
        reading_sigma_arcsec: arcsec(t2t.sqrt()),
        poses: rows,
        overall,
    })
}

/// The value and standard error where the value stands out most (|value| / se): of one pose,
/// or, with `mean`, of the mean over the poses too (an effect common to every pose, such as
/// the rotation an equal reversal on every joint gives, shows in the mean sqrt(P) x sooner).
pub(super) fn most_significant(
    rows: &[IsoRow],
    mean: bool,
    f: impl Fn(&IsoRow) -> (Option<f64>, Option<f64>),
) -> (Option<f64>, Option<f64>) {
    let mut all: Vec<(f64, f64)> = rows
        .iter()
        .filter_map(|r| match f(r) {
            (Some(v), Some(u)) => Some((v, u)),
            _ => None,
        })
        .collect();
    if mean && all.len() == rows.len() && all.len() > 1 {
        let n = all.len() as f64;
        let v = all.iter().map(|a| a.0).sum::<f64>() / n;
        let u = all.iter().map(|a| a.1 * a.1).sum::<f64>().sqrt() / n;
        all.push((v, u));
    }
    all.into_iter()
        .max_by(|a, b| (a.0.abs() / a.1.max(1e-300)).total_cmp(&(b.0.abs() / b.1.max(1e-300))))
        .map_or((None, None), |(v, u)| (Some(v), Some(u)))
}

/// One pose's cloud of readings around its command, for a picture: (dx, dy) in um per
/// reading, with its side, and the barycentre.
#[derive(Debug, Clone, PartialEq)]
pub struct Cloud {
    pub label: String,
    pub points_um: Vec<(f64, f64, Approach)>,
    pub barycentre_um: (f64, f64),
}

/// The clouds of every pose, in pose order.
pub fn clouds(readings: &[IsoReading]) -> Vec<Cloud> {
    let mut poses: Vec<usize> = readings.iter().map(|r| r.pose).collect();
    poses.sort_unstable();
    poses.dedup();
    poses
        .into_iter()
        .map(|p| {
            let pts: Vec<(f64, f64, Approach)> = readings
                .iter()
                .filter(|r| r.pose == p)
                .map(|r| {
                    let e = r.obs.error();
                    (e[0] * 1e3, e[1] * 1e3, r.approach)
                })
                .collect();
            let n = pts.len().max(1) as f64;
            let b = (pts.iter().map(|p| p.0).sum::<f64>() / n, pts.iter().map(|p| p.1).sum::<f64>() / n);
            Cloud { label: format!("P{}", p + 1), points_um: pts, barycentre_um: b }
        })
        .collect()
}
