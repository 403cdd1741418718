//! `prrcal check SESSION.ron [--poses N] [--cycles C] [--elapsed-h H] [--knock K]
//! [--controller HOST[:PORT] --tracker FILE]`: is the stage still calibrated? Re-measures the
//! ISO 9283 poses of the session's validated region with its chosen parameters, through the
//! one capture seam and loop (`bench::run_stops`), on the session's bench (the simulated stage
//! in process, later and knocked when asked; a Galil controller as `prrcal run` drives it),
//! and answers "still calibrated", "recalibrate" or "cannot tell". Never writes the session,
//! the calibration or the controller's files: the check is a file of its own beside it.
//!
//! Exit codes: 0 the check made (whatever its answer), 2 bad input, 3 the bench stopped, 1
//! otherwise.

use super::error::BadInput;
use super::run::BenchStopped;
use anyhow::{Context, Result};
use clap::Args;
use prrcal::bench::galil::{Axes, LinkTimeouts, parse_address};
use prrcal::bench::{
    Bench as _, GalilBench, MoveSettings, PointModel, RunEnd, Stop, StopEvent, TrackerFile, run_stops,
};
use prrcal::check::prepare::{self, last_capture_at};
use prrcal::check::schema::{CheckFile, CheckResult, check_ron, is_check_text};
use prrcal::check::{Verdict, judge};
use prrcal::measure::iso9283::{IsoPlan, duration_words};
use prrcal::model::{Joints, Params, inverse};
use prrcal::session::derive::recompute;
use prrcal::session::lock::lock_path;
use prrcal::session::schema::IsoCapture;
use prrcal::session::{Bench, Measured, Session, SessionError, SessionLock, Timestamp, parse_session};
use prrcal::sim::later::Knock;
use std::path::{Path, PathBuf};
use std::time::Duration;

#[derive(Debug, Args)]
pub struct CheckArgs {
    /// The session whose calibration is checked (left byte for byte as it is)
    pub session: PathBuf,
    /// Test poses, 1 to 5 (P1 the centre, P2..P5 the diagonals of the validated region)
    #[arg(long)]
    pub poses: Option<usize>,
    /// Cycles (default: as many as fit in ten minutes at the bench's time per move, at most 10)
    #[arg(long)]
    pub cycles: Option<usize>,
    /// The check file to write (default: NAME.check-N.ron beside the session, N the first free)
    #[arg(long, short = 'o')]
    pub out: Option<PathBuf>,
    /// Simulated bench: the stage this many hours after the session's last capture (its drift
    /// accumulated)
    #[arg(long, default_value_t = 0.0)]
    pub elapsed_h: f64,
    /// Simulated bench: a knock before the check, KIND:CHAIN:AMOUNT (joint-offset:2:20um,
    /// angle:1:30arcsec, length:3:5um)
    #[arg(long, value_parser = parse_knock)]
    pub knock: Option<Knock>,
    /// A Galil controller as the bench: HOST or HOST:PORT (default: the session's own, for a
    /// session measured on one)
    #[arg(long)]
    pub controller: Option<String>,
    /// With a Galil bench: the tracker's export file, or `emscon:HOST[:PORT]` (default: the
    /// session's)
    #[arg(long)]
    pub tracker: Option<PathBuf>,
    /// With a Galil bench: axis letters of chains 1, 2, 3 (default: the session's)
    #[arg(long)]
    pub axes: Option<String>,
    /// With a Galil bench: encoder counts per mm (default: the session's)
    #[arg(long)]
    pub counts_per_mm: Option<f64>,
    #[arg(long, default_value_t = 2.0)]
    pub speed_mm_s: f64,
    #[arg(long, default_value_t = 20.0)]
    pub accel_mm_s2: f64,
    /// How long to wait for the tracker's reading after a move settled (s)
    #[arg(long, default_value_t = 30.0)]
    pub tracker_timeout_s: f64,
}

fn parse_knock(s: &str) -> Result<Knock, String> {
    Knock::parse(s).map_err(|e| e.to_string())
}

/// `NAME.check-N.ron` beside the session, N the first number not taken.
fn default_out(session: &Path) -> PathBuf {
    let name = session.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let stem = name.strip_suffix(".ron").unwrap_or(&name).to_string();
    let dir = session.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    (1..).map(|n| dir.join(format!("{stem}.check-{n}.ron"))).find(|p| !p.exists()).expect("a free name")
}

/// The bench the check measures on.
enum CheckBench {
    Simulated(Box<prrcal::sim::SimStage>),
    Galil(Box<GalilBench>),
}

