//! Assistant measurements (paper Tables 3-5, model.md "Assistant measurements"): from
//! tracker points to alpha, A_i, l2, l3, beta and d0 per chain, with propagated
//! uncertainty, repeated rounds, robust outlier rejection and consistency checks.

use super::platform_fit::{FitError, PLATFORM_LABELS, PlatformTemplate};
use super::tracker_csv::{TrackerFile, TrackerReading};
use super::world_frame::{FrameError, WorldFrame};
use super::{AssistParams, TrackerPoint};
use crate::model::gauge::line_intersection_t;
use crate::model::kinematics::u;
use crate::model::params::wrap_pi;
use crate::model::{Joints, N_CHAINS, N_PARAMS, PER_CHAIN, ParamKind, ParamMatrix, ParamVector, Params, param_index};
use thiserror::Error;

/// Guide prefixes of chains 1, 2, 3 (the paper's joints X, Y, Z).
pub const GUIDES: [&str; 3] = ["X", "Y", "Z"];

/// Why the assistant points cannot be used at all.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum AssistError {
    #[error("world frame: {present} given but {missing} missing; give all three W points or none")]
    PartialWorld { present: String, missing: String },
    #[error("world frame: {0}")]
    Frame(#[from] FrameError),
}

/// Tolerances and defaults of the derivation.
#[derive(Debug, Clone, PartialEq)]
pub struct AssistOptions {
    /// Design values the consistency checks compare with (and the branch of the angles).
    pub nominal: Params,
    /// Tracker noise per coordinate (um), used when the rounds cannot estimate it.
    pub tracker_sd_um: f64,
    /// A reading farther than `max(outlier_factor * median distance, outlier_floor_mm)` from
    /// its label's median is excluded (needs three readings or more).
    pub outlier_factor: f64,
    pub outlier_floor_mm: f64,
    /// W_csx and W_csy distance from W_cso (mm) and its tolerance.
    pub w_axis_mm: f64,
    pub w_tol_mm: f64,
    /// Tolerance on the right angle at W_cso (deg).
    pub w_orth_tol_deg: f64,
    /// Tolerance of l2 and l3 against nominal (mm).
    pub length_tol_mm: f64,
    /// Largest difference between the platform triangle's sides (mm).
    pub triangle_tol_mm: f64,
    /// Largest |z| of a point in the world frame (mm).
    pub plane_tol_mm: f64,
    /// Largest distance of a guide point from its fitted line (mm).
    pub line_tol_mm: f64,
    /// Largest rms spread of a label's repeated readings (mm).
    pub spread_tol_mm: f64,
}

impl Default for AssistOptions {
    fn default() -> Self {
        AssistOptions {
            nominal: Params::nominal(),
            tracker_sd_um: 10.0,
            outlier_factor: 6.0,
            outlier_floor_mm: 0.1,
            w_axis_mm: 20.0,
            w_tol_mm: 0.5,
            w_orth_tol_deg: 0.5,
            length_tol_mm: 0.5,
            triangle_tol_mm: 0.5,
            plane_tol_mm: 0.5,
            line_tol_mm: 0.1,
            spread_tol_mm: 0.1,
        }
    }
}

/// Values derived for one chain (rad, mm); `None` where the points were not there.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DerivedChain {
    pub alpha: Option<f64>,
    pub d0: Option<f64>,
    /// Model sense: angle(P - C_i) - angle(C2 - C1).
    pub beta: Option<f64>,
    pub l3: Option<f64>,
    pub xa: Option<f64>,
    pub ya: Option<f64>,
    pub l2: Option<f64>,
    /// The paper's Table 7 angle: at C_i between C_i -> P and C_i -> C_(i+1).
    pub internal_beta: Option<f64>,
    /// Slider coordinate (B_i - A_i) . u(alpha_i) (mm), with or without joint readings.
    pub slider_mm: Option<f64>,
}

/// Values per chain in a flat layout: the seven parameters, internal beta, slider.
const PER_DERIVED: usize = PER_CHAIN + 2;
const N_DERIVED: usize = N_CHAINS * PER_DERIVED;

impl DerivedChain {
    fn get(&self, k: usize) -> Option<f64> {
        match k {
            0 => self.alpha,
            1 => self.d0,
            2 => self.beta,
            3 => self.l3,
            4 => self.xa,
            5 => self.ya,
            6 => self.l2,
            7 => self.internal_beta,
            _ => self.slider_mm,
        }
    }

    /// A parameter by kind.
    pub fn param(&self, kind: ParamKind) -> Option<f64> {
        self.get(kind.offset())
    }
}

/// All derived values.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Derived {
    pub chains: [DerivedChain; N_CHAINS],
}

impl Derived {
    fn flat(&self) -> [Option<f64>; N_DERIVED] {
        std::array::from_fn(|j| self.chains[j / PER_DERIVED].get(j % PER_DERIVED))
    }
}

/// One label's readings.
#[derive(Debug, Clone, PartialEq)]
pub struct LabelSummary {
    pub label: String,
    /// Readings given.
    pub readings: usize,
    /// Excluded outliers: (line in the file if known, else reading number 1.., distance
    /// from the label's median in mm).
    pub excluded: Vec<(usize, f64)>,
    /// Mean of the kept readings, tracker frame.
    pub mean_tracker: [f64; 3],
    /// The same in the world frame.
    pub world: [f64; 3],
    /// Rms distance of the kept readings from their mean (mm); 0 for one reading.
    pub spread_mm: f64,
}

/// Everything the assistant measurement says, for the operator and the identification.
#[derive(Debug, Clone, PartialEq)]
pub struct AssistReport {
    /// Derived parameters (nominal where not measured) and their standard uncertainty in
    /// the measured world frame (the propagated one, or the rounds' where they disagree;
    /// infinite where not measured). The frame's own uncertainty is `sigma_world_frame`.
    pub assist: AssistParams,
    /// The derived values (mean points).
    pub derived: Derived,
    /// Propagated from the noise of every point but the W points (rad, mm), in the
    /// measured world frame; index as [`Derived`]'s flat layout (9 per chain: the seven
    /// parameters, internal beta, slider coordinate).
    pub sigma_propagated: Vec<f64>,
    /// The W points' share: how far the measured world frame itself is uncertain (common to
    /// every derived value and every pose measured in that frame; not in `assist.sigma`).
    pub sigma_world_frame: Vec<f64>,
    /// Standard error of the mean over rounds, when the rounds allow it.
    pub sigma_rounds: Option<Vec<f64>>,
    /// The derivation of each round on its own (for a Table 7 view).
    pub per_round: Vec<Derived>,
    /// Point noise used for the propagation (um per coordinate) and where it came from.
    pub point_sd_um: f64,
    pub point_sd_from_rounds: bool,
    pub labels: Vec<LabelSummary>,
    pub world: WorldFrame,
    /// False when the file had no W points (taken as already in the world frame).
    pub world_from_w_points: bool,
    /// Rms and largest |z| of the points in the world frame (mm), and the label of the largest.
    pub z_rms_mm: f64,
    pub z_max_mm: f64,
    pub z_max_label: String,
    /// Consistency warnings; each names labels and numbers.
    pub warnings: Vec<String>,
    /// Things worth knowing that are not problems.
    pub notes: Vec<String>,
}

