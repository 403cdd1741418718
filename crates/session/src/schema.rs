//! The session schema (version [`VERSION`]): everything a calibration produced, as RON a person
//! can read. Raw captures are the source of truth; `results` are derived summaries that
//! `prrcal replay` recomputes from the captures. `docs/session.md` documents every field.
//!
//! Numbers are stored in the units a person reads (mm, degrees, um), exactly as captured:
//! RON writes floats in their shortest round-trip form, so nothing is lost on save and load.

use super::timestamp::Timestamp;
use crate::export::params_file::{ChainFile, StageFile};
use crate::identify::Method;
use crate::iso9283::Iso9283Summary;
use crate::measure::TrackerPoint;
use crate::measure::approach::Approach;
use crate::model::nongeometric::Imperfections;
use crate::model::{Joints, ParamKind, Params, Pose};
use serde::{Deserialize, Serialize};

/// The schema version this build writes. Older versions are migrated on load
/// (see `migrate.rs`); newer ones are refused.
pub const VERSION: u32 = 2;

/// One calibration session.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Session {
    /// Schema version ([`VERSION`] when written by this build).
    pub version: u32,
    /// When the session was started.
    pub created: Timestamp,
    /// The stage as designed: the nominal parameters everything is measured against.
    pub stage: StageFile,
    /// Where the captures come from.
    pub bench: Bench,
    /// Tracker precision: standard deviation per coordinate (um).
    pub tracker_sigma_um: f64,
    #[serde(default)]
    pub operator: String,
    #[serde(default)]
    pub notes: String,
    /// Raw captures, the source of truth.
    #[serde(default)]
    pub captures: Captures,
    /// The operator's choices.
    #[serde(default)]
    pub choices: Choices,
    /// Derived results (recomputable from `captures`, `stage` and `choices`).
    #[serde(default)]
    pub results: Results,
}

/// Where the captures come from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Bench {
    /// The built-in simulated stage: a paper scenario (`fig3`, `fig4`, `fig5`), its seed and
    /// its imperfections (`None`: the ideal stage, as in files written before they existed).
    Simulated {
        scenario: String,
        seed: u64,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        stage: Option<Imperfections>,
    },
    /// Numbers typed in by the operator.
    Manual,
    /// A tracker export file the tracker software appends to, watched for new rows;
    /// `rows_read`: the data rows the workbench has read of it (a resumed session reads on
    /// from there, not the captured rows again).
    TrackerFile {
        path: String,
        #[serde(default, skip_serializing_if = "is_zero")]
        rows_read: u64,
    },
    /// Files imported with `prrcal import` (paths as given on the command line).
    Imported { files: Vec<String> },
    /// A Galil controller over Ethernet (`HOST:PORT`), as its revision string named it when
    /// the session started, with the tracker export file its readings came through.
    Galil {
        address: String,
        revision: String,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        tracker_file: Option<String>,
        /// Axis letters of chains 1, 2, 3.
        #[serde(default = "default_axes")]
        axes: String,
        /// Encoder counts per mm.
        #[serde(default = "default_counts_per_mm")]
        counts_per_mm: f64,
        /// Rows of the tracker file the workbench had read (the W and assistant points come
        /// through it): a resumed session reads on from there.
        #[serde(default, skip_serializing_if = "is_zero")]
        rows_read: u64,
        /// The tracker driven over emScon instead of a file: its address and what its server
        /// said of itself (software, emScon version, serial number).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        emscon: Option<String>,
    },
}

fn default_axes() -> String {
    "ABC".into()
}

fn default_counts_per_mm() -> f64 {
    crate::export::galil::PAPER_COUNTS_PER_MM
}

fn is_zero(n: &u64) -> bool {
    *n == 0
}

/// A pose as a person reads it (mm, degrees).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PoseDeg {
    pub x_mm: f64,
    pub y_mm: f64,
    pub theta_deg: f64,
}

impl From<Pose> for PoseDeg {
    fn from(p: Pose) -> PoseDeg {
        PoseDeg { x_mm: p.x, y_mm: p.y, theta_deg: exact_degrees(p.theta) }
    }
}

