//! The run: the session opened or continued, the bench connected, every move of the plan.

use super::super::error::BadInput;
use super::args::{RunArgs, RunPhase};
use super::program::{run_program, stopped};
use super::record::{CommandSets, evidence_words, finished, missing_assist, record, refresh_results, stats_words};
use anyhow::{Context, Result};
use prrcal::bench::Bench as _;
use prrcal::bench::emscon::{EmsconSettings, EmsconTracker};
use prrcal::bench::galil::{Axes, LinkTimeouts, parse_address};
use prrcal::bench::{
    GalilBench, MoveSettings, PairingRule, PointModel, RunEnd, Stop, StopEvent, TrackerFile, run_stops,
};
use prrcal::export::params_file::StageFile;
use prrcal::measure::approach::Approach;
use prrcal::measure::grid_csv::points::{check_plan, read_plan_rows};
use prrcal::model::{Joints, Params, Pose};
use prrcal::session::lock::lock_path;
use prrcal::session::{Bench, Session, SessionError, SessionLock, Store, Timestamp};
use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

pub(super) fn same_target(a: &prrcal::session::PoseDeg, b: &Pose) -> bool {
    let b = prrcal::session::PoseDeg::from(*b);
    (a.x_mm - b.x_mm).abs() < 1e-9 && (a.y_mm - b.y_mm).abs() < 1e-9 && (a.theta_deg - b.theta_deg).abs() < 1e-9
}

/// The run's settings from the command line, each checked before anything is sent.
struct Checked {
    addr: SocketAddr,
    axes: Axes,
    rule: PairingRule,
    /// The tracker's emScon server, when `--tracker emscon:ADDR`.
    emscon: Option<SocketAddr>,
    /// The tracker's export file, when `--tracker FILE`.
    tracker_file: Option<PathBuf>,
}

/// The target of the plan not yet captured: its row, pose and joints.
type Todo = (usize, Pose, Joints);

pub fn run(a: &RunArgs) -> Result<()> {
    let c = checked(a)?;
    let rows = read_plan_rows(&a.plan)?;
    let plan: Vec<(Pose, Joints)> = rows.iter().map(|r| (r.target, r.q)).collect();
    let validation = a.phase == RunPhase::Validation;
    // One prrcal per session file, as the workbench: refused at once while another holds it;
    // held until `run` returns, whichever way.
    let _lock = SessionLock::acquire(&a.session).map_err(|e| match e {
        SessionError::Locked { .. } => anyhow::Error::new(BadInput(format!(
            "{e} (its lock {} is held); nothing was sent to the controller",
            lock_path(&a.session).display()
        ))),
        e => anyhow::Error::new(e),
    })?;
    let (mut store, mut session) = open_session(a, &c)?;
    // Every row checked before anything is sent: a slipped digit is never commanded.
    let nominal = session.stage.params(&a.session).unwrap_or_else(|_| Params::nominal());
    check_plan(&a.plan, &rows, &nominal).context("the plan is refused before the first move")?;
    let Some(todo) = remaining(a, &plan, &session, validation) else { return Ok(()) };
    note_missing_assist(a, &session, store.is_none());
    let model = point_model(a, &session)?;
    let mut bench = galil_bench(a, &c, &mut session, validation)?;
    connect_controller(a, &c, &mut bench, &mut session)?;
    // Ctrl-C, SIGTERM and SIGHUP stop the axes (the move in progress is interrupted, the
    // motors turned off) before the run ends; the session keeps every capture.
    let cancel = bench.cancel_flag();
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM, signal_hook::consts::SIGHUP] {
        signal_hook::flag::register(sig, cancel.clone()).context("installing the signal handler")?;
    }
    let mut store = match store.take() {
        Some(s) => s,
        None => {
            refresh_results(&mut session);
            let s = Store::create(&a.session, &session)?;
            println!("started the session {}", a.session.display());
            s
        }
    };
    bench.set_model(model);
    if let Some(p) = bench.pairer.as_mut() {
        p.rule = c.rule;
    }
    // Rows already in the tracker file are not this run's readings.
    bench.begin_step().map_err(|e| anyhow::anyhow!("{e}"))?;
    let total = plan.len();
    if a.program {
        return run_program(a, &mut bench, &todo, total, &mut store, &mut session, validation);
    }
    let cancelled = || cancel.load(std::sync::atomic::Ordering::Relaxed);
    host_driven(a, &mut bench, &todo, total, &mut store, &mut session, &cancelled)
}

