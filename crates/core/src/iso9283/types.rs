//! The readings of an ISO 9283 test and the figures it gives, per pose and overall.

use super::statistics::stage_text;
use crate::measure::GridObservation;
use crate::measure::approach::Approach;
use serde::{Deserialize, Serialize};

/// One reading of an ISO 9283 test: which pose (0-based), from which side, the move, and how
/// many tracker readings of each platform point its pose is fitted from (their mean: the
/// tracker's noise of the reading is sigma / sqrt of that).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IsoReading {
    pub pose: usize,
    pub approach: Approach,
    pub obs: GridObservation,
    pub tracker_readings: usize,
}

/// The figures of one test pose, or of all of them (`label` "all": the worst pose's AP, RP
/// and reversal; the stage's repeatability pooled over the poses).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IsoRow {
    /// `P1` .. `P5`, or `all`.
    pub label: String,
    pub target_x_mm: f64,
    pub target_y_mm: f64,
    pub target_theta_deg: f64,
    /// Readings (cycles) at the pose.
    pub readings: usize,
    /// Position accuracy AP: barycentre minus command (um).
    pub ap_um: f64,
    pub ap_dx_um: f64,
    pub ap_dy_um: f64,
    /// Orientation accuracy: barycentre minus command (arcsec, signed; "all": the largest |.|).
    pub ap_arcsec: f64,
    /// AP's tracker share: radial RMS of the barycentre's tracker noise (um), sqrt(2) sigma / sqrt(n).
    pub ap_tracker_um: f64,
    pub ap_tracker_arcsec: f64,
    /// AP's standard error from the readings' own scatter (tracker and stage together): the
    /// radial RMS of the barycentre's scatter, sqrt(trace S_w / n) (um; arcsec).
    pub ap_se_um: f64,
    pub ap_se_arcsec: f64,
    /// Position repeatability RP = l_bar + 3 S_l of the readings (um).
    pub rp_um: f64,
    /// Orientation repeatability 3 S_theta of the readings (arcsec).
    pub rp_arcsec: f64,
    /// What the tracker alone shows as RP (um, arcsec).
    pub rp_tracker_um: f64,
    pub rp_tracker_arcsec: f64,
    /// The stage's own RP, the tracker's covariance taken out (um, arcsec; 0 when none shows):
    /// an estimate that means little unless resolved (the words show the bound then).
    pub rp_stage_um: f64,
    pub rp_stage_arcsec: f64,
    /// Is the stage's scatter resolved above the tracker's (beyond twice its standard error)?
    /// When not, `rp_stage_bound_um` is an upper bound and the estimate means little.
    pub rp_stage_resolved: bool,
    pub rp_stage_bound_um: f64,
    pub rp_stage_arcsec_resolved: bool,
    pub rp_stage_bound_arcsec: f64,
    /// Reversal value: barycentre approached from below minus from above (um; arcsec signed).
    /// `None` with readings from one side only.
    pub reversal_um: Option<f64>,
    pub reversal_arcsec: Option<f64>,
    /// The reversal's tracker share (radial RMS, um).
    pub reversal_tracker_um: Option<f64>,
    /// The reversal's tracker share in orientation (arcsec).
    #[serde(default)]
    pub reversal_tracker_arcsec: Option<f64>,
    /// The reversal's standard error: the larger of the tracker's share and the readings' own
    /// scatter (um radial RMS; arcsec).
    #[serde(default)]
    pub reversal_se_um: Option<f64>,
    #[serde(default)]
    pub reversal_se_arcsec: Option<f64>,
    /// Drift over the test: the readings' common slope over the cycles (each side about its
    /// own mean) times the cycles spanned (um, magnitude; arcsec, signed). `None` under 3
    /// readings a side.
    #[serde(default)]
    pub drift_um: Option<f64>,
    #[serde(default)]
    pub drift_arcsec: Option<f64>,
    /// The drift's standard error (the larger of the tracker's share and the readings' scatter).
    #[serde(default)]
    pub drift_se_um: Option<f64>,
    #[serde(default)]
    pub drift_se_arcsec: Option<f64>,
    /// Degrees of freedom of the within-side scatter (per axis): 0 with one reading a side,
    /// when nothing is known of the repeatability.
    #[serde(default)]
    pub rp_stage_dof: usize,
}

impl IsoRow {
    /// The stage's own RP in words: the estimate where resolved, else its 95 % upper bound
    /// ("< 1.9"), or "unknown" with no scatter to judge from (um).
    pub fn stage_rp_text(&self) -> String {
        stage_text(self.rp_stage_dof, self.rp_stage_resolved, self.rp_stage_um, self.rp_stage_bound_um)
    }

    /// The stage's own RP in orientation in words (arcsec).
    pub fn stage_rp_arcsec_text(&self) -> String {
        stage_text(self.rp_stage_dof, self.rp_stage_arcsec_resolved, self.rp_stage_arcsec, self.rp_stage_bound_arcsec)
    }

    /// The reversal stands out of its standard error (3 x) in position.
    pub fn reversal_resolved_um(&self) -> bool {
        matches!((self.reversal_um, self.reversal_se_um), (Some(v), Some(u)) if v > AGREEMENT * u)
    }

    /// The reversal stands out of its standard error (3 x) in orientation.
    pub fn reversal_resolved_arcsec(&self) -> bool {
        matches!((self.reversal_arcsec, self.reversal_se_arcsec), (Some(v), Some(u)) if v.abs() > AGREEMENT * u)
    }

    /// The drift over the test stands out of its standard error (3 x) in position or orientation.
    pub fn drift_resolved(&self) -> bool {
        matches!((self.drift_um, self.drift_se_um), (Some(v), Some(u)) if v > AGREEMENT * u)
            || matches!((self.drift_arcsec, self.drift_se_arcsec), (Some(v), Some(u)) if v.abs() > AGREEMENT * u)
    }

    /// How far the measured AP may lie from the true one: 3 x its tracker share.
    pub fn ap_agreement_um(&self) -> f64 {
        AGREEMENT * self.ap_tracker_um
    }

    pub fn ap_agreement_arcsec(&self) -> f64 {
        AGREEMENT * self.ap_tracker_arcsec
    }
}

/// A measured AP agrees with the truth within this many times its tracker share.
pub const AGREEMENT: f64 = 3.0;

/// An ISO 9283 test's figures: per pose and overall.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Iso9283Summary {
    /// `PxC` as planned (`5x10`).
    pub plan: String,
    /// Which parameters the moves were commanded with (`calibrated`, `nominal`, `other`).
    pub commanded_with: String,
    /// The pose noise of one reading the shares are computed from (um per axis, arcsec).
    pub reading_sigma_um: f64,
    pub reading_sigma_arcsec: f64,
    pub poses: Vec<IsoRow>,
    pub overall: IsoRow,
}