/// The rounds' standard error of a derived value over its propagated sigma beyond which the
/// rounds' figure is taken (and a warning given): with 4 rounds (3 degrees of freedom) a
/// ratio above 2 happens by chance in 0.7 % of the values.
pub const ROUNDS_DISAGREE: f64 = 2.0;

impl AssistReport {
    /// Sigma of one flat derived value: the propagated one (from the point noise pooled
    /// over every repeated reading: many degrees of freedom), unless the rounds' own spread
    /// (a few degrees of freedom) is more than [`ROUNDS_DISAGREE`] times larger, which says
    /// the rounds differ by more than tracker noise. Taking the larger of the two always
    /// overstated the sigma by 15-25 % and made the fused prediction pessimistic.
    fn combined(&self, j: usize) -> f64 {
        let r = self.sigma_rounds.as_ref().map(|v| v[j]).unwrap_or(0.0);
        let p = self.sigma_propagated[j];
        if r > ROUNDS_DISAGREE * p { r } else { p }
    }

    /// The as-built platform template (P, C1..C3 in the world frame at the assistant pose),
    /// for measuring grid poses by the rigid fit.
    pub fn template(&self) -> Result<PlatformTemplate, FitError> {
        PlatformTemplate::from_world(
            PLATFORM_LABELS.map(|l| self.labels.iter().find(|s| s.label == l).map(|s| [s.world[0], s.world[1]])),
        )
    }

    /// The world frame's share of one parameter's uncertainty (rad, mm).
    pub fn world_frame_sigma(&self, chain: usize, kind: ParamKind) -> f64 {
        self.sigma_world_frame[chain * PER_DERIVED + kind.offset()]
    }

    /// Combined sigma of the internal beta of chain i (rad).
    pub fn internal_beta_sigma(&self, i: usize) -> f64 {
        self.combined(i * PER_DERIVED + PER_CHAIN)
    }

    /// Combined sigma of the slider coordinate of chain i (mm).
    pub fn slider_sigma(&self, i: usize) -> f64 {
        self.combined(i * PER_DERIVED + PER_CHAIN + 1)
    }
}

/// The input: readings (with file lines when known) and joint readings at the assistant
/// pose (one row per round; averaged).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct AssistInput {
    pub readings: Vec<TrackerReading>,
    pub joints: Vec<Joints>,
}

impl AssistInput {
    pub fn from_file(f: &TrackerFile, joints: Vec<Joints>) -> AssistInput {
        AssistInput { readings: f.readings.clone(), joints }
    }

    /// Points without line numbers (a simulated bench).
    pub fn from_points(points: &[TrackerPoint], joints: Vec<Joints>) -> AssistInput {
        AssistInput { readings: points.iter().map(|p| TrackerReading { point: p.clone(), line: 0 }).collect(), joints }
    }
}

fn dist3(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) }
}

fn mean3(v: &[[f64; 3]]) -> [f64; 3] {
    let n = v.len() as f64;
    let mut s = [0.0; 3];
    for p in v {
        for k in 0..3 {
            s[k] += p[k];
        }
    }
    s.map(|x| x / n)
}

/// Readings grouped by label, in first-seen order, with outliers marked.
struct Group {
    label: String,
    values: Vec<[f64; 3]>,
    lines: Vec<usize>,
    kept: Vec<bool>,
}

fn group(readings: &[TrackerReading], opt: &AssistOptions) -> Vec<Group> {
    let mut groups: Vec<Group> = Vec::new();
    for r in readings {
        let v = [r.point.x_mm, r.point.y_mm, r.point.z_mm];
        match groups.iter_mut().find(|g| g.label == r.point.label) {
            Some(g) => {
                g.values.push(v);
                g.lines.push(r.line);
            }
            None => {
                groups.push(Group { label: r.point.label.clone(), values: vec![v], lines: vec![r.line], kept: vec![] })
            }
        }
    }
    for g in &mut groups {
        g.kept = vec![true; g.values.len()];
        if g.values.len() >= 3 {
            // Robust: distance from the component-wise median, threshold from the median distance.
            let med: [f64; 3] = std::array::from_fn(|k| median(g.values.iter().map(|v| v[k]).collect()));
            let d: Vec<f64> = g.values.iter().map(|v| dist3(*v, med)).collect();
            let thr = (opt.outlier_factor * median(d.clone())).max(opt.outlier_floor_mm);
            for (k, dk) in d.iter().enumerate() {
                g.kept[k] = *dk <= thr;
            }
        }
    }
    groups
}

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
struct Guide {
    c: [f64; 2],
    d: [f64; 2],
    resid: f64,
    alpha: f64,
}

/// Where the points the derivation reads sit among the mean points: resolved once per
/// [`assist`] call, so that the many derivations of the propagation look nothing up by
/// name. Slots are in sorted label order, the order the guide points enter their line fits.
struct Layout {
    /// Labels by slot (sorted, unique).
    labels: Vec<String>,
    /// W_cso, W_csx, W_csy.
    w: [Option<usize>; 3],
    /// Each guide's points (`X_*`, `Y_*`, `Z_*`): one prefix is one run of sorted labels.
    guide: [std::ops::Range<usize>; N_CHAINS],
    guide_l: [Option<usize>; N_CHAINS],
    guide_r: [Option<usize>; N_CHAINS],
    b: [Option<usize>; N_CHAINS],
    c: [Option<usize>; N_CHAINS],
    p: Option<usize>,
}

const W_LABELS: [&str; 3] = ["W_cso", "W_csx", "W_csy"];