/// The degree value a person would write for `rad` (60.0, not 59.99999999999999) when one
/// converts back to exactly the same radians, else a degree value within a few ulps that
/// does; else plain conversion (degrees are coarser than radians: not every radian value
/// has an exact twin, and then the stored value is off by at most an ulp). Replay reads the
/// stored degrees, so its results never depend on the lost ulp.
pub fn exact_degrees(rad: f64) -> f64 {
    let d = rad.to_degrees();
    if !d.is_finite() {
        return d;
    }
    let rounded = (0..=12).map(|k| {
        let f = 10f64.powi(k);
        (d * f).round() / f
    });
    let near = (1..=4u64).flat_map(|k| [f64::from_bits(d.to_bits() + k), f64::from_bits(d.to_bits().wrapping_sub(k))]);
    rounded.chain(std::iter::once(d)).chain(near).find(|c| c.to_radians().to_bits() == rad.to_bits()).unwrap_or(d)
}

impl From<PoseDeg> for Pose {
    fn from(p: PoseDeg) -> Pose {
        Pose::from_deg(p.x_mm, p.y_mm, p.theta_deg)
    }
}

/// Every raw capture, by kind, each with its sequence number and time.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Captures {
    /// The sequence number the next capture gets (captures are numbered 1, 2, ... across kinds).
    pub next_seq: u64,
    /// Assistant points (paper Tables 3-5): tracker readings by label and round.
    #[serde(default)]
    pub assist_points: Vec<AssistPointCapture>,
    /// Joint readings at the assistant pose, per round (for d0).
    #[serde(default)]
    pub assist_joints: Vec<AssistJointsCapture>,
    /// Angles measured directly, per round (the paper's Table 7: alpha_i and the platform's
    /// internal angle beta_i), when the bench reports angles rather than points.
    #[serde(default)]
    pub assist_angles: Vec<AssistAnglesCapture>,
    /// Grid moves: target, joints commanded, what was measured.
    #[serde(default)]
    pub grid: Vec<PoseCapture>,
    /// Validation moves (with the calibrated parameters), same shape as grid moves.
    #[serde(default)]
    pub validation: Vec<PoseCapture>,
    /// ISO 9283 pose test (with the calibrated parameters): repeated cycles to a few poses.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub iso9283: Vec<IsoCapture>,
    /// Captures the operator undid: kept, never deleted.
    #[serde(default)]
    pub withdrawn: Vec<Withdrawn>,
}

/// One tracker reading of an assistant point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AssistPointCapture {
    pub seq: u64,
    /// When it was captured (`None` when the source had no times: imported files, version 1).
    pub at: Option<Timestamp>,
    /// Measurement round, 1-based.
    pub round: u32,
    pub point: TrackerPoint,
}

/// The joint readings (mm) when the assistant points of a round were measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AssistJointsCapture {
    pub seq: u64,
    pub at: Option<Timestamp>,
    pub round: u32,
    pub q_mm: [f64; 3],
}

/// One round of directly measured angles (deg), by name (`alpha_1_deg`, `beta_int_2_deg`, ...).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AssistAnglesCapture {
    pub seq: u64,
    pub at: Option<Timestamp>,
    pub round: u32,
    pub values_deg: Vec<(String, f64)>,
}

/// One move of the grid or validation set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseCapture {
    pub seq: u64,
    pub at: Option<Timestamp>,
    /// The pose asked for.
    pub target: PoseDeg,
    /// The joints of the move (mm): as the encoders read them when the bench reads them (a
    /// controller, an encoder log), else as commanded. Identification uses these.
    pub q_mm: [f64; 3],
    pub measured: Measured,
    /// The joints commanded (mm), when they differ from `q_mm` (read at the bench): the
    /// settle error is their difference.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub commanded_mm: Option<[f64; 3]>,
    /// The parameter set the joints were commanded with (`ParamSetId`: a digest of the
    /// set), for validation moves: a measured after belongs to that set.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub commanded_with: Option<String>,
    /// What proves the reading is this stop's, when it was paired from a tracker's file:
    /// per point its line, its distance from where the model puts it, the nearest other
    /// stop's distance (docs/galil.md, "A reading belongs to one stop").
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pairing: Option<crate::bench::PairingEvidence>,
    /// Per point, what a tracker measuring on request (emScon) said of it: its standard
    /// deviations, the air's temperature, pressure and humidity, the time.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub point_stats: Vec<crate::bench::emscon::PointStats>,
}

