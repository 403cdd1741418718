//! Identification: from grid observations (and optionally the assistant measurements) to
//! the 21 parameters, with the paper's methods, the exact ones and a fusion of both
//! (model.md, "Identification").
//!
//! Every method returns an [`Identification`]: the parameters in model.md's gauges, the
//! parameter covariance, the residuals before and after, an identifiability report, and
//! the error it predicts over the workspace (its covariance propagated through J on a
//! lattice).
//!
//! - [`Method::Decoupled`]: the paper's Eq. 14, per chain, SVD pseudo-inverse.
//! - [`Method::DecoupledIterated`]: Eq. 14 re-linearised at the estimate until it converges.
//! - [`Method::Nonlinear`]: output-error least squares on the exact forward kinematics
//!   (Levenberg-Marquardt) over the identifiable parameters; the rest stays nominal.
//! - [`Method::Combined`]: alpha, beta from the assistant, the others re-identified with
//!   them fixed (the paper's method done right).
//! - [`Method::PaperReplace`]: the paper's literal procedure (replace alpha, beta in a
//!   decoupled result), a labelled reproduction.
//! - [`Method::Fused`] (default): the exact model over all 21 with the assistant values as
//!   priors weighted by their uncertainty.

pub mod decoupled;
pub mod exact;
pub mod identifiability;
pub mod lm;
pub mod montecarlo;
pub mod observations;
pub mod prior;
pub mod report;
pub mod uncertainty;
pub mod validation;

use crate::measure::{AssistParams, GridObservation};
use crate::model::{KinError, N_PARAMS, ParamKind, ParamVector, Params, gauge, param_label};
use nalgebra::SMatrix;
use std::fmt;
use std::str::FromStr;
use thiserror::Error;

pub use identifiability::Identifiability;
pub use uncertainty::{PredictedError, Region};
pub use validation::{ErrorStats, Validation, validate};

/// 21 x 21 parameter covariance (rad, mm).
pub type ParamCovariance = SMatrix<f64, N_PARAMS, N_PARAMS>;

/// The paper's minimum number of poses for Eq. 14 (seven unknowns per chain).
pub const MIN_POSES: usize = 7;

/// An identification method, selectable by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// The paper's Eq. 14: per chain, first-order, SVD pseudo-inverse.
    Decoupled,
    /// Eq. 14 re-linearised at the estimate until it converges.
    DecoupledIterated,
    /// Output-error least squares on the exact forward kinematics, identifiable parameters only.
    Nonlinear,
    /// alpha, beta from the assistant measurements; the rest re-identified with them fixed.
    Combined,
    /// The paper's literal procedure: alpha, beta of a decoupled result replaced (reproduction).
    PaperReplace,
    /// Exact model over all 21 with the assistant values as priors.
    #[default]
    Fused,
}

impl Method {
    /// Every method, in the order reports list them.
    pub const ALL: [Method; 6] = [
        Method::Decoupled,
        Method::DecoupledIterated,
        Method::Nonlinear,
        Method::Combined,
        Method::PaperReplace,
        Method::Fused,
    ];

    /// The name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Method::Decoupled => "decoupled",
            Method::DecoupledIterated => "decoupled-iterated",
            Method::Nonlinear => "nonlinear",
            Method::Combined => "combined",
            Method::PaperReplace => "paper-replace",
            Method::Fused => "fused",
        }
    }

    /// One line saying what the method does.
    pub fn description(self) -> &'static str {
        match self {
            Method::Decoupled => "paper Eq. 14: per-chain first-order model, SVD pseudo-inverse",
            Method::DecoupledIterated => "Eq. 14 re-linearised at the estimate until it converges",
            Method::Nonlinear => "output-error least squares on the exact FK over the identifiable parameters",
            Method::Combined => "alpha, beta from the assistant; the other parameters re-identified with them fixed",
            Method::PaperReplace => {
                "REPRODUCTION of the paper's literal procedure: alpha, beta of the decoupled result replaced by the assistant's"
            }
            Method::Fused => "exact model over all 21 parameters, assistant values as priors weighted by their sigma",
        }
    }

    /// Does the method need the assistant measurements?
    pub fn needs_assist(self) -> bool {
        matches!(self, Method::Combined | Method::PaperReplace | Method::Fused)
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> Result<Method, String> {
        Method::ALL.into_iter().find(|m| m.name() == s).ok_or_else(|| {
            format!("unknown method `{s}`; expected one of {}", Method::ALL.map(Method::name).join(", "))
        })
    }
}

