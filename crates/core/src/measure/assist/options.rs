//! The tolerances and defaults of the assistant derivation.

use crate::model::Params;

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
