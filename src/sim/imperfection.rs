//! What a real stage does that the kinematic model does not (the knobs of the simulated
//! stage): per-joint repeatability, reversal error, encoder resolution and a slow drift.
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

use crate::model::{Joints, PER_CHAIN, ParamKind, Params, Pose, PoseModel};
use crate::rng::{Rng, normal, seeded, uniform};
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

/// Joint moves smaller than this (mm) keep the previous direction of approach (a joint that
/// did not move keeps whatever its play was taken up by).
const STILL_MM: f64 = 1e-9;

/// Where a move ends, joint by joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settled {
    /// What the encoders read (the commanded count).
    pub reading: Joints,
    /// The effective joint position the kinematics of the platform see.
    pub effective: Joints,
    /// Direction each slider approached from: +1 moving up, -1 moving down.
    pub approach: [f64; 3],
}

/// The transmission between the encoders and the platform, with its state: the previous
/// command (for the direction of approach), its random streams and the stage's clock.
#[derive(Debug)]
pub struct Transmission {
    pub knobs: Imperfections,
    scatter: Rng,
    last: Option<Joints>,
    /// The stage homes approaching from below: every joint starts "moving up".
    approach: [f64; 3],
    clock_s: f64,
}

impl Transmission {
    /// A transmission with these knobs, its scatter drawn from `seed`, the clock at 0.
    pub fn new(knobs: Imperfections, seed: u64) -> Transmission {
        Transmission { knobs, scatter: seeded(seed), last: None, approach: [1.0; 3], clock_s: 0.0 }
    }

    /// The stage's clock (s since the stage was set up).
    pub fn elapsed_s(&self) -> f64 {
        self.clock_s
    }

    /// Advance the clock by `dt_s` (a pause, a measurement the caller times itself).
    pub fn advance_s(&mut self, dt_s: f64) {
        if dt_s.is_finite() && dt_s > 0.0 {
            self.clock_s += dt_s;
        }
    }

    /// The clock in hours.
    pub fn elapsed_h(&self) -> f64 {
        self.clock_s / 3600.0
    }

