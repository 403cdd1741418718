//! The grid program: a few dozen lines for any plan. The joint targets live in three arrays
//! (`QA`, `QB`, `QC`, counts; see [`super::arrays`]) and one loop visits them; after each move
//! settles it logs the target number and the encoder positions (`PRR T n a b c`), which
//! [`super::log`] reads back as the joints of the captures.
//!
//! Commands, as Galil's DMC-41x3 command reference (rev 1840) defines them: `DA` (deallocate:
//! `DA *[0]` frees every array, so a second plan never finds the first one's), `DM`
//! (dimension), `SH` (servo here), `SPm=`, `ACm=`, `DCm=` (speed, acceleration, deceleration
//! of axis m, counts/s and counts/s^2), `TWm=` (the `MC` timeout after the profile ends, ms;
//! on a timeout thread 0 goes to `#MCTIME`), `PAm=` (position absolute), `BG`, `MC` (motion
//! complete: profile done and the encoder there), `WT` (ms), `AI n` / `AI -n` (wait for
//! input n high / low: a level, so the program waits for low first and then high, an edge),
//! `SB`/`CB` (set / clear an output), `MG` (message, to the handle `CF` names), `JP`, `EN`.
//! Axis commands use the `m=` form of each axis, never a comma list (a list maps to A, B,
//! C, D, whichever axes the chains are on).

use super::handlers::{handler_lines, stop_check};
use super::options::{
    DMC_LINE_CHARS, DMC40X0_ARRAY_ELEMENTS, DMC40X0_ARRAYS, GalilError, GalilOptions, TARGET_ARRAYS, TrackerWait, clip,
    scale_text, target_counts,
};
use crate::measure::approach::APPROACH_MM;
use crate::measure::grid_plan::PlannedMove;

/// The DMC grid program visiting the moves in order. Positions are absolute joint readings
/// in counts.
pub fn galil_program(moves: &[PlannedMove], opt: &GalilOptions) -> Result<String, GalilError> {
    let c = target_counts(moves, opt)?;
    let n = c.len();
    let ax: Vec<char> = opt.axes.chars().collect();
    let span = homing_span(&c, opt.counts_per_mm);
    let mut l = header(n, &moves[0], opt, &ax);
    l.extend(dims_routine(n));
    l.extend(grid_start(n, &span, opt, &ax));
    l.extend(target_loop(n, opt, &ax));
    l.extend(refusals());
    if let Some(ik) = &opt.ik {
        l.extend(ik.lines().map(str::to_string));
    }
    l.extend(handler_lines(&ax));
    let s = l.join("\n") + "\n";
    let problems = super::check::check_program(&s);
    if !problems.is_empty() {
        return Err(GalilError::Rules(problems.join("; ")));
    }
    Ok(s)
}

/// The homing check's window per chain (counts): every encoder within the plan's span plus a
/// margin before anything moves (an axis that was not homed reads near 0, far from the
/// ~126 mm of the stage).
fn homing_span(c: &[[i64; 3]], cpm: f64) -> Vec<(i64, i64)> {
    let margin = (10.0 * cpm).round() as i64;
    (0..3)
        .map(|k| {
            let lo = c.iter().map(|r| r[k]).min().unwrap_or(0);
            let hi = c.iter().map(|r| r[k]).max().unwrap_or(0);
            (lo - margin, hi + margin)
        })
        .collect()
}

