//! The derivation proper: guide lines fitted to the guide points, A_i where two guides meet,
//! the linkage and platform lengths and angles, from the mean points in the world frame.

use super::error::AssistError;
use super::guides::GUIDES;
use super::summary::Derived;
use crate::measure::labels::WORLD_LABELS;
use crate::measure::world_frame::WorldFrame;
use crate::model::gauge::line_intersection_t;
use crate::model::kinematics::u;
use crate::model::params::wrap_pi;
use crate::model::{Joints, N_CHAINS, Params};

/// Total least squares line through 2D points: centroid, unit direction, largest residual.
fn tls_line(pts: &[[f64; 2]]) -> Option<([f64; 2], [f64; 2], f64)> {
    if pts.len() < 2 {
        return None;
    }
    let n = pts.len() as f64;
    let c = [pts.iter().map(|p| p[0]).sum::<f64>() / n, pts.iter().map(|p| p[1]).sum::<f64>() / n];
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for p in pts {
        let (dx, dy) = (p[0] - c[0], p[1] - c[1]);
        sxx += dx * dx;
        sxy += dx * dy;
        syy += dy * dy;
    }
    if sxx + syy < 1e-12 {
        return None;
    }
    let phi = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    let d = u(phi);
    let resid = pts.iter().map(|p| ((p[0] - c[0]) * d[1] - (p[1] - c[1]) * d[0]).abs()).fold(0.0, f64::max);
    Some((c, d, resid))
}

/// A fitted guide: centroid, direction (oriented), largest residual, and its angle on the
/// nominal alpha's branch.
#[derive(Debug, Clone, Copy)]
pub(super) struct Guide {
    pub(super) c: [f64; 2],
    pub(super) d: [f64; 2],
    pub(super) resid: f64,
    pub(super) alpha: f64,
}

/// Where the points the derivation reads sit among the mean points (slots, in sorted label
/// order: the order the guide points enter their line fits), resolved once per [`super::assist`].
pub(super) struct Layout {
    /// Labels by slot (sorted, unique).
    pub(super) labels: Vec<String>,
    /// W_cso, W_csx, W_csy.
    pub(super) w: [Option<usize>; 3],
    /// Each guide's points (`X_*`, `Y_*`, `Z_*`): one prefix is one run of sorted labels.
    pub(super) guide: [std::ops::Range<usize>; N_CHAINS],
    pub(super) guide_l: [Option<usize>; N_CHAINS],
    pub(super) guide_r: [Option<usize>; N_CHAINS],
    pub(super) b: [Option<usize>; N_CHAINS],
    pub(super) c: [Option<usize>; N_CHAINS],
    pub(super) p: Option<usize>,
}

impl Layout {
    /// `labels` sorted and unique.
    pub(super) fn new(labels: Vec<String>) -> Layout {
        debug_assert!(labels.windows(2).all(|w| w[0] < w[1]));
        let at = |l: &str| labels.binary_search_by(|s| s.as_str().cmp(l)).ok();
        let guide = std::array::from_fn(|i| {
            let prefix = format!("{}_", GUIDES[i]);
            let lo = labels.partition_point(|l| l.as_str() < prefix.as_str());
            lo..lo + labels[lo..].iter().take_while(|l| l.starts_with(&prefix)).count()
        });
        Layout {
            w: WORLD_LABELS.map(at),
            guide,
            guide_l: GUIDES.map(|g| at(&format!("{g}_L"))),
            guide_r: GUIDES.map(|g| at(&format!("{g}_R"))),
            b: std::array::from_fn(|i| at(&format!("B{}", i + 1))),
            c: std::array::from_fn(|i| at(&format!("C{}", i + 1))),
            p: at("P"),
            labels,
        }
    }
}

