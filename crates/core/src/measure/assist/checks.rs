//! Consistency checks of the assistant points against the design: W points, linkage and
//! platform lengths, straight guides, an equilateral platform, points in the world plane.

use super::geometry::{Guide, Layout, worst_point};
use super::guides::GUIDES;
use super::options::AssistOptions;
use super::readings::dist3;
use super::summary::{Derived, LabelSummary};
use crate::model::N_CHAINS;

/// How many standard deviations of its own noise a check must fail by, beyond its tolerance,
/// to be a failure rather than a warning: then no noise explains it (a wrong point, a wrong
/// label, a wrong unit) and the commands refuse the points unless the operator accepts them.
pub const GROSS_SIGMAS: f64 = 5.0;

/// One failed check: what it says, and whether it fails far beyond its sigma.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Finding {
    pub(super) text: String,
    pub(super) gross: bool,
}

/// Collects the failed checks; `dev` is how far the value is from what was expected, `tol` the
/// tolerance and `sigma` the check's own noise (same unit).
struct Findings(Vec<Finding>);

impl Findings {
    fn push(&mut self, text: String, dev: f64, tol: f64, sigma: f64) {
        self.0.push(Finding { text, gross: dev.abs() > tol + GROSS_SIGMAS * sigma });
    }
}

/// Every failed check, each naming the labels and numbers involved (`means`: tracker frame,
/// `xy`: world frame, by slot; `sd_mm`: the point noise per coordinate).
#[allow(clippy::too_many_arguments)]
pub(super) fn checks(
    layout: &Layout,
    means: &[[f64; 3]],
    xy: &[[f64; 2]],
    derived: &Derived,
    guides: &[Option<Guide>],
    labels: &[LabelSummary],
    opt: &AssistOptions,
    sd_mm: f64,
) -> Vec<Finding> {
    let mut warnings = Findings(Vec::new());
    if let [Some(o), Some(x), Some(y)] = layout.w.map(|s| s.map(|s| means[s])) {
        w_points(&mut warnings, o, x, y, opt, sd_mm);
    }
    for (i, guide) in guides[..N_CHAINS].iter().enumerate() {
        lengths(&mut warnings, i, derived, opt, sd_mm);
        if let Some(g) = guide {
            straight_guide(&mut warnings, i, g, layout, xy, opt, sd_mm);
        }
    }
    triangle(&mut warnings, labels, opt, sd_mm);
    for l in labels {
        if l.world[2].abs() > opt.plane_tol_mm {
            warnings.push(
                format!(
                    "{} is {:.3} mm out of the world plane (tolerance {:.3} mm)",
                    l.label, l.world[2], opt.plane_tol_mm
                ),
                l.world[2],
                opt.plane_tol_mm,
                sd_mm,
            );
        }
    }
    warnings.0
}

/// The noise of a distance between two points, with `sd_mm` per coordinate.
fn sd_distance(sd_mm: f64) -> f64 {
    std::f64::consts::SQRT_2 * sd_mm
}

/// The W points (`o` W_cso, `x` W_csx, `y` W_csy, tracker frame): both axes as long as the
/// design, and at right angles.
fn w_points(warnings: &mut Findings, o: [f64; 3], x: [f64; 3], y: [f64; 3], opt: &AssistOptions, sd_mm: f64) {
    let sd_dist = sd_distance(sd_mm);
    for (name, p) in [("W_csx", x), ("W_csy", y)] {
        let dist = dist3(o, p);
        if (dist - opt.w_axis_mm).abs() > opt.w_tol_mm {
            warnings.push(
                format!("W_cso-{name} = {dist:.3} mm, expected {:.3} +- {:.3} mm", opt.w_axis_mm, opt.w_tol_mm),
                dist - opt.w_axis_mm,
                opt.w_tol_mm,
                sd_dist,
            );
        }
    }
    let (a, b) = ([x[0] - o[0], x[1] - o[1], x[2] - o[2]], [y[0] - o[0], y[1] - o[1], y[2] - o[2]]);
    let dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let na = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    let nb = (b[0] * b[0] + b[1] * b[1] + b[2] * b[2]).sqrt();
    if na > 0.0 && nb > 0.0 {
        let ang = (dot / (na * nb)).clamp(-1.0, 1.0).acos().to_degrees();
        if (ang - 90.0).abs() > opt.w_orth_tol_deg {
            // Each axis's direction from two points: sd sqrt(2) / length (rad).
            let sigma_deg = (sd_dist * (1.0 / (na * na) + 1.0 / (nb * nb)).sqrt()).to_degrees();
            warnings.push(
                format!("angle W_csx-W_cso-W_csy = {ang:.3} deg, expected 90 +- {:.3} deg", opt.w_orth_tol_deg),
                ang - 90.0,
                opt.w_orth_tol_deg,
                sigma_deg,
            );
        }
    }
}

