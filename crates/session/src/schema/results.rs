//! The derived results `prrcal replay` recomputes from the captures.

use crate::export::params_file::ChainFile;
use crate::identify::{AccuracyFigure, ErrorStats, Identifiability, Method, PredictedError};
use crate::iso9283::Iso9283Summary;
use crate::model::{ParamKind, Params, arcsec};
use serde::{Deserialize, Serialize};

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

impl PredictedSummary {
    /// The stored form of a prediction, with the stage's scatter of one move (its pose
    /// covariance, mm and rad) where the session states one.
    pub fn new(p: &PredictedError, scatter: Option<[[f64; 3]; 3]>) -> PredictedSummary {
        let f = p.figure;
        PredictedSummary {
            region: p.region.clone(),
            poses: p.poses,
            rms_dp_um: f.rms_um,
            max_dp_um: f.max_um,
            rms_dtheta_arcsec: f.rms_arcsec,
            max_dtheta_arcsec: f.max_arcsec,
            repeatability_dp_um: scatter.map(|c| (c[0][0] + c[1][1]).sqrt() * 1e3),
            repeatability_dtheta_arcsec: scatter.map(|c| arcsec(c[2][2].sqrt())),
        }
    }

    /// The predicted after of the calibration alone (without the stage's scatter).
    pub fn figure(&self) -> AccuracyFigure {
        AccuracyFigure {
            rms_um: self.rms_dp_um,
            max_um: self.max_dp_um,
            rms_arcsec: self.rms_dtheta_arcsec,
            max_arcsec: self.max_dtheta_arcsec,
        }
    }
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

impl From<&Identifiability> for IdentifiabilitySummary {
    /// The identifiability in numbers and in the words the workbench and the file show.
    fn from(i: &Identifiability) -> IdentifiabilitySummary {
        IdentifiabilitySummary {
            rank: i.rank,
            unknowns: i.n_params,
            condition: i.condition,
            singular_values: i.singular_values.clone(),
            weak: i.directions.iter().map(|d| d.text.clone()).collect(),
            implausible: i.implausible.iter().map(|d| d.text.clone()).collect(),
        }
    }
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

impl From<&ErrorStats> for ErrorSummary {
    fn from(e: &ErrorStats) -> ErrorSummary {
        ErrorSummary {
            moves: e.n,
            mean_dx_um: e.dx.mean,
            mean_dy_um: e.dy.mean,
            rms_dx_um: e.dx.rms,
            rms_dy_um: e.dy.rms,
            rms_dp_um: e.dp.rms,
            max_dp_um: e.dp.max,
            rms_dtheta_arcsec: e.dtheta.rms,
            max_dtheta_arcsec: e.dtheta.max,
        }
    }
}

impl ErrorSummary {
    /// The accuracy figure of these moves; its kind is the field that holds the summary.
    pub fn figure(&self) -> AccuracyFigure {
        AccuracyFigure {
            rms_um: self.rms_dp_um,
            max_um: self.max_dp_um,
            rms_arcsec: self.rms_dtheta_arcsec,
            max_arcsec: self.max_dtheta_arcsec,
        }
    }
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
