//! The ISO 9283 pose test as this stage runs it: P test poses, each visited once per cycle for
//! C cycles, approached from alternating sides cycle by cycle, commanded with the calibrated
//! parameters.
//!
//! ISO 9283 (manipulating industrial robots, performance criteria) is not public; its test
//! poses are described in public robot-performance papers (e.g. Slamani, Nubiola, Bonev,
//! "Assessment of the positioning performance of an industrial robot", Industrial Robot 39(1),
//! 2012; Suszynski et al., "Study of positioning accuracy parameters ... of a modular
//! industrial robot", Sensors 25(1) 108, 2025): P1 at the centre of the test cube, P2 to P5 on
//! the diagonals of one of its planes at 10 % of the diagonal's length from the corners, 30
//! cycles for a full report. A planar stage has one plane: the square inscribed in the
//! validated disc, so P2 to P5 lie at 80 % of the radius along its diagonals.

use super::approach::Approach;
use crate::model::Pose;
use serde::{Deserialize, Serialize};

/// The standard's number of cycles for a full report.
pub const FULL_REPORT_CYCLES: usize = 30;

/// Poses by cycles, as `--iso9283 PxC` gives them (`PxCxR`: R tracker readings of the
/// platform points at every stop, averaged: the tracker's share of each reading shrinks by
/// sqrt(R) while the stage's own scatter stays, so a stage's repeatability under the
/// tracker's noise shows).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct IsoPlan {
    /// Test poses, 1 to 5 (P1 the centre, P2..P5 the diagonals).
    pub poses: usize,
    /// Cycles, at least 2 (one per side of approach).
    pub cycles: usize,
    /// Tracker readings of the platform points per stop, at least 1.
    pub readings: usize,
}

impl Default for IsoPlan {
    /// 5 poses by 10 cycles, one reading a stop: the standard's poses, a third of its cycles
    /// (a quarter of an hour at the bench instead of 50 minutes).
    fn default() -> IsoPlan {
        IsoPlan { poses: 5, cycles: 10, readings: 1 }
    }
}

/// One stop of the test: which pose, in which cycle, from which side (all 0-based).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct IsoStop {
    pub pose: usize,
    pub cycle: usize,
    pub approach: Approach,
}

impl IsoPlan {
    /// Parse `PxC` (`5x10`, `5X30`) or `PxCxR` (`5x30x4`); the error says what was expected.
    pub fn parse(text: &str) -> Result<IsoPlan, String> {
        let bad = || {
            format!(
                "`{text}`; expected POSESxCYCLES such as 5x10 (poses 1 to 5, cycles at least 2), or \
                 POSESxCYCLESxREADINGS such as 5x30x4 (tracker readings per stop, at least 1)"
            )
        };
        let parts: Vec<&str> = text.trim().split(['x', 'X']).collect();
        if !(2..=3).contains(&parts.len()) {
            return Err(bad());
        }
        let n = |s: &str| s.trim().parse::<usize>().map_err(|_| bad());
        let readings = if parts.len() == 3 { n(parts[2])? } else { 1 };
        let plan = IsoPlan { poses: n(parts[0])?, cycles: n(parts[1])?, readings };
        plan.check().map_err(|_| bad())?;
        Ok(plan)
    }

    /// 1 to 5 poses, at least 2 cycles, at least 1 reading a stop.
    pub fn check(&self) -> Result<(), String> {
        if !(1..=5).contains(&self.poses) {
            return Err(format!("{} test poses; expected 1 to 5 (P1 the centre, P2..P5 the diagonals)", self.poses));
        }
        if self.cycles < 2 {
            return Err(format!("{} cycles; expected at least 2 (one per side of approach)", self.cycles));
        }
        if self.readings < 1 {
            return Err("0 tracker readings per stop; expected at least 1".into());
        }
        Ok(())
    }

    /// `5x10`, or `5x30x4` with several readings a stop.
    pub fn label(&self) -> String {
        if self.readings > 1 {
            format!("{}x{}x{}", self.poses, self.cycles, self.readings)
        } else {
            format!("{}x{}", self.poses, self.cycles)
        }
    }

    /// The test poses in a disc of `radius_mm` at `theta_deg`: P1 the centre, then P2..P5 at
    /// 80 % of the radius on the diagonals (+x+y, -x+y, -x-y, +x-y).
    pub fn test_poses(&self, radius_mm: f64, theta_deg: f64) -> Vec<Pose> {
        let d = 0.8 * radius_mm / std::f64::consts::SQRT_2;
        [(0.0, 0.0), (d, d), (-d, d), (-d, -d), (d, -d)]
            .iter()
            .take(self.poses)
            .map(|&(x, y)| Pose::from_deg(x, y, theta_deg))
            .collect()
    }