/// The command line's settings checked, each error naming its flag.
fn checked(a: &RunArgs) -> Result<Checked> {
    let addr = parse_address(&a.controller).map_err(|e| BadInput(format!("--controller: {e}")))?;
    let axes = Axes::parse(&a.axes)
        .ok_or_else(|| BadInput(format!("--axes `{}`: expected three distinct letters among A-H", a.axes)))?;
    for (name, v) in [
        ("--counts-per-mm", a.counts_per_mm),
        ("--speed-mm-s", a.speed_mm_s),
        ("--accel-mm-s2", a.accel_mm_s2),
        ("--tracker-timeout-s", a.tracker_timeout_s),
    ] {
        super::super::args::positive(name, v)?;
    }
    let rule = PairingRule {
        timeout: Duration::from_secs_f64(a.tracker_timeout_s),
        tolerance_mm: a.pairing_tolerance_mm,
        ..PairingRule::default()
    };
    rule.check().map_err(|e| BadInput(format!("--pairing-tolerance-mm: {e}")))?;
    let emscon =
        match a.tracker.as_ref().and_then(|t| prrcal::bench::emscon::parse_tracker_address(&t.to_string_lossy())) {
            Some(Ok(addr)) => Some(addr),
            Some(Err(e)) => return Err(BadInput(format!("--tracker {e}")).into()),
            None => None,
        };
    if a.program && emscon.is_some() {
        return Err(BadInput(
            "--program with an emScon tracker: the controller's program runs the moves, prrcal measures at each of \
             its waits only with a tracker file; run host-driven (without --program)"
                .into(),
        )
        .into());
    }
    if emscon.is_some() && a.emscon_meas_time_ms <= 0 {
        return Err(
            BadInput(format!("--emscon-meas-time-ms {}: expected a positive time", a.emscon_meas_time_ms)).into()
        );
    }
    let tracker_file = if emscon.is_some() { None } else { a.tracker.clone() };
    Ok(Checked { addr, axes, rule, emscon, tracker_file })
}

/// An existing session, continued; or a new one, not yet written: it is written only once
/// the controller answers (a run that cannot start leaves nothing behind).
fn open_session(a: &RunArgs, c: &Checked) -> Result<(Option<Store>, Session)> {
    if a.session.exists() {
        let (store, session) = Store::open(&a.session)?;
        return Ok((Some(store), session));
    }
    let stage = match &a.nominal {
        Some(p) => super::super::import::stage_file(p)?,
        None => StageFile::paper(),
    };
    let bench = Bench::Galil {
        address: c.addr.to_string(),
        revision: String::new(),
        tracker_file: c.tracker_file.as_ref().map(|p| p.display().to_string()),
        axes: c.axes.text(),
        counts_per_mm: a.counts_per_mm,
        rows_read: 0,
        emscon: c.emscon.map(|a| a.to_string()),
    };
    Ok((None, Session::new(stage, bench, a.tracker_um, "", Timestamp::now())))
}

/// The plan's targets the session has not captured yet (None, said, when there are none).
fn remaining(a: &RunArgs, plan: &[(Pose, Joints)], session: &Session, validation: bool) -> Option<Vec<Todo>> {
    let captured = if validation { &session.captures.validation } else { &session.captures.grid };
    let todo: Vec<Todo> = plan
        .iter()
        .enumerate()
        .filter(|(_, (t, _))| !captured.iter().any(|c| same_target(&c.target, t)))
        .map(|(k, (t, q))| (k, *t, *q))
        .collect();
    let kind = if validation { "validation" } else { "grid" };
    if todo.is_empty() {
        println!(
            "every one of the plan's {} targets is captured in {} already ({kind})",
            plan.len(),
            a.session.display()
        );
        return None;
    }
    if todo.len() < plan.len() {
        println!(
            "resuming: {} of the plan's {} targets are captured already; {} to go",
            plan.len() - todo.len(),
            plan.len(),
            todo.len()
        );
    }
    Some(todo)
}