/// Standard uncertainty of one measured pose: what the residuals are weighted by.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PoseSigma {
    /// Of x and of y (mm).
    pub xy_mm: f64,
    /// Of theta (rad).
    pub theta_rad: f64,
}

impl PoseSigma {
    /// From the tracker's point precision and the platform template the pose is fitted to
    /// (model.md, "Measured poses"): a 2D rigid fit of n points with noise sigma gives
    /// sigma / sqrt(n) on the centroid (P is the centroid of P, C1..C3 on a symmetric
    /// platform) and sigma / sqrt(sum r_k^2) on the angle, r_k the distances of the points
    /// from their centroid.
    pub fn from_tracker(point_sigma_mm: f64, template: &[[f64; 2]]) -> PoseSigma {
        let n = template.len().max(1) as f64;
        let c = template.iter().fold([0.0, 0.0], |a, p| [a[0] + p[0] / n, a[1] + p[1] / n]);
        let r2: f64 = template.iter().map(|p| (p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2)).sum();
        PoseSigma { xy_mm: point_sigma_mm / n.sqrt(), theta_rad: point_sigma_mm / r2.sqrt().max(1e-9) }
    }

    /// The paper's set-up: a 10 um tracker (AT901) measuring P and C1..C3 of a platform of
    /// circumradius `l3_mm`: 5 um on x, y and 10 um / (sqrt 3 l3) on theta (42.5 arcsec at 28 mm).
    pub fn tracker_um(point_sigma_um: f64, l3_mm: f64) -> PoseSigma {
        let template: Vec<[f64; 2]> = std::iter::once([0.0, 0.0])
            .chain((0..3).map(|k| {
                let a = (30.0 + 120.0 * k as f64).to_radians();
                [-l3_mm * a.cos(), -l3_mm * a.sin()]
            }))
            .collect();
        PoseSigma::from_tracker(point_sigma_um * 1e-3, &template)
    }

    /// Is this a usable weight (finite, positive)?
    pub fn is_valid(&self) -> bool {
        self.xy_mm.is_finite() && self.xy_mm > 0.0 && self.theta_rad.is_finite() && self.theta_rad > 0.0
    }
}

/// The spread of the manufacturing errors one expects before calibration (1 sigma per
/// parameter, rad and mm). Only the predicted figure uses it: what a method leaves
/// unidentified (locked at nominal, cut by the rank tolerance) contributes its tolerance.
pub fn tolerance(angle_deg: f64, length_mm: f64) -> ParamVector {
    ParamVector::from_fn(|j, _| if ParamKind::ALL[j % 7].is_angle() { angle_deg.to_radians() } else { length_mm })
}

/// Everything an identification stands on.
#[derive(Debug, Clone)]
pub struct IdentifyInput<'a> {
    /// The stage as designed: where the linearisation starts and what is kept for the
    /// parameters a method cannot identify.
    pub nominal: Params,
    /// The grid moves: target, commanded joints, measured pose.
    pub grid: &'a [GridObservation],
    /// The assistant measurements (needed by combined, paper-replace and fused).
    pub assist: Option<&'a AssistParams>,
    /// Uncertainty of a measured pose (from the tracker's precision).
    pub precision: PoseSigma,
    /// 1-sigma manufacturing tolerance (see [`tolerance`]); default 0.1 deg and 0.1 mm.
    pub tolerance: ParamVector,
    /// Where the predicted error is reported.
    pub regions: Vec<Region>,
}

impl<'a> IdentifyInput<'a> {
    /// Input with the default tolerance (0.1 deg, 0.1 mm) and regions (r10 and r15 at
    /// theta0 +- 3 deg).
    pub fn new(
        nominal: Params,
        grid: &'a [GridObservation],
        assist: Option<&'a AssistParams>,
        precision: PoseSigma,
    ) -> IdentifyInput<'a> {
        IdentifyInput { nominal, grid, assist, precision, tolerance: tolerance(0.1, 0.1), regions: Region::standard() }
    }
}

