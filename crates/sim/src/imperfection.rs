//! The simulated transmission: the stage model's non-geometric terms
//! ([`Imperfections`], in the core) acted out move by move on the stage's own clock.

use crate::model::Joints;
pub use crate::model::nongeometric::*;
use crate::rng::{Rng, normal, seeded, uniform};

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
    use crate::model::{Params, Pose};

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