/// A note when the session lacks what a calibration needs besides the moves.
fn note_missing_assist(a: &RunArgs, session: &Session, new_session: bool) {
    let Some(missing) = missing_assist(session) else { return };
    let p = a.session.display();
    // A new session can be started from the points; one that exists takes them in the
    // workbench (import writes new sessions only).
    let first = if new_session {
        format!(
            "measure them first and start the session from them (`prrcal import --nominal N.ron --assist POINTS \
             --assist-joints Q.csv -o {p}`, then run into it), or capture them afterwards in the workbench"
        )
    } else {
        "capture them in the workbench".to_string()
    };
    println!(
        "note: {p} has no {missing}: the moves are recorded, but it cannot be calibrated until it has them; \
         {first} (`prrcal tui {p}`, steps 2 and 3)"
    );
}

/// Where the model puts the platform's points: the session's stage in the world frame of
/// its W points, on the as-built platform. Without the W points no reading can be checked
/// against its stop, so a run that pairs readings needs them before it moves.
fn point_model(a: &RunArgs, session: &Session) -> Result<Option<PointModel>> {
    let params = session.stage.params(&a.session).unwrap_or_else(|_| Params::nominal());
    let assist: Vec<_> = session.captures.assist_points.iter().map(|c| c.point.clone()).collect();
    let q_assist = prrcal::session::pairing_check::assist_joints(session);
    let model = PointModel::from_assist(params, &assist, q_assist);
    if a.tracker.is_some() && model.is_none() {
        return Err(BadInput(format!(
            "{} has no world frame (the W points W_cso, W_csx, W_csy): each tracker reading is checked against \
             where its stop puts the platform in it, so measure the assistant points first (`prrcal import --assist \
             FILE --session {}`), or run without --tracker to record the joints alone",
            a.session.display(),
            a.session.display()
        ))
        .into());
    }
    Ok(model)
}

/// The controller's bench, with the tracker on emScon connected when the run has one (its
/// answer recorded in the session).
fn galil_bench(a: &RunArgs, c: &Checked, session: &mut Session, validation: bool) -> Result<GalilBench> {
    let settings = MoveSettings {
        counts_per_mm: a.counts_per_mm,
        speed_mm_s: a.speed_mm_s,
        accel_mm_s2: a.accel_mm_s2,
        settle_timeout: Duration::from_millis(a.settle_timeout_ms),
        ..MoveSettings::default()
    };
    let timeouts = LinkTimeouts { reply: Duration::from_millis(a.reply_timeout_ms), ..LinkTimeouts::default() };
    let bench =
        GalilBench::new(c.addr, c.axes, settings, timeouts, c.tracker_file.as_ref().map(|p| TrackerFile::new(p)));
    let Some(t) = c.emscon else { return Ok(bench) };
    let settings = EmsconSettings { meas_time_ms: a.emscon_meas_time_ms, ..EmsconSettings::default() };
    let mut tracker = EmsconTracker::new(t, settings);
    let info = tracker.connect().with_context(|| format!("connecting to the tracker's emScon server at {t}"))?;
    let text = format!("{t}: {}", info.text());
    println!("tracker on emScon at {text}{}", if info.initialized_here { " (initialised now)" } else { "" });
    // The bench's tracker: in a Galil session its own field; in one started otherwise (the
    // assistant points imported) a line of its notes, for the moves of this run.
    match &mut session.bench {
        Bench::Galil { emscon, .. } => *emscon = Some(text),
        _ => {
            let line = format!(
                "{kind} moves measured by the tracker on emScon at {text}, moved by the controller at {addr}",
                kind = if validation { "validation" } else { "grid" },
                addr = c.addr
            );
            if !session.notes.lines().any(|l| l == line) {
                if !session.notes.is_empty() && !session.notes.ends_with('\n') {
                    session.notes.push('\n');
                }
                session.notes.push_str(&line);
            }
        }
    }
    Ok(bench.with_emscon(tracker))
}

