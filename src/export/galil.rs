//! A Galil DMC motion program for a grid plan, written from Galil's public command
//! reference: `PA` (position absolute, counts), `BG` (begin motion), `MC` (wait for motion
//! complete, in position), `WT` (wait, ms), `SP`/`AC`/`DC` (speed, acceleration,
//! deceleration, counts/s and counts/s^2), `SH` (servo here), `MG` (message), `NO`
//! (comment), `EN` (end). Chains 1, 2, 3 drive axes A, B, C by default.

use crate::measure::grid_plan::PlannedMove;
use thiserror::Error;

/// Largest absolute position a DMC `PA` accepts (counts).
pub const PA_LIMIT_COUNTS: f64 = 2_147_483_647.0;

/// The paper's encoders: 0.05 um resolution, 20,000 counts per mm.
pub const PAPER_COUNTS_PER_MM: f64 = 20_000.0;

/// Why no program can be written.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum GalilError {
    #[error("counts per mm is {0}; expected a positive finite number")]
    BadScale(f64),
    #[error("axis letters `{0}`: expected three distinct letters among A-H")]
    BadAxes(String),
    #[error("{what} is {value}; expected a positive finite number")]
    BadMotion { what: &'static str, value: f64 },
    #[error("target {index} (q{chain} = {q_mm} mm) is {counts} counts, beyond the controller's +-2147483647")]
    OutOfRange { index: usize, chain: usize, q_mm: f64, counts: f64 },
}

/// Controller settings of the program.
#[derive(Debug, Clone, PartialEq)]
pub struct GalilOptions {
    pub counts_per_mm: f64,
    /// Axis letters driven by chains 1, 2, 3.
    pub axes: String,
    pub speed_mm_s: f64,
    pub accel_mm_s2: f64,
    /// Wait after each move, for the tracker to measure (ms).
    pub settle_ms: u32,
}

impl Default for GalilOptions {
    fn default() -> Self {
        GalilOptions {
            counts_per_mm: PAPER_COUNTS_PER_MM,
            axes: "ABC".into(),
            speed_mm_s: 2.0,
            accel_mm_s2: 20.0,
            settle_ms: 3000,
        }
    }
}

/// Joint reading (mm) to encoder counts (rounded to the nearest count).
pub fn counts(q_mm: f64, counts_per_mm: f64) -> f64 {
    (q_mm * counts_per_mm).round()
}

fn check(opt: &GalilOptions) -> Result<(), GalilError> {
    if !(opt.counts_per_mm.is_finite() && opt.counts_per_mm > 0.0) {
        return Err(GalilError::BadScale(opt.counts_per_mm));
    }
    let a: Vec<char> = opt.axes.chars().collect();
    let ok = a.len() == 3 && a.iter().all(|c| ('A'..='H').contains(c)) && a[0] != a[1] && a[1] != a[2] && a[0] != a[2];
    if !ok {
        return Err(GalilError::BadAxes(opt.axes.clone()));
    }
    for (what, value) in [("speed (mm/s)", opt.speed_mm_s), ("acceleration (mm/s^2)", opt.accel_mm_s2)] {
        if !(value.is_finite() && value > 0.0) {
            return Err(GalilError::BadMotion { what, value });
        }
    }
    Ok(())
}

/// The DMC program visiting the moves in order. Positions are absolute joint readings in
/// counts; the program assumes the encoders were zeroed where the readings are zero.
pub fn galil_program(moves: &[PlannedMove], opt: &GalilOptions) -> Result<String, GalilError> {
    check(opt)?;
    let ax = &opt.axes;
    let per_axis = |v: f64| {
        let c = (v * opt.counts_per_mm).round();
        format!("{c},{c},{c}")
    };
    let mut s = String::new();
    s += "NO prrcal grid program: absolute joint moves (PA) in encoder counts\n";
    s += &format!(
        "NO {} counts/mm; chains 1,2,3 on axes {}; {} targets\n",
        opt.counts_per_mm,
        ax.chars().map(String::from).collect::<Vec<_>>().join(","),
        moves.len()
    );
    s += "#GRID\n";
    s += &format!("SH {ax}\n");
    s += &format!("SP {}\n", per_axis(opt.speed_mm_s));
    s += &format!("AC {}\n", per_axis(opt.accel_mm_s2));
    s += &format!("DC {}\n", per_axis(opt.accel_mm_s2));
    for (n, m) in moves.iter().enumerate() {
        let c = m.q.0.map(|q| counts(q, opt.counts_per_mm));
        if let Some(k) = (0..3).find(|&k| !c[k].is_finite() || c[k].abs() > PA_LIMIT_COUNTS) {
            return Err(GalilError::OutOfRange { index: n + 1, chain: k + 1, q_mm: m.q.0[k], counts: c[k] });
        }
        let t = &m.target;
        s += &format!("MG \"T{} x {:.4} y {:.4} theta {:.4}\"\n", n + 1, t.x, t.y, t.theta_deg());
        s += &format!("PA {},{},{}\n", c[0], c[1], c[2]);
        s += &format!("BG {ax}\n");
        s += &format!("MC {ax}\n");
        s += &format!("WT {}\n", opt.settle_ms);
    }
    s += "MG \"GRID DONE\"\n";
    s += "EN\n";
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::measure::grid_plan::GridPlan;
    use crate::model::Params;

    #[test]
    fn paper_plan_program_moves_in_counts() {
        let r = GridPlan::paper().commands(&Params::nominal());
        let p = galil_program(&r.accepted, &GalilOptions::default()).unwrap();
        assert_eq!(p.matches("\nPA ").count(), 49);
        assert_eq!(p.matches("\nBG ABC\n").count(), 49);
        assert!(p.trim_end().ends_with("EN"));
        // First PA line: 20,000 counts/mm of the first command.
        let pa = p.lines().find(|l| l.starts_with("PA ")).unwrap();
        let c: Vec<f64> = pa[3..].split(',').map(|v| v.parse().unwrap()).collect();
        for (ck, qk) in c.iter().zip(r.accepted[0].q.0) {
            assert_eq!(*ck, (qk * 20_000.0).round());
        }
        assert!(p.contains("SP 40000,40000,40000"), "2 mm/s at 20,000 counts/mm");
    }

    #[test]
    fn bad_settings_and_range_are_errors() {
        let r = GridPlan::paper().commands(&Params::nominal());
        let bad = GalilOptions { counts_per_mm: 0.0, ..Default::default() };
        assert!(matches!(galil_program(&r.accepted, &bad), Err(GalilError::BadScale(_))));
        let bad = GalilOptions { axes: "AAB".into(), ..Default::default() };
        assert!(matches!(galil_program(&r.accepted, &bad), Err(GalilError::BadAxes(_))));
        let huge = GalilOptions { counts_per_mm: 1e8, ..Default::default() };
        let e = galil_program(&r.accepted, &huge).unwrap_err().to_string();
        assert!(e.contains("target 1") && e.contains("2147483647"), "{e}");
    }
}
