//! The verdict's terms: the floors, the evidence, the actions and limits, the input.

use crate::identify::{AccuracyFigure, PoseSigma};
use crate::iso9283::Iso9283Summary;
use crate::measure::GridObservation;
use crate::session::schema::Results;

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
    /// The figure itself; `evidence` says which kind it is.
    pub figure: AccuracyFigure,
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

/// Why there is no verdict yet.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NoVerdict(pub String);