impl Layout {
    /// `labels` sorted and unique.
    fn new(labels: Vec<String>) -> Layout {
        debug_assert!(labels.windows(2).all(|w| w[0] < w[1]));
        let at = |l: &str| labels.binary_search_by(|s| s.as_str().cmp(l)).ok();
        let guide = std::array::from_fn(|i| {
            let prefix = format!("{}_", GUIDES[i]);
            let lo = labels.partition_point(|l| l.as_str() < prefix.as_str());
            lo..lo + labels[lo..].iter().take_while(|l| l.starts_with(&prefix)).count()
        });
        Layout {
            w: W_LABELS.map(at),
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
fn frame(lay: &Layout, means: &[[f64; 3]]) -> Result<(WorldFrame, bool), AssistError> {
    let w = lay.w.map(|s| s.map(|s| means[s]));
    match (w[0], w[1], w[2]) {
        (Some(o), Some(x), Some(y)) => Ok((WorldFrame::from_points(o, x, y)?, true)),
        (None, None, None) => Ok((WorldFrame::identity(), false)),
        _ => {
            let names = |given: bool| -> Vec<&str> {
                (0..3).filter(|&k| w[k].is_some() == given).map(|k| W_LABELS[k]).collect()
            };
            Err(AssistError::PartialWorld { present: names(true).join(", "), missing: names(false).join(", ") })
        }
    }
}

/// World (x, y) of a tracker point.
fn world_xy(world: &WorldFrame, p: [f64; 3]) -> [f64; 2] {
    let v = world.to_world(p);
    [v[0], v[1]]
}

/// World (x, y) of every mean point, by slot.
fn fill_xy(world: &WorldFrame, means: &[[f64; 3]], xy: &mut Vec<[f64; 2]>) {
    xy.clear();
    xy.extend(means.iter().map(|p| world_xy(world, *p)));
}

/// A derivation whose points are those of the one being made but one, which does not build
/// the world frame: the guides and chains that do not read that point are its own.
#[derive(Clone, Copy)]
struct Unmoved<'a> {
    derived: &'a Derived,
    guides: &'a [Option<Guide>; N_CHAINS],
    moved: usize,
}

/// Derive from the points' world (x, y) by slot and the joints.
fn derive(
    lay: &Layout,
    xy: &[[f64; 2]],
    joints: Option<Joints>,
    opt: &AssistOptions,
    from: Option<Unmoved>,
) -> (Derived, [Option<Guide>; N_CHAINS]) {
    let at = |s: Option<usize>| s.map(|s| xy[s]);
    let nom = &opt.nominal;
    let reads = |s: Option<usize>| from.is_none_or(|f| s == Some(f.moved));
    // Guide i reads its own points only (its L and R among them). Of chain i, alpha, A_i and
    // the slider read guides i and i-1 and B_i; l2, l3 and the betas read B_i, C_i,
    // C_(i+1), P, and C1, C2 for the platform axis.
    let guide_moved: [bool; N_CHAINS] = std::array::from_fn(|i| from.is_none_or(|f| lay.guide[i].contains(&f.moved)));
    let slide_moved: [bool; N_CHAINS] =
        std::array::from_fn(|i| guide_moved[i] || guide_moved[(i + N_CHAINS - 1) % N_CHAINS] || reads(lay.b[i]));
    let platform_moved: [bool; N_CHAINS] = std::array::from_fn(|i| {
        [lay.b[i], lay.c[i], lay.c[(i + 1) % N_CHAINS], lay.p, lay.c[0], lay.c[1]].into_iter().any(reads)
    });
    let guides: [Option<Guide>; N_CHAINS] = std::array::from_fn(|i| {
        if let Some(f) = from
            && !guide_moved[i]
        {
            return f.guides[i];
        }
        let (c, mut d, resid) = tls_line(&xy[lay.guide[i].clone()])?;
        let sign = match (at(lay.guide_l[i]), at(lay.guide_r[i])) {
            (Some(l), Some(r)) => (r[0] - l[0]) * d[0] + (r[1] - l[1]) * d[1],
            _ => {
                let un = u(nom.chains[i].alpha);
                un[0] * d[0] + un[1] * d[1]
            }
        };
        if sign < 0.0 {
            d = [-d[0], -d[1]];
        }
        let ch = &nom.chains[i];
        let alpha = ch.alpha + wrap_pi(d[1].atan2(d[0]) - ch.alpha);
        Some(Guide { c, d, resid, alpha })
    });

    let mut out = match from {
        Some(f) => *f.derived,
        None => Derived::default(),
    };
    let q = joints;
    let (p, c1, c2) = (at(lay.p), at(lay.c[0]), at(lay.c[1]));
    let axis = match (c1, c2) {
        (Some(a), Some(b)) if platform_moved.contains(&true) => Some((b[1] - a[1]).atan2(b[0] - a[0])),
        _ => None,
    };
    for i in 0..N_CHAINS {
        let ch = &nom.chains[i];
        let dc = &mut out.chains[i];
        let b = at(lay.b[i]);
        if slide_moved[i] {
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
            (dc.slider_mm, dc.d0) = (None, None);
            if let (Some(b), Some(a), Some(g)) = (b, a_pt, g) {
                let s = (b[0] - a[0]) * g.d[0] + (b[1] - a[1]) * g.d[1];
                dc.slider_mm = Some(s);
                dc.d0 = q.map(|q| s - q.0[i]);
            }
        }
        if platform_moved[i] {
            let c = at(lay.c[i]);
            let cn = at(lay.c[(i + 1) % N_CHAINS]);
            let len = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).hypot(a[1] - b[1]);
            (dc.l2, dc.l3, dc.beta, dc.internal_beta) = (None, None, None, None);
            if let (Some(b), Some(c)) = (b, c) {
                dc.l2 = Some(len(b, c));
            }
            if let (Some(p), Some(c)) = (p, c) {
                dc.l3 = Some(len(p, c));
                if let Some(ax) = axis {
                    let beta = (p[1] - c[1]).atan2(p[0] - c[0]) - ax;
                    dc.beta = Some(ch.beta + wrap_pi(beta - ch.beta));
                }
                if let Some(cn) = cn {
                    let (v1, v2) = ([p[0] - c[0], p[1] - c[1]], [cn[0] - c[0], cn[1] - c[1]]);
                    let cross = v1[0] * v2[1] - v1[1] * v2[0];
                    let dot = v1[0] * v2[0] + v1[1] * v2[1];
                    dc.internal_beta = Some(cross.abs().atan2(dot));
                }
            }
        }
    }
    (out, guides)
}

/// The label of the guide point farthest from its fitted line (the last of equals).
fn worst_point<'a>(lay: &'a Layout, xy: &[[f64; 2]], i: usize, g: &Guide) -> &'a str {
    let (c, d) = (g.c, g.d);
    lay.guide[i]
        .clone()
        .map(|s| (s, ((xy[s][0] - c[0]) * d[1] - (xy[s][1] - c[1]) * d[0]).abs()))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map_or("", |(s, _)| lay.labels[s].as_str())
}

