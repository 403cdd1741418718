//! What the screens show, already computed: `update` fills these from the core (through
//! `derive`), views only lay them out. No view computes a number.

use super::status::Tone;
use prrcal::identify::{ErrorStats, Method};
use prrcal::model::{Joints, Params, Pose};

/// What the calibration predicts for the stage in use (approached from above, later).
#[derive(Debug, Clone, PartialEq)]
pub struct InUseLine {
    /// "from above, 1 h after the grid".
    pub case: String,
    pub reversal_um: f64,
    pub drift_um_per_h: f64,
    pub rms_um: f64,
    pub rms_arcsec: f64,
    pub upper95_um: f64,
    pub upper95_arcsec: f64,
}

/// Step 2: the world-frame points and their checks.
#[derive(Debug, Clone, PartialEq)]
pub struct WorldView {
    /// Per W label: mean position (tracker frame, mm), spread over rounds (um), rounds.
    pub points: Vec<(String, [f64; 3], f64, usize)>,
    /// |W_csx - W_cso| and |W_csy - W_cso| (mm): 20 mm by design.
    pub dist_x_mm: Option<f64>,
    pub dist_y_mm: Option<f64>,
    /// Angle between the two axes (deg): 90 by design.
    pub angle_deg: Option<f64>,
    /// Whether the frame could be built (and why not).
    pub frame_error: Option<String>,
    pub warnings: Vec<String>,
}

/// One derived parameter of the three chains with its uncertainty, in display units
/// (`None`: not derivable from the points so far).
#[derive(Debug, Clone, PartialEq)]
pub struct ParamRow {
    pub label: &'static str,
    pub unit: &'static str,
    pub cells: [Option<(f64, Option<f64>)>; 3],
}

/// Step 3: the parameters derived so far from the assistant points.
#[derive(Debug, Clone, PartialEq)]
pub struct AssistView {
    /// alpha, A (xa, ya), l2, l3, beta, d0 (d0 needs the joint readings).
    pub rows: Vec<ParamRow>,
    /// The paper's internal angle at C_i (Table 7), deg, when derivable.
    pub internal_beta_deg: [Option<f64>; 3],
    /// Consistency warnings, each naming the labels (the failures not among them).
    pub warnings: Vec<String>,
    /// Checks that fail far beyond what tracker noise explains (`assist` and `import` refuse
    /// such points): re-measure or check them before identifying.
    pub failures: Vec<String>,
    /// Notes (points kept aside, derivations not yet possible).
    pub notes: Vec<String>,
}

/// How a planned target stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlanFlag {
    Ok,
    /// Reachable but J1 badly conditioned beyond the limit.
    PoorlyConditioned,
    /// Out of reach or in the other assembly mode.
    Unreachable,
}

/// One target of the plan.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanTarget {
    pub pose: Pose,
    pub q: Option<Joints>,
    pub cond: Option<f64>,
    pub flag: PlanFlag,
    /// Why a target is not commanded.
    pub reason: Option<String>,
}

/// Step 4: the checked plan.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanView {
    pub targets: Vec<PlanTarget>,
    /// Indices into `targets` of the commanded ones, in visiting order.
    pub accepted: Vec<usize>,
    pub rejected: Vec<usize>,
    /// Largest reachable circle at each planned orientation (deg, mm).
    pub reach_radius_mm: Vec<(f64, f64)>,
    pub max_cond: f64,
    /// Longest single joint move between consecutive targets (mm).
    pub longest_move_mm: f64,
    /// Targets out of reach (or in the other assembly mode), and beyond the condition limit.
    pub n_unreachable: usize,
    pub n_poorly_conditioned: usize,
    /// Largest J1 condition number among the commandable targets.
    pub worst_cond: f64,
    /// Plot bounds (mm), symmetric about the origin.
    pub extent_mm: f64,
    /// The commandable moves in visiting order (what the joint table and motion program hold).
    pub moves: Vec<prrcal::measure::grid_plan::PlannedMove>,
}

impl PlanView {
    /// The commandable targets' (pose, joints), in visiting order.
    pub fn commands(&self) -> Vec<(Pose, Joints)> {
        self.accepted.iter().filter_map(|&i| Some((self.targets[i].pose, self.targets[i].q?))).collect()
    }
}

/// A heat map with a numeric legend.
#[derive(Debug, Clone, PartialEq)]
pub struct HeatMap {
    pub title: String,
    pub unit: &'static str,
    pub cols: usize,
    pub rows: usize,
    /// Row-major from the top row (largest y); `None` where nothing was measured.
    pub cells: Vec<Option<HeatCell>>,
    /// Legend ticks: (fraction 0..1, label).
    pub ticks: Vec<(f64, String)>,
    /// Largest value shown.
    pub max: f64,
    /// The colour scale itself, low to high (the legend's swatches).
    pub ramp: Vec<HeatCell>,
}

/// One cell: its colour (from the shared colour scale) and its fraction of the range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeatCell {
    pub rgb: (u8, u8, u8),
    pub fraction: f64,
}

/// One row of the identification table.
#[derive(Debug, Clone, PartialEq)]
pub struct IdRow {
    pub label: String,
    pub unit: &'static str,
    pub nominal: f64,
    pub identified: f64,
    pub sigma: Option<f64>,
    pub assist: Option<f64>,
    pub assist_sigma: Option<f64>,
    /// The value exported (identified, or assistant where the method takes it).
    pub chosen: f64,
    pub chosen_from: &'static str,
}

