//! A check file: one re-measurement of a calibration, written beside the session it checks
//! (never into it), with everything needed to judge it again alone: the parameters checked,
//! the world frame and platform template it was measured in, the band it is judged against,
//! the raw captures and the result (docs/session.md, "Checks").

use crate::export::params_file::StageFile;
use crate::iso9283::Iso9283Summary;
use crate::measure::TrackerPoint;
use crate::measure::iso9283::IsoPlan;
use crate::session::schema::{Bench, IsoCapture, ParamTable};
use crate::session::timestamp::Timestamp;
use crate::sim::later::Knock;
use serde::{Deserialize, Serialize};

/// The check file's schema version.
pub const CHECK_VERSION: u32 = 1;

/// The first line of every check file: what tells a check from a session.
pub const CHECK_HEADER: &str = "// prrcal check of a calibration";

/// One check of one calibration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CheckFile {
    pub version: u32,
    /// When the check was made (on the simulated bench: the simulated stage's date, the
    /// session's last capture plus `elapsed_h`).
    pub created: Timestamp,
    /// The session checked: its file name, relative to the check file's folder.
    pub session: String,
    /// FNV-1a digest of the session file's bytes when it was checked (`f` and 16 hex digits).
    pub session_digest: String,
    /// When the checked session was started.
    pub session_created: Timestamp,
    /// The stage's identifier (the history groups by it).
    pub stage_id: String,
    /// The bench the check measured on.
    pub bench: Bench,
    /// Simulated bench: hours of the stage's clock after the session's last capture.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub elapsed_h: Option<f64>,
    /// Simulated bench: the knock given to the stage before the check.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub knock: Option<Knock>,
    /// The session's stage (its nominal parameters).
    pub stage: StageFile,
    /// Tracker precision per coordinate (um), as the session states it.
    pub tracker_sigma_um: f64,
    /// The parameters checked (the session's chosen, exported set), with their uncertainty.
    pub params: ParamTable,
    /// `Params::set_id` of `params`.
    pub params_id: String,
    /// The mean readings of W_cso, W_csx, W_csy, P, C1, C2, C3 over the session's assistant
    /// rounds (tracker frame): the world frame and platform template the check measures in.
    pub frame: Vec<TrackerPoint>,
    /// What the check is judged against, from the session's results.
    pub band: Band,
    /// The poses by cycles re-measured (the ISO 9283 poses of the validated region).
    pub plan: IsoPlan,
    /// Seconds per move the bench states (the cost said before the check).
    pub seconds_per_move: f64,
    /// Every stop, raw (platform points in the tracker frame).
    #[serde(default)]
    pub captures: Vec<IsoCapture>,
    /// The result (`None` when the check was interrupted).
    #[serde(default)]
    pub result: Option<CheckResult>,
}

/// The band a check is judged in: the calibration's after at the validated region, from
/// the error model's prediction (its inner edge: a shift provably beyond it is beyond what
/// the calibration knows) to its measured after with the tracker's share taken out, plus
/// twice that estimate's uncertainty (its outer edge: a stage provably within it positions as
/// the calibration measured).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Band {
    /// Where it comes from, in words.
    pub source: String,
    /// Validation moves of the measured after.
    pub moves: usize,
    /// The identification's predicted after in the validated region (RMS, um and arcsec).
    pub predicted_um: f64,
    pub predicted_arcsec: f64,
    /// The measured after as the bench saw it (RMS |dp| um, RMS dtheta arcsec).
    pub after_um: f64,
    pub after_arcsec: f64,
    /// One reading's noise (tracker and repeatability), per axis (um) and in theta (arcsec).
    pub reading_um: f64,
    pub reading_arcsec: f64,
    /// The stage's part of the measured after (the readings' noise taken out) and its
    /// standard uncertainty.
    pub stage_um: f64,
    pub stage_u_um: f64,
    pub stage_arcsec: f64,
    pub stage_u_arcsec: f64,
    /// The outer edge: the larger of the stage's part and the prediction, plus twice the
    /// stage part's uncertainty.
    pub band_um: f64,
    pub band_arcsec: f64,
    /// The calibration's own ISO 9283 RP (um, arcsec), when it had a test.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rp_um: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rp_arcsec: Option<f64>,
}