/// Derive the assistant parameters from tracker readings.
pub fn assist(input: &AssistInput, opt: &AssistOptions) -> Result<AssistReport, AssistError> {
    let groups = group(&input.readings, opt);
    let mut warnings = Vec::new();
    let mut notes = Vec::new();
    // Mean points by slot (sorted label order); `slot[k]` is group k's.
    let mut order: Vec<usize> = (0..groups.len()).collect();
    order.sort_by(|&a, &b| groups[a].label.cmp(&groups[b].label));
    let mut slot = vec![0; groups.len()];
    for (s, &k) in order.iter().enumerate() {
        slot[k] = s;
    }
    let lay = Layout::new(order.iter().map(|&k| groups[k].label.clone()).collect());
    let means: Vec<[f64; 3]> = order
        .iter()
        .map(|&k| {
            let g = &groups[k];
            let kept: Vec<[f64; 3]> = g.values.iter().zip(&g.kept).filter(|(_, k)| **k).map(|(v, _)| *v).collect();
            mean3(&kept)
        })
        .collect();
    let joints = if input.joints.is_empty() {
        notes.push("no joint readings at the assistant pose: d0 not derived (give --joints)".to_string());
        None
    } else {
        let n = input.joints.len() as f64;
        Some(Joints(std::array::from_fn(|k| input.joints.iter().map(|q| q.0[k]).sum::<f64>() / n)))
    };
    let (world, has_w) = frame(&lay, &means)?;
    let mut base_xy = Vec::with_capacity(means.len());
    fill_xy(&world, &means, &mut base_xy);
    let (derived, guides) = derive(&lay, &base_xy, joints, opt, None);
    if !has_w {
        notes.push("no W points (W_cso, W_csx, W_csy): the points are taken as already in the world frame".to_string());
    }

    // Labels, spreads, outliers, pooled point noise.
    let mut labels = Vec::new();
    let (mut ss, mut dof) = (0.0, 0usize);
    for (gk, g) in groups.iter().enumerate() {
        let m = means[slot[gk]];
        let kept: Vec<[f64; 3]> = g.values.iter().zip(&g.kept).filter(|(_, k)| **k).map(|(v, _)| *v).collect();
        let spread = (kept.iter().map(|v| dist3(*v, m).powi(2)).sum::<f64>() / kept.len() as f64).sqrt();
        ss += kept.iter().map(|v| dist3(*v, m).powi(2)).sum::<f64>();
        dof += kept.len() - 1;
        let med: [f64; 3] = std::array::from_fn(|k| median(g.values.iter().map(|v| v[k]).collect()));
        let excluded: Vec<(usize, f64)> = (0..g.values.len())
            .filter(|&k| !g.kept[k])
            .map(|k| (if g.lines[k] > 0 { g.lines[k] } else { k + 1 }, dist3(g.values[k], med)))
            .collect();
        for (at, d) in &excluded {
            let where_ = if g.lines.iter().any(|l| *l > 0) { format!("line {at}") } else { format!("reading {at}") };
            warnings.push(format!(
                "{}: {where_} is {d:.3} mm from the median of its {} readings; excluded as an outlier",
                g.label,
                g.values.len()
            ));
        }
        if g.values.len() == 2 && dist3(g.values[0], g.values[1]) > opt.outlier_floor_mm {
            warnings.push(format!(
                "{}: its two readings are {:.3} mm apart; cannot tell which is wrong (measure it a third time)",
                g.label,
                dist3(g.values[0], g.values[1])
            ));
        }
        if spread > opt.spread_tol_mm {
            warnings.push(format!(
                "{}: kept readings spread {:.3} mm rms (tolerance {:.3} mm)",
                g.label, spread, opt.spread_tol_mm
            ));
        }
        labels.push(LabelSummary {
            label: g.label.clone(),
            readings: g.values.len(),
            excluded,
            mean_tracker: m,
            world: world.to_world(m),
            spread_mm: spread,
        });
    }
    let (point_sd_um, point_sd_from_rounds) =
        if dof >= 3 { ((ss / (3.0 * dof as f64)).sqrt() * 1e3, true) } else { (opt.tracker_sd_um, false) };
    if !point_sd_from_rounds {
        notes.push(format!(
            "too few repeated readings to estimate the point noise: {} um per coordinate assumed",
            opt.tracker_sd_um
        ));
    }

    // Propagated uncertainty: central differences over every mean coordinate.
    let base = derived.flat();
    // The W points' share is kept apart: the world frame is built once from them and every
    // point and grid pose is measured in it, so its error is common to all of them.
    let mut var = vec![0.0; N_DERIVED];
    let mut var_frame = vec![0.0; N_DERIVED];
    // The 21 parameters' covariance from the same derivatives: shared points correlate them.
    let mut cov_params = ParamMatrix::zeros();
    let h = 1e-4;
    // One coordinate is moved in place and put back. Moving a point that does not build the
    // frame leaves the frame and every other point's world (x, y) as they are: only its own
    // is recomputed.
    let (mut m, mut xy) = (means.clone(), base_xy.clone());
    for (gk, g) in groups.iter().enumerate() {
        let is_w = g.label.starts_with("W_cs");
        let s = slot[gk];
        let builds_frame = lay.w.contains(&Some(s));
        let n_kept = g.kept.iter().filter(|k| **k).count().max(1) as f64;
        let sd_mean = point_sd_um * 1e-3 / n_kept.sqrt();
        for k in 0..3 {
            let orig = m[s][k];
            let mut moved = |v: f64| -> Option<Derived> {
                m[s][k] = v;
                if builds_frame {
                    let (w, _) = frame(&lay, &m).ok()?;
                    fill_xy(&w, &m, &mut xy);
                } else {
                    xy[s] = world_xy(&world, m[s]);
                }
                let from = (!builds_frame).then_some(Unmoved { derived: &derived, guides: &guides, moved: s });
                Some(derive(&lay, &xy, joints, opt, from).0)
            };
            let (dp, dm) = (moved(orig + h), moved(orig - h));
            m[s][k] = orig;
            if builds_frame {
                xy.copy_from_slice(&base_xy);
            } else {
                xy[s] = base_xy[s];
            }
            let (Some(dp), Some(dm)) = (dp, dm) else {
                continue;
            };
            let (fp, fm) = (dp.flat(), dm.flat());
            let mut grad = ParamVector::zeros();
            for j in 0..N_DERIVED {
                if let (Some(a), Some(b)) = (fp[j], fm[j]) {
                    let dj = (a - b) / (2.0 * h);
                    let v = if is_w { &mut var_frame[j] } else { &mut var[j] };
                    *v += (dj * sd_mean).powi(2);
                    if j % PER_DERIVED < PER_CHAIN {
                        grad[j / PER_DERIVED * PER_CHAIN + j % PER_DERIVED] = dj * sd_mean;
                    }
                }
            }
            if !is_w {
                cov_params += grad * grad.transpose();
            }
        }
    }
    let sig = |v: &[f64]| -> Vec<f64> {
        (0..N_DERIVED).map(|j| if base[j].is_some() { v[j].sqrt() } else { f64::INFINITY }).collect()
    };
    let (sigma_propagated, sigma_world_frame) = (sig(&var), sig(&var_frame));
    if has_w {
        // The frame's rotation shows in every alpha alike; say how big it is next to the
        // line fits' own uncertainty, so that nobody mistakes it for a guide error.
        let (fr, fit) = (sigma_world_frame[0], sigma_propagated[0]);
        if fr.is_finite() && fit.is_finite() {
            notes.push(format!(
                "world frame from W points {:.0} mm apart: its rotation is uncertain by {:.4} deg ({:.0} arcsec), \
                 against {:.4} deg for the alpha_1 line fit; it is common to every alpha and to every pose measured in this frame",
                opt.w_axis_mm,
                fr.to_degrees(),
                fr.to_degrees() * 3600.0,
                fit.to_degrees()
            ));
        }
    }

    // Rounds: the k-th reading of every label (an excluded one replaced by the label's mean).
    let n_rounds = groups.iter().map(|g| g.values.len()).max().unwrap_or(0);
    let same = groups.iter().all(|g| g.values.len() == n_rounds);
    let mut per_round = Vec::new();
    let mut sigma_rounds: Option<Vec<f64>> = None;
    if n_rounds >= 2 && same {
        for r in 0..n_rounds {
            for (gk, g) in groups.iter().enumerate() {
                // Every round in the one world frame of the mean W points (see above): the
                // frame is `world` itself.
                let own = g.kept[r] && !g.label.starts_with("W_cs");
                m[slot[gk]] = if own { g.values[r] } else { means[slot[gk]] };
            }
            fill_xy(&world, &m, &mut xy);
            per_round.push(derive(&lay, &xy, joints, opt, None).0);
        }
        let nr = per_round.len() as f64;
        if per_round.len() >= 2 {
            let flats: Vec<[Option<f64>; N_DERIVED]> = per_round.iter().map(Derived::flat).collect();
            sigma_rounds = Some(
                (0..N_DERIVED)
                    .map(|j| {
                        let vals: Vec<f64> = flats.iter().filter_map(|f| f[j]).collect();
                        if vals.len() < 2 {
                            return f64::INFINITY;
                        }
                        let mu = vals.iter().sum::<f64>() / vals.len() as f64;
                        let var = vals.iter().map(|v| (v - mu).powi(2)).sum::<f64>() / (vals.len() as f64 - 1.0);
                        (var / nr).sqrt()
                    })
                    .collect(),
            );
        }
    } else if n_rounds >= 2 {
        notes.push("labels were measured different numbers of times: no per-round derivation".to_string());
    }

    if let Some(rounds) = &sigma_rounds {
        for (j, (&r, &p)) in rounds.iter().zip(&sigma_propagated).enumerate() {
            let (chain, k) = (j / PER_DERIVED, j % PER_DERIVED);
            if k < PER_CHAIN && r.is_finite() && p.is_finite() && r > ROUNDS_DISAGREE * p {
                let kind = ParamKind::ALL[k];
                warnings.push(format!(
                    "{}_{}: its rounds scatter more than the tracker noise explains (standard error {:.4} {u} over the rounds, {:.4} {u} from the point noise): the rounds' figure is used; check the points of that chain round by round",
                    kind.name(),
                    chain + 1,
                    kind.to_display(r),
                    kind.to_display(p),
                    u = kind.display_unit()
                ));
            }
        }
    }

    // Consistency checks.
    checks(&lay, &means, &base_xy, &derived, &guides, &labels, opt, &mut warnings);
    let zs: Vec<(f64, &str)> = labels.iter().map(|l| (l.world[2], l.label.as_str())).collect();
    let z_rms_mm = (zs.iter().map(|(z, _)| z * z).sum::<f64>() / zs.len().max(1) as f64).sqrt();
    let (z_max_mm, z_max_label) =
        zs.iter().map(|(z, l)| (z.abs(), l.to_string())).max_by(|a, b| a.0.total_cmp(&b.0)).unwrap_or_default();

    let mut report = AssistReport {
        assist: AssistParams::independent(opt.nominal, ParamVector::from_element(f64::INFINITY)),
        derived,
        sigma_propagated,
        sigma_world_frame,
        sigma_rounds,
        per_round,
        point_sd_um,
        point_sd_from_rounds,
        labels,
        world,
        world_from_w_points: has_w,
        z_rms_mm,
        z_max_mm,
        z_max_label,
        warnings,
        notes,
    };
    let mut params = opt.nominal;
    let mut sigma = ParamVector::from_element(f64::INFINITY);
    for i in 0..N_CHAINS {
        for kind in ParamKind::ALL {
            if let Some(v) = derived.chains[i].param(kind) {
                *params.chains[i].get_mut(kind) = v;
                sigma[param_index(i, kind)] = report.combined(i * PER_DERIVED + kind.offset());
            }
        }
    }
    debug_assert_eq!(sigma.len(), N_PARAMS);
    report.assist = AssistParams { params, sigma, correlation: correlation_of(&cov_params, &sigma) };
    Ok(report)
}

