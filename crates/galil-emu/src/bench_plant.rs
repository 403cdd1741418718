//! The simulated bench behind the simulated controller: the same hidden stage and tracker
//! frame as `prrcal simulate` for the scenario and seed, the servo settling a few counts off
//! the command, the stage moved through `Bench::move_to` (so whatever the stage models, the
//! encoders read what it returns), and the tracker writing its export.

use super::config::{ControllerConfig, ControllerError};
use super::plant::{AxisNow, Plant};
use super::tracker::TrackerSim;
use super::tracker_out::TrackerOut;
use crate::bench::Bench;
use crate::measure::TrackerPoint;
use crate::measure::labels::PLATFORM_LABELS;
use crate::model::{Joints, Params, home, inverse};
use crate::rng::{seeded, stream_seed, uniform};
use crate::sim::stage::{SimStage, assistant_labels};

/// The servo's settle error: uniform within +-5 counts (0.25 um at 20,000 counts/mm),
/// inside the controller's in-position band of 10.
pub const SETTLE_COUNTS: i64 = 5;

/// The stage, its servo and its tracker.
pub struct BenchPlant {
    stage: SimStage,
    counts_per_mm: f64,
    chain: [usize; 3],
    /// The servo's settle errors are drawn per command from this.
    settle_seed: u64,
    tracker: Option<TrackerOut>,
    /// How the tracker reads the stage (when it writes a file).
    schedule: TrackerSim,
    tracker_error: Option<String>,
    /// The chain axes' encoders at the last settle.
    counts: [i64; 3],
    /// The tracker's noise is drawn per stop and label from this.
    noise_seed: u64,
    tracker_sd_mm: f64,
    /// Readings over emScon per stop (encoders) and label.
    reads: std::collections::HashMap<([i64; 3], String), usize>,
    notes: Vec<String>,
}

impl BenchPlant {
    /// The stage of `cfg`'s scenario and seed, commanded to home with the nominal IK as
    /// `simulate` does, and the encoders there (four axes; D unused at 0). With a tracker
    /// file, `assist_rounds` rounds of every assistant label are appended first.
    pub fn new(cfg: &ControllerConfig) -> Result<(BenchPlant, Vec<i64>), ControllerError> {
        let mut stage = SimStage::of_scenario(cfg.scenario, cfg.seed, cfg.tracker_um)?
            .with_w_axis_mm(cfg.w_axis_mm)
            .with_noise_seed(stream_seed(cfg.seed, 102));
        let h = home();
        let q_home = inverse(&Params::nominal(), &h).map_err(crate::bench::BenchError::from)?;
        let q = stage.move_to(&q_home, &h)?;
        let cpm = cfg.counts_per_mm;
        let encoders =
            vec![(q.0[0] * cpm).round() as i64, (q.0[1] * cpm).round() as i64, (q.0[2] * cpm).round() as i64, 0];
        let tracker = match &cfg.tracker_out {
            Some(p) => {
                Some(TrackerOut::open(p).map_err(|source| ControllerError::TrackerFile { path: p.clone(), source })?)
            }
            None => None,
        };
        let mut plant = BenchPlant {
            stage,
            counts_per_mm: cpm,
            chain: [0, 1, 2],
            settle_seed: stream_seed(cfg.seed, 103),
            tracker,
            schedule: TrackerSim::new(cfg.tracker.clone()).map_err(|source| ControllerError::TrackerFile {
                path: cfg.tracker.log.clone().unwrap_or_default(),
                source,
            })?,
            tracker_error: None,
            counts: [encoders[0], encoders[1], encoders[2]],
            noise_seed: stream_seed(cfg.seed, 104),
            tracker_sd_mm: cfg.tracker_um * 1e-3,
            reads: std::collections::HashMap::new(),
            notes: Vec::new(),
        };
        for _ in 0..cfg.assist_rounds {
            let labels = assistant_labels();
            let pts = plant.read(&labels.iter().map(String::as_str).collect::<Vec<_>>());
            plant.write(&pts).map_err(|source| ControllerError::TrackerFile {
                path: cfg.tracker_out.clone().unwrap_or_default(),
                source,
            })?;
        }
        Ok((plant, encoders))
    }

