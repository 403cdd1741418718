//! What a real stage does that the kinematic model does not (the stage model's non-geometric
//! terms, the knobs of the simulated stage): per-joint repeatability, reversal error, encoder resolution and a slow drift.
//!
//! The paper's stage (section 4.1) is a semi closed loop: PI U-264 ultrasonic motors carry
//! the sliders, Renishaw Tonic linear encoders (0.05 um) read them, a Galil DMC1846 closes
//! the loop on those encoders only. The seed names what the transmission adds beyond the
//! encoders: "backlash, friction, elastic deformation" (section 1). So every imperfection
//! here sits where the encoder cannot see it, between the slider and the platform (the
//! passive joints and the linkages), except the encoder's own quantisation:
//!
//! - the servo holds the encoder at the commanded count: the reading is the command rounded
//!   to a count, the slider itself anywhere inside that count;
//! - the platform's effective joint position differs from the slider by a random settle
//!   scatter (repeatability, fresh on every move) and by half the reversal error, whose sign
//!   is the direction the slider last moved (backlash and friction hysteresis of the passive
//!   joints: approached from below the platform lags below, from above it lags above);
//! - the three linkages grow with the stage's clock (a temperature ramp), `drift_um_per_h`.
//!
//! Everything is driven by the stage's own clock and seeded streams, never the wall clock,
//! so a run is reproducible bit for bit. With every knob at zero ([`Imperfections::ideal`])
//! nothing here draws a number or changes a joint: the stage is the ideal one.

use crate::model::{PER_CHAIN, ParamKind, Params, Pose, PoseModel};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Default per-joint repeatability, 1 sigma (um). A guess: PI specifies its PILine drives as
/// free of backlash and play with sub-micron minimum incremental motion (PI, "Positioning
/// Capabilities of Ultrasonic Motors"), so the scatter is the passive joints' and the
/// linkages', which no document of this stage gives; 0.3 um per joint puts the platform's
/// ISO 9283 repeatability at about 0.5 um (RP through the kinematics at the test poses),
/// inside the micron-grade positioning the paper aims at.
pub const DEFAULT_REPEATABILITY_UM: f64 = 0.3;

/// Default reversal error per joint (um): effective position approached from above minus
/// from below. A guess of the same kind: friction hysteresis of two preloaded revolute
/// joints and a 95 mm linkage, about three times the repeatability.
pub const DEFAULT_REVERSAL_UM: f64 = 1.0;

/// The paper's encoder: Renishaw Tonic, 0.05 um resolution (section 4.1): 20,000 counts/mm.
pub const DEFAULT_COUNTS_PER_MM: f64 = 20_000.0;

/// Default growth of each linkage (um per hour). A guess from the materials: a 95 mm steel
/// linkage grows 1.1 um per kelvin (11.5e-6/K); ultrasonic motors warm up while they drive,
/// and in an SEM's vacuum nothing carries the heat away, so a ramp of about 1 K/h during a
/// session is plausible.
pub const DEFAULT_DRIFT_UM_PER_H: f64 = 1.0;

/// Default bench time per commanded move (s): the Galil program's move at 2 mm/s over a few
/// millimetres with its 3 s settle and tracker reading (`export::galil::GalilOptions`'s
/// defaults); a round number, also a guess for a manual tracker.
pub const DEFAULT_SECONDS_PER_MOVE: f64 = 5.0;

/// The knobs of the simulated stage. Zero is "not there" for each of them (an encoder of 0
/// counts/mm is an exact one).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Imperfections {
    /// Per-joint settle scatter the encoder does not see, 1 sigma (um).
    pub repeatability_um: f64,
    /// Per-joint reversal error: approached from above minus from below (um).
    pub reversal_um: f64,
    /// Encoder counts per mm; 0: an exact encoder.
    pub counts_per_mm: f64,
    /// Growth of every linkage per hour of the stage's clock (um/h).
    pub drift_um_per_h: f64,
    /// Seconds the stage's clock advances per commanded move.
    pub seconds_per_move: f64,
}

impl Default for Imperfections {
    /// The documented defaults (the constants above): a stage as imperfect as a real one.
    fn default() -> Imperfections {
        Imperfections {
            repeatability_um: DEFAULT_REPEATABILITY_UM,
            reversal_um: DEFAULT_REVERSAL_UM,
            counts_per_mm: DEFAULT_COUNTS_PER_MM,
            drift_um_per_h: DEFAULT_DRIFT_UM_PER_H,
            seconds_per_move: DEFAULT_SECONDS_PER_MOVE,
        }
    }
}

/// A knob that is not a number a stage can have.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{field} is {value}; expected {expected}")]
pub struct KnobError {
    pub field: &'static str,
    pub value: f64,
    pub expected: &'static str,
}

impl Imperfections {
    /// The ideal stage: every knob at zero (the clock still runs at the default pace, which
    /// changes nothing without drift).
    pub fn ideal() -> Imperfections {
        Imperfections {
            repeatability_um: 0.0,
            reversal_um: 0.0,
            counts_per_mm: 0.0,
            drift_um_per_h: 0.0,
            seconds_per_move: DEFAULT_SECONDS_PER_MOVE,
        }
    }

    /// Does the stage do exactly what the kinematics say?
    pub fn is_ideal(&self) -> bool {
        self.repeatability_um == 0.0
            && self.reversal_um == 0.0
            && self.counts_per_mm == 0.0
            && self.drift_um_per_h == 0.0
    }