pub fn run(a: &CheckArgs) -> Result<()> {
    let (bytes, session) = read_session(a)?;
    // Not while a workbench or a run has the session open (they may be changing it).
    let _lock = SessionLock::acquire(&a.session).map_err(|e| match e {
        SessionError::Locked { .. } => anyhow::Error::new(BadInput(format!(
            "{e} (its lock {} is held); check it once it is closed",
            lock_path(&a.session).display()
        ))),
        e => anyhow::Error::new(e),
    })?;
    let r = recompute(&session, None)
        .with_context(|| format!("replaying {}", a.session.display()))
        .map_err(|e| BadInput(prrcal::files::chain_text(&e)))?;
    let (plan, spm) = check_plan(a, &session)?;
    let simulated = matches!(session.bench, Bench::Simulated { .. }) && a.controller.is_none();
    if !simulated && (a.elapsed_h != 0.0 || a.knock.is_some()) {
        return Err(BadInput("--elapsed-h and --knock are for the simulated bench".into()).into());
    }
    let created = if simulated {
        last_capture_at(&session).plus_ms((a.elapsed_h * 3_600_000.0).round() as i64)
    } else {
        Timestamp::now()
    };
    let name = a.session.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let mut file = prepare::new_check(
        &session,
        &r,
        &name,
        &bytes,
        plan,
        created,
        simulated.then_some(a.elapsed_h),
        a.knock.filter(|_| simulated),
    )
    .map_err(|e| BadInput(format!("{}: {e}", a.session.display())))?;
    let chosen = r.chosen.expect("new_check needs a calibration");
    let poses = prepare::test_poses(&session, &plan);
    let q: Vec<Joints> = poses
        .iter()
        .map(|p| inverse(&chosen, p))
        .collect::<Result<_, _>>()
        .map_err(|e| BadInput(format!("a test pose is out of the calibrated stage's reach: {e}")))?;
    let out = a.out.clone().unwrap_or_else(|| default_out(&a.session));
    if out.exists() {
        return Err(BadInput(format!("{} exists; a check never overwrites a file", out.display())).into());
    }
    println!(
        "check of {} ({}, chosen set {}): the {} poses of the validated region; {} at the bench",
        a.session.display(),
        file.stage_id,
        file.params_id,
        plan.poses,
        plan.cost_words(spm).replacen("ISO 9283 ", "", 1)
    );
    let mut bench = check_bench(a, &session, &chosen, simulated)?;
    let stops: Vec<(usize, Stop)> = plan
        .stops()
        .into_iter()
        .enumerate()
        .map(|(k, s)| (k, Stop { readings: plan.readings, ..Stop::new(poses[s.pose], q[s.pose], s.approach) }))
        .collect();
    let at = (!matches!(bench, CheckBench::Galil(_))).then_some(created);
    measure(&mut bench, &plan, &stops, &mut file, &out, at)?;
    let result = judge(&file).map_err(|e| anyhow::anyhow!("judging the check: {e}"))?;
    file.result = Some(result.clone());
    prrcal::files::write_atomic(&out, check_ron(&file).as_bytes())?;
    // The session is never written: proven, not assumed.
    let after = prrcal::files::read_bytes(&a.session, "a session file (RON)")?;
    say_result(a, &result, &plan);
    println!(
        "wrote {} ({} stops); {} is {}; `prrcal replay {} --check` judges the check again",
        out.display(),
        file.captures.len(),
        a.session.display(),
        if after == bytes { "unchanged" } else { "CHANGED by someone else meanwhile" },
        out.display()
    );
    Ok(())
}

/// The session's bytes (to prove them unchanged after) and the session; a check file given
/// in its place is refused, saying what judges it.
fn read_session(a: &CheckArgs) -> Result<(Vec<u8>, Session)> {
    let bytes = prrcal::files::read_bytes(&a.session, "a session file (RON)")?;
    let text = String::from_utf8(bytes.clone())
        .map_err(|e| BadInput(format!("{}: not UTF-8 text ({e})", a.session.display())))?;
    if is_check_text(&text) {
        return Err(BadInput(format!(
            "{} is a check file, not a session; `prrcal replay {} --check` judges it again",
            a.session.display(),
            a.session.display()
        ))
        .into());
    }
    let session = parse_session(&a.session, &text)?;
    Ok((bytes, session))
}