    pub fn stage(&self) -> &SimStage {
        &self.stage
    }

    /// Stops the tracker has taken (a dropped reading too).
    pub fn measurements(&self) -> usize {
        self.schedule.readings()
    }

    /// Rows appended to the tracker file (assistant rounds included).
    pub fn tracker_rows(&self) -> usize {
        self.tracker.as_ref().map_or(0, TrackerOut::rows)
    }

    /// The last failure to write the tracker file or its log.
    pub fn tracker_error(&self) -> Option<&str> {
        self.tracker_error.as_deref().or(self.schedule.log_error.as_deref())
    }

    /// What happened that a controller would not report (a move the linkages could not
    /// reach).
    pub fn notes(&self) -> &[String] {
        &self.notes
    }

    fn read(&mut self, labels: &[&str]) -> Vec<TrackerPoint> {
        labels.iter().filter_map(|l| self.stage.measure(l).ok()).collect()
    }

    fn write(&mut self, pts: &[TrackerPoint]) -> std::io::Result<()> {
        match &mut self.tracker {
            Some(t) => t.append(pts),
            None => Ok(()),
        }
    }

    /// Every reflector nest the tracker can find now, tracker frame, noise-free: the fixed W
    /// and assistant nests, the platform's P, C1, C2, C3 where the stage stands.
    pub fn reflector_nests(&self) -> Vec<(String, [f64; 3])> {
        assistant_labels()
            .into_iter()
            .filter_map(|l| self.stage.world_point(&l).map(|w| (l, self.stage.to_tracker(w))))
            .collect()
    }

    /// A reading of `label` where the stage stands (tracker frame, mm), and the noise's
    /// standard deviation. A platform point's noise is the file tracker's for the same stop
    /// (its encoders, how many times the point was read at them, the label): the same stop
    /// reads the same whether the tracker writes a file or is asked over emScon, so
    /// calibrations through either link compare bit for bit.
    pub fn reflector_reading(&mut self, label: &str) -> Option<([f64; 3], f64)> {
        let visit = self.reads.entry((self.counts, label.to_string())).or_insert(0);
        *visit += 1;
        let visit = *visit as u64;
        let key = match PLATFORM_LABELS.iter().position(|p| *p == label) {
            Some(k) => {
                let mut key = stream_seed(self.noise_seed, visit | ((k as u64) << 32));
                for v in self.counts {
                    key = stream_seed(key, v as u64);
                }
                key
            }
            None => {
                let k = assistant_labels().iter().position(|p| p == label)? as u64;
                stream_seed(stream_seed(self.noise_seed, 1 << 63), visit | (k << 32))
            }
        };
        self.stage.set_noise_seed(key);
        let p = self.stage.measure(label).ok()?;
        Some(([p.x_mm, p.y_mm, p.z_mm], self.tracker_sd_mm))
    }

    /// The servo's settle error for axis `k` commanded to `commanded` counts: drawn from the
    /// command, so that a target approached again settles where it settled before (and its
    /// reading is the same), whatever else the bench did in between.
    fn settle_error(&self, k: usize, commanded: i64) -> i64 {
        let s = SETTLE_COUNTS as f64;
        let mut r = seeded(stream_seed(stream_seed(self.settle_seed, k as u64), commanded as u64));
        (uniform(&mut r, -s - 0.5, s + 0.5).round() as i64).clamp(-SETTLE_COUNTS, SETTLE_COUNTS)
    }
}

