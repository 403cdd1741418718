//! The operator's verdict: is the calibrated stage good, and if not, what to do. One pure
//! judgement and one wording, used by the workbench (steps 6-8) and the report alike.
//!
//! The figure judged is named for what it is: the identification's *predicted after* (its
//! covariance over a region, before any validation), the *measured after* (validation moves
//! commanded with the calibrated parameters, measured - target), or, when the validation
//! moves were commanded with other parameters, their *model residual* (measured -
//! FK(calibrated, q)), which is never called "after". Beside it: the tracker's noise floor
//! on one measured pose and the plan's predicted floor (what a measured pose of the
//! calibrated stage should show with this plan: the identification's uncertainty and the
//! tracker's noise together).
//!
//! When the session holds an ISO 9283 test commanded with the calibrated parameters, the
//! verdict judges on it (`iso9283` (the core)): the mean of C readings per pose sees below the
//! tracker's floor of one reading, and the spread of the readings is the stage's own
//! repeatability (plus the tracker's), which no re-measurement and no calibration removes.

use crate::identify::PoseSigma;
use crate::identify::reached_prepared;
use crate::iso9283::Iso9283Summary;
use crate::measure::GridObservation;
use crate::measure::labels::ASSIST_LABELS;
use crate::model::kinematics::Prepared;
use crate::model::params::wrap_pi;
use crate::model::{N_CHAINS, PER_CHAIN, ParamKind, Params, param_index, param_label};
use crate::session::schema::{ParamTable, Results};

/// A result is "at" a floor within this factor.
pub const FLOOR_FACTOR: f64 = 1.5;

/// A single pose is far off beyond this many floors in |dp| (a Rayleigh |dp| exceeds 3 x its
/// RMS with probability exp(-9) = 1.2e-4: about once in 8000 poses of pure noise).
pub const OUTLIER_DP: f64 = 3.0;
/// ... or this many floors in dtheta (normal: 6e-5 beyond 4 sigma).
pub const OUTLIER_DTHETA: f64 = 4.0;

/// What tracker noise alone puts on one measured pose (P and C1..C3 fitted to the
/// template, paper set-up): RMS |dp| sqrt(2) sigma_xy (um) and RMS dtheta (arcsec).
pub fn noise_floor(tracker_sigma_um: f64, l3_mm: f64) -> Floor {
    let p = PoseSigma::tracker_um(tracker_sigma_um, l3_mm);
    Floor { rms_um: std::f64::consts::SQRT_2 * p.xy_mm * 1e3, rms_arcsec: p.theta_rad.to_degrees() * 3600.0 }
}

/// Which figure the verdict judges: the evidence it rests on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Evidence {
    /// The identification's covariance propagated over a region (no validation yet).
    PredictedAfter,
    /// Validation moves commanded with the calibrated parameters: measured - target.
    MeasuredAfter,
    /// Validation moves commanded with other parameters: measured - FK(calibrated, q).
    ModelResidual,
    /// An ISO 9283 test commanded with the calibrated parameters: the pose accuracy AP (the
    /// mean of the cycles at each pose minus its command) beside the repeatability RP.
    Iso9283,
}

impl Evidence {
    pub fn name(self) -> &'static str {
        match self {
            Evidence::PredictedAfter => "predicted after",
            Evidence::MeasuredAfter => "measured after",
            Evidence::ModelResidual => "model residual",
            Evidence::Iso9283 => "ISO 9283 AP",
        }
    }
}

/// The words for the figures prrcal shows, each defined once: the workbench's `?` overlay
/// lists them, the README defines them the same way, and every screen, report and file uses
/// them (a test holds the README to this list).
pub const VOCABULARY: [(&str, &str); 7] = [
    (
        "measured after",
        "measured - target of validation moves commanded with the calibrated (chosen) parameters: what the \
         bench sees of the calibrated stage, tracker noise included. The only figure that can accept a calibration.",
    ),
    (
        "predicted after",
        "what the identification's own uncertainty predicts of the calibrated stage's true error over a named \
         region (r10: the poses within 10 mm of home at theta0), before any validation; no tracker noise in it.",
    ),
    (
        "predicted in use",
        "the predicted after with what use adds, where the session knows the stage's reversal, drift and \
         repeatability (a simulated stage): approached from above, an hour after the grid, one move's scatter \
         included; with its 95 % upper bound.",
    ),
    (
        "model residual",
        "measured - FK(calibrated, q) for the joints actually commanded: how well the model explains its data \
         (the grid's, or moves commanded with other parameters); never an accuracy, never called after.",
    ),
    ("before", "the uncalibrated stage: measured - target of moves commanded with the nominal parameters."),
    (
        "tracker floor",
        "what the tracker's noise alone puts on one measured pose (RMS |dp| um, dtheta arcsec): no measured \
         after can be below it.",
    ),
    (
        "plan floor",
        "the predicted after at the measured poses and the tracker floor together: what a measured after should \
         show with this plan.",
    ),
];

/// An RMS floor in position (|dp|, um) and orientation (dtheta, arcsec).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Floor {
    pub rms_um: f64,
    pub rms_arcsec: f64,
}

/// The judged figure: position and orientation over a named region.
#[derive(Debug, Clone, PartialEq)]
pub struct Accuracy {
    pub evidence: Evidence,
    /// Where: "r10 (...)" for a prediction, "the validation set" for measurements.
    pub region: String,
    pub poses: usize,
    pub rms_um: f64,
    pub max_um: f64,
    pub rms_arcsec: f64,
    pub max_arcsec: f64,
    /// A predicted after of one move: the calibration's own RMS, before the stage's
    /// repeatability is added (what the identification panel shows), when the two differ.
    pub calibration_alone: Option<Floor>,
}

/// What the operator should do.
#[derive(Debug, Clone, PartialEq)]
pub enum Action {
    /// The stage is good: export and use it.
    Accept,
    /// Measure these poses again (named).
    RemeasurePoses(Vec<String>),
    /// Add orientation layers to the plan (the plan limits, often orientation).
    AddOrientationLayers,
    /// Check these assistant points (labels).
    CheckAssistPoints(Vec<String>),
    /// Only a prediction so far, at the floor: measure the validation set to confirm it (never
    /// "accept" without a measured after).
    Validate,
    /// Measured from one side only (the validation set approaches from below): the reversal and
    /// the drift are unknown, so run the ISO 9283 test from both sides before accepting.
    TestBothSides,
    /// A set is measured in part: measure the rest before judging (what, measured, planned).
    MeasureTheRest(String, usize, usize),
    /// The stage's reversal limits it: approach every target from below, as it was calibrated.
    ApproachFromBelow,
    /// The stage drifts: calibrate again once it is warm (and keep the time short).
    CalibrateWhenWarm,
}

/// What limits the calibrated stage, as the verdict names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Limit {
    /// Nothing the test resolves beyond the calibration's own uncertainty.
    Calibration,
    /// The stage's own scatter (repeatability), measured or as stated for the session.
    Repeatability,
    /// The difference between the two sides of approach.
    Reversal,
    /// The change of the stage over the test.
    Drift,
}

impl Limit {
    pub fn name(self) -> &'static str {
        match self {
            Limit::Calibration => "the calibration",
            Limit::Repeatability => "repeatability",
            Limit::Reversal => "reversal",
            Limit::Drift => "drift",
        }
    }
}