/// An identified angle against the assistant-measured one.
#[derive(Debug, Clone, PartialEq)]
pub struct AnglePreview {
    pub label: String,
    pub identified_deg: f64,
    pub identified_sigma_deg: Option<f64>,
    pub assist_deg: Option<f64>,
    pub assist_sigma_deg: Option<f64>,
    pub diff_deg: Option<f64>,
    /// Within 2 combined standard uncertainties.
    pub agree: Option<bool>,
}

/// Step 6's result.
#[derive(Debug, Clone, PartialEq)]
pub struct IdentifyView {
    pub method: Method,
    pub poses: usize,
    pub rows: Vec<IdRow>,
    pub rank: usize,
    pub unknowns: usize,
    pub condition: f64,
    pub singular_values: Vec<f64>,
    /// Weak or unobservable directions in words.
    pub weak: Vec<String>,
    /// Implausible identified values (identifiability's check), named.
    pub implausible: Vec<String>,
    pub preview: Vec<AnglePreview>,
    /// Weighted residual sum of squares per degree of freedom (about 1 at the noise floor).
    pub chi2_per_dof: f64,
    /// Grid model residual (measured - FK(identified, q)): RMS |dp| (um) and dtheta (arcsec).
    pub residual_rms_um: f64,
    pub residual_rms_arcsec: f64,
    /// What it predicts for the calibrated stage over the plan's region: RMS |dp| (um) and
    /// dtheta (arcsec).
    pub predicted_rms_um: Option<f64>,
    /// The prediction's 95 % upper bounds on the RMS over r10 (um, arcsec).
    pub predicted_upper95: Option<(f64, f64)>,
    /// The prediction for the stage in use, where the session states the stage's knobs.
    pub predicted_in_use: Option<InUseLine>,
    pub predicted_rms_arcsec: Option<f64>,
    /// The identified platform axis angle and its consistency, in words.
    pub platform_axis: String,
    /// The parameters to export and to command the validation with.
    pub chosen: Params,
    pub notes: Vec<(Tone, String)>,
}

impl IdentifyView {
    /// Something the operator should look at.
    pub fn needs_attention(&self) -> bool {
        !self.check_reasons().is_empty()
    }

    /// Why the step says "check", each reason in full.
    pub fn check_reasons(&self) -> Vec<String> {
        let mut out: Vec<String> = self.implausible.iter().map(|a| format!("implausible: {a}")).collect();
        for p in self.preview.iter().filter(|p| p.agree == Some(false)) {
            let (d, s1, s2) = (p.diff_deg.unwrap_or(f64::NAN), p.identified_sigma_deg, p.assist_sigma_deg);
            let comb = s1.zip(s2).map(|(a, b)| a.hypot(b));
            out.push(match comb {
                Some(c) => format!(
                    "{} differs from the assistant's by {d:.4} deg, more than 2 x their combined uncertainty {c:.4} deg",
                    p.label
                ),
                None => format!("{} differs from the assistant's by {d:.4} deg", p.label),
            });
        }
        out
    }
}

/// Step 7's result.
#[derive(Debug, Clone, PartialEq)]
pub struct ValidateView {
    pub before: Option<ErrorStats>,
    pub after: ErrorStats,
    /// What the identification predicts of the calibrated stage's true RMS |dp| (um) and
    /// dtheta (arcsec) over the 10 mm region, and of the measured ones here (with the
    /// tracker's noise).
    pub predicted_rms_um: Option<f64>,
    pub predicted_rms_arcsec: Option<f64>,
    pub predicted_measured_rms_um: Option<f64>,
    pub predicted_measured_rms_arcsec: Option<f64>,
    pub map_before: Option<HeatMap>,
    pub map_after: HeatMap,
    /// |dp| along the grid order (the paper's Figs. 16, 18), in 0.1 um bars.
    pub curve_before_bars: Vec<u64>,
    pub curve_after_bars: Vec<u64>,
    /// Common top of both curves (0.1 um).
    pub curve_max: u64,
}

/// One method's predicted accuracy with the plan, for the Grid plan step.
#[derive(Debug, Clone, PartialEq)]
pub struct Advice {
    pub method: &'static str,
    /// Predicted after: RMS |dp| (um) and dtheta (arcsec) at the plan's targets and over the
    /// reachable workspace.
    pub inside_rms_um: Option<f64>,
    pub workspace_rms_um: Option<f64>,
    pub inside_rms_arcsec: Option<f64>,
    pub workspace_rms_arcsec: Option<f64>,
    /// What stays unobservable or weak, and what the method holds: one line per kind
    /// ("weak: l3_2, ya_3").
    pub weak: Vec<String>,
    pub failure: Option<String>,
}

/// Step 7's picture of the ISO 9283 test: every pose's readings around its command, drawn
/// at the command's place with the errors magnified (canvas coordinates, mm).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct IsoPicture {
    /// Readings approached from below and from above.
    pub below: Vec<(f64, f64)>,
    pub above: Vec<(f64, f64)>,
    /// Each pose's command and barycentre, and where its label goes.
    pub commands: Vec<(f64, f64, String)>,
    pub labels: Vec<(f64, f64, String)>,
    pub barycentres: Vec<(f64, f64)>,
    /// Half the canvas's side (mm).
    pub extent_mm: f64,
    /// 1 um of error is drawn as this many mm.
    pub mm_per_um: f64,
    /// The magnification in words (`errors x 200`).
    pub scale_words: String,
}