/// The answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Verdict {
    /// Within the band, the guard band of the check's own uncertainty included.
    StillCalibrated,
    /// Beyond the band by more than the guard band.
    Recalibrate,
    /// Inside the guard band: the check is too uncertain to tell.
    CannotTell,
}

impl Verdict {
    /// The operator's words.
    pub fn words(self) -> &'static str {
        match self {
            Verdict::StillCalibrated => "still calibrated",
            Verdict::Recalibrate => "recalibrate",
            Verdict::CannotTell => "cannot tell",
        }
    }
}

/// Which parameter change the shift points at (the error model's best single explanation).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointsAt {
    /// `d0_2`, or `l2_all` for every linkage together.
    pub param: String,
    /// `joint offset`, `angle`, `length`.
    pub kind: String,
    /// 1 to 3; 0 for all three chains together.
    pub chain: usize,
    /// The change it takes (um for lengths and offsets, arcsec for angles) and its standard
    /// uncertainty.
    pub change: f64,
    pub change_u: f64,
    pub unit: String,
    /// Share of the shift's chi-square it explains (0 to 1).
    pub explained: f64,
    /// Other parameters whose change explains the shift as well (the test poses cannot tell
    /// them apart: `beta_2` beside `d0_2`).
    #[serde(default)]
    pub alike: Vec<String>,
    /// The best of the rest, for the operator to weigh (`alpha_2: explains 0.61`).
    pub next: String,
}

/// A check's figures and answer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CheckResult {
    pub verdict: Verdict,
    /// The answer in words, with its figures.
    pub words: String,
    /// Why (each reason a line).
    pub reasons: Vec<String>,
    /// The ISO 9283 figures of the check's readings.
    pub iso: Iso9283Summary,
    /// The shift since the calibration, RMS over the poses (um), the check's noise and the
    /// calibration's predicted after taken out, with its standard uncertainty; the same in
    /// orientation (arcsec).
    pub shift_um: f64,
    pub shift_u_um: f64,
    pub shift_arcsec: f64,
    pub shift_u_arcsec: f64,
    /// "cannot tell": how many more cycles would tell (`None`: none would, the stage sits on
    /// the band's edge; or the answer is told).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub more_cycles: Option<usize>,
    /// "recalibrate": which parameter the shift points at.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub points_at: Option<PointsAt>,
}

/// The file's text for a check: the header line and pretty RON.
pub fn check_ron(c: &CheckFile) -> String {
    let pretty = ron::ser::PrettyConfig::new().depth_limit(3).struct_names(false).separate_tuple_members(false);
    // Every field's type serialises and judged numbers are finite.
    let body = crate::session::codec::ron_options().to_string_pretty(c, pretty).expect("a CheckFile always serialises");
    format!("{CHECK_HEADER}, version {CHECK_VERSION}: see docs/session.md (Checks).\n{body}\n")
}

/// Is this text a check file (its first line the check header)?
pub fn is_check_text(text: &str) -> bool {
    text.starts_with(CHECK_HEADER)
}

/// Parse a check file's text; the error names line, column and field.
pub fn parse_check(path: &std::path::Path, text: &str) -> Result<CheckFile, crate::session::SessionError> {
    let c: CheckFile = crate::session::codec::from_ron(path, text)?;
    if c.version != CHECK_VERSION {
        return Err(crate::session::SessionError::Invalid {
            path: path.to_path_buf(),
            field: "version".into(),
            msg: format!("{}; this build reads check files of version {CHECK_VERSION}", c.version),
        });
    }
    Ok(c)
}