/// The verdict with its numbers and its reason.
#[derive(Debug, Clone, PartialEq)]
pub struct Verdict {
    pub accuracy: Accuracy,
    pub tracker_floor: Floor,
    pub plan_floor: Option<Floor>,
    pub action: Action,
    /// Why, in a sentence or two (names the figures it compared).
    pub why: String,
    /// The ISO 9283 test judged (with `Evidence::Iso9283`).
    pub iso: Option<Iso9283Summary>,
    /// What limits the stage, where an ISO 9283 test tells.
    pub limit: Option<Limit>,
}

/// A pose of a capture list with the number the operator sees it by (1-based).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NumberedPose {
    pub number: usize,
    pub obs: GridObservation,
}

impl NumberedPose {
    /// Number the poses of a list in order.
    pub fn numbered(obs: &[GridObservation]) -> Vec<NumberedPose> {
        obs.iter().enumerate().map(|(i, o)| NumberedPose { number: i + 1, obs: *o }).collect()
    }
}

/// What the verdict is judged from.
#[derive(Debug, Clone, Copy)]
pub struct VerdictInput<'a> {
    pub results: &'a Results,
    pub tracker_sigma_um: f64,
    /// Platform radius (for the orientation floor).
    pub l3_mm: f64,
    /// The grid moves (their model residuals name the grid poses the fit cannot explain).
    pub grid: &'a [NumberedPose],
    /// The validation moves (their errors name the poses far off).
    pub validation: &'a [NumberedPose],
    /// How many validation moves are planned, when known (fewer measured: the verdict waits).
    pub validation_planned: Option<usize>,
}

/// A pose as the operator finds it: its number and target.
pub fn pose_name(set: &str, p: &NumberedPose) -> String {
    let t = &p.obs.target;
    format!("{set} #{} (x {:.2}, y {:.2} mm)", p.number, t.x, t.y)
}

/// The assistant points a parameter is derived from (docs/model.md#assistant-measurements).
pub fn assist_labels_of(j: usize) -> Vec<&'static str> {
    use crate::measure::labels::{GUIDE_LABELS as GUIDES, SLIDER_LABELS as B};
    const C: [&str; 3] = ["C1", "C2", "C3"];
    let (c, k) = (j / PER_CHAIN, ParamKind::ALL[j % PER_CHAIN]);
    let prev = (c + N_CHAINS - 1) % N_CHAINS;
    match k {
        ParamKind::Alpha => GUIDES[c].to_vec(),
        ParamKind::Xa | ParamKind::Ya => [GUIDES[prev], GUIDES[c]].concat(),
        ParamKind::D0 => [B[c], GUIDES[c][0], GUIDES[c][1]].to_vec(),
        ParamKind::L2 => vec![B[c], C[c]],
        ParamKind::L3 => vec!["P", C[c]],
        ParamKind::Beta => in_checklist_order(vec!["P", C[c], "C1", "C2"]),
    }
}

/// Labels in the checklist's order, once each.
fn in_checklist_order(mut labels: Vec<&'static str>) -> Vec<&'static str> {
    labels.sort_by_key(|l| ASSIST_LABELS.iter().position(|o| o == l).unwrap_or(ASSIST_LABELS.len()));
    labels.dedup();
    labels
}

/// The assistant-point labels a warning names (whole words only: `P` is a label).
pub fn labels_in(text: &str) -> Vec<&'static str> {
    let words: Vec<&str> = text.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_')).collect();
    ASSIST_LABELS.into_iter().filter(|l| words.contains(l)).collect()
}

/// Identified alpha and beta that differ from the assistant's by more than two combined
/// standard uncertainties (the Identify step's "DIFFER"), as parameter indices.
pub fn disagreeing_angles(identified: &ParamTable, assist: &ParamTable) -> Vec<usize> {
    let (pi, pa) = (identified.params().to_vector(), assist.params().to_vector());
    let sigma = |t: &ParamTable, j: usize| t.sigma[j / PER_CHAIN].values()[j % PER_CHAIN];
    (0..N_CHAINS)
        .flat_map(|c| [ParamKind::Alpha, ParamKind::Beta].map(|k| param_index(c, k)))
        .filter(|&j| match (sigma(identified, j), sigma(assist, j)) {
            (Some(s1), Some(s2)) if s1.is_finite() && s2.is_finite() => {
                wrap_pi(pi[j] - pa[j]).to_degrees().abs() > 2.0 * s1.hypot(s2)
            }
            _ => false,
        })
        .collect()
}

/// Per-pose error in um and arcsec.
fn dp_dtheta(e: [f64; 3]) -> (f64, f64) {
    (e[0].hypot(e[1]) * 1e3, e[2].to_degrees() * 3600.0)
}

/// Poses whose error is beyond the outlier limits of `floor`, worst first.
fn far_off(errors: &[(String, [f64; 3])], floor: &Floor) -> Vec<String> {
    let mut out: Vec<(f64, String)> = errors
        .iter()
        .filter_map(|(name, e)| {
            let (dp, dth) = dp_dtheta(*e);
            let score = (dp / (OUTLIER_DP * floor.rms_um)).max(dth.abs() / (OUTLIER_DTHETA * floor.rms_arcsec));
            (score > 1.0).then(|| (score, name.clone()))
        })
        .collect();
    out.sort_by(|a, b| b.0.total_cmp(&a.0));
    out.into_iter().map(|(_, n)| n).collect()
}

/// At most this many far-off poses are "a few" (more is not a pose problem).
fn few(n: usize) -> usize {
    (n / 10).max(2)
}

/// Distinct orientations of the grid's targets.
pub fn orientation_layers(grid: &[NumberedPose]) -> usize {
    let mut t: Vec<i64> = grid.iter().map(|p| (p.obs.target.theta * 1e6).round() as i64).collect();
    t.sort_unstable();
    t.dedup();
    t.len()
}

/// The grid's model residuals with the identified parameters (measured - FK(p, q)).
fn grid_residuals(p: &Params, grid: &[NumberedPose]) -> Vec<(String, [f64; 3])> {
    let k = Prepared::new(p);
    grid.iter()
        .filter_map(|g| {
            let reached = reached_prepared(&k, &g.obs).ok()?;
            Some((pose_name("grid", g), g.obs.measured.minus(&reached)))
        })
        .collect()
}

/// The assistant points to check: those named by the assistant's consistency warnings and
/// those behind identified angles that disagree with the assistant's; sorted, once each.
fn assist_suspects(r: &Results) -> Vec<String> {
    let mut labels: Vec<&'static str> = Vec::new();
    if let Some(a) = &r.assist {
        for w in &a.warnings {
            labels.extend(labels_in(w));
        }
        if let Some(id) = &r.identification {
            for j in disagreeing_angles(&id.params, &a.params) {
                labels.extend(assist_labels_of(j));
            }
        }
    }
    in_checklist_order(labels).into_iter().map(str::to_string).collect()
}

/// The platform points the measured poses are fitted to (a bad template is wrong everywhere).
fn platform_points() -> Vec<String> {
    ["C1", "C2", "C3", "P"].map(String::from).to_vec()
}

/// Why there is no verdict yet.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NoVerdict(pub String);

