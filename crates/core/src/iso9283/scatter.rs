//! The readings' scatter about each side's barycentre.

use crate::measure::approach::Approach;

pub(super) fn arcsec(rad: f64) -> f64 {
    rad.to_degrees() * 3600.0
}

/// Sums over a set of readings, grouped by side (for the per-side barycentres).
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Side {
    pub(super) n: usize,
    pub(super) sum: [f64; 3],
}

impl Side {
    pub(super) fn mean(&self) -> [f64; 3] {
        self.sum.map(|v| v / self.n.max(1) as f64)
    }
}

/// Within-side scatter of a set of readings: the per-reading distances from their side's
/// barycentre, the 2x2 covariance and theta's sum of squares, with the degrees of freedom.
#[derive(Debug, Clone, Default)]
pub(super) struct Scatter {
    pub(super) l: Vec<f64>,
    pub(super) cov_sum: [[f64; 2]; 2],
    pub(super) theta_ss: f64,
    pub(super) dof: usize,
}

impl Scatter {
    /// Radial RMS of the barycentre of `n` readings with this within-side covariance (mm).
    pub(super) fn barycentre_se_mm(&self, n: f64) -> f64 {
        if self.dof == 0 {
            return 0.0;
        }
        ((self.cov_sum[0][0] + self.cov_sum[1][1]) / self.dof as f64 / n).sqrt()
    }
}

pub(super) fn scatter(errors: &[(Approach, [f64; 3])], into: &mut Scatter) -> [Side; 2] {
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

pub(super) fn side_index(a: Approach) -> usize {
    match a {
        Approach::FromBelow => 0,
        Approach::FromAbove => 1,
    }
}

/// l_bar + 3 S_l of distances (mm in, um out).
pub(super) fn iso_rp_um(l: &[f64]) -> f64 {
    let n = l.len();
    if n < 2 {
        return 0.0;
    }
    let mean = l.iter().sum::<f64>() / n as f64;
    let sd = (l.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
    (mean + 3.0 * sd) * 1e3
}
