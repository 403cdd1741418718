//! The controller's limits (DMC-40x0 user manual and command reference), the options of a
//! program, its errors, and joints in counts.

use crate::measure::grid_plan::PlannedMove;
use thiserror::Error;

/// Largest absolute position a DMC `PA` accepts (counts).
pub const PA_LIMIT_COUNTS: f64 = 2_147_483_647.0;

/// The paper's encoders: 0.05 um resolution, 20,000 counts per mm.
pub const PAPER_COUNTS_PER_MM: f64 = 20_000.0;

/// Array memory of a DMC-40x0 (Galil DMC-40x0 user manual, memory specification: 24,000
/// array elements in at most 30 arrays; 4,000 program lines of 80 characters).
pub const DMC40X0_ARRAY_ELEMENTS: usize = 24_000;
/// Most arrays a DMC-40x0 holds.
pub const DMC40X0_ARRAYS: usize = 30;
/// Characters of a DMC-40x0 program line.
pub const DMC_LINE_CHARS: usize = 80;
/// Lines of DMC-40x0 program memory.
pub const DMC40X0_PROGRAM_LINES: usize = 4_000;

/// How long `MC` waits for an axis to be in position after its profile (`TW`, ms): an
/// ultrasonic axis settles within tens of ms; one that has not after 5 s has stalled.
pub const DEFAULT_MC_TIMEOUT_MS: u32 = 5000;

/// Array names of the joint targets, chains 1, 2, 3.
pub const TARGET_ARRAYS: [&str; 3] = ["QA", "QB", "QC"];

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
    #[error(
        "the plan's {targets} targets need 3 arrays of {per_array} elements ({needed} in all); the controller \
         holds {limit} array elements: split the plan (one orientation at a time) or use a coarser step"
    )]
    ArraysTooLarge { targets: usize, per_array: usize, needed: usize, limit: usize },
    #[error("no targets: a program needs at least one")]
    Empty,
    #[error("digital {what} {value}: expected 1 to 96")]
    BadIo { what: &'static str, value: u32 },
    #[error("the emitted program breaks the controller's rules: {0}")]
    Rules(String),
}

/// How the program waits for the tracker at each target.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TrackerWait {
    /// A fixed wait of `settle_ms` after the move (the tracker measures meanwhile).
    #[default]
    Fixed,
    /// Wait until digital input `input` goes high (the tracker's "measured" signal), then
    /// until it is released; with `trigger`, raise that output while waiting (the
    /// tracker's "measure now").
    Input { input: u32, trigger: Option<u32> },
    /// Print `PRR WAIT n` and wait until the host sets `HOSTGO=1`.
    Host,
}

/// Controller settings of the program.
#[derive(Debug, Clone, PartialEq)]
pub struct GalilOptions {
    pub counts_per_mm: f64,
    /// Axis letters driven by chains 1, 2, 3.
    pub axes: String,
    pub speed_mm_s: f64,
    pub accel_mm_s2: f64,
    /// Wait after each move settles before the encoders are logged (ms): with
    /// [`TrackerWait::Fixed`], the tracker's measuring time.
    pub settle_ms: u32,
    pub wait: TrackerWait,
    /// Array elements the controller holds (DMC-40x0: 24,000).
    pub array_elements: usize,
    /// File name of the array data, as the program's header names it.
    pub arrays_file: String,
    /// How long `MC` waits for an axis to be in position once its profile has ended (`TW`,
    /// ms, at most 32,767); then `#MCTIME` stops the run.
    pub mc_timeout_ms: u32,
    /// What the program is, for its header (session, parameter set, date, version): one
    /// `REM` line each.
    pub about: Vec<String>,
    /// The calibrated IK subroutines ([`ik::ik_routines`]) to carry in the same program, so
    /// that one download holds both and every label once.
    pub ik: Option<String>,
}

impl Default for GalilOptions {
    fn default() -> Self {
        GalilOptions {
            counts_per_mm: PAPER_COUNTS_PER_MM,
            axes: "ABC".into(),
            speed_mm_s: 2.0,
            accel_mm_s2: 20.0,
            settle_ms: 3000,
            wait: TrackerWait::Fixed,
            array_elements: DMC40X0_ARRAY_ELEMENTS,
            arrays_file: "the array file beside this program".into(),
            mc_timeout_ms: DEFAULT_MC_TIMEOUT_MS,
            about: Vec::new(),
            ik: None,
        }
    }
}

/// Joint reading (mm) to encoder counts (rounded to the nearest count).
pub fn counts(q_mm: f64, counts_per_mm: f64) -> f64 {
    (q_mm * counts_per_mm).round()
}

pub(crate) fn check(opt: &GalilOptions) -> Result<(), GalilError> {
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
    if !(1..=32_767).contains(&opt.mc_timeout_ms) {
        return Err(GalilError::BadMotion { what: "MC timeout (ms, TW: 1 to 32767)", value: opt.mc_timeout_ms as f64 });
    }
    if let TrackerWait::Input { input, trigger } = opt.wait {
        for (what, v) in [("input", Some(input)), ("output", trigger)] {
            if let Some(v) = v.filter(|v| !(1..=96).contains(v)) {
                return Err(GalilError::BadIo { what, value: v });
            }
        }
    }
    Ok(())
}

/// The joint targets in counts, checked against the controller's range and memory.
pub fn target_counts(moves: &[PlannedMove], opt: &GalilOptions) -> Result<Vec<[i64; 3]>, GalilError> {
    check(opt)?;
    if moves.is_empty() {
        return Err(GalilError::Empty);
    }
    let per_array = moves.len() + 1;
    let needed = 3 * per_array;
    if needed > opt.array_elements {
        return Err(GalilError::ArraysTooLarge { targets: moves.len(), per_array, needed, limit: opt.array_elements });
    }
    moves
        .iter()
        .enumerate()
        .map(|(n, m)| {
            let c = m.q.0.map(|q| counts(q, opt.counts_per_mm));
            if let Some(k) = (0..3).find(|&k| !c[k].is_finite() || c[k].abs() > PA_LIMIT_COUNTS) {
                return Err(GalilError::OutOfRange { index: n + 1, chain: k + 1, q_mm: m.q.0[k], counts: c[k] });
            }
            Ok(c.map(|v| v as i64))
        })
        .collect()
}

/// Counts per mm as the header prints it (an integer when it is one).
pub(crate) fn scale_text(cpm: f64) -> String {
    if cpm.fract() == 0.0 && cpm.abs() < 1e15 { format!("{}", cpm as i64) } else { format!("{cpm}") }
}

/// A string cut to `n` characters (a REM line stays within the line width).
pub(crate) fn clip(s: &str, n: usize) -> String {
    s.chars().take(n).collect()
}