/// The world frame of the W points (the identity without them) and whether it came from them.
pub(super) fn frame(layout: &Layout, means: &[[f64; 3]]) -> Result<(WorldFrame, bool), AssistError> {
    let w = layout.w.map(|s| s.map(|s| means[s]));
    match (w[0], w[1], w[2]) {
        (Some(o), Some(x), Some(y)) => Ok((WorldFrame::from_points(o, x, y)?, true)),
        (None, None, None) => Ok((WorldFrame::identity(), false)),
        _ => {
            let names = |given: bool| -> Vec<&str> {
                (0..3).filter(|&k| w[k].is_some() == given).map(|k| WORLD_LABELS[k]).collect()
            };
            Err(AssistError::PartialWorld { present: names(true).join(", "), missing: names(false).join(", ") })
        }
    }
}

/// World (x, y) of every mean point, by slot.
pub(super) fn world_xy(world: &WorldFrame, means: &[[f64; 3]]) -> Vec<[f64; 2]> {
    means
        .iter()
        .map(|p| {
            let v = world.to_world(*p);
            [v[0], v[1]]
        })
        .collect()
}

/// Derive from the points' world (x, y) by slot and the joints (`nominal` gives each
/// angle's branch and each guide's sense when its L and R points are missing).
pub(super) fn derive(
    layout: &Layout,
    xy: &[[f64; 2]],
    joints: Option<Joints>,
    nominal: &Params,
) -> (Derived, [Option<Guide>; N_CHAINS]) {
    let at = |s: Option<usize>| s.map(|s| xy[s]);
    let guides: [Option<Guide>; N_CHAINS] = std::array::from_fn(|i| {
        let (c, mut d, resid) = tls_line(&xy[layout.guide[i].clone()])?;
        let sign = match (at(layout.guide_l[i]), at(layout.guide_r[i])) {
            (Some(l), Some(r)) => (r[0] - l[0]) * d[0] + (r[1] - l[1]) * d[1],
            _ => {
                let un = u(nominal.chains[i].alpha);
                un[0] * d[0] + un[1] * d[1]
            }
        };
        if sign < 0.0 {
            d = [-d[0], -d[1]];
        }
        let ch = &nominal.chains[i];
        let alpha = ch.alpha + wrap_pi(d[1].atan2(d[0]) - ch.alpha);
        Some(Guide { c, d, resid, alpha })
    });

    let mut out = Derived::default();
    let (p, c1, c2) = (at(layout.p), at(layout.c[0]), at(layout.c[1]));
    let axis = match (c1, c2) {
        (Some(a), Some(b)) => Some((b[1] - a[1]).atan2(b[0] - a[0])),
        _ => None,
    };
    for i in 0..N_CHAINS {
        let ch = &nominal.chains[i];
        let dc = &mut out.chains[i];
        let b = at(layout.b[i]);
        // alpha, A_i and the slider read guides i and i-1 and B_i.
        let g = guides[i].as_ref();
        let gp = guides[(i + N_CHAINS - 1) % N_CHAINS].as_ref();
        dc.alpha = g.map(|g| g.alpha);
        let a_pt = match (g, gp) {
            (Some(g), Some(gp)) => {
                line_intersection_t(g.c, g.d, gp.c, gp.d).map(|t| [g.c[0] + t * g.d[0], g.c[1] + t * g.d[1]])
            }
            _ => None,
        };
        (dc.xa, dc.ya) = (a_pt.map(|a| a[0]), a_pt.map(|a| a[1]));
        if let (Some(b), Some(a), Some(g)) = (b, a_pt, g) {
            let s = (b[0] - a[0]) * g.d[0] + (b[1] - a[1]) * g.d[1];
            dc.slider_mm = Some(s);
            dc.d0 = joints.map(|q| s - q.0[i]);
        }
        // l2, l3 and the betas read B_i, C_i, C_(i+1), P, and C1, C2 for the platform axis.
        let c = at(layout.c[i]);
        let c_next = at(layout.c[(i + 1) % N_CHAINS]);
        let len = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).hypot(a[1] - b[1]);
        if let (Some(b), Some(c)) = (b, c) {
            dc.l2 = Some(len(b, c));
        }
        if let (Some(p), Some(c)) = (p, c) {
            dc.l3 = Some(len(p, c));
            if let Some(ax) = axis {
                let beta = (p[1] - c[1]).atan2(p[0] - c[0]) - ax;
                dc.beta = Some(ch.beta + wrap_pi(beta - ch.beta));
            }
            if let Some(cn) = c_next {
                let (v1, v2) = ([p[0] - c[0], p[1] - c[1]], [cn[0] - c[0], cn[1] - c[1]]);
                let cross = v1[0] * v2[1] - v1[1] * v2[0];
                let dot = v1[0] * v2[0] + v1[1] * v2[1];
                dc.internal_beta = Some(cross.abs().atan2(dot));
            }
        }
    }
    (out, guides)
}