/// The correlation of the propagated covariance, for the parameters that were measured:
/// the rounds' spread may raise a sigma (the combined sigma is the larger), the correlation
/// the shared points give stays.
fn correlation_of(cov: &ParamMatrix, sigma: &ParamVector) -> ParamMatrix {
    let sd = ParamVector::from_fn(|j, _| cov[(j, j)].max(0.0).sqrt());
    ParamMatrix::from_fn(|i, j| {
        if i == j {
            1.0
        } else if sigma[i].is_finite() && sigma[j].is_finite() && sd[i] > 0.0 && sd[j] > 0.0 {
            (cov[(i, j)] / (sd[i] * sd[j])).clamp(-1.0, 1.0)
        } else {
            0.0
        }
    })
}

#[allow(clippy::too_many_arguments)]
fn checks(
    lay: &Layout,
    means: &[[f64; 3]],
    xy: &[[f64; 2]],
    d: &Derived,
    guides: &[Option<Guide>],
    labels: &[LabelSummary],
    opt: &AssistOptions,
    warnings: &mut Vec<String>,
) {
    if let [Some(o), Some(x), Some(y)] = lay.w.map(|s| s.map(|s| means[s])) {
        for (name, p) in [("W_csx", x), ("W_csy", y)] {
            let dist = dist3(o, p);
            if (dist - opt.w_axis_mm).abs() > opt.w_tol_mm {
                warnings.push(format!(
                    "W_cso-{name} = {dist:.3} mm, expected {:.3} +- {:.3} mm",
                    opt.w_axis_mm, opt.w_tol_mm
                ));
            }
        }
        let (a, b) = ([x[0] - o[0], x[1] - o[1], x[2] - o[2]], [y[0] - o[0], y[1] - o[1], y[2] - o[2]]);
        let dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        let na = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
        let nb = (b[0] * b[0] + b[1] * b[1] + b[2] * b[2]).sqrt();
        if na > 0.0 && nb > 0.0 {
            let ang = (dot / (na * nb)).clamp(-1.0, 1.0).acos().to_degrees();
            if (ang - 90.0).abs() > opt.w_orth_tol_deg {
                warnings.push(format!(
                    "angle W_csx-W_cso-W_csy = {ang:.3} deg, expected 90 +- {:.3} deg",
                    opt.w_orth_tol_deg
                ));
            }
        }
    }
    for i in 0..N_CHAINS {
        let ch = &opt.nominal.chains[i];
        if let Some(l2) = d.chains[i].l2
            && (l2 - ch.l2).abs() > opt.length_tol_mm
        {
            warnings.push(format!(
                "linkage B{n}-C{n} = {l2:.3} mm, expected {:.3} +- {:.3} mm (check B{n} and C{n})",
                ch.l2,
                opt.length_tol_mm,
                n = i + 1
            ));
        }
        if let Some(l3) = d.chains[i].l3
            && (l3 - ch.l3).abs() > opt.length_tol_mm
        {
            warnings.push(format!(
                "platform radius P-C{n} = {l3:.3} mm, expected {:.3} +- {:.3} mm (check P and C{n})",
                ch.l3,
                opt.length_tol_mm,
                n = i + 1
            ));
        }
        if let Some(g) = &guides[i]
            && g.resid > opt.line_tol_mm
        {
            warnings.push(format!(
                "guide {}: {} is {:.3} mm off the fitted line (tolerance {:.3} mm)",
                GUIDES[i],
                worst_point(lay, xy, i, g),
                g.resid,
                opt.line_tol_mm
            ));
        }
    }
    let c: Vec<Option<[f64; 3]>> = ["C1", "C2", "C3"].iter().map(|l| labels_world(labels, l)).collect();
    if let (Some(a), Some(b), Some(e)) = (c[0], c[1], c[2]) {
        let s = [dist2(a, b), dist2(b, e), dist2(e, a)];
        let (mx, mn) = (s[0].max(s[1]).max(s[2]), s[0].min(s[1]).min(s[2]));
        if mx - mn > opt.triangle_tol_mm {
            warnings.push(format!(
                "platform triangle not equilateral: C1-C2 {:.3}, C2-C3 {:.3}, C3-C1 {:.3} mm (sides differ by {:.3} mm, tolerance {:.3} mm)",
                s[0],
                s[1],
                s[2],
                mx - mn,
                opt.triangle_tol_mm
            ));
        }
    }
    for l in labels {
        if l.world[2].abs() > opt.plane_tol_mm {
            warnings.push(format!(
                "{} is {:.3} mm out of the world plane (tolerance {:.3} mm)",
                l.label, l.world[2], opt.plane_tol_mm
            ));
        }
    }
}

