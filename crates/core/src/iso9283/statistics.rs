//! The statistics the figures rest on: RP of a Gaussian scatter, normal and chi-square
//! quantiles, the stage's variance with the tracker's taken out.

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

/// A bound's confidence: one-sided 95 %.
pub const BOUND_CONFIDENCE: f64 = 0.95;

pub(super) fn stage_text(dof: usize, resolved: bool, est: f64, bound: f64) -> String {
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
pub(super) fn stage_variance(ss: f64, nu: f64, tracker: f64, family: usize) -> (f64, bool, f64) {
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
pub(super) fn rp_of_trace_worst_shape(trace: f64) -> f64 {
    (0..=20)
        .map(|k| {
            let f = k as f64 / 20.0;
            rp_of_covariance([[trace * (0.5 + 0.5 * f), 0.0], [0.0, trace * (0.5 - 0.5 * f)]])
        })
        .fold(0.0, f64::max)
}