    /// Every stop in order: each cycle visits P1..PP, from below on even cycles, from above
    /// on odd ones.
    pub fn stops(&self) -> Vec<IsoStop> {
        (0..self.cycles)
            .flat_map(|cycle| {
                (0..self.poses).map(move |pose| IsoStop { pose, cycle, approach: Approach::of_cycle(cycle) })
            })
            .collect()
    }

    /// Commanded moves of the test: a pre-position and the pose at every stop.
    pub fn moves(&self) -> usize {
        2 * self.poses * self.cycles
    }

    /// What the test costs at the bench, in words: poses x cycles, the moves and the time at
    /// `seconds_per_move`.
    pub fn cost_words(&self, seconds_per_move: f64) -> String {
        let s = self.moves() as f64 * seconds_per_move;
        let readings =
            if self.readings > 1 { format!(", {} tracker readings a stop", self.readings) } else { String::new() };
        format!(
            "ISO 9283 {}: {} poses x {} cycles = {} stops{readings}, {} moves (a pre-position and the pose) x {} s = {}",
            self.label(),
            self.poses,
            self.cycles,
            self.poses * self.cycles,
            self.moves(),
            trim_number(seconds_per_move),
            duration_words(s)
        )
    }
}

fn trim_number(v: f64) -> String {
    let s = format!("{v:.1}");
    s.strip_suffix(".0").map(str::to_string).unwrap_or(s)
}

/// `8 min 20 s`, `1 h 05 min`, `40 s`.
pub fn duration_words(seconds: f64) -> String {
    let s = seconds.max(0.0).round() as u64;
    match s {
        0..60 => format!("{s} s"),
        60..3600 => format!("{} min {:02} s", s / 60, s % 60),
        _ => format!("{} h {:02} min", s / 3600, (s % 3600) / 60),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plans_parse_and_bad_ones_are_refused_by_name() {
        assert_eq!(IsoPlan::parse("5x10").unwrap(), IsoPlan { poses: 5, cycles: 10, readings: 1 });
        assert_eq!(IsoPlan::parse(" 3X30 ").unwrap(), IsoPlan { poses: 3, cycles: 30, readings: 1 });
        assert_eq!(IsoPlan::parse("5x30x4").unwrap(), IsoPlan { poses: 5, cycles: 30, readings: 4 });
        assert_eq!(IsoPlan::parse("5x30x4").unwrap().label(), "5x30x4");
        for bad in ["5", "6x10", "0x10", "5x1", "ax3", "5x-2", "5x10x0", "5x10x2x1"] {
            let e = IsoPlan::parse(bad).unwrap_err();
            assert!(e.contains(bad.trim()) && e.contains("POSESxCYCLES"), "{e}");
        }
        assert_eq!(IsoPlan::default().label(), "5x10");
    }

    #[test]
    fn poses_sit_on_the_diagonals_at_80_percent_and_cycles_alternate() {
        let p = IsoPlan { poses: 5, cycles: 4, readings: 1 };
        let poses = p.test_poses(10.0, 60.0);
        assert_eq!(poses[0], Pose::from_deg(0.0, 0.0, 60.0));
        for q in &poses[1..] {
            assert!((q.x.hypot(q.y) - 8.0).abs() < 1e-12 && (q.x.abs() - q.y.abs()).abs() < 1e-12, "{q}");
        }
        let stops = p.stops();
        assert_eq!(stops.len(), 20);
        assert_eq!(stops[4], IsoStop { pose: 4, cycle: 0, approach: Approach::FromBelow });
        assert_eq!(stops[5], IsoStop { pose: 0, cycle: 1, approach: Approach::FromAbove });
        assert_eq!(p.moves(), 40);
    }

    #[test]
    fn the_cost_is_said_in_poses_cycles_moves_and_time() {
        let w = IsoPlan::default().cost_words(5.0);
        assert_eq!(
            w,
            "ISO 9283 5x10: 5 poses x 10 cycles = 50 stops, 100 moves (a pre-position and the pose) x 5 s = 8 min 20 s"
        );
        assert!(
            IsoPlan { readings: 4, ..IsoPlan::default() }
                .cost_words(5.0)
                .contains("50 stops, 4 tracker readings a stop")
        );
        assert_eq!(duration_words(3900.0), "1 h 05 min");
        assert_eq!(duration_words(42.4), "42 s");
    }
}