    /// Command joints `q`: the clock advances by one move, the directions of approach follow
    /// from the previous command, and the joints settle.
    pub fn settle(&mut self, q: &Joints) -> Settled {
        self.advance_s(self.knobs.seconds_per_move);
        if let Some(prev) = self.last {
            for i in 0..3 {
                let d = q.0[i] - prev.0[i];
                if d.abs() > STILL_MM {
                    self.approach[i] = d.signum();
                }
            }
        }
        self.last = Some(*q);
        let k = self.knobs;
        let res = k.resolution_mm();
        let mut reading = *q;
        let mut effective = *q;
        for i in 0..3 {
            if res > 0.0 {
                // The servo holds the commanded count; the slider is anywhere inside it.
                reading.0[i] = (q.0[i] / res).round() * res;
                effective.0[i] = reading.0[i] + uniform(&mut self.scatter, -0.5, 0.5) * res;
            }
            if k.repeatability_um > 0.0 {
                effective.0[i] += k.repeatability_um * 1e-3 * normal(&mut self.scatter);
            }
            // Backlash: the platform lags behind the slider by half the reversal error.
            effective.0[i] -= self.approach[i] * 0.5 * k.reversal_um * 1e-3;
        }
        Settled { reading, effective, approach: self.approach }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn knobs(r: f64, b: f64, cpm: f64, d: f64) -> Imperfections {
        Imperfections {
            repeatability_um: r,
            reversal_um: b,
            counts_per_mm: cpm,
            drift_um_per_h: d,
            seconds_per_move: 10.0,
        }
    }

    #[test]
    fn the_ideal_transmission_changes_nothing() {
        let mut t = Transmission::new(Imperfections::ideal(), 1);
        for q in [[126.0, 126.5, 127.0], [125.1234567, 126.0, 126.9]] {
            let s = t.settle(&Joints(q));
            assert_eq!(s.reading, Joints(q));
            assert_eq!(s.effective, Joints(q));
        }
        assert!(Imperfections::ideal().is_ideal() && !Imperfections::default().is_ideal());
    }

    #[test]
    fn the_encoder_reads_the_commanded_count_and_the_slider_sits_inside_it() {
        let mut t = Transmission::new(knobs(0.0, 0.0, 20_000.0, 0.0), 2);
        let q = Joints([126.123_456_78, 126.0, 125.999_987]);
        let s = t.settle(&q);
        for i in 0..3 {
            let counts = s.reading.0[i] * 20_000.0;
            assert!((counts - counts.round()).abs() < 1e-6, "reading {} is not a count", s.reading.0[i]);
            assert!((s.reading.0[i] - q.0[i]).abs() <= 0.5 / 20_000.0 + 1e-12);
            assert!((s.effective.0[i] - s.reading.0[i]).abs() <= 0.5 / 20_000.0 + 1e-12);
        }
    }

    #[test]
    fn reversal_follows_the_direction_of_approach() {
        // From below (up) the platform lags B/2 below, from above B/2 above: B apart.
        let mut t = Transmission::new(knobs(0.0, 2.0, 0.0, 0.0), 3);
        let q = Joints([126.0; 3]);
        t.settle(&Joints([125.9; 3]));
        let up = t.settle(&q);
        t.settle(&Joints([126.1; 3]));
        let down = t.settle(&q);
        assert_eq!(up.approach, [1.0; 3]);
        assert_eq!(down.approach, [-1.0; 3]);
        for i in 0..3 {
            assert!(((down.effective.0[i] - up.effective.0[i]) * 1e3 - 2.0).abs() < 1e-9);
            assert!(((q.0[i] - up.effective.0[i]) * 1e3 - 1.0).abs() < 1e-9);
        }
        // A joint that does not move keeps its direction.
        let same = t.settle(&Joints([126.0, 126.0, 126.2]));
        assert_eq!(same.approach, [-1.0, -1.0, 1.0]);
    }

    #[test]
    fn repeatability_scatters_with_its_sigma_and_the_clock_runs() {
        let mut t = Transmission::new(knobs(0.5, 0.0, 0.0, 0.0), 4);
        let n = 4000;
        let d: Vec<f64> = (0..n).map(|_| (t.settle(&Joints([126.0; 3])).effective.0[1] - 126.0) * 1e3).collect();
        let mean = d.iter().sum::<f64>() / n as f64;
        let sd = (d.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
        assert!(mean.abs() < 0.03 && (sd / 0.5 - 1.0).abs() < 0.05, "mean {mean}, sd {sd}");
        assert_eq!(t.elapsed_s(), 10.0 * n as f64);
        t.advance_s(5.0);
        assert_eq!(t.elapsed_s(), 10.0 * n as f64 + 5.0);
    }

    #[test]
    fn drift_grows_the_linkages_with_the_clock() {
        let p = Params::nominal();
        let k = knobs(0.0, 0.0, 0.0, 2.0);
        let q = k.drifted(&p, 1.5);
        for i in 0..3 {
            assert!(((q.chains[i].l2 - p.chains[i].l2) * 1e3 - 3.0).abs() < 1e-9);
        }
        assert_eq!(Imperfections::ideal().drifted(&p, 100.0), p);
        // From below, the reversal is an offset of every d0 by -B/2.
        let b = knobs(0.0, 3.0, 0.0, 0.0).approached_from_below(&p);
        for i in 0..3 {
            assert!(((p.chains[i].d0 - b.chains[i].d0) * 1e3 - 1.5).abs() < 1e-12);
        }
        // ... and the transmission agrees: from below, effective = command - B/2.
        let mut t = Transmission::new(knobs(0.0, 3.0, 0.0, 0.0), 1);
        t.settle(&Joints([125.0; 3]));
        let e = t.settle(&Joints([126.0; 3])).effective;
        assert!(((126.0 - e.0[0]) * 1e3 - 1.5).abs() < 1e-9);
    }

    #[test]
    fn pose_scatter_is_the_joint_scatter_through_the_kinematics() {
        // Against finite differences of the forward kinematics: moving joint i by h moves the
        // pose by J_qi h, so the covariance is sum_i var J_qi J_qi^T.
        let p = Params::nominal();
        let pose = Pose::from_deg(3.0, -2.0, 60.0);
        let k = knobs(0.4, 0.0, 0.0, 0.0);
        let c = k.pose_covariance(&p, &pose).unwrap();
        let q = crate::model::inverse(&p, &pose).unwrap();
        let h = 1e-6;
        let mut want = [[0.0; 3]; 3];
        for i in 0..3 {
            let mut qh = q;
            qh.0[i] += h;
            let x = crate::model::forward_robust(&p, &qh, &pose).unwrap();
            let d = x.minus(&pose).map(|v| v / h);
            for a in 0..3 {
                for b in 0..3 {
                    want[a][b] += 0.4e-3 * 0.4e-3 * d[a] * d[b];
                }
            }
        }
        for a in 0..3 {
            for b in 0..3 {
                assert!((c[a][b] - want[a][b]).abs() < 1e-6 * want[a][a].max(want[b][b]), "{a}{b}: {c:?} vs {want:?}");
            }
        }
    }

    #[test]
    fn the_stage_in_use_is_what_the_transmission_does_from_above_and_later() {
        // The truth in use against the transmission itself: approach a target from above
        // an hour after a grid approached it from below; the platform's kinematics at the
        // encoder reading with `in_use`'s parameters are those of the effective joints with
        // the drifted truth.
        let truth = Params::nominal();
        let k = knobs(0.0, 2.0, 0.0, 3.0);
        let grid_h = 0.5;
        let as_grid_saw = k.approached_from_below(&k.drifted(&truth, grid_h));
        let case = UseCase { from_above: true, hours_after_grid: 1.0 };
        let used = k.in_use(&as_grid_saw, &case);
        let mut t = Transmission::new(k, 1);
        t.advance_s((grid_h + 1.0) * 3600.0 - 2.0 * k.seconds_per_move);
        t.settle(&Joints([127.0; 3]));
        let s = t.settle(&Joints([126.0; 3]));
        let later = k.drifted(&truth, t.elapsed_h());
        for i in 0..3 {
            // slider = reading + d0 on both sides of the equation.
            let via_in_use = s.reading.0[i] + used.chains[i].d0;
            let via_stage = s.effective.0[i] + later.chains[i].d0;
            assert!((via_in_use - via_stage).abs() < 1e-12, "joint {i}: {via_in_use} vs {via_stage}");
            assert!((used.chains[i].l2 - later.chains[i].l2).abs() < 1e-12);
        }
        assert_eq!(k.in_use(&as_grid_saw, &UseCase { from_above: false, hours_after_grid: 0.0 }), as_grid_saw);
        assert_eq!(case.words(), "from above, 1 h after the grid");
    }

    #[test]
    fn bad_knobs_are_named() {
        let mut k = Imperfections { reversal_um: -1.0, ..Imperfections::default() };
        let e = k.check().unwrap_err();
        assert_eq!(e.field, "reversal_um");
        assert!(e.to_string().contains("reversal_um is -1"), "{e}");
        k.reversal_um = 0.0;
        k.drift_um_per_h = f64::NAN;
        assert_eq!(k.check().unwrap_err().field, "drift_um_per_h");
    }
}
