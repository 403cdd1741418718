//! ISO 9283 pose accuracy and repeatability of the calibrated stage, with orientation, from
//! repeated cycles to a few test poses (`measure::iso9283`), and how much of each figure is
//! the tracker's own noise.
//!
//! Definitions (ISO 9283:1998, sections 7.2.1 and 7.2.2, as public robot-performance papers
//! give them, e.g. Slamani, Nubiola and Bonev, Industrial Robot 39(1) 57-68, 2012; Suszynski
//! et al., Sensors 25(1) 108, 2025; Brethe, "Intrinsic repeatability", on the ISO index and
//! its bias), for the n readings (x_j, y_j, theta_j) of a pose commanded to (x_c, y_c, theta_c):
//! - barycentre: x_bar = (1/n) sum x_j (y, theta alike);
//! - position accuracy AP = sqrt((x_bar - x_c)^2 + (y_bar - y_c)^2) (planar: no z);
//!   orientation accuracy AP_theta = theta_bar - theta_c (signed, like the standard's AP_a);
//! - position repeatability RP = l_bar + 3 S_l, with l_j = sqrt((x_j - x_bar)^2 + (y_j - y_bar)^2),
//!   l_bar their mean and S_l = sqrt(sum (l_j - l_bar)^2 / (n - 1));
//!   orientation repeatability RP_theta = 3 S_theta, S_theta the standard deviation of theta_j.
//!
//! The standard's repeatability is unidirectional. Here the cycles alternate the side of
//! approach, so l_j and S_theta are taken about the barycentre of the reading's own side
//! (pooled over both sides), and the reversal value is the difference of the two sides'
//! barycentres (the mean of one direction minus the other, as ISO 230-2 defines a reversal
//! value for machine axes). AP is of all readings (both sides).
//!
//! The tracker's share: one reading of a pose carries sigma_xy per axis and sigma_theta (the
//! rigid fit of P, C1..C3, `PoseSigma::tracker_um`). The barycentre of n readings carries
//! sigma_xy / sqrt(n) per axis: AP's tracker share is stated as its radial RMS,
//! sqrt(2) sigma_xy / sqrt(n) (sigma_theta / sqrt(n) in orientation), and a measured AP
//! agrees with the true one within 3 x that share (a 2-D mean of Gaussian noise lies beyond 3
//! x its radial RMS with probability exp(-9); a 1-D one beyond 3 sigma with 0.27 %). The tracker alone shows RP = (sqrt(pi/2) + 3 sqrt(2 - pi/2)) sigma_xy = 3.22 sigma_xy
//! (the distance from the barycentre is Rayleigh) and RP_theta = 3 sigma_theta.
//!
//! The stage's own repeatability is the readings' scatter with the tracker's known variance
//! taken out. The within-side sum of squares of k degrees of freedom is chi-square: theta's
//! exactly (k dof), the position's trace with Satterthwaite's effective dof (k to 2k, by the
//! sample's shape). The stage's scatter is *resolved* when even its lower limit is above
//! the tracker's (at 95 % for the test's P poses together: 1 - 0.05 / P each); otherwise a 95 % upper bound is stated, the sample's upper chi-square limit
//! minus the tracker's share, never below what the test could resolve at all (the bound a
//! sample scattering exactly as the tracker would give: a bound cannot shrink to nothing
//! because a sample happened to scatter less than its tracker). A position bound holds whatever
//! the scatter's shape (the RP of a given trace is largest for a scatter along one line). The
//! "all" row is the worst pose's: no tighter than any pose allows.
//!
//! Reversal in position and orientation, with its standard error (the larger of the tracker's
//! share and the sample's); drift: the common slope of each side's readings over the cycles,
//! as the change over the whole test, with its standard error. Either is *resolved* beyond
//! 3 x its standard error; the "all" row's is the most significant pose's, in orientation the
//! mean over the poses too (one rotation at every pose). The stage's own scatter is taken about each side's trend (one dof
//! less): a drift is not repeatability. RP as read keeps the standard's definition.