/// One stop of an ISO 9283 test: a pose of the test, in a cycle, approached from one side.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IsoCapture {
    pub seq: u64,
    pub at: Option<Timestamp>,
    /// Test pose, 1-based (P1 the centre, P2..P5 the diagonals).
    pub pose: u32,
    /// Cycle, 1-based.
    pub cycle: u32,
    /// The side every joint approached from (`FromBelow`, `FromAbove`).
    pub approach: Approach,
    pub target: PoseDeg,
    /// The joints the encoders read (mm).
    pub q_mm: [f64; 3],
    pub measured: Measured,
    /// The joints commanded (mm), when they differ from `q_mm` (read at the bench).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub commanded_mm: Option<[f64; 3]>,
    /// The parameter set the joints were commanded with (`ParamSetId`), as for validation
    /// moves: the test judges that set even where a controller read the joints a few counts off.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub commanded_with: Option<String>,
}

/// What the tracker gave at a move.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Measured {
    /// A pose, already fitted by the tracker software (world frame).
    Pose(PoseDeg),
    /// Platform points (`P`, `C1`..`C3`, at least two) in the tracker's frame; the pose is
    /// their rigid fit to the as-built platform (docs/model.md#measured-poses).
    Points(Vec<TrackerPoint>),
    /// Not measured yet: the move was made and its joints read, no tracker reading was paired
    /// with it (`prrcal run` without `--tracker`). Left out of every result, and named.
    Pending,
}

/// A capture the operator undid, with when.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Withdrawn {
    pub at: Option<Timestamp>,
    pub capture: Capture,
}

/// Any one capture.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Capture {
    AssistPoint(AssistPointCapture),
    AssistJoints(AssistJointsCapture),
    AssistAngles(AssistAnglesCapture),
    Grid(PoseCapture),
    Validation(PoseCapture),
    Iso9283(IsoCapture),
}

impl Capture {
    /// The same capture without its time (to compare what was measured, not when).
    pub fn untimed(&self) -> Capture {
        let mut c = self.clone();
        match &mut c {
            Capture::AssistPoint(x) => x.at = None,
            Capture::AssistJoints(x) => x.at = None,
            Capture::AssistAngles(x) => x.at = None,
            Capture::Grid(x) | Capture::Validation(x) => x.at = None,
            Capture::Iso9283(x) => x.at = None,
        }
        c
    }

    pub fn seq(&self) -> u64 {
        match self {
            Capture::AssistPoint(c) => c.seq,
            Capture::AssistJoints(c) => c.seq,
            Capture::AssistAngles(c) => c.seq,
            Capture::Grid(c) | Capture::Validation(c) => c.seq,
            Capture::Iso9283(c) => c.seq,
        }
    }
}

/// The operator's choices.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Choices {
    /// Identification method, stored by name (`None`: the default method).
    #[serde(default)]
    pub method: Option<Method>,
    /// Parameters that take their assistant-measured value, by label (`alpha_1`, `beta_3`, ...).
    #[serde(default)]
    pub assist_params: Vec<String>,
    /// The grid plan's settings, so that a resumed session offers the same moves
    /// (`None`: written by a tool without a plan step; the TUI then starts from its defaults).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plan: Option<PlanChoice>,
    /// Measurement rounds of the W and assistant points the operator chose (the TUI's
    /// session step), saved when the session starts so that a resumed session offers them
    /// (`None`: written without a session step; the captured rounds then decide).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rounds: Option<u32>,
}

/// The settings of the grid plan (the TUI's plan step): a square lattice of `step_mm` inside
/// the circle of `radius_mm`, at each of `orientations_deg`; the validation set is the grid
/// interleaved with every `validation_stride`-th point kept in x and y.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanChoice {
    pub radius_mm: f64,
    pub step_mm: f64,
    pub orientations_deg: Vec<f64>,
    /// 1 (every point of the interleaved lattice) in files written before the field.
    #[serde(default = "every_point", skip_serializing_if = "is_every_point")]
    pub validation_stride: u32,
}