/// The check's poses and cycles, and the bench's time per move they were sized with.
fn check_plan(a: &CheckArgs, session: &Session) -> Result<(IsoPlan, f64)> {
    // A tracker on emScon measures each stop's four points itself: its time is the stop's
    // too (a stop is two moves, the pre-position and the pose).
    let on_emscon = a.tracker.as_ref().map_or_else(
        || matches!(&session.bench, Bench::Galil { emscon: Some(_), .. }),
        |t| t.to_string_lossy().starts_with("emscon:"),
    );
    let tracker_s = if on_emscon {
        prrcal::bench::emscon::seconds_per_stop(4, &prrcal::bench::emscon::EmsconSettings::default())
    } else {
        0.0
    };
    let spm = prepare::seconds_per_move(session) + tracker_s / 2.0;
    let plan = prepare::plan(a.poses, a.cycles, spm).map_err(|e| BadInput(format!("--poses/--cycles: {e}")))?;
    Ok((plan, spm))
}

/// The bench the check measures on: the simulated stage (later, knocked, when asked), or
/// the controller.
fn check_bench(a: &CheckArgs, session: &Session, chosen: &Params, simulated: bool) -> Result<CheckBench> {
    if !simulated {
        return Ok(CheckBench::Galil(Box::new(galil_bench(a, session, chosen)?)));
    }
    let stage = prepare::later_stage(session, a.elapsed_h, a.knock.as_ref())
        .map_err(|e| BadInput(format!("{}: {e}", a.session.display())))?;
    if a.elapsed_h > 0.0 || a.knock.is_some() {
        let when = if a.elapsed_h > 0.0 {
            format!("{} after", duration_words(a.elapsed_h * 3600.0))
        } else {
            "right after".to_string()
        };
        println!(
            "the simulated stage {when} the session{}",
            a.knock.map_or(String::new(), |k| format!(", knocked ({})", k.label()))
        );
    }
    Ok(CheckBench::Simulated(Box::new(stage)))
}

/// Every stop measured through the one capture driver, each into the check file (on a real
/// bench, on disk the moment it is made; `at`: the simulated stage's clock, else now). A
/// bench that stops leaves the stops captured in the file, with no answer.
fn measure(
    bench: &mut CheckBench,
    plan: &IsoPlan,
    stops: &[(usize, Stop)],
    file: &mut CheckFile,
    out: &Path,
    at: Option<Timestamp>,
) -> Result<()> {
    let iso_stops = plan.stops();
    let galil = matches!(bench, CheckBench::Galil(_));
    let cancel = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    if galil {
        for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM, signal_hook::consts::SIGHUP] {
            signal_hook::flag::register(sig, cancel.clone()).context("installing the signal handler")?;
        }
    }
    let total = stops.len();
    let mut record = |k: usize, stop: &Stop, cap: &prrcal::bench::StopCapture| -> Result<(), String> {
        let s = iso_stops[k];
        file.captures.push(IsoCapture {
            seq: k as u64 + 1,
            at: Some(at.unwrap_or_else(Timestamp::now)),
            pose: s.pose as u32 + 1,
            cycle: s.cycle as u32 + 1,
            approach: s.approach,
            target: stop.target.into(),
            q_mm: cap.q_read.0,
            measured: if cap.points.is_empty() { Measured::Pending } else { Measured::Points(cap.points.clone()) },
            commanded_mm: None,
            commanded_with: None,
        });
        if galil {
            prrcal::files::write_atomic(out, check_ron(file).as_bytes()).map_err(|e| e.to_string())?;
        }
        Ok(())
    };
    let mut events = |ev: StopEvent| match ev {
        StopEvent::Retrying { index, why } => {
            eprintln!("stop {}/{total}: {why}; approaching the target again", index + 1)
        }
        StopEvent::Failed { index, error } => eprintln!("stop {}/{total}: {error}", index + 1),
        StopEvent::Captured { .. } => {}
    };
    let cancelled = || cancel.load(std::sync::atomic::Ordering::Relaxed);
    let end = match bench {
        CheckBench::Simulated(b) => run_stops(b.as_mut(), stops, &mut record, &mut events, &cancelled),
        CheckBench::Galil(b) => {
            b.set_cancel(cancel.clone());
            // The controller checks its encoders' span, servos the axes and sets the speeds.
            let joints: Vec<Joints> = stops.iter().map(|(_, s)| s.q).collect();
            b.prepare(&joints).map_err(|e| BenchStopped(format!("before the first stop: {e}")))?;
            run_stops(b.as_mut(), stops, &mut record, &mut events, &cancelled)
        }
    };
    let (index, why) = match end {
        RunEnd::Done => return Ok(()),
        RunEnd::Cancelled { next } => {
            let safety = match bench {
                CheckBench::Galil(b) => b.make_safe().map_or(String::new(), |s| format!("; {s}")),
                CheckBench::Simulated(_) => String::new(),
            };
            (next, format!("interrupted{safety}"))
        }
        RunEnd::Stopped { index, error } => (index, error),
    };
    prrcal::files::write_atomic(out, check_ron(file).as_bytes())?;
    Err(BenchStopped(format!(
        "stop {} of {total}: {why}; the {} stops captured are in {} (no answer)",
        index + 1,
        file.captures.len(),
        out.display()
    ))
    .into())
}