/// Chain `i`'s linkage and platform radius against the design.
fn lengths(warnings: &mut Findings, i: usize, derived: &Derived, opt: &AssistOptions, sd_mm: f64) {
    let ch = &opt.nominal.chains[i];
    let n = i + 1;
    let (l2, l3) = (derived.chains[i].l2, derived.chains[i].l3);
    for (v, nom, what, check) in [
        (l2, ch.l2, format!("linkage B{n}-C{n}"), format!("B{n} and C{n}")),
        (l3, ch.l3, format!("platform radius P-C{n}"), format!("P and C{n}")),
    ] {
        if let Some(text) = length_warning(v, nom, opt, &what, &check) {
            warnings.push(text, v.unwrap_or(nom) - nom, opt.length_tol_mm, sd_distance(sd_mm));
        }
    }
}

/// Guide `i`'s points on its fitted line `g` (`xy`: world frame, by slot), naming the
/// worst.
fn straight_guide(
    warnings: &mut Findings,
    i: usize,
    g: &Guide,
    layout: &Layout,
    xy: &[[f64; 2]],
    opt: &AssistOptions,
    sd_mm: f64,
) {
    if g.resid > opt.line_tol_mm {
        warnings.push(
            format!(
                "guide {}: {} is {:.3} mm off the fitted line (tolerance {:.3} mm)",
                GUIDES[i],
                worst_point(layout, xy, i, g),
                g.resid,
                opt.line_tol_mm
            ),
            g.resid,
            opt.line_tol_mm,
            sd_mm,
        );
    }
}

/// The platform's C1, C2, C3 (world frame): an equilateral triangle, its sides alike.
fn triangle(warnings: &mut Findings, labels: &[LabelSummary], opt: &AssistOptions, sd_mm: f64) {
    // A difference of two distances.
    let sd_diff = 2.0 * sd_mm;
    let c: Vec<Option<[f64; 3]>> = ["C1", "C2", "C3"].iter().map(|l| labels_world(labels, l)).collect();
    if let (Some(a), Some(b), Some(e)) = (c[0], c[1], c[2]) {
        let s = [dist2(a, b), dist2(b, e), dist2(e, a)];
        let (mx, mn) = (s[0].max(s[1]).max(s[2]), s[0].min(s[1]).min(s[2]));
        if mx - mn > opt.triangle_tol_mm {
            warnings.push(
                format!(
                    "platform triangle not equilateral: C1-C2 {:.3}, C2-C3 {:.3}, C3-C1 {:.3} mm (sides differ by {:.3} mm, tolerance {:.3} mm)",
                    s[0],
                    s[1],
                    s[2],
                    mx - mn,
                    opt.triangle_tol_mm
                ),
                mx - mn,
                opt.triangle_tol_mm,
                sd_diff,
            );
        }
    }
}

/// A derived length (`what`) farther from its nominal than the tolerance, naming the points
/// to check.
fn length_warning(value: Option<f64>, nominal: f64, opt: &AssistOptions, what: &str, check: &str) -> Option<String> {
    let value = value?;
    ((value - nominal).abs() > opt.length_tol_mm).then(|| {
        format!("{what} = {value:.3} mm, expected {nominal:.3} +- {:.3} mm (check {check})", opt.length_tol_mm)
    })
}

fn labels_world(labels: &[LabelSummary], l: &str) -> Option<[f64; 3]> {
    labels.iter().find(|s| s.label == l).map(|s| s.world)
}

fn dist2(a: [f64; 3], b: [f64; 3]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// How far the points lie out of the world plane: rms and largest |z| (mm), and the label of
/// the largest.
pub(super) struct PlaneStats {
    pub(super) rms_mm: f64,
    pub(super) max_mm: f64,
    pub(super) max_label: String,
}

impl PlaneStats {
    pub(super) fn of(labels: &[LabelSummary]) -> PlaneStats {
        let zs: Vec<(f64, &str)> = labels.iter().map(|l| (l.world[2], l.label.as_str())).collect();
        let rms_mm = (zs.iter().map(|(z, _)| z * z).sum::<f64>() / zs.len().max(1) as f64).sqrt();
        let (max_mm, max_label) =
            zs.iter().map(|(z, l)| (z.abs(), l.to_string())).max_by(|a, b| a.0.total_cmp(&b.0)).unwrap_or_default();
        PlaneStats { rms_mm, max_mm, max_label }
    }
}

#[cfg(test)]
mod tests {
    use crate::measure::assist::{AssistOptions, assist, paper_fixture as fixture};

    #[test]
    fn printed_c3_is_flagged() {
        let r = assist(&fixture("table5_printed_c3.csv"), &AssistOptions::default()).unwrap();
        let w = r.warnings.join("\n");
        assert!(w.contains("linkage B3-C3 = 125.0"), "{w}");
        assert!(w.contains("platform triangle not equilateral"), "{w}");
        assert!(w.contains("C2-C3 11.0"), "{w}");
        // the corrected table raises none of these
        assert!(assist(&fixture("table5.csv"), &AssistOptions::default()).unwrap().warnings.is_empty());
    }
}