fn every_point() -> u32 {
    1
}

fn is_every_point(stride: &u32) -> bool {
    *stride == 1
}

impl PlanChoice {
    /// The grid plan these settings describe.
    pub fn grid_plan(&self) -> crate::measure::grid_plan::GridPlan {
        crate::measure::grid_plan::GridPlan::new(self.radius_mm, self.step_mm, &self.orientations_deg)
    }

    /// The validation set's plan: the grid interleaved, thinned by the stride.
    pub fn validation_plan(&self) -> crate::measure::grid_plan::GridPlan {
        self.grid_plan().validation(self.validation_stride.max(1) as usize)
    }
}

/// One chain's standard uncertainties; `None` where not determined.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChainSigma {
    pub alpha_deg: Option<f64>,
    pub d0_mm: Option<f64>,
    pub beta_deg: Option<f64>,
    pub l3_mm: Option<f64>,
    pub xa_mm: Option<f64>,
    pub ya_mm: Option<f64>,
    pub l2_mm: Option<f64>,
}

impl ChainSigma {
    /// From internal units (rad, mm); non-finite values mean "not determined".
    pub fn from_internal(values: [f64; 7]) -> ChainSigma {
        let v = |k: ParamKind| {
            let s = k.to_display(values[k.offset()]);
            s.is_finite().then_some(s)
        };
        ChainSigma {
            alpha_deg: v(ParamKind::Alpha),
            d0_mm: v(ParamKind::D0),
            beta_deg: v(ParamKind::Beta),
            l3_mm: v(ParamKind::L3),
            xa_mm: v(ParamKind::Xa),
            ya_mm: v(ParamKind::Ya),
            l2_mm: v(ParamKind::L2),
        }
    }

    /// In the paper's order, display units.
    pub fn values(&self) -> [Option<f64>; 7] {
        [self.alpha_deg, self.d0_mm, self.beta_deg, self.l3_mm, self.xa_mm, self.ya_mm, self.l2_mm]
    }
}

/// 21 parameters with their uncertainty, as a person reads them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParamTable {
    pub chains: [ChainFile; 3],
    pub sigma: [ChainSigma; 3],
}

impl ParamTable {
    /// From parameters and standard uncertainties in internal units (rad, mm; non-finite:
    /// not determined).
    pub fn new(p: &Params, sigma: &crate::model::ParamVector) -> ParamTable {
        ParamTable {
            chains: std::array::from_fn(|i| ChainFile::from(&p.chains[i])),
            sigma: std::array::from_fn(|i| ChainSigma::from_internal(std::array::from_fn(|k| sigma[i * 7 + k]))),
        }
    }

    pub fn params(&self) -> Params {
        Params { chains: std::array::from_fn(|i| crate::model::Chain::from(&self.chains[i])) }
    }
}

/// Derived results, stored as summaries. Each is `None` until it can be computed.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Results {
    /// Parameters derived from the assistant points.
    #[serde(default)]
    pub assist: Option<AssistSummary>,
    /// The identification with the chosen method.
    #[serde(default)]
    pub identification: Option<IdentificationSummary>,
    /// Rank, conditioning and weak directions of the identification.
    #[serde(default)]
    pub identifiability: Option<IdentifiabilitySummary>,
    /// Before/after statistics on the validation captures.
    #[serde(default)]
    pub validation: Option<ValidationSummary>,
    /// ISO 9283 accuracy and repeatability of the ISO captures.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub iso9283: Option<Iso9283Summary>,
    /// Averages of the directly measured angles over their rounds.
    #[serde(default)]
    pub angle_rounds: Vec<AngleRoundStat>,
    /// The parameters to export: identified, with the ones named in
    /// `choices.assist_params` taking their assistant values.
    #[serde(default)]
    pub chosen: Option<ParamTable>,
    /// Why a result is missing (no grid yet, too few poses, ...), in words.
    #[serde(default)]
    pub notes: Vec<String>,
    /// Not computed for the captures as they stand: the workbench saved a capture before it
    /// recomputed the results (it saves each capture at once). Every result is then empty,
    /// and `prrcal replay` computes them. Absent when the results are current.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub pending: bool,
}