/// What every branch of the verdict weighs: the floors, the fit and its words, the suspects.
struct Weighed {
    tracker: Floor,
    layers: usize,
    grid_res: Vec<(String, [f64; 3])>,
    fit_rms_um: f64,
    fit_rms_arcsec: f64,
    /// The model cannot explain its own grid: its residual is above the tracker floor.
    model_over: bool,
    fit_words: String,
    suspects: Vec<String>,
    ident_words: String,
}

impl Weighed {
    /// The model cannot explain its own grid: a few bad grid poses, or the template.
    fn model_limited(&self, why_prefix: String) -> (Action, String) {
        let bad = far_off(&self.grid_res, &self.tracker);
        let action = if !bad.is_empty() && bad.len() <= few(self.grid_res.len()) {
            Action::RemeasurePoses(bad)
        } else if !self.suspects.is_empty() {
            Action::CheckAssistPoints(self.suspects.clone())
        } else {
            Action::CheckAssistPoints(platform_points())
        };
        let how = match &action {
            Action::RemeasurePoses(_) => "a few grid poses are far off: measure them again (redo)",
            _ => "look for bad captures or unmodelled effects; the platform template comes from these points",
        };
        (
            action,
            format!(
                "{why_prefix}Limited by the model: {}, more than {FLOOR_FACTOR} x the tracker floor; {how}.",
                self.fit_words
            ),
        )
    }
}

/// The verdict on a session's results.
pub fn judge(input: &VerdictInput) -> Result<Verdict, NoVerdict> {
    let r = input.results;
    let Some(id) = &r.identification else { return Err(NoVerdict("no identification yet".into())) };
    let tracker = noise_floor(input.tracker_sigma_um, input.l3_mm);
    let fit = &id.residuals_after;
    let w = Weighed {
        tracker,
        layers: orientation_layers(input.grid),
        grid_res: grid_residuals(&id.params.params(), input.grid),
        fit_rms_um: fit.rms_dp_um,
        fit_rms_arcsec: fit.rms_dtheta_arcsec,
        model_over: fit.rms_dp_um > FLOOR_FACTOR * tracker.rms_um
            || fit.rms_dtheta_arcsec > FLOOR_FACTOR * tracker.rms_arcsec,
        fit_words: format!(
            "the grid model residual (measured - FK(calibrated, q)) is RMS {:.1} um, {:.1} arcsec on {} poses (chi2/dof {:.2})",
            fit.rms_dp_um, fit.rms_dtheta_arcsec, id.poses, id.chi2_per_dof
        ),
        suspects: assist_suspects(r),
        ident_words: r.identifiability.as_ref().map_or(String::new(), |i| {
            format!(" Identifiability: rank {} of {}, condition {:.3e}.", i.rank, i.unknowns, i.condition)
        }),
    };
    let (accuracy, plan_floor) = judged_accuracy(input, tracker)?;
    if let Some(iso) = r.iso9283.as_ref().filter(|i| i.commanded_with == "calibrated" && !i.poses.is_empty()) {
        let first = id.predicted.first();
        let predicted = first.map(|p| Floor { rms_um: p.rms_dp_um, rms_arcsec: p.rms_dtheta_arcsec });
        let stated = first.and_then(|p| {
            Some(Floor { rms_um: p.repeatability_dp_um?, rms_arcsec: p.repeatability_dtheta_arcsec.unwrap_or(0.0) })
        });
        let v = judge_iso(iso, predicted, stated, tracker, w.model_over, &w.suspects, w.layers, || {
            w.model_limited(String::new())
        });
        return Ok(v);
    }
    let (action, why) = match accuracy.evidence {
        Evidence::ModelResidual => {
            let v = r.validation.as_ref().expect("a model residual comes from a validation");
            (
                Action::RemeasurePoses(vec![format!("the validation set ({} moves)", v.moves)]),
                format!(
                    "No verdict on accuracy from a model residual: the {} validation moves were commanded with the {} \
                     parameters, so there is no measured after; measure them again with the calibrated parameters.",
                    v.moves, v.commanded_with
                ),
            )
        }
        Evidence::PredictedAfter => on_predicted_after(&w, &accuracy),
        // An ISO 9283 test was judged above; the arm keeps the match whole.
        Evidence::MeasuredAfter | Evidence::Iso9283 => {
            let (action, why) = on_measured_after(&w, input, &accuracy, plan_floor);
            one_sided(action, why, input)
        }
    };
    Ok(Verdict { accuracy, tracker_floor: tracker, plan_floor, action, why, iso: None, limit: None })
}

/// The figure judged (measured after or model residual of the validation set; else the
/// identification's predicted after) and the plan's floor.
fn judged_accuracy(input: &VerdictInput, tracker: Floor) -> Result<(Accuracy, Option<Floor>), NoVerdict> {
    let r = input.results;
    let Some(id) = &r.identification else { return Err(NoVerdict("no identification yet".into())) };
    if let Some(v) = &r.validation {
        let (evidence, s) = match &v.measured_after {
            Some(a) => (Evidence::MeasuredAfter, a),
            None => (Evidence::ModelResidual, &v.model_residual),
        };
        let plan =
            v.predicted_dp_rms_um.zip(v.predicted_dtheta_rms_arcsec).map(|(u, a)| Floor { rms_um: u, rms_arcsec: a });
        let acc = Accuracy {
            evidence,
            region: "the validation set".into(),
            poses: v.moves,
            rms_um: s.rms_dp_um,
            max_um: s.max_dp_um,
            rms_arcsec: s.rms_dtheta_arcsec,
            max_arcsec: s.max_dtheta_arcsec,
            calibration_alone: None,
        };
        return Ok((acc, plan));
    }
    let Some(p) = id.predicted.first() else {
        return Err(NoVerdict(format!(
            "the {} identification gives no covariance to predict from; measure the validation set (step 7)",
            id.method
        )));
    };
    // A single move of the calibrated stage adds the stage's own scatter (its
    // repeatability) to the calibration's error.
    let (rep_um, rep_as) = (p.repeatability_dp_um.unwrap_or(0.0), p.repeatability_dtheta_arcsec.unwrap_or(0.0));
    let acc = Accuracy {
        evidence: Evidence::PredictedAfter,
        region: p.region.clone(),
        poses: p.poses,
        rms_um: p.rms_dp_um.hypot(rep_um),
        max_um: p.max_dp_um.hypot(rep_um),
        rms_arcsec: p.rms_dtheta_arcsec.hypot(rep_as),
        max_arcsec: p.max_dtheta_arcsec.hypot(rep_as),
        calibration_alone: (rep_um > 0.0 || rep_as > 0.0)
            .then_some(Floor { rms_um: p.rms_dp_um, rms_arcsec: p.rms_dtheta_arcsec }),
    };
    let plan = Floor { rms_um: acc.rms_um.hypot(tracker.rms_um), rms_arcsec: acc.rms_arcsec.hypot(tracker.rms_arcsec) };
    Ok((acc, Some(plan)))
}

