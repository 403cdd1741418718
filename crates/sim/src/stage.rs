//! The simulated stage: hidden true parameters, a tracker with its own frame and noise.
//! The world frame is the model frame: W_cso at the origin, W_csx and W_csy 20 mm along
//! its axes on the static platform (z = 0).

use super::imperfection::Transmission;
use crate::bench::{Bench, BenchError};
use crate::measure::TrackerPoint;
use crate::measure::labels::{PLATFORM_LABELS, SLIDER_LABELS, WORLD_LABELS};
use crate::model::kinematics::{Prepared, u, vertex};
use crate::model::nongeometric::Imperfections;
use crate::model::{Joints, Params, Pose, home, inverse};
use crate::rng::stream_seed;
use crate::rng::{Rng, normal, seeded, uniform};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// Default tracker noise: the AT901's 10 um per coordinate (paper section 4.1).
pub const TRACKER_SD_UM: f64 = 10.0;

/// Distance of W_csx and W_csy from W_cso (paper Table 4).
pub const W_AXIS_MM: f64 = 20.0;

/// Stations (distance from A_i along guide i, mm) of the simulated guide points: suffix
/// `L` near A_i, `R` near the far corner, numbered ones between (each is one more
/// point on that guide, docs/model.md#assistant-measurements).
pub const GUIDE_STATIONS: [(&str, f64); 5] = [("L", 20.0), ("2", 100.0), ("3", 180.0), ("4", 260.0), ("R", 340.0)];

/// Guide prefixes of chains 1, 2, 3 (the paper's joints X, Y, Z).
pub const GUIDE_PREFIX: [&str; 3] = ["X", "Y", "Z"];

/// Every label the simulated stage can measure, in the order an operator would.
pub fn assistant_labels() -> Vec<String> {
    let mut v: Vec<String> = WORLD_LABELS.iter().map(|s| s.to_string()).collect();
    for g in GUIDE_PREFIX {
        v.extend(GUIDE_STATIONS.iter().map(|(s, _)| format!("{g}_{s}")));
    }
    v.extend(SLIDER_LABELS.iter().chain(&PLATFORM_LABELS[1..]).chain(&PLATFORM_LABELS[..1]).map(|s| s.to_string()));
    v
}

/// The simulated bench. Every imperfection of the stage lives in its [`Transmission`], so any
/// driver of [`Bench`] meets them; `move_to` returns what the encoders read.
#[derive(Debug)]
pub struct SimStage {
    truth: Params,
    /// The truth's kinematics kernel (every move is an FK with it; rebuilt per move when the
    /// linkages drift).
    kernel: Prepared,
    transmission: Transmission,
    /// Tracker frame: `tracker = rot * world + shift`.
    rot: UnitQuaternion<f64>,
    shift: Vector3<f64>,
    sd_mm: f64,
    w_axis_mm: f64,
    noise: Rng,
    q: Joints,
    pose: Pose,
}

impl SimStage {
    /// The simulated stage of a scenario and seed: its truth drawn from the seed's truth
    /// stream, its tracker from the next (what `simulate`, the workbench, the check and the
    /// controller's emulator all build, so that one seed is one stage everywhere).
    pub fn of_scenario(
        scenario: super::scenario::Scenario,
        seed: u64,
        tracker_sd_um: f64,
    ) -> Result<SimStage, BenchError> {
        SimStage::new(scenario.truth(stream_seed(seed, 100)), stream_seed(seed, 101), tracker_sd_um)
    }

    /// A stage with true parameters `truth`, a tracker frame and noise stream drawn from
    /// `seed`, tracker noise `tracker_sd_um` per coordinate. The platform starts at home.
    pub fn new(truth: Params, seed: u64, tracker_sd_um: f64) -> Result<SimStage, BenchError> {
        let mut frame = seeded(stream_seed(seed, 0));
        // A uniformly random rotation (normalised Gaussian quaternion) and a shift of a
        // few metres: the tracker stands anywhere.
        let qv: Vec<f64> = (0..4).map(|_| normal(&mut frame)).collect();
        let rot = UnitQuaternion::from_quaternion(Quaternion::new(qv[0], qv[1], qv[2], qv[3]));
        let shift = Vector3::new(
            uniform(&mut frame, -3000.0, 3000.0),
            uniform(&mut frame, -3000.0, 3000.0),
            uniform(&mut frame, -500.0, 500.0),
        );
        let q = inverse(&truth, &home())?;
        Ok(SimStage {
            truth,
            kernel: Prepared::new(&truth),
            rot,
            shift,
            sd_mm: tracker_sd_um * 1e-3,
            w_axis_mm: W_AXIS_MM,
            noise: seeded(stream_seed(seed, 1)),
            transmission: Transmission::new(Imperfections::ideal(), stream_seed(seed, 2)),
            q,
            pose: home(),
        })
    }