impl Results {
    /// Results not computed yet for the captures as they stand.
    pub fn pending() -> Results {
        Results { pending: true, ..Results::default() }
    }
}

/// Mean and spread over rounds of one directly measured angle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AngleRoundStat {
    pub name: String,
    pub rounds: usize,
    pub mean_deg: f64,
    /// Sample standard deviation over the rounds.
    pub sd_deg: f64,
    /// Standard error of the mean.
    pub sem_deg: f64,
}

/// What the assistant points say of the parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AssistSummary {
    pub params: ParamTable,
    /// Consistency warnings, in words.
    #[serde(default)]
    pub warnings: Vec<String>,
}

/// An identification's outcome.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IdentificationSummary {
    pub method: Method,
    /// Number of grid poses used.
    pub poses: usize,
    /// Poses left out, with why.
    #[serde(default)]
    pub skipped: Vec<String>,
    /// Identified parameters (docs/model.md#gauges) with their standard uncertainty.
    pub params: ParamTable,
    /// Parameters not estimated from the grid, each with its value's source and why.
    #[serde(default)]
    pub held: Vec<String>,
    /// Grid residuals, measured minus FK of the commanded joints: with the nominal and
    /// with the identified parameters.
    pub residuals_before: ErrorSummary,
    pub residuals_after: ErrorSummary,
    /// Weighted residual sum of squares per degree of freedom (about 1 at the noise floor).
    pub chi2_per_dof: f64,
    /// The identified platform's C1 -> C2 axis angle in its own frame (0 for the true
    /// stage) and its standard uncertainty (arcsec): a consistency figure.
    #[serde(default)]
    pub platform_axis_arcsec: Option<f64>,
    #[serde(default)]
    pub platform_axis_sigma_arcsec: Option<f64>,
    /// The error the method predicts for the calibrated stage over workspace regions.
    #[serde(default)]
    pub predicted: Vec<PredictedSummary>,
    #[serde(default)]
    pub notes: Vec<String>,
}

/// Predicted error of the calibrated stage over one region (the parameter covariance
/// propagated through J on a lattice).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PredictedSummary {
    pub region: String,
    /// Lattice poses used.
    pub poses: usize,
    /// Expected RMS of |dp| over the region.
    pub rms_dp_um: f64,
    /// Expected largest |dp|.
    pub max_dp_um: f64,
    pub rms_dtheta_arcsec: f64,
    /// Expected largest |dtheta|.
    #[serde(default)]
    pub max_dtheta_arcsec: f64,
    /// The stage's own scatter of one move (its repeatability through the kinematics: RMS
    /// |dp| um, dtheta arcsec), which a single move of the calibrated stage adds to the
    /// figures above; `None` for a stage of unknown repeatability.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub repeatability_dp_um: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub repeatability_dtheta_arcsec: Option<f64>,
}

/// Identifiability in numbers and words.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IdentifiabilitySummary {
    pub rank: usize,
    pub unknowns: usize,
    pub condition: f64,
    pub singular_values: Vec<f64>,
    /// Each unobservable or weak direction, in words.
    #[serde(default)]
    pub weak: Vec<String>,
    /// Identified values outside what the stage can physically be, in words.
    #[serde(default)]
    pub implausible: Vec<String>,
}

/// The stored summary of a set of moves' deviations (the statistics of `identify::ErrorStats`,
/// in the file's units).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ErrorSummary {
    pub moves: usize,
    pub mean_dx_um: f64,
    pub mean_dy_um: f64,
    pub rms_dx_um: f64,
    pub rms_dy_um: f64,
    pub rms_dp_um: f64,
    pub max_dp_um: f64,
    pub rms_dtheta_arcsec: f64,
    pub max_dtheta_arcsec: f64,
}