/// The label of the guide point farthest from its fitted line (the last of equals).
pub(super) fn worst_point<'a>(layout: &'a Layout, xy: &[[f64; 2]], i: usize, g: &Guide) -> &'a str {
    let (c, d) = (g.c, g.d);
    layout.guide[i]
        .clone()
        .map(|s| (s, ((xy[s][0] - c[0]) * d[1] - (xy[s][1] - c[1]) * d[0]).abs()))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map_or("", |(s, _)| layout.labels[s].as_str())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::measure::assist::{AssistOptions, assist, paper_fixture as fixture};

    fn deg(v: Option<f64>) -> f64 {
        v.unwrap().to_degrees()
    }

    #[test]
    fn table5_gives_table6() {
        let r = assist(&fixture("table5.csv"), &AssistOptions::default()).unwrap();
        assert!(r.warnings.is_empty(), "{:?}", r.warnings);
        assert!(!r.world_from_w_points && r.notes.iter().any(|n| n.contains("already in the world frame")));
        let d = &r.derived.chains;
        // Table 6, within the table's rounding (inputs to 0.01 mm).
        for (i, (alpha, a)) in
            [(0.0, [-181.86, -105.0]), (120.0, [181.86, -105.0]), (240.0, [0.0, 210.0])].into_iter().enumerate()
        {
            assert!((deg(d[i].alpha) - alpha).abs() < 0.005, "alpha_{}: {}", i + 1, deg(d[i].alpha));
            assert!((d[i].xa.unwrap() - a[0]).abs() < 0.005 && (d[i].ya.unwrap() - a[1]).abs() < 0.005);
            assert!((d[i].l2.unwrap() - 95.00).abs() < 0.015, "l2_{}: {:?}", i + 1, d[i].l2);
            assert!((d[i].l3.unwrap() - 28.00).abs() < 0.01, "l3_{}: {:?}", i + 1, d[i].l3);
            assert!((deg(d[i].internal_beta) - 30.00).abs() < 0.03, "internal beta_{}", i + 1);
        }
        // Table 6 prints 29.99 for chain 1's internal angle: 29.995 truncated, not rounded.
        let b1 = deg(d[0].internal_beta);
        assert!((b1 - 29.995).abs() < 0.0005, "{b1}");
        assert_eq!(format!("{:.2}", (b1 * 100.0).floor() / 100.0), "29.99");
        // Model-sense beta: 30, 150, 270 deg (Table 8's absolute sense).
        for (i, b) in [30.0, 150.0, 270.0].into_iter().enumerate() {
            assert!((deg(d[i].beta) - b).abs() < 0.03, "beta_{}: {}", i + 1, deg(d[i].beta));
        }
    }

    #[test]
    fn table6_d_131_81_is_not_derivable_from_table5() {
        // docs/model.md#paper-corrections: Table 5's sliders sit at 141.47, 134.64, 121.30 mm from A_i; Table 6's
        // d_i = 131.81 is none of them.
        let r = assist(&fixture("table5.csv"), &AssistOptions::default()).unwrap();
        for (i, s) in [141.47, 134.64, 121.30].into_iter().enumerate() {
            let got = r.derived.chains[i].slider_mm.unwrap();
            assert!((got - s).abs() < 0.01, "s_{} = {got}", i + 1);
            assert!((got - 131.81).abs() > 1.0);
        }
        // With joint readings, d0 = s - q.
        let mut input = fixture("table5.csv");
        input.joints = vec![Joints([141.0, 134.0, 121.0])];
        let r = assist(&input, &AssistOptions::default()).unwrap();
        assert!((r.assist.params.chains[0].d0 - 0.47).abs() < 0.01, "{}", r.assist.params.chains[0].d0);
    }
}