/// Connect to the controller, say what answered, and record its revision in a Galil session
/// that has none.
fn connect_controller(a: &RunArgs, c: &Checked, bench: &mut GalilBench, session: &mut Session) -> Result<()> {
    let moves = bench.connect().context("connecting to the controller")?;
    println!(
        "controller at {}: {} (commands on {}, messages on {}); chains 1, 2, 3 on axes {}, {} counts/mm",
        c.addr,
        moves.revision(),
        moves.handles().0,
        moves.handles().1,
        c.axes.text(),
        a.counts_per_mm
    );
    let revision_now = moves.revision().to_string();
    if let Bench::Galil { revision, .. } = &mut session.bench
        && revision.is_empty()
    {
        *revision = revision_now;
    }
    Ok(())
}

/// The moves driven from here, stop by stop through the one capture driver, each capture
/// recorded as it is made; the run's end said.
fn host_driven(
    a: &RunArgs,
    bench: &mut GalilBench,
    todo: &[Todo],
    total: usize,
    store: &mut Store,
    session: &mut Session,
    cancelled: &dyn Fn() -> bool,
) -> Result<()> {
    let validation = a.phase == RunPhase::Validation;
    let sets = CommandSets::of_session(validation, session, &a.session);
    let first_k = todo[0].0;
    let joints: Vec<Joints> = todo.iter().map(|t| t.2).collect();
    bench.prepare(&joints).map_err(|e| stopped(&a.session, session, validation, first_k, total, &e.to_string()))?;
    // Every target approached from below, as calibration practice does (a reversal error
    // then does not enter the identification).
    let stops: Vec<(usize, Stop)> = todo.iter().map(|(k, t, q)| (*k, Stop::new(*t, *q, Approach::FromBelow))).collect();
    let end = run_stops(
        bench,
        &stops,
        &mut |k, stop, cap| {
            record(store, session, &sets, stop.target, stop.q, cap, &a.session).map_err(|e| format!("{e:#}"))?;
            let settle: Vec<String> = (0..3).map(|i| format!("{:.2}", (stop.q.0[i] - cap.q_read.0[i]) * 1e3)).collect();
            println!(
                "move {}/{total} {}: joints read {}, settle {} um{}",
                k + 1,
                stop.target,
                cap.q_read,
                settle.join(" "),
                match (&cap.evidence, cap.stats.is_empty()) {
                    (Some(e), _) => evidence_words(e),
                    (None, false) => stats_words(&cap.stats),
                    (None, true) => " (no tracker)".to_string(),
                }
            );
            Ok(())
        },
        &mut |ev| match ev {
            StopEvent::Retrying { index, why } => {
                eprintln!("move {}/{total}: {why}; approaching the target again", index + 1)
            }
            StopEvent::Failed { index, error } => eprintln!("move {}/{total}: {error}", index + 1),
            StopEvent::Captured { .. } => {}
        },
        cancelled,
    );
    if let Some(t) = bench.emscon.as_ref() {
        println!(
            "the tracker measured {} points over emScon ({} measured again after a failure)",
            t.measured, t.remeasured
        );
    }
    let kind = if validation { "validation" } else { "grid" };
    match end {
        RunEnd::Done => {
            finished(
                session,
                &a.session,
                &format!("the plan's {total} {kind} moves are captured in {}", a.session.display()),
            );
            Ok(())
        }
        RunEnd::Cancelled { next } => {
            let safety = bench.make_safe().map_or(String::new(), |s| format!("; {s}"));
            Err(stopped(&a.session, session, validation, next, total, &format!("interrupted{safety}")).into())
        }
        RunEnd::Stopped { index, error } => Err(stopped(&a.session, session, validation, index, total, &error).into()),
    }
}