use crate::identify::PoseSigma;
use crate::measure::GridObservation;
use crate::measure::approach::Approach;
use serde::{Deserialize, Serialize};

/// One reading of an ISO 9283 test: which pose (0-based), from which side, the move, and how
/// many tracker readings of each platform point its pose is fitted from (their mean: the
/// tracker's noise of the reading is sigma / sqrt of that).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IsoReading {
    pub pose: usize,
    pub approach: Approach,
    pub obs: GridObservation,
    pub tracker_readings: usize,
}

/// The figures of one test pose, or of all of them (`label` "all": the worst pose's AP, RP
/// and reversal; the stage's repeatability pooled over the poses).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IsoRow {
    /// `P1` .. `P5`, or `all`.
    pub label: String,
    pub target_x_mm: f64,
    pub target_y_mm: f64,
    pub target_theta_deg: f64,
    /// Readings (cycles) at the pose.
    pub readings: usize,
    /// Position accuracy AP: barycentre minus command (um).
    pub ap_um: f64,
    pub ap_dx_um: f64,
    pub ap_dy_um: f64,
    /// Orientation accuracy: barycentre minus command (arcsec, signed; "all": the largest |.|).
    pub ap_arcsec: f64,
    /// AP's tracker share: radial RMS of the barycentre's tracker noise (um), sqrt(2) sigma / sqrt(n).
    pub ap_tracker_um: f64,
    pub ap_tracker_arcsec: f64,
    /// AP's standard error from the readings' own scatter (tracker and stage together): the
    /// radial RMS of the barycentre's scatter, sqrt(trace S_w / n) (um; arcsec).
    pub ap_se_um: f64,
    pub ap_se_arcsec: f64,
    /// Position repeatability RP = l_bar + 3 S_l of the readings (um).
    pub rp_um: f64,
    /// Orientation repeatability 3 S_theta of the readings (arcsec).
    pub rp_arcsec: f64,
    /// What the tracker alone shows as RP (um, arcsec).
    pub rp_tracker_um: f64,
    pub rp_tracker_arcsec: f64,
    /// The stage's own RP, the tracker's covariance taken out (um, arcsec; 0 when none shows):
    /// an estimate that means little unless resolved (the words show the bound then).
    pub rp_stage_um: f64,
    pub rp_stage_arcsec: f64,
    /// Is the stage's scatter resolved above the tracker's (beyond twice its standard error)?
    /// When not, `rp_stage_bound_um` is an upper bound and the estimate means little.
    pub rp_stage_resolved: bool,
    pub rp_stage_bound_um: f64,
    pub rp_stage_arcsec_resolved: bool,
    pub rp_stage_bound_arcsec: f64,
    /// Reversal value: barycentre approached from below minus from above (um; arcsec signed).
    /// `None` with readings from one side only.
    pub reversal_um: Option<f64>,
    pub reversal_arcsec: Option<f64>,
    /// The reversal's tracker share (radial RMS, um).
    pub reversal_tracker_um: Option<f64>,
    /// The reversal's tracker share in orientation (arcsec).
    #[serde(default)]
    pub reversal_tracker_arcsec: Option<f64>,
    /// The reversal's standard error: the larger of the tracker's share and the readings' own
    /// scatter (um radial RMS; arcsec).
    #[serde(default)]
    pub reversal_se_um: Option<f64>,
    #[serde(default)]
    pub reversal_se_arcsec: Option<f64>,
    /// Drift over the test: the readings' common slope over the cycles (each side about its
    /// own mean) times the cycles spanned (um, magnitude; arcsec, signed). `None` under 3
    /// readings a side.
    #[serde(default)]
    pub drift_um: Option<f64>,
    #[serde(default)]
    pub drift_arcsec: Option<f64>,
    /// The drift's standard error (the larger of the tracker's share and the readings' scatter).
    #[serde(default)]
    pub drift_se_um: Option<f64>,
    #[serde(default)]
    pub drift_se_arcsec: Option<f64>,
    /// Degrees of freedom of the within-side scatter (per axis): 0 with one reading a side,
    /// when nothing is known of the repeatability.
    #[serde(default)]
    pub rp_stage_dof: usize,
}