fn labels_world(labels: &[LabelSummary], l: &str) -> Option<[f64; 3]> {
    labels.iter().find(|s| s.label == l).map(|s| s.world)
}

fn dist2(a: [f64; 3], b: [f64; 3]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::measure::tracker_csv::read_tracker_csv;
    use crate::sim::{CampaignConfig, Scenario, simulate};
    use std::path::Path;

    fn fixture(name: &str) -> AssistInput {
        let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/paper").join(name);
        AssistInput::from_file(&read_tracker_csv(&p).unwrap(), vec![])
    }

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
        // model.md: Table 5's sliders sit at 141.47, 134.64, 121.30 mm from A_i; Table 6's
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

    #[test]
    fn simulated_campaign_recovers_the_truth_within_sigma() {
        let c = simulate(&CampaignConfig::paper(Scenario::Fig3, 21)).unwrap();
        let input = AssistInput::from_points(&c.assistant_points, vec![c.assistant_joints]);
        let r = assist(&input, &AssistOptions::default()).unwrap();
        assert!(r.world_from_w_points && r.point_sd_from_rounds);
        assert!((r.point_sd_um - 10.0).abs() < 3.0, "{}", r.point_sd_um);
        assert_eq!(r.per_round.len(), 4);
        assert!(r.warnings.is_empty(), "{:?}", r.warnings);
        // The measurement happens in the measured world frame: compare with the truth
        // expressed in it (beta and l3 against the true platform axis), in sigmas.
        let floor = c.floor_params_with(true, false);
        for i in 0..3 {
            for kind in ParamKind::ALL {
                let j = param_index(i, kind);
                let (got, want, s) =
                    (r.assist.params.chains[i].get(kind), floor.chains[i].get(kind), r.assist.sigma[j]);
                assert!(s.is_finite() && s > 0.0, "{kind:?}_{}", i + 1);
                assert!((got - want).abs() < 5.0 * s + 1e-9, "{}_{}: {got} vs {want}, sigma {s}", kind.name(), i + 1);
            }
        }
        // alpha from the 5-point line fit: about a millidegree (model.md: about 0.0014 deg).
        let s_alpha = r.assist.sigma[param_index(0, ParamKind::Alpha)].to_degrees();
        assert!(s_alpha > 2e-4 && s_alpha < 5e-3, "{s_alpha}");
    }

    #[test]
    fn template_from_the_report_measures_grid_poses_like_the_campaign() {
        let c = simulate(&CampaignConfig::paper(Scenario::Fig5, 4)).unwrap();
        let r = assist(&AssistInput::from_points(&c.assistant_points, vec![]), &AssistOptions::default()).unwrap();
        let tpl = r.template().unwrap();
        let o = &c.grid[10];
        let pose =
            tpl.fit_near(crate::sim::campaign::platform_xy(&c.grid_points[10], &r.world), o.target.theta).unwrap();
        assert!((pose.x - o.measured.x).abs() < 1e-9 && (pose.theta - o.measured.theta).abs() < 1e-12);
    }

    #[test]
    fn outliers_are_named_and_excluded() {
        let c = simulate(&CampaignConfig::paper(Scenario::Fig4, 2)).unwrap();
        let mut pts = c.assistant_points.clone();
        let k = pts.iter().position(|p| p.label == "C2").unwrap();
        pts[k].x_mm += 5.0;
        let bad = assist(&AssistInput::from_points(&pts, vec![]), &AssistOptions::default()).unwrap();
        let good = assist(&AssistInput::from_points(&c.assistant_points, vec![]), &AssistOptions::default()).unwrap();
        assert!(
            bad.warnings.iter().any(|w| w.starts_with("C2: reading 1 is ") && w.contains("excluded")),
            "{:?}",
            bad.warnings
        );
        let l = bad.labels.iter().find(|l| l.label == "C2").unwrap();
        assert_eq!(l.excluded.len(), 1);
        assert!((l.excluded[0].1 - 5.0).abs() < 0.05, "{:?}", l.excluded);
        // The excluded reading does not move the result by more than noise.
        let (a, b) = (bad.assist.params.chains[1].l3, good.assist.params.chains[1].l3);
        assert!((a - b).abs() < 0.02, "{a} vs {b}");
    }

    #[test]
    fn partial_w_points_are_an_error_naming_them() {
        let mut pts = simulate(&CampaignConfig::paper(Scenario::Fig4, 2)).unwrap().assistant_points;
        pts.retain(|p| p.label != "W_csy");
        let e = assist(&AssistInput::from_points(&pts, vec![]), &AssistOptions::default()).unwrap_err();
        assert!(e.to_string().contains("W_cso, W_csx given but W_csy missing"), "{e}");
    }

    #[test]
    fn w_points_out_of_tolerance_are_flagged() {
        let mut pts = simulate(&CampaignConfig::paper(Scenario::Fig4, 2)).unwrap().assistant_points;
        for p in pts.iter_mut().filter(|p| p.label == "W_csx") {
            p.x_mm += 1.0;
            p.y_mm += 1.0;
        }
        let r = assist(&AssistInput::from_points(&pts, vec![]), &AssistOptions::default()).unwrap();
        let w = r.warnings.join("\n");
        assert!(w.contains("W_cso-W_csx = "), "{w}");
    }
}

