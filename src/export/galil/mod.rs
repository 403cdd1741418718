//! Galil DMC programs for a DMC-40x0-class controller, written from Galil's public command
//! reference: `PA` (position absolute, counts), `BG` (begin motion), `MC` (wait for motion
//! complete, in position), `WT` (wait, ms), `AI` (wait for a digital input), `SB`/`CB`
//! (set/clear an output), `SP`/`AC`/`DC` (speed, acceleration, deceleration, counts/s and
//! counts/s^2), `SH` (servo here), `DM` (dimension arrays), `MG` (message), `JP` (jump),
//! `ST`/`AB` (stop, abort), `REM` (comment), `EN` (end). Chains 1, 2, 3 drive axes A, B, C
//! by default.
//!
//! The grid program is a few dozen lines for any plan: the joint targets live in three
//! arrays (`QA`, `QB`, `QC`, counts), downloaded from the array file written beside the
//! program, and one loop visits them. After each move settles it logs the target number
//! and the encoder positions; [`log`] reads that log back as the joints of the captures.
//! [`ik`] writes the calibrated inverse kinematics as a DMC subroutine; [`check`] holds the
//! rules every emitted program obeys.

pub mod check;
#[cfg(test)]
mod emu;
pub mod ik;
pub mod log;
#[cfg(test)]
mod tests;

use crate::measure::grid_plan::PlannedMove;
use std::fmt::Write;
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

/// The array data of a grid program: a header row naming the arrays (`QA,QB,QC`), one row
/// per target (counts), and a last row holding the number of targets in every column, which
/// the program checks before it moves (the layout of an array download file: one column per
/// array, its name in the header).
pub fn galil_arrays_csv(moves: &[PlannedMove], opt: &GalilOptions) -> Result<String, GalilError> {
    let c = target_counts(moves, opt)?;
    let mut s = TARGET_ARRAYS.join(",") + "\n";
    for r in &c {
        let _ = writeln!(s, "{},{},{}", r[0], r[1], r[2]);
    }
    let n = c.len();
    let _ = writeln!(s, "{n},{n},{n}");
    Ok(s)
}

/// Both files of a grid program.
#[derive(Debug, Clone, PartialEq)]
pub struct GalilFiles {
    pub program: String,
    pub arrays_csv: String,
}

/// The program and its array data.
pub fn galil_files(moves: &[PlannedMove], opt: &GalilOptions) -> Result<GalilFiles, GalilError> {
    Ok(GalilFiles { program: galil_program(moves, opt)?, arrays_csv: galil_arrays_csv(moves, opt)? })
}

/// Where the array data of a program at `program` go: `NAME.arrays.csv` beside it.
pub fn arrays_path(program: &std::path::Path) -> std::path::PathBuf {
    program.with_extension("arrays.csv")
}

/// Write the program and its array file (beside it, [`arrays_path`]) atomically; returns
/// what was written, for a person.
pub fn write_galil(
    program: &std::path::Path,
    moves: &[PlannedMove],
    opt: &GalilOptions,
) -> Result<Vec<(String, std::path::PathBuf)>, crate::files::FileError> {
    let arrays = arrays_path(program);
    let name = arrays.file_name().map_or_else(|| arrays.display().to_string(), |n| n.to_string_lossy().into());
    let opt = GalilOptions { arrays_file: name, ..opt.clone() };
    let f = galil_files(moves, &opt).map_err(|e| crate::files::FileError::bad(program, None, None, e.to_string()))?;
    crate::files::write_atomic(&arrays, f.arrays_csv.as_bytes())?;
    crate::files::write_atomic(program, f.program.as_bytes())?;
    Ok(vec![("Galil motion program".into(), program.to_path_buf()), ("Galil target arrays".into(), arrays)])
}

/// Counts per mm as the header prints it (an integer when it is one).
fn scale_text(cpm: f64) -> String {
    if cpm.fract() == 0.0 && cpm.abs() < 1e15 { format!("{}", cpm as i64) } else { format!("{cpm}") }
}