/// The program's `REM` header: what it is, how to home and run it, its arrays, messages,
/// log, timeouts, approach, faults and tracker wait (`first` the plan's first move).
fn header(n: usize, first: &PlannedMove, opt: &GalilOptions, ax: &[char]) -> Vec<String> {
    let cpm = opt.counts_per_mm;
    let mut l: Vec<String> = Vec::new();
    let mut rem = |t: String| l.push(format!("REM {t}"));
    rem(format!("prrcal grid program for a DMC-40x0: {n} targets"));
    for a in &opt.about {
        rem(clip(&a.replace(';', ","), DMC_LINE_CHARS - 4));
    }
    rem(format!("chains 1,2,3 on axes {},{},{}, positions in encoder counts", ax[0], ax[1], ax[2]));
    rem(format!("encoder scale {} counts/mm: q (mm) = counts / {}", scale_text(cpm), scale_text(cpm)));
    rem("q = 0 where the encoder reads 0. Slider s = q + d0 along guide i".into());
    rem("from A_i (the guide intersection), d0 the encoder zero offset".into());
    rem("of the parameter set (nominal 0). The program commands q only.".into());
    rem("HOMING REQUIRED: home every axis and set its position (DP) so".into());
    rem(format!("that it reads q, first target q = {:.4},{:.4},{:.4} mm", first.q.0[0], first.q.0[1], first.q.0[2]));
    rem("#GRID refuses to move when an encoder is outside the plan +-10 mm".into());
    rem("RUN: download this program (Galil's software leaves out the REM".into());
    rem("lines), XQ #DIMS (frees every array, dimensions QA QB QC), then".into());
    rem("download the arrays: QD, one array each, from".into());
    rem(clip(&opt.arrays_file.replace(';', "_"), DMC_LINE_CHARS - 4));
    rem("then XQ #GRID. prrcal run --program does all of this itself.".into());
    rem(format!("arrays: QA QB QC, counts of chains 1 2 3 for targets 1..{n} in"));
    rem(format!("elements 0..{}, and element {n} of each holds {n}, the number of", n - 1));
    rem("targets, checked before anything moves (a download that failed)".into());
    rem(format!("memory: 3 x {} elements, a DMC-40x0 holds {DMC40X0_ARRAY_ELEMENTS} in", n + 1));
    rem(format!("at most {DMC40X0_ARRAYS} arrays (user manual, memory specification)"));
    rem("MESSAGES go to the handle CF names. prrcal's link sets CF to its".into());
    rem("own message handle and CW 1 (top bit set) when it connects.".into());
    rem("LOG after each settled move: PRR T n a b c (target n of the".into());
    rem(format!("plan, 1..{n}, a b c the encoders {},{},{} in counts)", ax[0], ax[1], ax[2]));
    rem(format!("MC TIMEOUT: {} ms after a profile ends (TW, then #MCTIME)", opt.mc_timeout_ms));
    rem(format!(
        "APPROACH from below: joints first {} mm short of the target",
        APPROACH_MM.map(|v| v.to_string()).join(", ")
    ));
    rem("FAULTS: position error, limit switch, MC timeout, command error:".into());
    rem("the axes stop (ST), the motors go off (MO), PRR ERR kind n ...".into());
    rem("then PRR HALT n, and the program ends".into());
    match opt.wait {
        TrackerWait::Fixed => rem(format!("tracker: fixed wait of {} ms at each target", opt.settle_ms)),
        TrackerWait::Input { input, trigger } => {
            let t = trigger.map_or(String::new(), |o| format!(", output {o} high meanwhile"));
            rem(format!("tracker: waits for input {input} low, then high (an edge){t}"));
        }
        TrackerWait::Host => rem("tracker: prints PRR WAIT n, waits for the host's HOSTGO=1".into()),
    }
    l
}

/// `#DIMS`: every array freed, the three target arrays of `n` targets (and the count)
/// dimensioned.
fn dims_routine(n: usize) -> Vec<String> {
    vec![
        "#DIMS".into(),
        "TNUM=0".into(),
        "DA *[0]".into(),
        format!("DM {}", TARGET_ARRAYS.map(|a| format!("{a}[{}]", n + 1)).join(",")),
        "EN".into(),
    ]
}

/// The start of `#GRID`: the arrays' count and the homing checked (`span` per chain), the
/// axes servoed, their speed, acceleration, deceleration and `MC` timeout set, the begin
/// logged.
fn grid_start(n: usize, span: &[(i64, i64)], opt: &GalilOptions, ax: &[char]) -> Vec<String> {
    let cpm = opt.counts_per_mm;
    let mut l = vec!["#GRID".to_string(), "TNUM=0".into(), format!("{}=0", super::handlers::STOP_FLAG)];
    l.push(format!("JP #NODATA,(QA[{n}]<>{n})|(QB[{n}]<>{n})|(QC[{n}]<>{n})"));
    for (k, a) in ax.iter().enumerate() {
        l.push(format!("JP #NOHOME,(_TP{a}<{})|(_TP{a}>{})", span[k].0, span[k].1));
    }
    l.push(format!("SH {}", opt.axes));
    let per_axis = |cmd: &str, v: f64| ax.iter().map(|a| format!("{cmd}{a}={}", v.round())).collect::<Vec<_>>();
    l.extend(
        per_axis("SP", opt.speed_mm_s * cpm)
            .into_iter()
            .chain(per_axis("AC", opt.accel_mm_s2 * cpm))
            .chain(per_axis("DC", opt.accel_mm_s2 * cpm))
            .chain(per_axis("TW", opt.mc_timeout_ms as f64)),
    );
    l.push(format!("MG \"PRR BEGIN {n}\""));
    l
}