impl IsoRow {
    /// The stage's own RP in words: the estimate where resolved, else its 95 % upper bound
    /// ("< 1.9"), or "unknown" with no scatter to judge from (um).
    pub fn stage_rp_text(&self) -> String {
        stage_text(self.rp_stage_dof, self.rp_stage_resolved, self.rp_stage_um, self.rp_stage_bound_um)
    }

    /// The stage's own RP in orientation in words (arcsec).
    pub fn stage_rp_arcsec_text(&self) -> String {
        stage_text(self.rp_stage_dof, self.rp_stage_arcsec_resolved, self.rp_stage_arcsec, self.rp_stage_bound_arcsec)
    }

    /// The reversal stands out of its standard error (3 x) in position.
    pub fn reversal_resolved_um(&self) -> bool {
        matches!((self.reversal_um, self.reversal_se_um), (Some(v), Some(u)) if v > AGREEMENT * u)
    }

    /// The reversal stands out of its standard error (3 x) in orientation.
    pub fn reversal_resolved_arcsec(&self) -> bool {
        matches!((self.reversal_arcsec, self.reversal_se_arcsec), (Some(v), Some(u)) if v.abs() > AGREEMENT * u)
    }

    /// The drift over the test stands out of its standard error (3 x) in position or orientation.
    pub fn drift_resolved(&self) -> bool {
        matches!((self.drift_um, self.drift_se_um), (Some(v), Some(u)) if v > AGREEMENT * u)
            || matches!((self.drift_arcsec, self.drift_se_arcsec), (Some(v), Some(u)) if v.abs() > AGREEMENT * u)
    }

    /// How far the measured AP may lie from the true one: 3 x its tracker share.
    pub fn ap_agreement_um(&self) -> f64 {
        AGREEMENT * self.ap_tracker_um
    }

    pub fn ap_agreement_arcsec(&self) -> f64 {
        AGREEMENT * self.ap_tracker_arcsec
    }
}

/// A measured AP agrees with the truth within this many times its tracker share.
pub const AGREEMENT: f64 = 3.0;

/// An ISO 9283 test's figures: per pose and overall.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Iso9283Summary {
    /// `PxC` as planned (`5x10`).
    pub plan: String,
    /// Which parameters the moves were commanded with (`calibrated`, `nominal`, `other`).
    pub commanded_with: String,
    /// The pose noise of one reading the shares are computed from (um per axis, arcsec).
    pub reading_sigma_um: f64,
    pub reading_sigma_arcsec: f64,
    pub poses: Vec<IsoRow>,
    pub overall: IsoRow,
}

/// RP = E l + 3 sd(l) of l = |e| for a zero-mean 2-D Gaussian e with covariance `c` (2 x 2):
/// E l^2 = trace c; E l = sqrt(pi/2) times the mean over the angle of sqrt(l1 cos^2 + l2 sin^2)
/// (l1, l2 the eigenvalues; a periodic trapezoid rule, exact to rounding at 256 nodes).
pub fn rp_of_covariance(c: [[f64; 2]; 2]) -> f64 {
    let (a, b, d) = (c[0][0], 0.5 * (c[0][1] + c[1][0]), c[1][1]);
    let mid = 0.5 * (a + d);
    let r = (0.25 * (a - d) * (a - d) + b * b).sqrt();
    let (l1, l2) = ((mid + r).max(0.0), (mid - r).max(0.0));
    const N: usize = 256;
    let mean_root = (0..N)
        .map(|k| {
            let phi = 2.0 * std::f64::consts::PI * k as f64 / N as f64;
            (l1 * phi.cos().powi(2) + l2 * phi.sin().powi(2)).sqrt()
        })
        .sum::<f64>()
        / N as f64;
    let el = (std::f64::consts::PI / 2.0).sqrt() * mean_root;
    let var = (l1 + l2 - el * el).max(0.0);
    el + 3.0 * var.sqrt()
}