impl Plant for BenchPlant {
    fn settle(&mut self, _move_no: usize, axes: &[AxisNow]) -> Vec<i64> {
        let mut out: Vec<i64> = axes.iter().map(|a| a.proposed).collect();
        for (k, a) in axes.iter().enumerate() {
            if a.settling {
                out[k] += self.settle_error(k, a.commanded);
            }
        }
        if !self.chain.iter().any(|&k| axes[k].settling) {
            return out;
        }
        let cpm = self.counts_per_mm;
        let q = Joints(self.chain.map(|k| (out[k] - axes[k].zero) as f64 / cpm));
        let seed = self.stage.true_pose();
        match self.stage.move_to(&q, &seed) {
            Ok(read) => {
                for (i, &k) in self.chain.iter().enumerate() {
                    out[k] = (read.0[i] * cpm).round() as i64 + axes[k].zero;
                }
            }
            Err(e) => {
                // The linkages cannot assemble there: the sliders jam where the stage was,
                // the error grows to the commanded distance.
                for &k in &self.chain {
                    if axes[k].settling {
                        out[k] = axes[k].before;
                    }
                }
                self.notes.push(format!("a move jammed: {e}"));
            }
        }
        self.counts = self.chain.map(|k| out[k]);
        out
    }

    fn still(&mut self, now: f64) {
        if self.tracker.is_some() {
            self.schedule.still(now, self.counts);
        }
    }

    fn moving(&mut self, _now: f64) {
        self.schedule.moving();
    }

    fn tracker_next(&self) -> Option<f64> {
        self.tracker.as_ref().and(self.schedule.next_event())
    }

    fn tracker_advance(&mut self, now: f64) {
        let (stage, seed) = (&mut self.stage, self.noise_seed);
        self.schedule.advance(now, &mut self.tracker, &mut |l, stop| {
            // The noise of a point is the stop's (its encoders and the how-many-th stop there it
            // is) and the label's: a stop reads the same whatever the tracker's timing, so that
            // calibrations through different tracker behaviours compare bit for bit; a stop
            // made again at the same encoders (a target approached again) reads anew.
            let k = PLATFORM_LABELS.iter().position(|p| *p == l).unwrap_or(9) as u64;
            let c = stop.counts;
            let mut key = stream_seed(seed, stop.visit as u64 | (k << 32));
            for v in c {
                key = stream_seed(key, v as u64);
            }
            stage.set_noise_seed(key);
            stage.measure(l).ok()
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::scenario::Scenario;

    #[test]
    fn the_same_stage_and_frame_as_simulate() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.csv");
        let cfg = ControllerConfig {
            tracker_out: Some(path.clone()),
            assist_rounds: 2,
            tracker_um: 0.0,
            ..ControllerConfig::new("127.0.0.1:0".parse().unwrap(), Scenario::Fig4, 5)
        };
        let (plant, enc) = BenchPlant::new(&cfg).unwrap();
        // Home: the nominal IK joints, 126.224 mm each (README, Conventions), 20,000 counts/mm.
        for e in &enc[..3] {
            assert!((*e as f64 / 20_000.0 - 126.224).abs() < 5e-4, "{e}");
        }
        assert_eq!(enc[3], 0);
        // The simulated campaign's stage: the same truth and, noise-free, the same tracker
        // frame (W_cso read where simulate's stage reads it).
        let camp = crate::sim::simulate(&crate::sim::CampaignConfig {
            tracker_sd_um: 0.0,
            ..crate::sim::CampaignConfig::paper(Scenario::Fig4, 5)
        })
        .unwrap();
        assert_eq!(plant.stage().truth(), &camp.truth);
        let text = std::fs::read_to_string(&path).unwrap();
        let rows: Vec<&str> = text.lines().collect();
        assert_eq!(rows.len(), 1 + 2 * assistant_labels().len());
        let first = camp.assistant_points.iter().find(|p| p.label == "W_cso").unwrap();
        let ours: Vec<f64> = rows[1].split(',').skip(1).map(|v| v.parse().unwrap()).collect();
        assert!(rows[1].starts_with("W_cso,"));
        assert!((ours[0] - first.x_mm).abs() < 1e-9 && (ours[2] - first.z_mm).abs() < 1e-9, "{ours:?} {first:?}");
    }
}