    /// Every knob finite and >= 0, named when not.
    pub fn check(&self) -> Result<(), KnobError> {
        for (field, value) in [
            ("repeatability_um", self.repeatability_um),
            ("reversal_um", self.reversal_um),
            ("counts_per_mm", self.counts_per_mm),
            ("drift_um_per_h", self.drift_um_per_h),
            ("seconds_per_move", self.seconds_per_move),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(KnobError { field, value, expected: "a finite number >= 0" });
            }
        }
        Ok(())
    }

    /// The encoder's resolution (mm); 0 for an exact encoder.
    pub fn resolution_mm(&self) -> f64 {
        if self.counts_per_mm > 0.0 { 1.0 / self.counts_per_mm } else { 0.0 }
    }

    /// The true parameters after `hours` of the stage's clock: every linkage grown by the drift.
    pub fn drifted(&self, truth: &Params, hours: f64) -> Params {
        let mut p = *truth;
        if self.drift_um_per_h != 0.0 {
            for ch in &mut p.chains {
                ch.l2 += self.drift_um_per_h * 1e-3 * hours;
            }
        }
        p
    }

    /// The stage as it behaves when every target is approached from below (a calibration
    /// grid's way): the platform's joints lag half the reversal below the sliders, which is
    /// the same as each encoder offset d0 that much smaller. The kinematics a one-sided
    /// calibration identifies, and the truth to score it against.
    pub fn approached_from_below(&self, truth: &Params) -> Params {
        let mut p = *truth;
        for ch in &mut p.chains {
            ch.d0 -= 0.5 * self.reversal_um * 1e-3;
        }
        p
    }
}

/// How the stage is used after its calibration: from which side its targets are approached,
/// and how long after the middle of the calibration grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UseCase {
    pub from_above: bool,
    pub hours_after_grid: f64,
}

impl UseCase {
    /// The four cases `evaluate` reports: from below and from above, at the grid's time and
    /// `hours` later.
    pub fn four(hours: f64) -> [UseCase; 4] {
        [(false, 0.0), (true, 0.0), (false, hours), (true, hours)]
            .map(|(from_above, hours_after_grid)| UseCase { from_above, hours_after_grid })
    }

    /// "from above, 1 h after the grid".
    pub fn words(&self) -> String {
        let side = if self.from_above { "from above" } else { "from below" };
        if self.hours_after_grid == 0.0 {
            format!("{side}, at the grid's time")
        } else {
            format!("{side}, {} h after the grid", self.hours_after_grid)
        }
    }

    /// Per-joint shift of the effective joints from the grid's (mm) and growth of every
    /// linkage since the grid (mm) on a stage with these knobs.
    pub fn shifts_mm(&self, k: &Imperfections) -> (f64, f64) {
        let joint = if self.from_above { k.reversal_um * 1e-3 } else { 0.0 };
        (joint, k.drift_um_per_h * 1e-3 * self.hours_after_grid)
    }
}

impl Imperfections {
    /// The true parameters of the stage in use, from the stage as the grid saw it
    /// ([`Imperfections::approached_from_below`] of the drifted truth, or the same in a
    /// measured frame): approached from above, every effective joint one reversal higher
    /// (each d0 larger by it); later, every linkage grown by the drift.
    pub fn in_use(&self, as_grid_saw: &Params, case: &UseCase) -> Params {
        let (joint, linkage) = case.shifts_mm(self);
        let mut p = *as_grid_saw;
        for ch in &mut p.chains {
            ch.d0 += joint;
            ch.l2 += linkage;
        }
        p
    }

    /// The RMS over `poses` of the scatter one move adds (1 sigma, the joints' variance
    /// through the kinematics of `p`): position (um) and orientation (arcsec).
    pub fn scatter_rms(&self, p: &Params, poses: &[Pose]) -> Option<(f64, f64)> {
        let (mut xy, mut t, mut n) = (0.0, 0.0, 0usize);
        for pose in poses {
            if let Some(c) = self.pose_covariance(p, pose) {
                xy += c[0][0] + c[1][1];
                t += c[2][2];
                n += 1;
            }
        }
        (n > 0).then(|| ((xy / n as f64).sqrt() * 1e3, (t / n as f64).sqrt().to_degrees() * 3600.0))
    }
}

impl Imperfections {
    /// Variance of each effective joint about its mean (mm^2): the repeatability and the
    /// slider's place inside its count (uniform over one count: res^2 / 12).
    pub fn joint_variance_mm2(&self) -> f64 {
        let res = self.resolution_mm();
        (self.repeatability_um * 1e-3).powi(2) + res * res / 12.0
    }

    /// The covariance (mm, mm, rad) of the platform's pose over repeated moves to `pose`
    /// from one side: the joints' scatter through the kinematics, `J_q diag(var) J_q^T` with
    /// J_q the pose's derivative by the joints (J's d0 columns: slider = reading + d0). `None`
    /// where the stage cannot reach or is singular.
    pub fn pose_covariance(&self, p: &Params, pose: &Pose) -> Option<[[f64; 3]; 3]> {
        let j = PoseModel::at(p, pose).ok()?.error_jacobian()?;
        let var = self.joint_variance_mm2();
        let mut c = [[0.0; 3]; 3];
        for i in 0..3 {
            let col = i * PER_CHAIN + ParamKind::D0.offset();
            for (a, row) in c.iter_mut().enumerate() {
                for (b, v) in row.iter_mut().enumerate() {
                    *v += var * j[(a, col)] * j[(b, col)];
                }
            }
        }
        Some(c)
    }
}