/// A parameter a method did not estimate from the grid, with its value and why.
#[derive(Debug, Clone, PartialEq)]
pub struct HeldParam {
    /// Index in the 21-vector.
    pub index: usize,
    /// Value it was held at (rad, mm).
    pub value: f64,
    /// Where the value comes from and why it was held.
    pub why: String,
}

impl HeldParam {
    pub fn label(&self) -> String {
        param_label(self.index)
    }
}

/// Per-pose residuals before (nominal) and after (identified), measured minus model
/// `FK(params, q)`: (dx mm, dy mm, dtheta rad).
#[derive(Debug, Clone, PartialEq)]
pub struct Residuals {
    pub before: Vec<[f64; 3]>,
    pub after: Vec<[f64; 3]>,
    pub before_stats: ErrorStats,
    pub after_stats: ErrorStats,
    /// Weighted sum of squares after (grid, and the prior rows of a fused fit), divided by
    /// its degrees of freedom (about 1 when the model explains the data down to the noise).
    pub chi2_per_dof: f64,
    /// Those degrees of freedom: 3 per pose, plus prior rows, less the parameters estimated.
    pub dof: usize,
}

/// Solver facts.
#[derive(Debug, Clone, PartialEq)]
pub struct SolverReport {
    pub iterations: usize,
    pub converged: bool,
    /// What stopped it.
    pub stop: String,
}

/// The result of one identification.
#[derive(Debug, Clone)]
pub struct Identification {
    pub method: Method,
    /// Identified parameters in the guide gauge (A_i on guide intersections); beta as fitted.
    pub params: Params,
    /// The identified platform's C1 -> C2 axis angle with its uncertainty (zero for the truth).
    pub platform_axis: PlatformAxis,
    /// The same stage as the fit produced it, before the gauges were applied.
    pub fitted: Params,
    /// Covariance of `params` (gauge coordinates): measurement noise propagated through the
    /// estimator plus, for what the method leaves unidentified, the tolerance.
    pub covariance: Option<ParamCovariance>,
    /// Parameters estimated from the data.
    pub free: Vec<usize>,
    /// Parameters held (at nominal or at the assistant's value), each with why.
    pub held: Vec<HeldParam>,
    pub residuals: Residuals,
    pub identifiability: Identifiability,
    /// Predicted error over each region.
    pub predicted: Vec<PredictedError>,
    pub solver: SolverReport,
    /// Per-chain rank and singular values of Eq. 14 (decoupled methods).
    pub decoupled: Option<decoupled::DecoupledReport>,
    /// Poses left out, with why.
    pub skipped: Vec<String>,
    /// Anything else the operator should read.
    pub notes: Vec<String>,
}

/// Why an identification could not be done.
#[derive(Debug, Error)]
pub enum IdentifyError {
    #[error(
        "too few usable poses: {usable} usable, {needed} needed ({why}){}",
        if skipped.is_empty() { String::new() } else { format!("; left out: {}", skipped.join("; ")) }
    )]
    TooFewPoses { usable: usize, needed: usize, why: String, skipped: Vec<String> },
    #[error("method `{method}` needs the assistant measurements (paper Tables 3-5); none were given")]
    NeedsAssist { method: Method },
    #[error("bad input: {what}")]
    BadInput { what: String },
    #[error("{during}: {source}")]
    Kinematics {
        during: String,
        #[source]
        source: KinError,
    },
    #[error("method `{method}` failed: {why}")]
    Failed { method: Method, why: String },
}

/// Run one method.
pub fn identify(input: &IdentifyInput, method: Method) -> Result<Identification, IdentifyError> {
    check_input(input, method)?;
    let obs = observations::usable(&input.nominal, input.grid)?;
    let mut id = match method {
        Method::Decoupled => decoupled::run(input, &obs, false)?,
        Method::DecoupledIterated => decoupled::run(input, &obs, true)?,
        Method::PaperReplace => decoupled::paper_replace(input, &obs)?,
        Method::Nonlinear | Method::Combined | Method::Fused => exact::run(input, &obs, method)?,
    };
    id.skipped = obs.skipped.clone();
    Ok(id)
}