/// The DMC grid program visiting the moves in order: a few dozen lines for any plan, the
/// targets in arrays (see [`galil_arrays_csv`]). Positions are absolute joint readings in
/// counts.
pub fn galil_program(moves: &[PlannedMove], opt: &GalilOptions) -> Result<String, GalilError> {
    let c = target_counts(moves, opt)?;
    let n = c.len();
    let ax: Vec<char> = opt.axes.chars().collect();
    let axes = &opt.axes;
    let cpm = opt.counts_per_mm;
    let per_axis = |v: f64| {
        let c = (v * cpm).round();
        format!("{c},{c},{c}")
    };
    // Homing check: every encoder within the plan's span plus a margin before anything
    // moves (an axis that was not homed reads near 0, far from the ~126 mm of the stage).
    let margin = (10.0 * cpm).round() as i64;
    let span: Vec<(i64, i64)> = (0..3)
        .map(|k| {
            let lo = c.iter().map(|r| r[k]).min().unwrap_or(0);
            let hi = c.iter().map(|r| r[k]).max().unwrap_or(0);
            (lo - margin, hi + margin)
        })
        .collect();
    let first = &moves[0];
    let mut s = String::new();
    let mut l = |t: String| {
        s.push_str(&t);
        s.push('\n');
    };
    l(format!("REM prrcal grid program for a DMC-40x0: {n} targets"));
    l(format!("REM chains 1,2,3 on axes {},{},{}, positions in encoder counts", ax[0], ax[1], ax[2]));
    l(format!("REM encoder scale {} counts/mm: q (mm) = counts / {}", scale_text(cpm), scale_text(cpm)));
    l("REM q = 0 where the encoder reads 0. Slider s = q + d0 along guide i".into());
    l("REM from A_i (the guide intersection), d0 the encoder zero offset".into());
    l("REM of the parameter set (nominal 0). The program commands q only.".into());
    l("REM HOMING REQUIRED: home every axis and set its position (DP) so".into());
    l(format!("REM that it reads q, first target q = {:.4},{:.4},{:.4} mm", first.q.0[0], first.q.0[1], first.q.0[2]));
    l("REM #GRID refuses to move when an encoder is outside the plan +-10 mm".into());
    l("REM RUN: XQ #DIMS, then download the arrays QA,QB,QC from".into());
    l(format!("REM {}", clip(&opt.arrays_file.replace(';', "_"), DMC_LINE_CHARS - 4)));
    l("REM (one column per array), then XQ #GRID".into());
    l(format!("REM arrays: 3 of {} elements, a DMC-40x0 holds {} elements", n + 1, DMC40X0_ARRAY_ELEMENTS));
    l(format!("REM in at most {DMC40X0_ARRAYS} arrays (user manual, memory specification)"));
    l("REM LOG after each settled move: PRR T n a b c (target n of the".into());
    l(format!("REM plan, 1..{n}, a b c the encoders {},{},{} in counts)", ax[0], ax[1], ax[2]));
    l("REM errors print PRR ERR ... and stop the axes".into());
    match opt.wait {
        TrackerWait::Fixed => l(format!("REM tracker: fixed wait of {} ms at each target", opt.settle_ms)),
        TrackerWait::Input { input, trigger } => {
            let t = trigger.map_or(String::new(), |o| format!(", output {o} high meanwhile"));
            l(format!("REM tracker: waits for input {input} high then low{t}"));
        }
        TrackerWait::Host => l("REM tracker: prints PRR WAIT n, waits for the host's HOSTGO=1".into()),
    }
    l("#DIMS".into());
    l(format!("DM QA[{}],QB[{}],QC[{}]", n + 1, n + 1, n + 1));
    l("EN".into());
    l("#GRID".into());
    l(format!("JP #NODATA,(QA[{n}]<>{n})|(QB[{n}]<>{n})|(QC[{n}]<>{n})"));
    for (k, a) in ax.iter().enumerate() {
        l(format!("JP #NOHOME,(_TP{a}<{})|(_TP{a}>{})", span[k].0, span[k].1));
    }
    l(format!("SH {axes}"));
    l(format!("SP {}", per_axis(opt.speed_mm_s)));
    l(format!("AC {}", per_axis(opt.accel_mm_s2)));
    l(format!("DC {}", per_axis(opt.accel_mm_s2)));
    l(format!("MG \"PRR BEGIN {n}\""));
    l("TIDX=0".into());
    l("#LOOP".into());
    l("TNUM=TIDX+1".into());
    l("PA QA[TIDX],QB[TIDX],QC[TIDX]".into());
    l(format!("BG {axes}"));
    l(format!("MC {axes}"));
    l(format!("WT {}", opt.settle_ms));
    l(log_mg("PRR T ", &ax));
    match opt.wait {
        TrackerWait::Fixed => {}
        TrackerWait::Input { input, trigger } => {
            if let Some(o) = trigger {
                l(format!("SB {o}"));
            }
            l(format!("AI {input}"));
            l(format!("AI -{input}"));
            if let Some(o) = trigger {
                l(format!("CB {o}"));
            }
        }
        TrackerWait::Host => {
            l("HOSTGO=0".into());
            l("MG \"PRR WAIT \",TNUM{F5.0}".into());
            l("#WAITH".into());
            l("JP #WAITH,HOSTGO=0".into());
        }
    }
    l("TIDX=TIDX+1".into());
    l(format!("JP #LOOP,TIDX<{n}"));
    l(format!("MG \"PRR END {n}\""));
    l("EN".into());
    l("#NODATA".into());
    l("MG \"PRR ERR NODATA: XQ #DIMS, download the arrays, XQ #GRID\"".into());
    l("EN".into());
    l("#NOHOME".into());
    l("MG \"PRR ERR NOHOME: an encoder is outside the plan, home first\"".into());
    l("EN".into());
    l("REM automatic subroutines: stop, report, abort the program".into());
    l("#POSERR".into());
    l(format!("ST {axes}"));
    l(format!(
        "MG \"PRR ERR POSERR \",TNUM{{F5.0}},\" \",_TE{}{{F8.0}},\" \",_TE{}{{F8.0}},\" \",_TE{}{{F8.0}}",
        ax[0], ax[1], ax[2]
    ));
    l("AB".into());
    l("EN".into());
    l("#LIMSWI".into());
    l(format!("ST {axes}"));
    l(log_mg("PRR ERR LIMSWI ", &ax));
    l("AB".into());
    l("EN".into());
    l("#CMDERR".into());
    l("MG \"PRR ERR CMDERR \",_TC{F4.0},\" \",_ED{F5.0}".into());
    l("AB".into());
    l("EN".into());
    let problems = check::check_program(&s);
    if !problems.is_empty() {
        return Err(GalilError::Rules(problems.join("; ")));
    }
    Ok(s)
}

/// The `MG` line of the encoder log: `PREFIX n a b c` (target number, encoders in counts).
fn log_mg(prefix: &str, ax: &[char]) -> String {
    format!(
        "MG \"{prefix}\",TNUM{{F5.0}},\" \",_TP{}{{F10.0}},\" \",_TP{}{{F10.0}},\" \",_TP{}{{F10.0}}",
        ax[0], ax[1], ax[2]
    )
}

/// A string cut to `n` characters (a REM line stays within the line width).
fn clip(s: &str, n: usize) -> String {
    s.chars().take(n).collect()
}