/// Validation figures (identify::validation): before, measured after and model residual.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ValidationSummary {
    pub moves: usize,
    /// Which parameters the moves were commanded with, told from their joints: `calibrated`
    /// (the chosen parameters), `nominal` or `other`.
    #[serde(default = "commanded_other")]
    pub commanded_with: String,
    /// measured - FK(nominal, q): the uncalibrated stage at these moves.
    pub before: ErrorSummary,
    /// measured - target of moves commanded with the calibrated parameters: what the bench
    /// sees. `None` when the moves were commanded otherwise.
    #[serde(default)]
    pub measured_after: Option<ErrorSummary>,
    /// measured - FK(calibrated, q): how well the model explains the moves (a cross-check).
    /// Files before schema 2.1 called it `after`.
    #[serde(alias = "after")]
    pub model_residual: ErrorSummary,
    /// The identification's predicted RMS of |dp| at these moves (um), when it has a covariance.
    pub predicted_dp_rms_um: Option<f64>,
    /// The same for dtheta (arcsec).
    #[serde(default)]
    pub predicted_dtheta_rms_arcsec: Option<f64>,
    #[serde(default)]
    pub skipped: Vec<String>,
}

fn commanded_other() -> String {
    "other".into()
}

/// Where a capture landed: its sequence number.
pub type Seq = u64;

impl Session {
    /// A new session with no captures.
    pub fn new(stage: StageFile, bench: Bench, tracker_sigma_um: f64, operator: &str, created: Timestamp) -> Session {
        Session {
            version: VERSION,
            created,
            stage,
            bench,
            tracker_sigma_um,
            operator: operator.to_string(),
            notes: String::new(),
            captures: Captures { next_seq: 1, ..Captures::default() },
            choices: Choices::default(),
            results: Results::default(),
        }
    }

    fn take_seq(&mut self) -> Seq {
        let s = self.captures.next_seq.max(1);
        self.captures.next_seq = s + 1;
        s
    }

    /// Record one tracker reading of an assistant point (label per docs/model.md#assistant-measurements) in a round.
    pub fn record_assist_point(&mut self, round: u32, point: TrackerPoint, at: impl Into<Option<Timestamp>>) -> Seq {
        let seq = self.take_seq();
        self.captures.assist_points.push(AssistPointCapture { seq, at: at.into(), round, point });
        seq
    }

    /// Record the joint readings of the assistant pose in a round.
    pub fn record_assist_joints(&mut self, round: u32, q: Joints, at: impl Into<Option<Timestamp>>) -> Seq {
        let seq = self.take_seq();
        self.captures.assist_joints.push(AssistJointsCapture { seq, at: at.into(), round, q_mm: q.0 });
        seq
    }

    /// Record one round of directly measured angles (deg), by name.
    pub fn record_assist_angles(
        &mut self,
        round: u32,
        values_deg: Vec<(String, f64)>,
        at: impl Into<Option<Timestamp>>,
    ) -> Seq {
        let seq = self.take_seq();
        self.captures.assist_angles.push(AssistAnglesCapture { seq, at: at.into(), round, values_deg });
        seq
    }

    /// A grid or validation move's capture under the next sequence number.
    fn pose_capture(&mut self, target: Pose, q: Joints, measured: Measured, at: Option<Timestamp>) -> PoseCapture {
        PoseCapture {
            seq: self.take_seq(),
            at,
            target: target.into(),
            q_mm: q.0,
            measured,
            commanded_mm: None,
            commanded_with: None,
            pairing: None,
            point_stats: Vec::new(),
        }
    }

    /// Record a grid move: the target, the joints actually commanded, what was measured.
    pub fn record_grid(
        &mut self,
        target: Pose,
        q: Joints,
        measured: Measured,
        at: impl Into<Option<Timestamp>>,
    ) -> Seq {
        let c = self.pose_capture(target, q, measured, at.into());
        let seq = c.seq;
        self.captures.grid.push(c);
        seq
    }