    /// The same stage with these imperfections (repeatability, reversal, encoder, drift): its
    /// scatter comes from its own stream of the seed, so the tracker's noise is unchanged.
    pub fn with_imperfections(mut self, knobs: Imperfections) -> SimStage {
        self.transmission.knobs = knobs;
        self
    }

    /// The stage's imperfections.
    pub fn imperfections(&self) -> &Imperfections {
        &self.transmission.knobs
    }

    /// The stage's clock (s): every move advances it by the knobs' seconds per move.
    pub fn elapsed_s(&self) -> f64 {
        self.transmission.elapsed_s()
    }

    /// Advance the stage's clock (a resumed session's moves so far, a pause).
    pub fn advance_s(&mut self, dt_s: f64) {
        self.transmission.advance_s(dt_s);
    }

    /// The true parameters now (the linkages drifted by the clock).
    pub fn truth_now(&self) -> Params {
        self.transmission.knobs.drifted(&self.truth, self.transmission.elapsed_h())
    }

    /// A knock (a chain's joint offset, angle or length changed from now on): the hidden
    /// truth changes, the tracker and the clock stay.
    pub fn knock(&mut self, k: &super::later::Knock) {
        self.truth = k.apply(&self.truth);
        self.kernel = Prepared::new(&self.truth_now());
    }

    /// Put W_csx and W_csy `mm` from W_cso instead of the paper's 20 mm (a longer base
    /// makes the measured world frame's rotation proportionally more certain).
    pub fn with_w_axis_mm(mut self, mm: f64) -> SimStage {
        self.w_axis_mm = mm;
        self
    }

    /// Draw the tracker's noise from `seed` instead; the frame and the truth stay. A second
    /// bench on the same stage (the simulated controller beside `simulate`) whose readings
    /// are independent of the first's.
    pub fn with_noise_seed(mut self, seed: u64) -> SimStage {
        self.noise = seeded(seed);
        self
    }

    /// Draw the next readings' noise from `seed` (the simulated controller's tracker: the same
    /// stop reads the same whatever the tracker's timing).
    pub fn set_noise_seed(&mut self, seed: u64) {
        self.noise = seeded(seed);
    }

    /// The hidden truth when the stage was set up (for scoring only; [`SimStage::truth_now`]
    /// with drift).
    pub fn truth(&self) -> &Params {
        &self.truth
    }

    /// The platform's true pose now.
    pub fn true_pose(&self) -> Pose {
        self.pose
    }

    /// Where a labelled point truly is, in the world frame.
    pub fn world_point(&self, label: &str) -> Option<[f64; 3]> {
        let now = self.truth_now();
        let p = &now;
        let pt2 = |v: [f64; 2]| Some([v[0], v[1], 0.0]);
        match label {
            "W_cso" => Some([0.0, 0.0, 0.0]),
            "W_csx" => Some([self.w_axis_mm, 0.0, 0.0]),
            "W_csy" => Some([0.0, self.w_axis_mm, 0.0]),
            "P" => pt2([self.pose.x, self.pose.y]),
            "B1" | "B2" | "B3" | "C1" | "C2" | "C3" => {
                let i = (label.as_bytes()[1] - b'1') as usize;
                let ch = &p.chains[i];
                if label.starts_with('B') {
                    let d = u(ch.alpha);
                    let s = self.q.0[i] + ch.d0;
                    pt2([ch.xa + s * d[0], ch.ya + s * d[1]])
                } else {
                    pt2(vertex(ch, &self.pose))
                }
            }
            _ => {
                let (prefix, suffix) = label.split_once('_')?;
                let i = GUIDE_PREFIX.iter().position(|g| *g == prefix)?;
                let t = GUIDE_STATIONS.iter().find(|(s, _)| *s == suffix)?.1;
                let ch = &p.chains[i];
                let d = u(ch.alpha);
                pt2([ch.xa + t * d[0], ch.ya + t * d[1]])
            }
        }
    }