/// Before any validation: the identification's predicted after against the floors.
fn on_predicted_after(w: &Weighed, accuracy: &Accuracy) -> (Action, String) {
    if w.model_over {
        return w.model_limited(String::new());
    }
    if !w.suspects.is_empty() {
        return (
            Action::CheckAssistPoints(w.suspects.clone()),
            format!(
                "The identification and the assistant measurement disagree (or the assistant points warn); \
                 {}.",
                w.fit_words
            ),
        );
    }
    // The prediction is of the true error: it should stay below what the tracker sees.
    let (pos_weak, theta_weak) = (accuracy.rms_um > w.tracker.rms_um, accuracy.rms_arcsec > w.tracker.rms_arcsec);
    if pos_weak || theta_weak {
        let what = match (pos_weak, theta_weak) {
            (true, true) => "position and orientation",
            (true, false) => "position",
            _ => "orientation",
        };
        return (
            Action::AddOrientationLayers,
            format!(
                "Limited by the plan: the predicted after in {what} is above the tracker floor with {} \
                 orientation layer(s); add orientations (or a larger radius: prrcal advise).{}",
                w.layers, w.ident_words
            ),
        );
    }
    (
        Action::Validate,
        "A prediction from the fit's uncertainty, below the tracker floor: measure the validation set to \
         confirm it."
            .to_string(),
    )
}

/// A measured after at the floor is of a set measured from one side, all of it or in part:
/// never "accept" on it. Measured in part, the verdict waits for the rest; measured whole, the
/// reversal and the drift are still unknown until the ISO 9283 test has approached from both sides.
fn one_sided(action: Action, why: String, input: &VerdictInput) -> (Action, String) {
    if action != Action::Accept {
        return (action, why);
    }
    let measured = input.validation.len();
    if let Some(planned) = input.validation_planned.filter(|&p| measured < p) {
        return (
            Action::MeasureTheRest("the validation set".into(), measured, planned),
            format!(
                "{why} Measured on {measured} of the {planned} validation moves only: measure the rest before \
                 accepting."
            ),
        );
    }
    (
        Action::TestBothSides,
        format!(
            "{why} Measured from below only: the reversal (from above) and the drift are unknown until ISO 9283 \
             approaches from both sides."
        ),
    )
}

/// The validation set measured with the calibrated parameters: the measured after against
/// the floors, far-off poses first.
fn on_measured_after(
    w: &Weighed,
    input: &VerdictInput,
    accuracy: &Accuracy,
    plan_floor: Option<Floor>,
) -> (Action, String) {
    let tracker = w.tracker;
    let floor = plan_floor.map_or(tracker, |p| Floor {
        rms_um: p.rms_um.max(tracker.rms_um),
        rms_arcsec: p.rms_arcsec.max(tracker.rms_arcsec),
    });
    let val_errors: Vec<(String, [f64; 3])> =
        input.validation.iter().map(|p| (pose_name("validation", p), p.obs.error())).collect();
    let bad = far_off(&val_errors, &floor);
    let pos_ok = accuracy.rms_um <= FLOOR_FACTOR * floor.rms_um;
    let theta_ok = accuracy.rms_arcsec <= FLOOR_FACTOR * floor.rms_arcsec;
    let times = format!(
        "{:.1}x the floor in position, {:.1}x in orientation",
        accuracy.rms_um / floor.rms_um,
        accuracy.rms_arcsec / floor.rms_arcsec
    );
    let layers = w.layers;
    if !bad.is_empty() && bad.len() <= few(val_errors.len()) {
        let n = bad.len();
        return (
            Action::RemeasurePoses(bad),
            format!(
                "{n} validation pose(s) far off (beyond {OUTLIER_DP} x the floor in |dp| or {OUTLIER_DTHETA} \
                 x in dtheta) while the rest is {}: measure them again (r: redo).",
                if pos_ok && theta_ok { "at the floor" } else { "not either" }
            ),
        );
    }
    if pos_ok && theta_ok {
        return (
            Action::Accept,
            format!(
                "At the tracker's noise floor in position and orientation: the measured after is within \
                 {FLOOR_FACTOR} x the floors (grid model residual RMS {:.1} um, {:.1} arcsec).",
                w.fit_rms_um, w.fit_rms_arcsec
            ),
        );
    }
    if w.model_over {
        return w.model_limited(format!("The measured after is {times}. "));
    }
    if !w.suspects.is_empty() {
        return (
            Action::CheckAssistPoints(w.suspects.clone()),
            format!(
                "The measured after is {times} while the fit explains its grid, and the identification \
                 disagrees with the assistant measurement (or its points warn)."
            ),
        );
    }
    if pos_ok && layers > 1 {
        // Orientation alone, with several layers: theta is measured through the platform template.
        return (
            Action::CheckAssistPoints(platform_points()),
            format!(
                "The measured after is {times}: orientation alone is off with {layers} orientation layers; \
                 the orientation is measured through the platform template (C1, C2, C3, P)."
            ),
        );
    }
    (
        Action::AddOrientationLayers,
        format!(
            "Limited by the plan: the fit explains the grid but the measured after is {times} with {layers} \
             orientation layer(s); add orientations (or a larger radius: prrcal advise).{}",
            w.ident_words
        ),
    )
}

/// A pose's AP is beyond what the calibration's prediction and the noise of its mean allow by
/// this factor (3: a 2-D mean beyond 3 x its radial RMS has probability exp(-9)).
pub const ISO_AP_FACTOR: f64 = 3.0;

/// One effect on the calibrated stage in use, as an ISO 9283 test shows it: its size in
/// position (um) and orientation (arcsec), whether the test resolves it, and its words.
struct Effect {
    limit: Limit,
    um: f64,
    arcsec: f64,
    resolved: bool,
    words: String,
}

impl Effect {
    /// Its size in units of one reading's tracker floor, the larger of position and orientation.
    fn size(&self, t: &Floor) -> f64 {
        (self.um / t.rms_um).max(self.arcsec / t.rms_arcsec)
    }
}

/// What the test shows of each effect. Repeatability: the stage's RP where resolved, else the
/// repeatability the session states (its prediction's share, as an RP) below the tracker's
/// resolution; reversal and drift: half of each (the spread about their middle), where
/// resolved. The calibration: its predicted after.
fn iso_effects(iso: &Iso9283Summary, pred: Floor, stated: Option<Floor>) -> Vec<Effect> {
    use crate::iso9283::rp_of_isotropic;
    let o = &iso.overall;
    let n = o.readings / iso.poses.len().max(1);
    let mut out = vec![Effect {
        limit: Limit::Calibration,
        um: pred.rms_um,
        arcsec: pred.rms_arcsec,
        resolved: true,
        words: format!("the calibration (predicted after {:.1} um, {:.1} arcsec)", pred.rms_um, pred.rms_arcsec),
    }];
    let measured_rp = o.rp_stage_resolved || o.rp_stage_arcsec_resolved;
    if measured_rp {
        let um = if o.rp_stage_resolved { o.rp_stage_um } else { 0.0 };
        let arcsec = if o.rp_stage_arcsec_resolved { o.rp_stage_arcsec } else { 0.0 };
        out.push(Effect {
            limit: Limit::Repeatability,
            um,
            arcsec,
            resolved: true,
            words: format!(
                "repeatability (the stage's RP {} um, {} arcsec)",
                o.stage_rp_text(),
                o.stage_rp_arcsec_text()
            ),
        });
    } else if let Some(st) = stated.filter(|s| s.rms_um > 0.0 || s.rms_arcsec > 0.0) {
        // RMS |dp| of an isotropic scatter is sqrt(2) sigma; its RP rp_of_isotropic(sigma).
        let um = rp_of_isotropic(st.rms_um / std::f64::consts::SQRT_2);
        let arcsec = 3.0 * st.rms_arcsec;
        out.push(Effect {
            limit: Limit::Repeatability,
            um,
            arcsec,
            resolved: false,
            words: format!(
                "repeatability (as the session states it, RP about {um:.1} um, {arcsec:.0} arcsec; the stage's RP \
                 measured {} um, {} arcsec: below what the tracker resolves in {n} readings a pose)",
                o.stage_rp_text(),
                o.stage_rp_arcsec_text()
            ),
        });
    }
    let (rev_um, rev_as) = (o.reversal_resolved_um(), o.reversal_resolved_arcsec());
    if rev_um || rev_as {
        let (u, a) = (o.reversal_um.unwrap_or(0.0), o.reversal_arcsec.unwrap_or(0.0).abs());
        out.push(Effect {
            limit: Limit::Reversal,
            um: if rev_um { 0.5 * u } else { 0.0 },
            arcsec: if rev_as { 0.5 * a } else { 0.0 },
            resolved: true,
            words: format!(
                "reversal (the two sides of approach differ by {u:.1} +- {:.1} um, {a:.0} +- {:.0} arcsec)",
                o.reversal_se_um.unwrap_or(0.0),
                o.reversal_se_arcsec.unwrap_or(0.0)
            ),
        });
    }
    if o.drift_resolved() {
        let (u, a) = (o.drift_um.unwrap_or(0.0), o.drift_arcsec.unwrap_or(0.0).abs());
        out.push(Effect {
            limit: Limit::Drift,
            um: 0.5 * u,
            arcsec: 0.5 * a,
            resolved: true,
            words: format!(
                "drift (the stage moved {u:.1} +- {:.1} um, {a:.0} +- {:.0} arcsec over the test's {n} cycles)",
                o.drift_se_um.unwrap_or(0.0),
                o.drift_se_arcsec.unwrap_or(0.0)
            ),
        });
    }
    out
}