    /// Record one stop of an ISO 9283 test (pose and cycle 1-based).
    #[allow(clippy::too_many_arguments)]
    pub fn record_iso(
        &mut self,
        pose: u32,
        cycle: u32,
        approach: Approach,
        target: Pose,
        q: Joints,
        measured: Measured,
        at: impl Into<Option<Timestamp>>,
    ) -> Seq {
        let seq = self.take_seq();
        self.captures.iso9283.push(IsoCapture {
            seq,
            at: at.into(),
            pose,
            cycle,
            approach,
            target: target.into(),
            q_mm: q.0,
            measured,
            commanded_mm: None,
            commanded_with: None,
        });
        seq
    }

    /// Record a validation move.
    pub fn record_validation(
        &mut self,
        target: Pose,
        q: Joints,
        measured: Measured,
        at: impl Into<Option<Timestamp>>,
    ) -> Seq {
        let c = self.pose_capture(target, q, measured, at.into());
        let seq = c.seq;
        self.captures.validation.push(c);
        seq
    }

    /// Undo the most recent capture (of any kind): it moves to `captures.withdrawn`, never
    /// deleted. Returns it, or `None` when there is nothing to undo.
    pub fn withdraw_last(&mut self, at: impl Into<Option<Timestamp>>) -> Option<Capture> {
        let c = &self.captures;
        let last = [
            c.assist_points.last().map(|x| x.seq),
            c.assist_joints.last().map(|x| x.seq),
            c.assist_angles.last().map(|x| x.seq),
            c.grid.last().map(|x| x.seq),
            c.validation.last().map(|x| x.seq),
            c.iso9283.last().map(|x| x.seq),
        ];
        let (kind, _) = last.iter().enumerate().filter_map(|(k, s)| s.map(|s| (k, s))).max_by_key(|&(_, s)| s)?;
        let c = &mut self.captures;
        let capture = match kind {
            0 => Capture::AssistPoint(c.assist_points.pop()?),
            1 => Capture::AssistJoints(c.assist_joints.pop()?),
            2 => Capture::AssistAngles(c.assist_angles.pop()?),
            3 => Capture::Grid(c.grid.pop()?),
            4 => Capture::Validation(c.validation.pop()?),
            _ => Capture::Iso9283(c.iso9283.pop()?),
        };
        c.withdrawn.push(Withdrawn { at: at.into(), capture: capture.clone() });
        Some(capture)
    }

    /// Undo the live capture numbered `seq` (the workbench undoes any one of its captures,
    /// not only the latest): it moves to `captures.withdrawn`, never deleted. Returns it, or
    /// `None` when no live capture has that number.
    pub fn withdraw(&mut self, seq: Seq, at: impl Into<Option<Timestamp>>) -> Option<Capture> {
        fn take<T>(v: &mut Vec<T>, seq: Seq, of: impl Fn(&T) -> Seq) -> Option<T> {
            v.iter().position(|x| of(x) == seq).map(|i| v.remove(i))
        }
        let c = &mut self.captures;
        let capture = take(&mut c.assist_points, seq, |x| x.seq)
            .map(Capture::AssistPoint)
            .or_else(|| take(&mut c.assist_joints, seq, |x| x.seq).map(Capture::AssistJoints))
            .or_else(|| take(&mut c.assist_angles, seq, |x| x.seq).map(Capture::AssistAngles))
            .or_else(|| take(&mut c.grid, seq, |x| x.seq).map(Capture::Grid))
            .or_else(|| take(&mut c.validation, seq, |x| x.seq).map(Capture::Validation))
            .or_else(|| take(&mut c.iso9283, seq, |x| x.seq).map(Capture::Iso9283))?;
        c.withdrawn.push(Withdrawn { at: at.into(), capture: capture.clone() });
        Some(capture)
    }

    /// Number of live captures (withdrawn ones not counted).
    pub fn capture_count(&self) -> usize {
        let c = &self.captures;
        c.assist_points.len()
            + c.assist_joints.len()
            + c.assist_angles.len()
            + c.grid.len()
            + c.validation.len()
            + c.iso9283.len()
    }