/// The answer, its reasons, and what would tell when it cannot.
fn say_result(a: &CheckArgs, result: &CheckResult, plan: &IsoPlan) {
    println!("{}", result.words);
    for line in &result.reasons {
        println!("  {line}");
    }
    if let Some(p) = &result.points_at
        && !p.next.is_empty()
    {
        println!("  the next best explanation: {}", p.next);
    }
    if result.verdict == Verdict::CannotTell
        && let Some(m) = result.more_cycles
    {
        println!("  `prrcal check {} --cycles {}` would tell", a.session.display(), plan.cycles + m);
    }
}

/// A Galil controller as the bench, as `prrcal run` drives it: the session's address,
/// tracker file, axes and encoder scale unless given.
fn galil_bench(a: &CheckArgs, s: &Session, chosen: &Params) -> Result<GalilBench> {
    let (address, tracker, axes, cpm) = match &s.bench {
        Bench::Galil { address, tracker_file, axes, counts_per_mm, emscon, .. } => {
            // A tracker on emScon is kept as `ADDR: what its server said`.
            let emscon =
                emscon.as_ref().map(|t| PathBuf::from(format!("emscon:{}", t.split(": ").next().unwrap_or(t))));
            let tracker = emscon.or(tracker_file.clone().map(PathBuf::from));
            (Some(address.clone()), tracker, Some(axes.clone()), Some(*counts_per_mm))
        }
        _ => (None, None, None, None),
    };
    let address = a.controller.clone().or(address).ok_or_else(|| {
        BadInput(format!(
            "{}'s bench ({}) cannot move the stage: give the controller (--controller HOST[:PORT] --tracker FILE)",
            a.session.display(),
            match &s.bench {
                Bench::Manual => "manual entry",
                Bench::Imported { .. } => "imported files",
                Bench::TrackerFile { .. } => "a tracker file",
                _ => "another bench",
            }
        ))
    })?;
    let addr = parse_address(&address).map_err(|e| BadInput(format!("--controller: {e}")))?;
    let axes_text = a.axes.clone().or(axes).unwrap_or_else(|| "ABC".into());
    let axes = Axes::parse(&axes_text)
        .ok_or_else(|| BadInput(format!("--axes `{axes_text}`: expected three distinct letters among A-H")))?;
    let tracker = a
        .tracker
        .clone()
        .or(tracker)
        .ok_or_else(|| BadInput("a check reads the tracker: give its export file (--tracker FILE)".to_string()))?;
    let counts_per_mm = a.counts_per_mm.or(cpm).unwrap_or(20_000.0);
    for (name, v) in [
        ("--counts-per-mm", counts_per_mm),
        ("--speed-mm-s", a.speed_mm_s),
        ("--accel-mm-s2", a.accel_mm_s2),
        ("--tracker-timeout-s", a.tracker_timeout_s),
    ] {
        super::args::positive(name, v)?;
    }
    let settings =
        MoveSettings { counts_per_mm, speed_mm_s: a.speed_mm_s, accel_mm_s2: a.accel_mm_s2, ..MoveSettings::default() };
    let emscon = match prrcal::bench::emscon::parse_tracker_address(&tracker.to_string_lossy()) {
        Some(Ok(at)) => Some(at),
        Some(Err(e)) => return Err(BadInput(format!("--tracker {e}")).into()),
        None => None,
    };
    let mut bench = GalilBench::new(addr, axes, settings, LinkTimeouts::default(), Some(TrackerFile::new(&tracker)));
    let moves = bench.connect().context("connecting to the controller")?;
    println!("controller at {addr}: {}", moves.revision());
    if let Some(at) = emscon {
        let mut t = prrcal::bench::emscon::EmsconTracker::new(at, Default::default());
        let info = t.connect().with_context(|| format!("connecting to the tracker's emScon server at {at}"))?;
        println!("tracker on emScon at {at}: {}", info.text());
        bench = bench.with_emscon(t);
    }
    let assist: Vec<_> = s.captures.assist_points.iter().map(|c| c.point.clone()).collect();
    let model = PointModel::from_assist(*chosen, &assist, prrcal::session::pairing_check::assist_joints(s));
    bench.set_model(model);
    if let Some(p) = bench.pairer.as_mut() {
        p.rule.timeout = Duration::from_secs_f64(a.tracker_timeout_s);
    }
    bench.begin_step().map_err(|e| anyhow::anyhow!("{e}"))?;
    Ok(bench)
}