/// The verdict on an ISO 9283 test: accept when every pose's AP is within what the
/// calibration predicts and its mean's scatter allow, naming the limit that holds (the
/// largest of the calibration, the repeatability, the reversal and the drift the test shows);
/// else name the poses and what limits the stage or the calibration. Never "re-measure": the
/// spread of a pose's readings is the stage's repeatability and the tracker's. A test measured
/// in part, or from one side, is not accepted.
#[allow(clippy::too_many_arguments)]
fn judge_iso(
    iso: &Iso9283Summary,
    predicted: Option<Floor>,
    stated: Option<Floor>,
    tracker: Floor,
    model_over: bool,
    suspects: &[String],
    layers: usize,
    model_limited: impl Fn() -> (Action, String),
) -> Verdict {
    let o = &iso.overall;
    let pred = predicted.unwrap_or(Floor { rms_um: 0.0, rms_arcsec: 0.0 });
    let n = iso.poses.len();
    let rms = |f: &dyn Fn(&crate::iso9283::IsoRow) -> f64| {
        (iso.poses.iter().map(|r| f(r).powi(2)).sum::<f64>() / n.max(1) as f64).sqrt()
    };
    let accuracy = Accuracy {
        evidence: Evidence::Iso9283,
        region: format!("the {n} ISO 9283 poses ({} readings each)", iso.poses[0].readings),
        poses: n,
        rms_um: rms(&|r| r.ap_um),
        max_um: o.ap_um,
        rms_arcsec: rms(&|r| r.ap_arcsec),
        max_arcsec: o.ap_arcsec.abs(),
        calibration_alone: None,
    };
    let within = |r: &crate::iso9283::IsoRow, half_rev: bool| {
        let (hu, ha) = if half_rev {
            (0.5 * r.reversal_um.unwrap_or(0.0), 0.5 * r.reversal_arcsec.unwrap_or(0.0).abs())
        } else {
            (0.0, 0.0)
        };
        let allow = ISO_AP_FACTOR * r.ap_se_um.max(r.ap_tracker_um).hypot(pred.rms_um) + hu;
        let allow_t = ISO_AP_FACTOR * r.ap_se_arcsec.max(r.ap_tracker_arcsec).hypot(pred.rms_arcsec) + ha;
        r.ap_um <= allow && r.ap_arcsec.abs() <= allow_t
    };
    let name = |r: &crate::iso9283::IsoRow| format!("{} (x {:.2}, y {:.2} mm)", r.label, r.target_x_mm, r.target_y_mm);
    let off: Vec<String> = iso.poses.iter().filter(|r| !within(r, false)).map(name).collect();
    let effects = iso_effects(iso, pred, stated);
    let top = effects.iter().max_by(|a, b| a.size(&tracker).total_cmp(&b.size(&tracker))).expect("the calibration");
    let mut limit = top.limit;
    let limit_words = format!("Limit: {}.", top.words);
    let others: Vec<&str> = effects
        .iter()
        .filter(|e| e.limit != limit && e.limit != Limit::Calibration && e.resolved)
        .map(|e| e.words.as_str())
        .collect();
    let also = if others.is_empty() { String::new() } else { format!(" Also: {}.", others.join("; ")) };
    let rp = format!("repeatability RP {} um, {} arcsec", o.stage_rp_text(), o.stage_rp_arcsec_text());
    let planned = crate::measure::iso9283::IsoPlan::parse(iso.plan.split_whitespace().next().unwrap_or(""))
        .ok()
        .map(|p| p.poses * p.cycles);
    let (action, why) = if let Some(planned) = planned.filter(|&p| o.readings < p) {
        (
            Action::MeasureTheRest("the ISO 9283 test".into(), o.readings, planned),
            format!(
                "Measured on {} of the test's {planned} stops only: AP {:.1} um, {:.1} arcsec so far; measure the \
                 rest (i) before judging. {limit_words}",
                o.readings,
                o.ap_um,
                o.ap_arcsec.abs()
            ),
        )
    } else if o.reversal_um.is_none() {
        (
            Action::TestBothSides,
            format!(
                "Every reading approached from one side: the reversal is unknown; run the test from both sides. \
                 {limit_words}"
            ),
        )
    } else if off.is_empty() && limit != Limit::Drift && !(limit == Limit::Reversal && top.size(&tracker) > 1.0) {
        let how = match limit {
            Limit::Repeatability if top.resolved => "calibration cannot do better than the repeatability".to_string(),
            Limit::Reversal => "approached from above the stage is off by the reversal: approach from below, as \
                                 calibrated, where it matters"
                .to_string(),
            _ => format!(
                "the stage's repeatability is below what the tracker resolves in {} readings a pose; AP is known to \
                 +-{:.1} um, {} see further",
                iso.poses[0].readings,
                o.ap_tracker_um,
                if iso.poses[0].readings < crate::measure::iso9283::FULL_REPORT_CYCLES {
                    "the standard's 30 cycles (c) or more readings a stop"
                } else {
                    "more readings a stop (--iso9283 5x30x4)"
                }
            ),
        };
        (
            Action::Accept,
            format!(
                "The calibrated stage is within AP {:.1} um, {:.1} arcsec of its targets at the {n} poses, {rp}; \
                 {how}. {limit_words}{also}",
                o.ap_um,
                o.ap_arcsec.abs()
            ),
        )
    } else {
        let poses = if off.is_empty() { "the test poses".to_string() } else { off.join(", ") };
        let beyond = format!(
            "AP at {poses} is beyond what the calibration's prediction ({:.1} um, {:.1} arcsec) and the scatter of \
             the mean allow ({ISO_AP_FACTOR} x); their spread is the stage's {rp} and the tracker's, so measuring \
             them again changes nothing",
            pred.rms_um, pred.rms_arcsec
        );
        let explained_by_reversal = iso.poses.iter().all(|r| within(r, true));
        let drift_seen = effects.iter().any(|e| e.limit == Limit::Drift);
        let reversal_seen = effects.iter().any(|e| e.limit == Limit::Reversal);
        if limit == Limit::Drift || (drift_seen && !explained_by_reversal) {
            let d = effects.iter().find(|e| e.limit == Limit::Drift).expect("a drift");
            limit = Limit::Drift;
            let others: Vec<&str> =
                effects.iter().filter(|e| e.limit == Limit::Reversal).map(|e| e.words.as_str()).collect();
            let also = if others.is_empty() { String::new() } else { format!(" Also: {}.", others.join("; ")) };
            (
                Action::CalibrateWhenWarm,
                format!(
                    "{beyond}: the stage drifts. Limit: {}. Let it warm up, calibrate again and validate soon \
                     after.{also}",
                    d.words
                ),
            )
        } else if limit == Limit::Reversal || (reversal_seen && explained_by_reversal) {
            let r = effects.iter().find(|e| e.limit == Limit::Reversal).expect("a reversal");
            let limit_words = format!("Limit: {}.", r.words);
            let also = if limit == Limit::Reversal { also.clone() } else { format!(" Also: {}.", top.words) };
            limit = Limit::Reversal;
            let how = if explained_by_reversal {
                "half the reversal explains it"
            } else {
                "the reversal is the largest effect"
            };
            (
                Action::ApproachFromBelow,
                format!(
                    "{beyond}: {how}. {limit_words} The calibration holds approached from below (as the grid \
                     was): approach every target from below.{also}"
                ),
            )
        } else if model_over {
            let (a, why) = model_limited();
            (a, format!("{beyond}. {why} {limit_words}"))
        } else if !suspects.is_empty() {
            (
                Action::CheckAssistPoints(suspects.to_vec()),
                format!("{beyond}; the identification disagrees with the assistant measurement (or its points warn)."),
            )
        } else {
            (
                Action::AddOrientationLayers,
                format!(
                    "{beyond}: limited by the plan with {layers} orientation layer(s); add orientations or a larger \
                     radius (prrcal advise).{also}"
                ),
            )
        }
    };
    let limit = match action {
        Action::AddOrientationLayers | Action::CheckAssistPoints(_) | Action::RemeasurePoses(_) => None,
        _ => Some(limit),
    };
    Verdict { accuracy, tracker_floor: tracker, plan_floor: None, action, why, iso: Some(iso.clone()), limit }
}