    /// A world point in the tracker frame (noise-free).
    pub fn to_tracker(&self, w: [f64; 3]) -> [f64; 3] {
        let t = self.rot * Vector3::from(w) + self.shift;
        [t[0], t[1], t[2]]
    }
}

impl Bench for SimStage {
    fn move_to(&mut self, q: &Joints, expected: &Pose) -> Result<Joints, BenchError> {
        if self.transmission.knobs.is_ideal() {
            self.transmission.advance_s(self.transmission.knobs.seconds_per_move);
            let pose = self.kernel.forward_robust(q, expected)?;
            self.q = *q;
            self.pose = pose;
            return Ok(*q);
        }
        let settled = self.transmission.settle(q);
        if self.transmission.knobs.drift_um_per_h != 0.0 {
            self.kernel = Prepared::new(&self.truth_now());
        }
        // The platform goes where its effective joints put it (B_i too: the linkage keeps its
        // length); the controller reports what its encoders read.
        let pose = self.kernel.forward_robust(&settled.effective, expected)?;
        self.q = settled.effective;
        self.pose = pose;
        Ok(settled.reading)
    }

    fn measure(&mut self, label: &str) -> Result<TrackerPoint, BenchError> {
        let w = self.world_point(label).ok_or_else(|| BenchError::UnknownLabel(label.to_string()))?;
        let t = self.to_tracker(w);
        let mut n = [0.0; 3];
        for v in &mut n {
            *v = self.sd_mm * normal(&mut self.noise);
        }
        Ok(TrackerPoint { label: label.to_string(), x_mm: t[0] + n[0], y_mm: t[1] + n[1], z_mm: t[2] + n[2] })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Scenario;
    use crate::model::Pose;

    #[test]
    fn measures_the_truth_in_a_turned_frame_reproducibly() {
        let truth = Scenario::Fig4.truth(3);
        let mut a = SimStage::new(truth, 5, TRACKER_SD_UM).unwrap();
        let mut b = SimStage::new(truth, 5, TRACKER_SD_UM).unwrap();
        for l in assistant_labels() {
            assert_eq!(a.measure(&l).unwrap(), b.measure(&l).unwrap(), "{l}");
        }
        // Noise-free: distances are those of the world (the frame is rigid).
        let mut quiet = SimStage::new(truth, 5, 0.0).unwrap();
        let o = quiet.measure("W_cso").unwrap();
        let x = quiet.measure("W_csx").unwrap();
        let d = ((x.x_mm - o.x_mm).powi(2) + (x.y_mm - o.y_mm).powi(2) + (x.z_mm - o.z_mm).powi(2)).sqrt();
        assert!((d - 20.0).abs() < 1e-9, "{d}");
        assert!(o.x_mm.abs() > 1.0 || o.y_mm.abs() > 1.0, "the tracker frame is shifted");
        assert!(matches!(quiet.measure("Q7"), Err(BenchError::UnknownLabel(_))));
        // Another noise stream: the same frame, other readings.
        let mut c = SimStage::new(truth, 5, TRACKER_SD_UM).unwrap().with_noise_seed(77);
        let (pa, pc) = (a.measure("P").unwrap(), c.measure("P").unwrap());
        assert_ne!(pa, pc);
        assert!((pa.x_mm - pc.x_mm).abs() < 0.1 && (pa.z_mm - pc.z_mm).abs() < 0.1, "{pa:?} {pc:?}");
    }

    #[test]
    fn linkage_and_platform_follow_the_true_kinematics() {
        let truth = Scenario::Fig5.truth(8);
        let mut s = SimStage::new(truth, 1, 0.0).unwrap();
        let target = Pose::from_deg(3.0, -4.0, 61.0);
        let q = inverse(&Params::nominal(), &target).unwrap();
        s.move_to(&q, &target).unwrap();
        let pose = s.true_pose();
        assert!((pose.x - 3.0).abs() < 0.5 && (pose.theta_deg() - 61.0).abs() < 0.5, "{pose}");
        for i in 0..3 {
            let b = s.world_point(&format!("B{}", i + 1)).unwrap();
            let c = s.world_point(&format!("C{}", i + 1)).unwrap();
            let l2 = ((b[0] - c[0]).powi(2) + (b[1] - c[1]).powi(2)).sqrt();
            assert!((l2 - truth.chains[i].l2).abs() < 1e-9, "chain {i}: {l2}");
        }
    }
}