impl IdentifyError {
    /// `map_err` adapter: a kinematic failure while doing `during`.
    pub fn kinematics(during: &str) -> impl Fn(KinError) -> IdentifyError + '_ {
        move |source| IdentifyError::Kinematics { during: during.to_string(), source }
    }
}

fn check_input(input: &IdentifyInput, method: Method) -> Result<(), IdentifyError> {
    if let Some(l) = input.nominal.first_non_finite() {
        return Err(IdentifyError::BadInput { what: format!("nominal parameter {l} is not finite") });
    }
    if !input.precision.is_valid() {
        return Err(IdentifyError::BadInput {
            what: format!(
                "tracker precision must be finite and positive (sigma xy {} mm, theta {} rad)",
                input.precision.xy_mm, input.precision.theta_rad
            ),
        });
    }
    if let Some(j) = (0..N_PARAMS).find(|&j| !(input.tolerance[j].is_finite() && input.tolerance[j] >= 0.0)) {
        return Err(IdentifyError::BadInput {
            what: format!("tolerance of {} is {}; expected finite, >= 0", param_label(j), input.tolerance[j]),
        });
    }
    if method.needs_assist() {
        let Some(a) = input.assist else { return Err(IdentifyError::NeedsAssist { method }) };
        if let Some(l) = a.params.first_non_finite() {
            return Err(IdentifyError::BadInput { what: format!("assistant parameter {l} is not finite") });
        }
        if let Some(j) = (0..N_PARAMS).find(|&j| a.sigma[j].is_nan() || a.sigma[j] <= 0.0) {
            return Err(IdentifyError::BadInput {
                what: format!(
                    "assistant sigma of {} is {}; expected > 0 (or infinite: not measured)",
                    param_label(j),
                    a.sigma[j]
                ),
            });
        }
    }
    Ok(())
}

/// Put a fitted stage into the guide gauge (A_i on the guide intersections, d0_i moved with
/// them: the joints-to-pose map is unchanged) and carry a covariance along (first order, the
/// gauge map differentiated numerically). The platform axis is NOT rotated: the measured
/// theta is the angle of C1C2, so the fit's beta already predict theta in that sense, and
/// rotating them would shift every predicted theta (model.md, "Gauges").
pub fn gauge_with_covariance(p: &Params, cov: Option<&ParamCovariance>) -> (Params, Option<ParamCovariance>) {
    (gauge::guide_gauge(p), cov.map(|c| carry_covariance(p, c, gauge::guide_gauge)))
}

/// `G C G^T` with G the numerical derivative of `map` at `p`.
pub(crate) fn carry_covariance(p: &Params, c: &ParamCovariance, map: fn(&Params) -> Params) -> ParamCovariance {
    let v = p.to_vector();
    let mut jac = ParamCovariance::zeros();
    for k in 0..N_PARAMS {
        let h = if ParamKind::ALL[k % 7].is_angle() { 1e-7 } else { 1e-6 };
        let (mut vp, mut vm) = (v, v);
        vp[k] += h;
        vm[k] -= h;
        let d = (map(&p.with_vector(&vp)).to_vector() - map(&p.with_vector(&vm)).to_vector()) / (2.0 * h);
        jac.set_column(k, &d);
    }
    jac * c * jac.transpose()
}

/// The angle of the identified platform's C1 -> C2 axis in its own frame (model.md,
/// "Gauges"): zero for the true stage, so a consistency figure for the fit. Near zero with
/// a small sigma where the data determine beta and l3; where they do not (one orientation),
/// its sigma is large and its value says nothing about the stage.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlatformAxis {
    pub phi_rad: f64,
    /// Standard uncertainty of phi from the parameter covariance (`None` without one).
    pub sigma_rad: Option<f64>,
}