/// The loop over the `n` targets: each approached from below, settled, logged and waited
/// at for the tracker; the end logged.
fn target_loop(n: usize, opt: &GalilOptions, ax: &[char]) -> Vec<String> {
    let (axes, cpm) = (&opt.axes, opt.counts_per_mm);
    let mut l = vec!["TIDX=0".to_string(), "#LOOP".into(), "TNUM=TIDX+1".into(), stop_check()];
    // Every target approached from below: each joint first to its pre-position, as
    // calibration practice approaches from one side (a reversal error then does not enter
    // the identification).
    for (k, a) in ax.iter().enumerate() {
        let short = (APPROACH_MM[k] * cpm).round() as i64;
        l.push(format!("PA{a}={}[TIDX]-{short}", TARGET_ARRAYS[k]));
    }
    l.extend([format!("BG {axes}"), format!("MC {axes}"), stop_check()]);
    for (k, a) in ax.iter().enumerate() {
        l.push(format!("PA{a}={}[TIDX]", TARGET_ARRAYS[k]));
    }
    l.extend([format!("BG {axes}"), format!("MC {axes}"), stop_check()]);
    l.extend([format!("WT {}", opt.settle_ms), stop_check(), log_mg("PRR T ", ax)]);
    l.extend(tracker_wait(opt.wait));
    l.extend(["TIDX=TIDX+1".to_string(), format!("JP #LOOP,TIDX<{n}"), format!("MG \"PRR END {n}\""), "EN".into()]);
    l
}

/// What the loop does at a settled target for the tracker: nothing more (a fixed wait), an
/// edge of the done input (the trigger output high meanwhile), or the host's `HOSTGO`.
fn tracker_wait(wait: TrackerWait) -> Vec<String> {
    let mut l = Vec::new();
    match wait {
        TrackerWait::Fixed => {}
        TrackerWait::Input { input, trigger } => {
            // A level wait passes at once on a done-signal still high from the last
            // target: wait for it to drop first, then for it to rise.
            l.push(format!("AI -{input}"));
            if let Some(o) = trigger {
                l.push(format!("SB {o}"));
            }
            l.push(format!("AI {input}"));
            if let Some(o) = trigger {
                l.push(format!("CB {o}"));
            }
            l.push(stop_check());
        }
        TrackerWait::Host => {
            l.push("HOSTGO=0".into());
            l.push("MG \"PRR WAIT \",TNUM{F5.0}".into());
            l.push("#WAITH".into());
            l.push(stop_check());
            l.push("JP #WAITH,HOSTGO=0".into());
        }
    }
    l
}

/// The routines `#GRID` jumps to before anything moves: no arrays downloaded, not homed.
fn refusals() -> Vec<String> {
    [
        "#NODATA",
        "MG \"PRR ERR NODATA: XQ #DIMS, download the arrays, XQ #GRID\"",
        "EN",
        "#NOHOME",
        "MG \"PRR ERR NOHOME: an encoder is outside the plan, home first\"",
        "EN",
    ]
    .map(String::from)
    .to_vec()
}

/// The `MG` line of the encoder log: `PREFIX n a b c` (target number, encoders in counts).
pub(super) fn log_mg(prefix: &str, ax: &[char]) -> String {
    format!(
        "MG \"{prefix}\",TNUM{{F5.0}},\" \",_TP{}{{F10.0}},\" \",_TP{}{{F10.0}},\" \",_TP{}{{F10.0}}",
        ax[0], ax[1], ax[2]
    )
}