/// The derivation as it was before the slot layout (labels looked up in a map of mean
/// points, the map copied for every moved coordinate), kept to show that the fast path
/// gives the same bits.
#[cfg(test)]
mod reference {
    use super::*;
    use crate::sim::{CampaignConfig, Scenario, simulate};
    use std::collections::BTreeMap;

    /// A fitted guide: centroid, direction (oriented), largest residual and its label.
    #[derive(Debug, Clone)]
    pub struct Guide {
        pub c: [f64; 2],
        pub d: [f64; 2],
        pub resid: f64,
        pub worst: String,
    }

    /// What `derive` returns: the values, the world frame, whether it came from W points,
    /// and the fitted guides.
    pub type Derivation = (Derived, WorldFrame, bool, Vec<Option<Guide>>);

    /// Derive from mean points (tracker frame) and joints. Also returns the world frame.
    pub fn derive(
        means: &BTreeMap<String, [f64; 3]>,
        joints: Option<Joints>,
        opt: &AssistOptions,
    ) -> Result<Derivation, AssistError> {
        let w: Vec<Option<&[f64; 3]>> = ["W_cso", "W_csx", "W_csy"].iter().map(|l| means.get(*l)).collect();
        let (world, has_w) = match (w[0], w[1], w[2]) {
            (Some(o), Some(x), Some(y)) => (WorldFrame::from_points(*o, *x, *y)?, true),
            (None, None, None) => (WorldFrame::identity(), false),
            _ => {
                let names = ["W_cso", "W_csx", "W_csy"];
                let present: Vec<&str> = (0..3).filter(|&k| w[k].is_some()).map(|k| names[k]).collect();
                let missing: Vec<&str> = (0..3).filter(|&k| w[k].is_none()).map(|k| names[k]).collect();
                return Err(AssistError::PartialWorld { present: present.join(", "), missing: missing.join(", ") });
            }
        };
        let xy = |l: &str| {
            means.get(l).map(|p| {
                let v = world.to_world(*p);
                [v[0], v[1]]
            })
        };
        let nom = &opt.nominal;
        let guides: Vec<Option<Guide>> = (0..N_CHAINS)
            .map(|i| {
                let prefix = format!("{}_", GUIDES[i]);
                let labels: Vec<&String> = means.keys().filter(|l| l.starts_with(&prefix)).collect();
                let pts: Vec<[f64; 2]> = labels.iter().filter_map(|l| xy(l)).collect();
                let (c, mut d, resid) = tls_line(&pts)?;
                let (l, r) = (xy(&format!("{prefix}L")), xy(&format!("{prefix}R")));
                let sign = match (l, r) {
                    (Some(l), Some(r)) => (r[0] - l[0]) * d[0] + (r[1] - l[1]) * d[1],
                    _ => {
                        let un = u(nom.chains[i].alpha);
                        un[0] * d[0] + un[1] * d[1]
                    }
                };
                if sign < 0.0 {
                    d = [-d[0], -d[1]];
                }
                let worst = labels
                    .iter()
                    .filter_map(|l| xy(l).map(|p| (l, ((p[0] - c[0]) * d[1] - (p[1] - c[1]) * d[0]).abs())))
                    .max_by(|a, b| a.1.total_cmp(&b.1))
                    .map(|(l, _)| l.to_string())
                    .unwrap_or_default();
                Some(Guide { c, d, resid, worst })
            })
            .collect();

        let mut out = Derived::default();
        let q = joints;
        let (p, c1, c2) = (xy("P"), xy("C1"), xy("C2"));
        let axis = match (c1, c2) {
            (Some(a), Some(b)) => Some((b[1] - a[1]).atan2(b[0] - a[0])),
            _ => None,
        };
        for i in 0..N_CHAINS {
            let ch = &nom.chains[i];
            let dc = &mut out.chains[i];
            let g = guides[i].as_ref();
            let gp = guides[(i + N_CHAINS - 1) % N_CHAINS].as_ref();
            if let Some(g) = g {
                let a = g.d[1].atan2(g.d[0]);
                dc.alpha = Some(ch.alpha + wrap_pi(a - ch.alpha));
            }
            let a_pt = match (g, gp) {
                (Some(g), Some(gp)) => {
                    line_intersection_t(g.c, g.d, gp.c, gp.d).map(|t| [g.c[0] + t * g.d[0], g.c[1] + t * g.d[1]])
                }
                _ => None,
            };
            if let Some(a) = a_pt {
                dc.xa = Some(a[0]);
                dc.ya = Some(a[1]);
            }
            let b = xy(&format!("B{}", i + 1));
            let c = xy(&format!("C{}", i + 1));
            let cn = xy(&format!("C{}", (i + 1) % N_CHAINS + 1));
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
                if let Some(cn) = cn {
                    let (v1, v2) = ([p[0] - c[0], p[1] - c[1]], [cn[0] - c[0], cn[1] - c[1]]);
                    let cross = v1[0] * v2[1] - v1[1] * v2[0];
                    let dot = v1[0] * v2[0] + v1[1] * v2[1];
                    dc.internal_beta = Some(cross.abs().atan2(dot));
                }
            }
            if let (Some(b), Some(a), Some(g)) = (b, a_pt, g) {
                let s = (b[0] - a[0]) * g.d[0] + (b[1] - a[1]) * g.d[1];
                dc.slider_mm = Some(s);
                dc.d0 = q.map(|q| s - q.0[i]);
            }
        }
        Ok((out, world, has_w, guides))
    }

    /// Derived values, propagated sigmas (points, frame), per-round values and each guide's
    /// worst point and residual.
    type OldAssist = (Derived, Vec<f64>, Vec<f64>, Vec<Derived>, Vec<(String, f64)>);

    /// What [`assist`] says (for the guide warnings, their worst points), computed the old
    /// way from the same groups and point noise.
    fn old_assist(input: &AssistInput, opt: &AssistOptions, point_sd_um: f64) -> OldAssist {
        let groups = group(&input.readings, opt);
        let means: BTreeMap<String, [f64; 3]> = groups
            .iter()
            .map(|g| {
                let kept: Vec<[f64; 3]> = g.values.iter().zip(&g.kept).filter(|(_, k)| **k).map(|(v, _)| *v).collect();
                (g.label.clone(), mean3(&kept))
            })
            .collect();
        let n = input.joints.len() as f64;
        let joints = (!input.joints.is_empty())
            .then(|| Joints(std::array::from_fn(|k| input.joints.iter().map(|q| q.0[k]).sum::<f64>() / n)));
        let (derived, .., guides) = derive(&means, joints, opt).unwrap();
        let worst = guides.iter().flatten().map(|g| (g.worst.clone(), g.resid)).collect();
        let base = derived.flat();
        let (mut var, mut var_frame) = (vec![0.0; N_DERIVED], vec![0.0; N_DERIVED]);
        let h = 1e-4;
        for g in &groups {
            let is_w = g.label.starts_with("W_cs");
            let n_kept = g.kept.iter().filter(|k| **k).count().max(1) as f64;
            let sd_mean = point_sd_um * 1e-3 / n_kept.sqrt();
            for k in 0..3 {
                let mut plus = means.clone();
                let mut minus = means.clone();
                plus.get_mut(&g.label).unwrap()[k] += h;
                minus.get_mut(&g.label).unwrap()[k] -= h;
                let (Ok((dp, ..)), Ok((dm, ..))) = (derive(&plus, joints, opt), derive(&minus, joints, opt)) else {
                    continue;
                };
                let (fp, fm) = (dp.flat(), dm.flat());
                for j in 0..N_DERIVED {
                    if let (Some(a), Some(b)) = (fp[j], fm[j]) {
                        let dj = (a - b) / (2.0 * h);
                        let v = if is_w { &mut var_frame[j] } else { &mut var[j] };
                        *v += (dj * sd_mean).powi(2);
                    }
                }
            }
        }
        let sig = |v: &[f64]| -> Vec<f64> {
            (0..N_DERIVED).map(|j| if base[j].is_some() { v[j].sqrt() } else { f64::INFINITY }).collect()
        };
        let mut per_round = Vec::new();
        let n_rounds = groups.iter().map(|g| g.values.len()).max().unwrap_or(0);
        if n_rounds >= 2 && groups.iter().all(|g| g.values.len() == n_rounds) {
            for r in 0..n_rounds {
                let m: BTreeMap<String, [f64; 3]> = groups
                    .iter()
                    .map(|g| {
                        let own = g.kept[r] && !g.label.starts_with("W_cs");
                        (g.label.clone(), if own { g.values[r] } else { means[&g.label] })
                    })
                    .collect();
                if let Ok((d, ..)) = derive(&m, joints, opt) {
                    per_round.push(d);
                }
            }
        }
        (derived, sig(&var), sig(&var_frame), per_round, worst)
    }

    fn bits(d: &Derived) -> Vec<Option<u64>> {
        d.flat().iter().map(|v| v.map(f64::to_bits)).collect()
    }

    #[test]
    fn slot_layout_gives_the_same_bits_as_the_label_map() {
        for (seed, scenario) in [(3, Scenario::Fig3), (8, Scenario::Fig4), (13, Scenario::Fig5)] {
            let c = simulate(&CampaignConfig::paper(scenario, seed)).unwrap();
            let mut pts = c.assistant_points.clone();
            // A bent guide (named in a warning), an outlier, labels the derivation does not
            // use or that sort between the ones it does, and a shuffled file order.
            for p in pts.iter_mut() {
                match p.label.as_str() {
                    "Y_3" => p.x_mm += 0.3,
                    "Z_2" => p.y_mm -= 0.2,
                    _ => {}
                }
            }
            let k = pts.iter().position(|p| p.label == "B2").unwrap();
            pts[k].x_mm += 4.0;
            for (from, to) in [("X_3", "X_3b"), ("W_csx", "W_csq"), ("C3", "Cz")] {
                let copies: Vec<TrackerPoint> = pts
                    .iter()
                    .filter(|p| p.label == from)
                    .map(|p| TrackerPoint { label: to.to_string(), y_mm: p.y_mm + 1.0, ..p.clone() })
                    .collect();
                pts.extend(copies);
            }
            let n = pts.len();
            pts.rotate_left(seed as usize % n);
            pts.reverse();
            let opt = AssistOptions::default();
            for (input, with_w) in [
                (AssistInput::from_points(&pts, vec![c.assistant_joints]), true),
                (
                    AssistInput::from_points(
                        &pts.iter().filter(|p| !p.label.starts_with("W_cs")).cloned().collect::<Vec<_>>(),
                        vec![],
                    ),
                    false,
                ),
            ] {
                let r = assist(&input, &opt).unwrap();
                assert_eq!(r.world_from_w_points, with_w);
                let (derived, sp, sw, per_round, worst) = old_assist(&input, &opt, r.point_sd_um);
                assert_eq!(bits(&r.derived), bits(&derived));
                assert_eq!(
                    r.sigma_propagated.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                    sp.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
                );
                assert_eq!(
                    r.sigma_world_frame.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                    sw.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
                );
                assert_eq!(r.per_round.len(), 4);
                assert_eq!(
                    r.per_round.iter().map(bits).collect::<Vec<_>>(),
                    per_round.iter().map(bits).collect::<Vec<_>>()
                );
                // The guide warnings name the same worst points.
                let named: Vec<&str> = r
                    .warnings
                    .iter()
                    .filter(|w| w.starts_with("guide "))
                    .map(|w| w.split(' ').nth(2).unwrap())
                    .collect();
                let over: Vec<&str> =
                    worst.iter().filter(|(_, resid)| *resid > opt.line_tol_mm).map(|(l, _)| l.as_str()).collect();
                assert!(!over.is_empty());
                assert_eq!(named, over);
            }
        }
    }
}