/// The action in a few words.
pub fn action_words(a: &Action) -> String {
    match a {
        Action::Accept => "accept".into(),
        Action::RemeasurePoses(p) => format!("re-measure {}", list(p, 4)),
        Action::AddOrientationLayers => "add orientation layers to the plan".into(),
        Action::CheckAssistPoints(p) => format!("check the assistant points {}", list(p, 13)),
        Action::Validate => "validate (step 7)".into(),
        Action::TestBothSides => "run ISO 9283 from both sides (step 7, i)".into(),
        Action::MeasureTheRest(what, m, p) => format!("measure the rest of {what} ({m} of {p} measured)"),
        Action::ApproachFromBelow => "approach every target from below (reversal)".into(),
        Action::CalibrateWhenWarm => "calibrate again once the stage is warm (drift)".into(),
    }
}

fn list(items: &[String], at_most: usize) -> String {
    if items.len() <= at_most {
        items.join(", ")
    } else {
        format!("{} and {} more", items[..at_most].join(", "), items.len() - at_most)
    }
}

/// The verdict in words, the same on the workbench and in the report: the action, the
/// judged figure over its region beside both floors, and why.
pub fn wording(v: &Verdict) -> String {
    let a = &v.accuracy;
    if let Some(iso) = &v.iso {
        let o = &iso.overall;
        return format!(
            "{}: ISO 9283 {} ({} poses x {} readings): AP max {:.1} +- {:.1} um, {:.1} +- {:.1} arcsec (+- tracker \
             share); RP as read {:.1} um, {:.1} arcsec (one reading's tracker floor {:.1} um, {:.1} arcsec). {}",
            action_words(&v.action),
            iso.plan,
            a.poses,
            iso.poses[0].readings,
            o.ap_um,
            o.ap_tracker_um,
            o.ap_arcsec.abs(),
            o.ap_tracker_arcsec,
            o.rp_um,
            o.rp_arcsec,
            v.tracker_floor.rms_um,
            v.tracker_floor.rms_arcsec,
            v.why
        );
    }
    let plan =
        v.plan_floor.map_or(String::new(), |p| format!(", plan floor {:.1} um, {:.1} arcsec", p.rms_um, p.rms_arcsec));
    let alone = a.calibration_alone.map_or(String::new(), |c| {
        format!(
            " (one move: the calibration's RMS {:.2} um, {:.1} arcsec with the stage's repeatability added)",
            c.rms_um, c.rms_arcsec
        )
    });
    format!(
        "{}: {} over {} ({} poses) RMS {:.1} um (max {:.1}), {:.1} arcsec (max {:.1}){alone}; tracker floor {:.1} um, \
         {:.1} arcsec{plan}. {}",
        action_words(&v.action),
        a.evidence.name(),
        a.region,
        a.poses,
        a.rms_um,
        a.max_um,
        a.rms_arcsec,
        a.max_arcsec,
        v.tracker_floor.rms_um,
        v.tracker_floor.rms_arcsec,
        v.why
    )
}

/// The text for a judgement that may not exist yet (the report's and the screen's).
pub fn outcome_wording(o: &Result<Verdict, NoVerdict>) -> String {
    match o {
        Ok(v) => wording(v),
        Err(NoVerdict(why)) => format!("No verdict: {why}."),
    }
}