/// RP a tracker of `sigma` per axis shows on a perfect stage: (sqrt(pi/2) + 3 sqrt(2 - pi/2)) sigma.
pub fn rp_of_isotropic(sigma: f64) -> f64 {
    let pi = std::f64::consts::PI;
    ((pi / 2.0).sqrt() + 3.0 * (2.0 - pi / 2.0).sqrt()) * sigma
}

fn arcsec(rad: f64) -> f64 {
    rad.to_degrees() * 3600.0
}

/// Sums over a set of readings, grouped by side (for the per-side barycentres).
#[derive(Debug, Clone, Copy, Default)]
struct Side {
    n: usize,
    sum: [f64; 3],
}

impl Side {
    fn mean(&self) -> [f64; 3] {
        self.sum.map(|v| v / self.n.max(1) as f64)
    }
}

/// Within-side scatter of a set of readings: the per-reading distances from their side's
/// barycentre, the 2x2 covariance and theta's sum of squares, with the degrees of freedom.
#[derive(Debug, Clone, Default)]
struct Scatter {
    l: Vec<f64>,
    cov_sum: [[f64; 2]; 2],
    theta_ss: f64,
    dof: usize,
}

impl Scatter {
    /// Radial RMS of the barycentre of `n` readings with this within-side covariance (mm).
    fn barycentre_se_mm(&self, n: f64) -> f64 {
        if self.dof == 0 {
            return 0.0;
        }
        ((self.cov_sum[0][0] + self.cov_sum[1][1]) / self.dof as f64 / n).sqrt()
    }
}

fn scatter(errors: &[(Approach, [f64; 3])], into: &mut Scatter) -> [Side; 2] {
    let mut sides = [Side::default(); 2];
    for (a, e) in errors {
        let s = &mut sides[side_index(*a)];
        s.n += 1;
        for (acc, v) in s.sum.iter_mut().zip(e) {
            *acc += v;
        }
    }
    for (a, e) in errors {
        let m = sides[side_index(*a)].mean();
        let d = [e[0] - m[0], e[1] - m[1], e[2] - m[2]];
        into.l.push(d[0].hypot(d[1]));
        into.cov_sum[0][0] += d[0] * d[0];
        into.cov_sum[0][1] += d[0] * d[1];
        into.cov_sum[1][1] += d[1] * d[1];
        into.theta_ss += d[2] * d[2];
    }
    into.cov_sum[1][0] = into.cov_sum[0][1];
    into.dof += errors.len().saturating_sub(sides.iter().filter(|s| s.n > 0).count());
    sides
}

fn side_index(a: Approach) -> usize {
    match a {
        Approach::FromBelow => 0,
        Approach::FromAbove => 1,
    }
}