    /// Every live capture, in sequence order.
    pub fn all_captures(&self) -> Vec<Capture> {
        let c = &self.captures;
        let mut v: Vec<Capture> = c
            .assist_points
            .iter()
            .cloned()
            .map(Capture::AssistPoint)
            .chain(c.assist_joints.iter().cloned().map(Capture::AssistJoints))
            .chain(c.assist_angles.iter().cloned().map(Capture::AssistAngles))
            .chain(c.grid.iter().cloned().map(Capture::Grid))
            .chain(c.validation.iter().cloned().map(Capture::Validation))
            .chain(c.iso9283.iter().cloned().map(Capture::Iso9283))
            .collect();
        v.sort_by_key(Capture::seq);
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::home;

    fn t(ms: i64) -> Timestamp {
        Timestamp::from_unix_ms(ms)
    }

    #[test]
    fn captures_are_numbered_across_kinds_and_undo_keeps_them() {
        let mut s = Session::new(StageFile::paper(), Bench::Manual, 10.0, "op", t(0));
        let p = TrackerPoint { label: "P".into(), x_mm: 1.0, y_mm: 2.0, z_mm: 0.0 };
        assert_eq!(s.record_assist_point(1, p, t(1)), 1);
        assert_eq!(s.record_assist_joints(1, Joints([126.0; 3]), t(2)), 2);
        assert_eq!(s.record_grid(home(), Joints([126.2; 3]), Measured::Pose(home().into()), t(3)), 3);
        assert_eq!(s.record_assist_joints(2, Joints([127.0; 3]), t(4)), 4);
        let undone = s.withdraw_last(t(5)).unwrap();
        assert_eq!(undone.seq(), 4);
        assert_eq!(s.withdraw_last(t(6)).unwrap().seq(), 3);
        assert_eq!(s.capture_count(), 2);
        assert_eq!(s.captures.withdrawn.len(), 2);
        assert_eq!(s.all_captures().iter().map(Capture::seq).collect::<Vec<_>>(), [1, 2]);
        // Numbers are never reused after an undo.
        assert_eq!(s.record_assist_joints(2, Joints([127.0; 3]), t(7)), 5);
    }

    #[test]
    fn any_capture_can_be_withdrawn_by_its_number() {
        let mut s = Session::new(StageFile::paper(), Bench::Manual, 10.0, "op", t(0));
        let p = TrackerPoint { label: "P".into(), x_mm: 1.0, y_mm: 2.0, z_mm: 0.0 };
        s.record_assist_point(1, p, t(1));
        s.record_grid(home(), Joints([126.2; 3]), Measured::Pose(home().into()), t(2));
        s.record_assist_joints(1, Joints([126.0; 3]), t(3));
        assert_eq!(s.withdraw(1, t(4)).map(|c| c.seq()), Some(1));
        assert_eq!(s.withdraw(1, t(5)), None, "withdrawn once");
        assert_eq!(s.all_captures().iter().map(Capture::seq).collect::<Vec<_>>(), [2, 3]);
        assert_eq!(s.captures.withdrawn.len(), 1);
    }

    #[test]
    fn poses_in_degrees_keep_their_radians() {
        for deg in [60.0, 57.0, 63.0, 60.000_1, 0.1, -33.3, 359.97] {
            let rad = f64::to_radians(deg);
            assert_eq!(exact_degrees(rad), deg);
        }
        let mut r = prrcal_core::rng::seeded(3);
        for _ in 0..2000 {
            let rad = prrcal_core::rng::uniform(&mut r, -7.0, 7.0);
            // Degrees are coarser than radians near the same value: not every radian value
            // has an exact degree twin, but the nearest is within an ulp.
            let back: Pose = PoseDeg::from(Pose::new(1.0, 2.0, rad)).into();
            assert!((back.theta - rad).abs() <= 2.0 * f64::EPSILON * rad.abs(), "{rad}");
        }
    }

    #[test]
    fn param_table_keeps_values_and_marks_undetermined_sigma() {
        let p = Params::nominal();
        let mut sigma = crate::model::ParamVector::from_element(f64::INFINITY);
        sigma[0] = 1e-4;
        let t = ParamTable::new(&p, &sigma);
        assert!((t.sigma[0].alpha_deg.unwrap() - 1e-4f64.to_degrees()).abs() < 1e-18);
        assert_eq!(t.sigma[0].d0_mm, None);
        assert!((t.params().to_vector() - p.to_vector()).amax() < 1e-12);
    }
}