impl PlatformAxis {
    pub fn of(p: &Params, cov: Option<&ParamCovariance>) -> PlatformAxis {
        let phi_rad = gauge::platform_axis_angle(p);
        let sigma_rad = cov.map(|c| {
            let v = p.to_vector();
            let grad = ParamVector::from_fn(|k, _| {
                let h = 1e-7;
                let (mut vp, mut vm) = (v, v);
                vp[k] += h;
                vm[k] -= h;
                let d =
                    gauge::platform_axis_angle(&p.with_vector(&vp)) - gauge::platform_axis_angle(&p.with_vector(&vm));
                crate::model::params::wrap_pi(d) / (2.0 * h)
            });
            (grad.transpose() * c * grad)[(0, 0)].max(0.0).sqrt()
        });
        PlatformAxis { phi_rad, sigma_rad }
    }

    /// Is phi within `k` of its sigma of zero (true without a sigma only when phi is ~0)?
    pub fn consistent(&self, k: f64) -> bool {
        match self.sigma_rad {
            Some(s) => self.phi_rad.abs() <= k * s.max(1e-12),
            None => self.phi_rad.abs() < 1e-9,
        }
    }

    /// One line for reports: "platform axis angle phi = 1.2 +- 3.4 arcsec (consistent with 0)".
    pub fn describe(&self) -> String {
        let arcsec = |r: f64| r.to_degrees() * 3600.0;
        let value = match self.sigma_rad {
            Some(s) => format!("{:.1} +- {:.1} arcsec", arcsec(self.phi_rad), arcsec(s)),
            None => format!("{:.1} arcsec", arcsec(self.phi_rad)),
        };
        let verdict = if self.consistent(3.0) {
            "consistent with 0, as the definition of theta (C1 -> C2) requires"
        } else {
            "NOT consistent with 0: the identified beta, l3 disagree with theta = angle of C1C2; check the platform points C1, C2"
        };
        format!("platform axis angle phi (C1 -> C2 in the platform frame) = {value}: {verdict}")
    }
}

#[cfg(test)]
pub(crate) mod testdata;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn methods_parse_by_name_and_fused_is_default() {
        for m in Method::ALL {
            assert_eq!(m.name().parse::<Method>().unwrap(), m);
        }
        assert_eq!(Method::default(), Method::Fused);
        let e = "pseudo".parse::<Method>().unwrap_err();
        assert!(e.contains("decoupled-iterated") && e.contains("fused"), "{e}");
    }

    #[test]
    fn pose_sigma_of_the_paper_tracker() {
        let s = PoseSigma::tracker_um(10.0, 28.0);
        assert!((s.xy_mm - 0.005).abs() < 1e-12);
        // 10 um / sqrt(3 * 28^2) rad
        let want = 0.01 / (3.0f64 * 28.0 * 28.0).sqrt();
        assert!((s.theta_rad - want).abs() < 1e-12, "{}", s.theta_rad);
        assert!((s.theta_rad.to_degrees() * 3600.0 - 42.5).abs() < 0.1);
    }

    #[test]
    fn fused_without_assist_is_refused_by_name() {
        let obs = testdata::Campaign::new(1, 0.01, 0.01).grid_obs();
        let input = IdentifyInput::new(Params::nominal(), &obs, None, PoseSigma::tracker_um(10.0, 28.0));
        let e = identify(&input, Method::Fused).unwrap_err();
        assert!(matches!(e, IdentifyError::NeedsAssist { .. }) && e.to_string().contains("fused"), "{e}");
    }

    #[test]
    fn too_few_poses_says_how_many_and_why() {
        let obs = testdata::Campaign::new(1, 0.01, 0.01).grid_obs();
        let input = IdentifyInput::new(Params::nominal(), &obs[..5], None, PoseSigma::tracker_um(10.0, 28.0));
        let e = identify(&input, Method::Decoupled).unwrap_err().to_string();
        assert!(e.contains("5 usable") && e.contains("7 needed") && e.contains("seven"), "{e}");
    }

    #[test]
    fn bad_precision_is_named() {
        let obs = testdata::Campaign::new(1, 0.01, 0.01).grid_obs();
        let input = IdentifyInput::new(Params::nominal(), &obs, None, PoseSigma { xy_mm: 0.0, theta_rad: 1e-4 });
        let e = identify(&input, Method::Nonlinear).unwrap_err().to_string();
        assert!(e.contains("tracker precision"), "{e}");
    }
}