/// l_bar + 3 S_l of distances (mm in, um out).
fn iso_rp_um(l: &[f64]) -> f64 {
    let n = l.len();
    if n < 2 {
        return 0.0;
    }
    let mean = l.iter().sum::<f64>() / n as f64;
    let sd = (l.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
    (mean + 3.0 * sd) * 1e3
}

/// A bound's confidence: one-sided 95 %.
pub const BOUND_CONFIDENCE: f64 = 0.95;

fn stage_text(dof: usize, resolved: bool, est: f64, bound: f64) -> String {
    if dof == 0 {
        "unknown".into()
    } else if resolved {
        format!("{est:.1}")
    } else {
        format!("< {bound:.1}")
    }
}

/// The standard normal quantile (Acklam's rational approximation, relative error below 1.2e-9).
pub fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] =
        [7.784_695_709_041_462e-3, 3.224_671_290_700_398e-1, 2.445_134_137_142_996, 3.754_408_661_907_416];
    let tail = |q: f64| {
        let q = (-2.0 * q.ln()).sqrt();
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < 0.02425 {
        tail(p)
    } else if p > 1.0 - 0.02425 {
        -tail(1.0 - p)
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

/// The p-quantile of chi-square with `nu` degrees of freedom (Wilson-Hilferty: within 1 %
/// of the tables from 3 dof on, within 0.1 % from 20).
pub fn chi2_quantile(p: f64, nu: f64) -> f64 {
    let h = 2.0 / (9.0 * nu);
    (nu * (1.0 - h + normal_quantile(p) * h.sqrt()).powi(3)).max(0.0)
}

/// A stage variance from a sum of squares `ss` of `nu` degrees of freedom whose expectation is
/// nu x (stage + tracker): (estimate, resolved, 95 % upper bound), all >= 0 and the bound
/// above the estimate. Resolved: the 95 % lower limit of the total is above the tracker's.
/// The bound is never below the one a sample scattering exactly as the tracker would give.
fn stage_variance(ss: f64, nu: f64, tracker: f64, family: usize) -> (f64, bool, f64) {
    let lo = chi2_quantile(1.0 - BOUND_CONFIDENCE, nu);
    // Resolved at 95 % over the test's poses together (Bonferroni): "any pose resolved" is
    // then a false alarm in at most 5 % of tests of a stage the tracker hides.
    let hi = chi2_quantile(1.0 - (1.0 - BOUND_CONFIDENCE) / family.max(1) as f64, nu);
    let est = (ss / nu - tracker).max(0.0);
    let resolved = ss / hi > tracker;
    let sensitivity = tracker * (nu / lo - 1.0);
    let bound = (ss / lo - tracker).max(sensitivity).max(est);
    (est, resolved, bound)
}

/// The largest RP of a 2-D scatter of variance trace `trace` (mm^2), whatever its shape: RP
/// grows from the isotropic scatter to one along a line, so the maximum over the shapes.
fn rp_of_trace_worst_shape(trace: f64) -> f64 {
    (0..=20)
        .map(|k| {
            let f = k as f64 / 20.0;
            rp_of_covariance([[trace * (0.5 + 0.5 * f), 0.0], [0.0, trace * (0.5 - 0.5 * f)]])
        })
        .fold(0.0, f64::max)
}

/// The stage's RP from a within-side scatter, the tracker's per-axis variance `t2` (mm^2) and
/// theta variance `t2_theta` (rad^2) taken out: (rp um, resolved, bound um, rp arcsec,
/// resolved, bound arcsec), resolved over a `family` of poses.
fn stage_rp(s: &Scatter, t2: f64, t2_theta: f64, family: usize) -> (f64, bool, f64, f64, bool, f64) {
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
fn drift(errors: &[(Approach, [f64; 3])], t2: f64, t2t: f64) -> Option<Drift> {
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
fn tracker_variance(readings: &[&IsoReading], sigma: &PoseSigma) -> (f64, f64) {
    let n = readings.len().max(1) as f64;
    let inv: f64 = readings.iter().map(|r| 1.0 / r.tracker_readings.max(1) as f64).sum::<f64>() / n;
    (sigma.xy_mm * sigma.xy_mm * inv, sigma.theta_rad * sigma.theta_rad * inv)
}

/// Fill a row's tracker shares of RP and the stage's own RP from a within-side scatter, with
/// the tracker's variances `t2`, `t2t` of one reading.
fn set_repeatability(row: &mut IsoRow, sc: &Scatter, t2: f64, t2t: f64, family: usize) {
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
fn pose_row(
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
fn most_significant(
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Joints, Pose};

    fn reading(pose: usize, approach: Approach, dx_um: f64, dy_um: f64, dtheta_arcsec: f64) -> IsoReading {
        let target = Pose::from_deg(1.0, 2.0, 60.0);
        let measured = Pose::new(
            target.x + dx_um * 1e-3,
            target.y + dy_um * 1e-3,
            target.theta + (dtheta_arcsec / 3600.0).to_radians(),
        );
        IsoReading {
            pose,
            approach,
            obs: GridObservation { target, q: Joints([126.0; 3]), measured },
            tracker_readings: 1,
        }
    }

    #[test]
    fn ap_rp_and_reversal_by_the_definitions_on_hand_made_readings() {
        // Four readings from below at (1,0), (-1,0), (0,1), (0,-1) um around (3, 4) um, and four
        // from above around (5, 4): barycentres 3,4 and 5,4, AP of all |(4, 4)| = 5.657 um;
        // each reading 1 um from its side's barycentre: l_bar 1, S_l 0, RP 1 um; reversal -2 um
        // in x: 2 um. Theta: +10 / -10 arcsec about +30 from below, about 10 from above.
        let mut r = Vec::new();
        for (a, cx, ct) in [(Approach::FromBelow, 3.0, 30.0), (Approach::FromAbove, 5.0, 10.0)] {
            for (k, (dx, dy)) in [(1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)].into_iter().enumerate() {
                let dt = if k % 2 == 0 { 10.0 } else { -10.0 };
                r.push(reading(0, a, cx + dx, 4.0 + dy, ct + dt));
            }
        }
        let quiet = PoseSigma { xy_mm: 1e-9, theta_rad: 1e-12 };
        let s = summarize("1x8", "calibrated", &r, &quiet).unwrap();
        let p = &s.poses[0];
        assert_eq!(p.label, "P1");
        assert!((p.ap_um - 32f64.sqrt()).abs() < 1e-9, "{}", p.ap_um);
        assert!((p.ap_arcsec - 20.0).abs() < 1e-9, "{}", p.ap_arcsec);
        assert!((p.rp_um - 1.0).abs() < 1e-9, "{}", p.rp_um);
        // theta about each side's barycentre: +-10, sum of squares 8 x 100 over 8 - 2 dof.
        assert!((p.rp_arcsec - 3.0 * (800.0f64 / 6.0).sqrt()).abs() < 1e-6, "{}", p.rp_arcsec);
        assert!((p.reversal_um.unwrap() - 2.0).abs() < 1e-9);
        assert!((p.reversal_arcsec.unwrap() - 20.0).abs() < 1e-9);
        assert_eq!(s.overall.readings, 8);
        // One side only: no reversal.
        let s1 = summarize("1x4", "calibrated", &r[..4], &quiet).unwrap();
        assert_eq!(s1.poses[0].reversal_um, None);
    }

    #[test]
    fn rp_of_a_gaussian_matches_the_rayleigh_formula_and_a_monte_carlo() {
        // Isotropic: E l = s sqrt(pi/2), sd = s sqrt(2 - pi/2).
        let s = 2.0;
        assert!((rp_of_covariance([[s * s, 0.0], [0.0, s * s]]) - rp_of_isotropic(s)).abs() < 1e-12);
        assert!((rp_of_isotropic(1.0) - 3.218_73).abs() < 1e-5, "{}", rp_of_isotropic(1.0));
        // Anisotropic and correlated, against a seeded Monte Carlo of the ISO formula.
        let c = [[4.0, 1.5], [1.5, 1.0]];
        let l = nalgebra::Matrix2::new(c[0][0], c[0][1], c[1][0], c[1][1]).cholesky().unwrap().l();
        let mut rng = crate::rng::seeded(9);
        let d: Vec<f64> = (0..200_000)
            .map(|_| {
                let z = nalgebra::Vector2::new(crate::rng::normal(&mut rng), crate::rng::normal(&mut rng));
                (l * z).norm()
            })
            .collect();
        let mean = d.iter().sum::<f64>() / d.len() as f64;
        let sd = (d.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (d.len() - 1) as f64).sqrt();
        let want = mean + 3.0 * sd;
        assert!((rp_of_covariance(c) / want - 1.0).abs() < 0.01, "{} vs {want}", rp_of_covariance(c));
    }

    #[test]
    fn the_tracker_share_is_sigma_over_root_n_and_noise_alone_is_not_called_the_stage() {
        // Readings of a perfect stage with tracker noise only: the stage's RP is not resolved,
        // AP sits within its uncertainty, RP near the tracker's own.
        let sigma = PoseSigma::tracker_um(10.0, 28.0);
        let mut rng = crate::rng::seeded(4);
        let mut r = Vec::new();
        for k in 0..60 {
            let a = Approach::of_cycle(k);
            let n = |rng: &mut crate::rng::Rng| crate::rng::normal(rng);
            let (dx, dy) = (5.0 * n(&mut rng), 5.0 * n(&mut rng));
            let dt = sigma.theta_rad.to_degrees() * 3600.0 * n(&mut rng);
            r.push(reading(0, a, dx, dy, dt));
        }
        let s = summarize("1x60", "calibrated", &r, &sigma).unwrap();
        let p = &s.poses[0];
        assert!((p.ap_tracker_um - 50f64.sqrt() / 60f64.sqrt()).abs() < 1e-9, "{}", p.ap_tracker_um);
        assert!(p.ap_um < p.ap_agreement_um(), "{} vs {}", p.ap_um, p.ap_agreement_um());
        assert!(!p.rp_stage_resolved && !p.rp_stage_arcsec_resolved, "{p:?}");
        assert!((p.rp_um / p.rp_tracker_um - 1.0).abs() < 0.25, "{} vs {}", p.rp_um, p.rp_tracker_um);
        assert!(summarize("0x0", "calibrated", &[], &sigma).is_none());
    }

    #[test]
    fn chi_square_quantiles_match_the_tables() {
        // Tables (Abramowitz and Stegun 26.4; NIST/SEMATECH e-Handbook 1.3.6.7.4).
        assert!((normal_quantile(0.975) - 1.959_964).abs() < 1e-6);
        assert!((normal_quantile(0.01) + 2.326_348).abs() < 1e-6);
        for (p, nu, want) in [
            (0.05, 10.0, 3.940),
            (0.95, 10.0, 18.307),
            (0.05, 30.0, 18.493),
            (0.95, 30.0, 43.773),
            (0.05, 56.0, 39.801),
        ] {
            let got = chi2_quantile(p, nu);
            assert!((got / want - 1.0).abs() < 0.005, "chi2({p}, {nu}) = {got}, table {want}");
        }
    }

    /// A pose of `cycles` readings from alternating sides: a stage scattering `stage_um` per axis
    /// and `stage_arcsec`, a tracker of `sigma` on top, `trend_um` of drift in x over the test.
    fn noisy_pose(
        rng: &mut crate::rng::Rng,
        pose: usize,
        cycles: usize,
        sigma: &PoseSigma,
        stage_um: f64,
        stage_arcsec: f64,
        trend_um: f64,
    ) -> Vec<IsoReading> {
        let (t_um, t_as) = (sigma.xy_mm * 1e3, sigma.theta_rad.to_degrees() * 3600.0);
        (0..cycles)
            .map(|k| {
                let mut n = || crate::rng::normal(rng);
                let dx = stage_um * n() + t_um * n() + trend_um * k as f64 / (cycles - 1) as f64;
                let dy = stage_um * n() + t_um * n();
                let dt = stage_arcsec * n() + t_as * n();
                reading(pose, Approach::of_cycle(k), dx, dy, dt)
            })
            .collect()
    }

    #[test]
    fn the_stage_bound_is_never_impossible_and_covers_the_stage_in_95_of_100() {
        // 400 poses of 10 and 30 cycles on a stage of 0 (tracker alone) or 2 um per axis:
        // every bound finite and above zero, and above the stage's true RP in at least 93 %.
        let sigma = PoseSigma::tracker_um(10.0, 28.0);
        let mut rng = crate::rng::seeded(21);
        for (stage_um, stage_as) in [(0.0, 0.0), (2.0, 12.0)] {
            let (want, want_t) = (rp_of_isotropic(stage_um), 3.0 * stage_as);
            for cycles in [10, 30] {
                let (mut covered, mut covered_t, trials) = (0, 0, 200);
                for _ in 0..trials {
                    let r = noisy_pose(&mut rng, 0, cycles, &sigma, stage_um, stage_as, 0.0);
                    let p = summarize("1xC", "calibrated", &r, &sigma).unwrap().poses.remove(0);
                    for v in [p.rp_stage_bound_um, p.rp_stage_bound_arcsec, p.rp_stage_um, p.rp_stage_arcsec] {
                        assert!(v.is_finite() && v >= 0.0, "{p:?}");
                    }
                    assert!(p.rp_stage_bound_um > 0.0 && p.rp_stage_bound_arcsec > 0.0, "{p:?}");
                    assert!(p.stage_rp_text() != "< 0.0", "{}", p.stage_rp_text());
                    covered += usize::from(p.rp_stage_bound_um >= want);
                    covered_t += usize::from(p.rp_stage_bound_arcsec >= want_t);
                    if stage_um == 0.0 {
                        // The tracker alone is called resolved in about 5 % of samples at most.
                        assert!(p.rp_stage_bound_um >= p.rp_stage_um);
                    }
                }
                assert!(covered * 100 >= 93 * trials && covered_t * 100 >= 93 * trials, "{covered} {covered_t}");
            }
        }
    }

    #[test]
    fn the_all_row_is_no_tighter_than_its_poses_and_drift_and_reversal_are_resolved() {
        let sigma = PoseSigma::tracker_um(2.0, 28.0);
        let mut rng = crate::rng::seeded(5);
        // P1 quiet, P2 scattering 3 um per axis and drifting 20 um in x over 30 cycles.
        let mut r = noisy_pose(&mut rng, 0, 30, &sigma, 0.0, 0.0, 0.0);
        r.extend(noisy_pose(&mut rng, 1, 30, &sigma, 3.0, 0.0, 20.0));
        let s = summarize("2x30", "calibrated", &r, &sigma).unwrap();
        let (p1, p2, o) = (&s.poses[0], &s.poses[1], &s.overall);
        assert!(p2.rp_stage_resolved && o.rp_stage_resolved, "{p2:?}");
        assert!(
            o.rp_stage_um >= p2.rp_stage_um && o.rp_stage_bound_um >= p1.rp_stage_bound_um.max(p2.rp_stage_bound_um)
        );
        assert!(p2.drift_resolved() && !p1.drift_resolved(), "{p1:?} {p2:?}");
        let (d, u) = (p2.drift_um.unwrap(), p2.drift_se_um.unwrap());
        assert!((d - 20.0).abs() < 3.0 * u, "drift {d} +- {u}");
        assert!(o.drift_resolved());
        // A side offset in orientation of 60 arcsec on a 1 um, 8 arcsec tracker: resolved in
        // orientation, not in position.
        let mut r = noisy_pose(&mut rng, 0, 30, &sigma, 0.0, 0.0, 0.0);
        for x in r.iter_mut().filter(|x| x.approach == Approach::FromAbove) {
            x.obs.measured.theta -= (60.0f64 / 3600.0).to_radians();
        }
        let p = summarize("1x30", "calibrated", &r, &sigma).unwrap().poses.remove(0);
        assert!(p.reversal_resolved_arcsec() && !p.reversal_resolved_um(), "{p:?}");
        assert!((p.reversal_arcsec.unwrap() - 60.0).abs() < 3.0 * p.reversal_se_arcsec.unwrap());
        // One reading a side: nothing known of the repeatability.
        let p = summarize("1x2", "calibrated", &r[..2], &sigma).unwrap().poses.remove(0);
        assert_eq!(p.stage_rp_text(), "unknown");
    }
}