#[cfg(test)]
mod sigma_check {
    use super::*;
    use crate::sim::{CampaignConfig, Scenario, simulate};

    /// Over many simulated campaigns, the error of each derived parameter (against the
    /// truth in the measured world frame) divided by its stated sigma has an rms near 1: the
    /// uncertainty is neither hidden nor inflated.
    #[test]
    fn stated_sigma_matches_the_spread_over_campaigns() {
        let n = 40;
        let mut z2 = [0.0; N_PARAMS];
        let mut count = [0usize; N_PARAMS];
        for seed in 0..n {
            let c = simulate(&CampaignConfig::paper(Scenario::Fig4, 1000 + seed)).unwrap();
            let r = assist(
                &AssistInput::from_points(&c.assistant_points, vec![c.assistant_joints]),
                &AssistOptions::default(),
            )
            .unwrap();
            // The truth in the measured world frame, in its own platform frame: beta and l3
            // are measured against the true C1 -> C2 axis, alpha and A in the W points' frame.
            let floor = c.floor_params_with(true, false).to_vector();
            let got = r.assist.params.to_vector();
            for j in 0..N_PARAMS {
                let s = r.assist.sigma[j];
                if s.is_finite() {
                    z2[j] += ((got[j] - floor[j]) / s).powi(2);
                    count[j] += 1;
                }
            }
        }
        for kind in ParamKind::ALL {
            // Pool the three chains of one kind.
            let (s, k): (f64, usize) =
                (0..N_CHAINS).map(|i| param_index(i, kind)).fold((0.0, 0), |(s, k), j| (s + z2[j], k + count[j]));
            assert_eq!(k, 3 * n as usize, "{kind:?} derived in every campaign");
            let rms = (s / k as f64).sqrt();
            assert!(rms > 0.5 && rms < 1.3, "{}: rms of error/sigma = {rms:.3}", kind.name());
        }
    }
}
