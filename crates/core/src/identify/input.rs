//! What an identification stands on: the grid, the assistant values, the tracker's precision
//! and the manufacturing tolerance, checked before any method runs.

use super::error::IdentifyError;
use super::method::Method;
use super::uncertainty::Region;
use crate::measure::{AssistParams, GridObservation};
use crate::model::{N_PARAMS, ParamKind, ParamVector, Params, param_label};

/// The paper's minimum number of poses for Eq. 14 (seven unknowns per chain).
pub const MIN_POSES: usize = 7;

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
    /// (docs/model.md#measured-poses): a 2D rigid fit of n points with noise sigma gives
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

    /// This pose noise with a stage's own scatter added (`cov`: the pose covariance of one
    /// move, mm and rad, from the joints' repeatability): x and y take the mean of the two
    /// position variances, theta its variance, each in quadrature with the tracker's.
    pub fn with_scatter(&self, cov: &[[f64; 3]; 3]) -> PoseSigma {
        let xy2 = 0.5 * (cov[0][0] + cov[1][1]);
        if xy2 == 0.0 && cov[2][2] == 0.0 {
            return *self;
        }
        PoseSigma { xy_mm: (self.xy_mm * self.xy_mm + xy2).sqrt(), theta_rad: self.theta_rad.hypot(cov[2][2].sqrt()) }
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

pub(crate) fn check_input(input: &IdentifyInput, method: Method) -> Result<(), IdentifyError> {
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