/// Names of the parameters behind a list of indices (for messages).
pub fn param_names(js: &[usize]) -> Vec<String> {
    js.iter().map(|&j| param_label(j)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Params, Pose, inverse};
    use crate::session::schema::{ErrorSummary, IdentificationSummary, PredictedSummary, ValidationSummary};

    const TRACKER_UM: f64 = 10.0;

    /// A deterministic spread in [-1, 1] (no RNG needed for a fixed test set).
    fn wobble(k: usize, axis: usize) -> f64 {
        ((k * 3 + axis) as f64 * 1.618_034).sin()
    }

    /// Targets on a 5 x 5 grid (2.5 mm) at each orientation, joints by nominal IK, measured =
    /// target + `err(k)` (dx mm, dy mm, dtheta rad).
    fn poses(thetas: &[f64], err: &dyn Fn(usize) -> [f64; 3]) -> Vec<NumberedPose> {
        let p = Params::nominal();
        let mut out = Vec::new();
        for &t in thetas {
            for i in 0..5 {
                for j in 0..5 {
                    let target = Pose::from_deg(-5.0 + 2.5 * i as f64, -5.0 + 2.5 * j as f64, t);
                    let q = inverse(&p, &target).unwrap();
                    let e = err(out.len());
                    let measured = Pose { x: target.x + e[0], y: target.y + e[1], theta: target.theta + e[2] };
                    out.push(GridObservation { target, q, measured });
                }
            }
        }
        NumberedPose::numbered(&out)
    }

    /// Noise of about `um` per axis and `arcsec` in theta.
    fn noise(um: f64, arcsec: f64) -> impl Fn(usize) -> [f64; 3] {
        move |k| [wobble(k, 0) * um * 1e-3, wobble(k, 1) * um * 1e-3, (wobble(k, 2) * arcsec / 3600.0).to_radians()]
    }

    /// Statistics by the plain formulas (not the code under test).
    fn stats(ps: &[NumberedPose]) -> ErrorSummary {
        let n = ps.len() as f64;
        let e: Vec<[f64; 3]> = ps.iter().map(|p| p.obs.error()).collect();
        let dp: Vec<f64> = e.iter().map(|e| (e[0] * e[0] + e[1] * e[1]).sqrt() * 1e3).collect();
        let th: Vec<f64> = e.iter().map(|e| e[2] * 180.0 / std::f64::consts::PI * 3600.0).collect();
        let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / n).sqrt();
        ErrorSummary {
            moves: ps.len(),
            mean_dx_um: 0.0,
            mean_dy_um: 0.0,
            rms_dx_um: rms(&e.iter().map(|e| e[0] * 1e3).collect::<Vec<_>>()),
            rms_dy_um: rms(&e.iter().map(|e| e[1] * 1e3).collect::<Vec<_>>()),
            rms_dp_um: rms(&dp),
            max_dp_um: dp.iter().cloned().fold(0.0, f64::max),
            rms_dtheta_arcsec: rms(&th),
            max_dtheta_arcsec: th.iter().map(|t| t.abs()).fold(0.0, f64::max),
        }
    }

    /// Results of an identification (the nominal stage, so the grid's model residual is its
    /// measured - target) with a prediction over r10, and optionally a validation.
    fn results(grid: &[NumberedPose], validation: Option<(&[NumberedPose], &str)>) -> Results {
        let sigma = crate::model::ParamVector::repeat(1e-4);
        let fit = stats(grid);
        let mut r = Results {
            identification: Some(IdentificationSummary {
                method: crate::identify::Method::Fused,
                poses: grid.len(),
                skipped: vec![],
                params: ParamTable::new(&Params::nominal(), &sigma),
                held: vec![],
                residuals_before: fit,
                residuals_after: fit,
                chi2_per_dof: 1.0,
                platform_axis_arcsec: None,
                platform_axis_sigma_arcsec: None,
                predicted: vec![PredictedSummary {
                    region: "r10".into(),
                    poses: 100,
                    rms_dp_um: 1.0,
                    max_dp_um: 2.5,
                    rms_dtheta_arcsec: 5.0,
                    max_dtheta_arcsec: 12.0,
                    repeatability_dp_um: None,
                    repeatability_dtheta_arcsec: None,
                }],
                notes: vec![],
            }),
            ..Results::default()
        };
        if let Some((v, with)) = validation {
            let s = stats(v);
            r.validation = Some(ValidationSummary {
                moves: v.len(),
                commanded_with: with.into(),
                before: s,
                measured_after: (with == "calibrated").then_some(s),
                model_residual: s,
                predicted_dp_rms_um: Some(7.2),
                predicted_dtheta_rms_arcsec: Some(43.0),
                skipped: vec![],
            });
        }
        r
    }

    fn judged(r: &Results, grid: &[NumberedPose], validation: &[NumberedPose]) -> Result<Verdict, NoVerdict> {
        judge(&VerdictInput {
            results: r,
            tracker_sigma_um: TRACKER_UM,
            l3_mm: 28.0,
            grid,
            validation,
            validation_planned: None,
        })
    }

    // The floor of a 10 um tracker: |dp| sqrt(2) x 5 um = 7.07 um, so noise of 4 um per axis
    // (RMS |dp| about 4 um) is well within it.
    #[test]
    fn noise_floor_of_a_pose_from_four_points() {
        // P, C1..C3 at 10 um fitted rigidly: 5 um per coordinate, |dp| sqrt(2) x 5 um;
        // dtheta 10 um / sqrt(3 x 28^2) = 42.5 arcsec (an independent formula).
        let Floor { rms_um: um, rms_arcsec: arcsec } = noise_floor(10.0, 28.0);
        assert!((um - 50f64.sqrt()).abs() < 1e-9, "{um}");
        assert!((arcsec - (0.01 / (3.0f64 * 784.0).sqrt()).to_degrees() * 3600.0).abs() < 1e-9, "{arcsec}");
    }

    #[test]
    fn measured_after_within_the_floor_from_one_side_asks_for_both_sides_not_accept() {
        let grid = poses(&[60.0], &noise(4.0, 20.0));
        let val = poses(&[60.0], &noise(4.0, 20.0));
        let r = results(&grid, Some((&val, "calibrated")));
        let v = judged(&r, &grid, &val).unwrap();
        assert_eq!(v.action, Action::TestBothSides, "{}", wording(&v));
        assert_eq!(v.accuracy.evidence, Evidence::MeasuredAfter);
        let w = wording(&v);
        assert!(
            w.starts_with(
                "run ISO 9283 from both sides (step 7, i): measured after over the validation set (25 poses)"
            ),
            "{w}"
        );
        assert!(w.contains("tracker floor 7.1 um") && w.contains("plan floor 7.2 um"), "{w}");
        assert!(w.contains("the reversal (from above) and the drift are unknown"), "{w}");
        // 25 of 52 planned moves measured: the verdict waits for the rest and says so.
        let v = judge(&VerdictInput {
            results: &r,
            tracker_sigma_um: TRACKER_UM,
            l3_mm: 28.0,
            grid: &grid,
            validation: &val,
            validation_planned: Some(52),
        })
        .unwrap();
        assert_eq!(v.action, Action::MeasureTheRest("the validation set".into(), 25, 52), "{}", wording(&v));
        assert!(wording(&v).starts_with("measure the rest of the validation set (25 of 52 measured)"));
    }

    #[test]
    fn one_pose_far_off_is_named_for_remeasuring() {
        let grid = poses(&[60.0], &noise(4.0, 20.0));
        let base = noise(4.0, 20.0);
        // Pose 8 of the validation set 60 um off in x: beyond 3 x 7.2 um.
        let val = poses(&[60.0], &|k| if k == 7 { [0.060, 0.0, 0.0] } else { base(k) });
        let r = results(&grid, Some((&val, "calibrated")));
        let v = judged(&r, &grid, &val).unwrap();
        let t = val[7].obs.target;
        let name = format!("validation #8 (x {:.2}, y {:.2} mm)", t.x, t.y);
        assert_eq!(v.action, Action::RemeasurePoses(vec![name.clone()]), "{}", wording(&v));
        assert!(wording(&v).starts_with(&format!("re-measure {name}")), "{}", wording(&v));
    }

    #[test]
    fn orientation_off_with_one_layer_adds_layers_with_three_checks_the_template() {
        // Position at 4 um, orientation about 0.7 x 200 arcsec RMS: beyond 1.5 x 43 arcsec.
        let grid = poses(&[60.0], &noise(4.0, 20.0));
        let val = poses(&[60.0], &noise(4.0, 200.0));
        let r = results(&grid, Some((&val, "calibrated")));
        let v = judged(&r, &grid, &val).unwrap();
        assert_eq!(v.action, Action::AddOrientationLayers, "{}", wording(&v));
        assert!(v.accuracy.rms_um <= FLOOR_FACTOR * 7.2, "position is fine: {}", v.accuracy.rms_um);
        let grid3 = poses(&[57.0, 60.0, 63.0], &noise(4.0, 20.0));
        let r = results(&grid3, Some((&val, "calibrated")));
        let v = judged(&r, &grid3, &val).unwrap();
        assert_eq!(v.action, Action::CheckAssistPoints(platform_points()), "{}", wording(&v));
    }

    #[test]
    fn a_grid_the_fit_cannot_explain_names_its_bad_pose() {
        let base = noise(4.0, 20.0);
        // Grid pose 3 is 80 um off: the fit residual is above 1.5 x the floor.
        let grid = poses(&[60.0], &|k| if k == 2 { [0.0, 0.080, 0.0] } else { base(k) });
        let r = results(&grid, None);
        let v = judged(&r, &grid, &[]).unwrap();
        assert_eq!(v.accuracy.evidence, Evidence::PredictedAfter);
        let t = grid[2].obs.target;
        assert_eq!(v.action, Action::RemeasurePoses(vec![format!("grid #3 (x {:.2}, y {:.2} mm)", t.x, t.y)]));
        assert!(v.why.contains("Limited by the model"), "{}", v.why);
    }

    #[test]
    fn predicted_after_and_model_residual_are_named_as_such() {
        let grid = poses(&[60.0], &noise(4.0, 20.0));
        let r = results(&grid, None);
        let v = judged(&r, &grid, &[]).unwrap();
        let w = wording(&v);
        assert_eq!(v.action, Action::Validate, "{w}");
        assert!(w.starts_with("validate (step 7): predicted after"), "{w}");
        assert!(w.contains("predicted after over r10 (100 poses) RMS 1.0 um (max 2.5)"), "{w}");
        assert!(!w.contains("measured after"), "{w}");
        // Plan floor: the prediction and the tracker floor together.
        let p = v.plan_floor.unwrap();
        assert!((p.rms_um - (1.0f64 + 50.0).sqrt()).abs() < 1e-9, "{p:?}");
        // Validation moves commanded with the nominal parameters: a model residual, never an "after".
        let val = poses(&[60.0], &noise(4.0, 20.0));
        let r = results(&grid, Some((&val, "nominal")));
        let v = judged(&r, &grid, &val).unwrap();
        let w = wording(&v);
        assert_eq!(v.accuracy.evidence, Evidence::ModelResidual);
        assert!(w.contains("model residual over the validation set") && w.contains("no measured after"), "{w}");
        assert!(matches!(v.action, Action::RemeasurePoses(ref p) if p[0].starts_with("the validation set")));
        assert_eq!(judged(&Results::default(), &grid, &[]), Err(NoVerdict("no identification yet".into())));
    }

    #[test]
    fn a_disagreeing_angle_names_its_assistant_points() {
        use crate::session::schema::AssistSummary;
        let grid = poses(&[60.0], &noise(4.0, 20.0));
        let val = poses(&[60.0], &noise(12.0, 20.0));
        let mut r = results(&grid, Some((&val, "calibrated")));
        // The assistant's alpha_2 0.05 deg off, both known to 1e-4 rad (0.0057 deg).
        let mut a = Params::nominal();
        a.chains[1].alpha += 0.05f64.to_radians();
        let sigma = crate::model::ParamVector::repeat(1e-4);
        r.assist = Some(AssistSummary { params: ParamTable::new(&a, &sigma), warnings: vec![] });
        let v = judged(&r, &grid, &val).unwrap();
        assert_eq!(v.action, Action::CheckAssistPoints(vec!["Y_L".into(), "Y_R".into()]), "{}", wording(&v));
        // A consistency warning names its labels (whole words: the `P` in `Pose` is not P).
        assert_eq!(labels_in("Pose: |B3 C3| is 95.4 mm, P far"), vec!["B3", "C3", "P"]);
        assert_eq!(assist_labels_of(param_index(0, ParamKind::Beta)), vec!["C1", "C2", "P"]);
    }

    /// An ISO test of 5 poses by `cycles` on a 10 um tracker: tracker noise (seeded), plus a
    /// side offset of `rev_arcsec` (from above) and a drift of `drift_arcsec` over the test.
    fn iso(cycles: usize, rev_arcsec: f64, drift_arcsec: f64) -> Iso9283Summary {
        use crate::iso9283::{IsoReading, summarize};
        use crate::measure::approach::Approach;
        let sigma = PoseSigma::tracker_um(TRACKER_UM, 28.0);
        let mut rng = crate::rng::seeded(3);
        let mut r = Vec::new();
        for c in 0..cycles {
            for p in 0..5 {
                let target = Pose::from_deg(p as f64, 0.0, 60.0);
                let a = Approach::of_cycle(c);
                let mut n = || crate::rng::normal(&mut rng);
                let rev = if a == Approach::FromAbove { rev_arcsec } else { 0.0 };
                let dt = sigma.theta_rad * n()
                    + ((rev + drift_arcsec * c as f64 / (cycles - 1) as f64) / 3600.0).to_radians();
                let measured = Pose::new(target.x + sigma.xy_mm * n(), target.y + sigma.xy_mm * n(), target.theta + dt);
                let q = inverse(&Params::nominal(), &target).unwrap();
                r.push(IsoReading {
                    pose: p,
                    approach: a,
                    obs: GridObservation { target, q, measured },
                    tracker_readings: 1,
                });
            }
        }
        summarize(&format!("5x{cycles}"), "calibrated", &r, &sigma).unwrap()
    }

    fn iso_verdict(iso: &Iso9283Summary) -> Verdict {
        let pred = Some(Floor { rms_um: 1.1, rms_arcsec: 7.4 });
        judge_iso(iso, pred, None, noise_floor(TRACKER_UM, 28.0), false, &[], 1, || unreachable!())
    }

    #[test]
    fn the_iso_verdict_names_the_limit_that_holds() {
        // Tracker noise only: accept, the calibration the limit, the repeatability unresolved.
        let v = iso_verdict(&iso(30, 0.0, 0.0));
        assert_eq!((v.action.clone(), v.limit), (Action::Accept, Some(Limit::Calibration)), "{}", wording(&v));
        assert!(v.why.contains("below what the tracker resolves") && !v.why.contains("< 0.0"), "{}", v.why);
        // A reversal of 150 arcsec (20 um on every joint): not accepted, the reversal named.
        let v = iso_verdict(&iso(30, 150.0, 0.0));
        assert_eq!((v.action.clone(), v.limit), (Action::ApproachFromBelow, Some(Limit::Reversal)), "{}", wording(&v));
        assert!(v.why.contains("Limit: reversal"), "{}", v.why);
        // A drift of 200 arcsec over the test: calibrate again when warm.
        let v = iso_verdict(&iso(30, 0.0, 200.0));
        assert_eq!((v.action.clone(), v.limit), (Action::CalibrateWhenWarm, Some(Limit::Drift)), "{}", wording(&v));
        // A test measured in part waits for the rest.
        let mut part = iso(10, 0.0, 0.0);
        part.plan = "5x30".into();
        let v = iso_verdict(&part);
        assert_eq!(v.action, Action::MeasureTheRest("the ISO 9283 test".into(), 50, 150), "{}", wording(&v));
    }
}
