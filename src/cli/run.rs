//! `prrcal run --controller ADDR[:PORT] --plan JOINTS.csv [--tracker FILE | --tracker
//! emscon:HOST[:PORT]] --session S.ron`:
//! the bench without the workbench. Commands every move of the plan on a Galil controller
//! (host-driven, [`prrcal::bench::host_moves`]), reads the encoders, pairs each move with the
//! tracker's reading when a tracker file is given, and records each capture into the
//! session the moment it is made, as the TUI does. A session that exists is continued (the
//! plan's targets it holds already are not moved to again), so the same command run again
//! after a fault resumes at the move that failed.
//!
//! Exit codes: 0 the plan done, 2 bad input, 3 the bench stopped (a fault, named with its
//! move; the motors made safe), 1 otherwise.

use super::error::BadInput;
use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use prrcal::bench::emscon::{EmsconSettings, EmsconTracker};
use prrcal::bench::galil::{Axes, LinkTimeouts, parse_address};
use prrcal::bench::{
    Bench as _, GalilBench, MoveSettings, PairingEvidence, PairingRule, PointModel, RunEnd, Stop, StopCapture,
    StopEvent, TrackerFile, run_stops,
};
use prrcal::export::params_file::StageFile;
use prrcal::measure::approach::Approach;
use prrcal::measure::grid_csv::points::{check_plan, read_plan_rows};
use prrcal::model::{Joints, Params, Pose};
use prrcal::session::lock::lock_path;
use prrcal::session::{Bench, Measured, Session, SessionError, SessionLock, Store, Timestamp};
use std::path::PathBuf;
use std::time::Duration;

/// The moves stopped at the bench (exit code 3).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct BenchStopped(pub String);

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub enum RunPhase {
    /// grid moves, for identification
    #[default]
    Grid,
    /// validation moves (commanded with the calibrated parameters)
    Validation,
}

#[derive(Debug, Args)]
pub struct RunArgs {
    /// The Galil controller: HOST or HOST:PORT (Galil's port 23 when none is given)
    #[arg(long)]
    pub controller: String,
    /// The moves: a joint-command table (`prrcal plan -o`)
    #[arg(long)]
    pub plan: PathBuf,
    /// The tracker's export file, to which it appends its readings of P, C1, C2, C3 after each
    /// move, or `emscon:HOST[:PORT]`: a Leica tracker's emScon server (port 700), which prrcal
    /// points at each point and measures after the stop settled; without it the joints are
    /// recorded and the moves await their readings
    #[arg(long)]
    pub tracker: Option<PathBuf>,
    /// emScon: how long the tracker measures one point (ms, stationary mode)
    #[arg(long, default_value_t = 1000)]
    pub emscon_meas_time_ms: i32,
    /// The session to record into: continued when it exists, else started
    #[arg(long)]
    pub session: PathBuf,
    /// What the moves are
    #[arg(long, value_enum, default_value_t)]
    pub phase: RunPhase,
    /// Axis letters of chains 1, 2, 3
    #[arg(long, default_value = "ABC")]
    pub axes: String,
    /// Encoder counts per mm (the paper's encoders: 20000)
    #[arg(long, default_value_t = 20_000.0)]
    pub counts_per_mm: f64,
    #[arg(long, default_value_t = 2.0)]
    pub speed_mm_s: f64,
    #[arg(long, default_value_t = 20.0)]
    pub accel_mm_s2: f64,
    /// How long one reply of the controller may take (ms)
    #[arg(long, default_value_t = 2000)]
    pub reply_timeout_ms: u64,
    /// How long an axis may take to come into position after its profile ends (ms)
    #[arg(long, default_value_t = 5000)]
    pub settle_timeout_ms: u64,
    /// How long to wait for the tracker's reading after a move settled (s)
    #[arg(long, default_value_t = 30.0)]
    pub tracker_timeout_s: f64,
    /// A new session's stage (.ron or .csv); default the paper's
    #[arg(long)]
    pub nominal: Option<PathBuf>,
    /// A new session's tracker precision per coordinate (um)
    #[arg(long, default_value_t = 10.0)]
    pub tracker_um: f64,
    /// Program mode: download the grid program and its arrays and let the controller run the
    /// loop; each move is read from its log lines as it completes, and at each target it waits
    /// for prrcal (`PRR WAIT`) to pair the tracker's reading
    #[arg(long)]
    pub program: bool,
    /// Program mode: the program's wait after each move settles, before it logs (ms)
    #[arg(long, default_value_t = 100)]
    pub settle_ms: u32,
    /// Largest distance of a tracker reading from where the model puts its point at a stop
    /// (mm); below half the 0.22 mm between a pre-position's points and its target's
    /// (docs/galil.md, "A reading belongs to one stop")
    #[arg(long, default_value_t = 0.1)]
    pub pairing_tolerance_mm: f64,
}

fn same_target(a: &prrcal::session::PoseDeg, b: &Pose) -> bool {
    let b = prrcal::session::PoseDeg::from(*b);
    (a.x_mm - b.x_mm).abs() < 1e-9 && (a.y_mm - b.y_mm).abs() < 1e-9 && (a.theta_deg - b.theta_deg).abs() < 1e-9
}

pub fn run(a: &RunArgs) -> Result<()> {
    let addr = parse_address(&a.controller).map_err(|e| BadInput(format!("--controller: {e}")))?;
    let axes = Axes::parse(&a.axes)
        .ok_or_else(|| BadInput(format!("--axes `{}`: expected three distinct letters among A-H", a.axes)))?;
    for (name, v) in [
        ("--counts-per-mm", a.counts_per_mm),
        ("--speed-mm-s", a.speed_mm_s),
        ("--accel-mm-s2", a.accel_mm_s2),
        ("--tracker-timeout-s", a.tracker_timeout_s),
    ] {
        super::args::positive(name, v)?;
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

    // An existing session is continued; a new one is written only once the controller
    // answers (a run that cannot start leaves nothing behind).
    let existing = if a.session.exists() { Some(Store::open(&a.session)?) } else { None };
    let (mut store, mut session) = match existing {
        Some((store, session)) => (Some(store), session),
        None => {
            let stage = match &a.nominal {
                Some(p) => super::import::stage_file(p)?,
                None => StageFile::paper(),
            };
            let bench = Bench::Galil {
                address: addr.to_string(),
                revision: String::new(),
                tracker_file: tracker_file.as_ref().map(|p| p.display().to_string()),
                axes: axes.text(),
                counts_per_mm: a.counts_per_mm,
                rows_read: 0,
                emscon: emscon.map(|a| a.to_string()),
            };
            (None, Session::new(stage, bench, a.tracker_um, "", Timestamp::now()))
        }
    };
    // Every row checked before anything is sent: a slipped digit is never commanded.
    let nominal = session.stage.params(&a.session).unwrap_or_else(|_| Params::nominal());
    check_plan(&a.plan, &rows, &nominal).context("the plan is refused before the first move")?;
    let captured = |s: &Session| if validation { s.captures.validation.clone() } else { s.captures.grid.clone() };
    let todo: Vec<(usize, Pose, Joints)> = plan
        .iter()
        .enumerate()
        .filter(|(_, (t, _))| !captured(&session).iter().any(|c| same_target(&c.target, t)))
        .map(|(k, (t, q))| (k, *t, *q))
        .collect();
    let kind = if validation { "validation" } else { "grid" };
    if todo.is_empty() {
        println!(
            "every one of the plan's {} targets is captured in {} already ({kind})",
            plan.len(),
            a.session.display()
        );
        return Ok(());
    }
    if todo.len() < plan.len() {
        println!(
            "resuming: {} of the plan's {} targets are captured already; {} to go",
            plan.len() - todo.len(),
            plan.len(),
            todo.len()
        );
    }

    if let Some(missing) = missing_assist(&session) {
        let p = a.session.display();
        // A new session can be started from the points; one that exists takes them in the
        // workbench (import writes new sessions only).
        let first = if store.is_none() {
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

    // Where the model puts the platform's points: the session's stage in the world frame of
    // its W points, on the as-built platform. Without the W points no reading can be checked
    // against its stop, so a run that pairs readings needs them before it moves.
    let params = session.stage.params(&a.session).unwrap_or_else(|_| Params::nominal());
    let assist: Vec<_> = session.captures.assist_points.iter().map(|c| c.point.clone()).collect();
    let q_assist = prrcal::session::pairing_check::assist_joints(&session);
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

    let settings = MoveSettings {
        counts_per_mm: a.counts_per_mm,
        speed_mm_s: a.speed_mm_s,
        accel_mm_s2: a.accel_mm_s2,
        settle_timeout: Duration::from_millis(a.settle_timeout_ms),
        ..MoveSettings::default()
    };
    let timeouts = LinkTimeouts { reply: Duration::from_millis(a.reply_timeout_ms), ..LinkTimeouts::default() };
    let mut bench = GalilBench::new(addr, axes, settings, timeouts, tracker_file.as_ref().map(|p| TrackerFile::new(p)));
    if let Some(t) = emscon {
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
                    kind = if validation { "validation" } else { "grid" }
                );
                if !session.notes.lines().any(|l| l == line) {
                    if !session.notes.is_empty() && !session.notes.ends_with('\n') {
                        session.notes.push('\n');
                    }
                    session.notes.push_str(&line);
                }
            }
        }
        bench = bench.with_emscon(tracker);
    }
    let moves = bench.connect().context("connecting to the controller")?;
    println!(
        "controller at {addr}: {} (commands on {}, messages on {}); chains 1, 2, 3 on axes {}, {} counts/mm",
        moves.revision(),
        moves.handles().0,
        moves.handles().1,
        axes.text(),
        a.counts_per_mm
    );
    let revision_now = moves.revision().to_string();
    if let Bench::Galil { revision, .. } = &mut session.bench
        && revision.is_empty()
    {
        *revision = revision_now;
    }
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
        p.rule = rule;
    }
    // Rows already in the tracker file are not this run's readings.
    bench.begin_step().map_err(|e| anyhow::anyhow!("{e}"))?;
    let total = plan.len();
    if a.program {
        return run_program(a, &mut bench, &todo, total, &mut store, &mut session, validation);
    }
    let sets = CommandSets::of_session(validation, &session, &a.session);
    let first_k = todo[0].0;
    let joints: Vec<Joints> = todo.iter().map(|t| t.2).collect();
    bench.prepare(&joints).map_err(|e| stopped(&a.session, &session, validation, first_k, total, &e.to_string()))?;
    // Every target approached from below, as calibration practice does (a reversal error
    // then does not enter the identification).
    let stops: Vec<(usize, Stop)> = todo.iter().map(|(k, t, q)| (*k, Stop::new(*t, *q, Approach::FromBelow))).collect();
    let end = run_stops(
        &mut bench,
        &stops,
        &mut |k, stop, cap| {
            record(&mut store, &mut session, &sets, stop.target, stop.q, cap, &a.session)
                .map_err(|e| format!("{e:#}"))?;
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
        &|| cancel.load(std::sync::atomic::Ordering::Relaxed),
    );
    if let Some(t) = bench.emscon.as_ref() {
        println!(
            "the tracker measured {} points over emScon ({} measured again after a failure)",
            t.measured, t.remeasured
        );
    }
    match end {
        RunEnd::Done => {
            finished(
                &session,
                &a.session,
                &format!("the plan's {total} {kind} moves are captured in {}", a.session.display()),
            );
            Ok(())
        }
        RunEnd::Cancelled { next } => {
            let safety = bench.make_safe().map_or(String::new(), |s| format!("; {s}"));
            Err(stopped(&a.session, &session, validation, next, total, &format!("interrupted{safety}")).into())
        }
        RunEnd::Stopped { index, error } => Err(stopped(&a.session, &session, validation, index, total, &error).into()),
    }
}

/// A capture's pairing in a few words: the file's lines and the largest distance from the
/// model's prediction.
fn evidence_words(e: &PairingEvidence) -> String {
    let off = e.off_um.iter().copied().fold(0.0, f64::max);
    let other = e.other_um.iter().copied().fold(f64::INFINITY, f64::min);
    let dropped =
        if e.dropped.is_empty() { String::new() } else { format!(", {} rows of other stops", e.dropped.len()) };
    format!(
        ", tracker lines {:?} (within {off:.0} um of this stop, {other:.0} um or more from any other{dropped})",
        e.lines
    )
}

/// An emScon capture in a few words: the points' largest standard deviation and the air.
fn stats_words(s: &[prrcal::bench::emscon::PointStats]) -> String {
    let sd = s.iter().flat_map(|p| p.std_um).fold(0.0, f64::max);
    let t = s.iter().map(|p| p.temperature_c).sum::<f64>() / s.len().max(1) as f64;
    format!(
        ", measured by the tracker (emScon) after the stop settled: {} points, std up to {sd:.1} um, {t:.2} C",
        s.len()
    )
}

/// The assistant points a session lacks for its calibration (the W points give the world
/// frame the readings are located in, P, C1, C2, C3 the platform they are fitted to), in
/// words; `None` when it has them all.
fn missing_assist(s: &Session) -> Option<String> {
    use prrcal::measure::labels::{PLATFORM_LABELS, WORLD_LABELS};
    let has = |l: &&str| s.captures.assist_points.iter().any(|c| c.point.label == *l);
    let world: Vec<&str> = WORLD_LABELS.iter().filter(|l| !has(l)).copied().collect();
    let platform: Vec<&str> = PLATFORM_LABELS.iter().filter(|l| !has(l)).copied().collect();
    let mut parts = Vec::new();
    if !world.is_empty() {
        parts.push(format!("{} (the world frame)", world.join(", ")));
    }
    if !platform.is_empty() {
        parts.push(format!("{} (the as-built platform)", platform.join(", ")));
    }
    if parts.is_empty() {
        return None;
    }
    Some(format!("assistant points {}", parts.join(" and ")))
}

/// The end of a run: "done" only when the session calibrates; else that it cannot be
/// calibrated yet, and what is missing.
fn finished(s: &Session, path: &std::path::Path, made: &str) {
    if s.results.identification.is_some() {
        println!("done: {made}; `prrcal replay {} --check` recomputes its results", path.display());
        return;
    }
    let mut missing = Vec::new();
    if let Some(m) = missing_assist(s) {
        missing.push(m);
    }
    let pending = s.captures.grid.iter().filter(|c| matches!(c.measured, Measured::Pending)).count();
    if pending > 0 {
        missing.push(format!("the tracker's readings of {pending} grid moves (recorded without --tracker)"));
    }
    if missing.is_empty() {
        // Nothing this run can name: the derivation's own reasons.
        missing.extend(s.results.notes.iter().cloned());
    }
    println!(
        "recorded: {made}. {} cannot be calibrated yet: missing {}",
        path.display(),
        if missing.is_empty() { "an identification (see `prrcal replay`)".to_string() } else { missing.join("; ") }
    );
}

/// Record one move into the session and save it.
fn record(
    store: &mut Store,
    session: &mut Session,
    sets: &CommandSets,
    target: Pose,
    commanded: Joints,
    cap: &StopCapture,
    path: &std::path::Path,
) -> Result<()> {
    let validation = sets.validation;
    let measured = if cap.points.is_empty() { Measured::Pending } else { Measured::Points(cap.points.clone()) };
    let at = Timestamp::now();
    if validation {
        session.record_validation(target, cap.q_read, measured, at);
    } else {
        session.record_grid(target, cap.q_read, measured, at);
    }
    let list = if validation { &mut session.captures.validation } else { &mut session.captures.grid };
    if let Some(c) = list.last_mut() {
        c.commanded_mm = Some(commanded.0);
        c.pairing = cap.evidence.clone();
        c.point_stats = cap.stats.clone();
        if validation {
            c.commanded_with = sets.of(&target, &commanded);
        }
    }
    refresh_results(session);
    store.save(session).with_context(|| format!("saving into {}", path.display()))?;
    Ok(())
}

/// What a run's moves are (validation or grid) and, for validation, the parameter sets its
/// commands may have been computed with: the session's chosen (calibrated) set and the
/// nominal one.
struct CommandSets {
    validation: bool,
    sets: Vec<Params>,
}

impl CommandSets {
    fn of_session(validation: bool, s: &Session, path: &std::path::Path) -> CommandSets {
        let mut sets = Vec::new();
        if validation {
            if let Some(chosen) = prrcal::session::derive::recompute(s, None).ok().and_then(|r| r.chosen) {
                sets.push(chosen);
            }
            sets.push(s.stage.params(path).unwrap_or_else(|_| Params::nominal()));
        }
        CommandSets { validation, sets }
    }

    /// The identifier of the set whose inverse kinematics gives `q` at `target` (within the
    /// command tolerance of identify's validation): the validation's measured after belongs to
    /// it.
    fn of(&self, target: &Pose, q: &Joints) -> Option<String> {
        let tol = prrcal::identify::COMMAND_TOL_MM;
        self.sets.iter().find_map(|p| {
            let ik = prrcal::model::inverse(p, target).ok()?;
            (0..3).all(|i| (ik.0[i] - q.0[i]).abs() <= tol).then(|| p.set_id())
        })
    }
}

/// The session's results for the captures it holds now, as `replay` computes them (a
/// session file's results are never older than its captures).
fn refresh_results(session: &mut Session) {
    session.results = match prrcal::session::derive::recompute(session, None) {
        Ok(r) => r.results,
        Err(e) => prrcal::session::Results { notes: vec![e.to_string()], ..Default::default() },
    };
}

/// Program mode: the remaining targets as a grid program the controller runs; each
/// `PRR T` line is a move made, each `PRR WAIT` the moment to pair the tracker's reading
/// (the same pairing as host moves; the pre-position's joints are the program's command).
fn run_program(
    a: &RunArgs,
    bench: &mut GalilBench,
    todo: &[(usize, Pose, Joints)],
    total: usize,
    store: &mut Store,
    session: &mut Session,
    validation: bool,
) -> Result<()> {
    use prrcal::bench::StopMade;
    use prrcal::bench::program_mode::{ProgramEvent, run_program as follow};
    use prrcal::export::galil::{GalilOptions, TrackerWait, array_downloads, galil_program};
    use prrcal::measure::grid_plan::PlannedMove;
    let sets = &CommandSets::of_session(validation, session, &a.session);
    let nominal = session.stage.params(&a.session).unwrap_or_else(|_| Params::nominal());
    let moves: Vec<PlannedMove> = todo
        .iter()
        .map(|(k, t, q)| {
            let check = prrcal::model::workspace::check_pose(&nominal, t)
                .map_err(|e| BadInput(format!("{}, row {}: {e}", a.plan.display(), k + 1)))?;
            Ok(PlannedMove { index: *k, target: *t, q: *q, check })
        })
        .collect::<Result<_>>()?;
    let opt = GalilOptions {
        counts_per_mm: a.counts_per_mm,
        axes: a.axes.clone(),
        speed_mm_s: a.speed_mm_s,
        accel_mm_s2: a.accel_mm_s2,
        settle_ms: a.settle_ms,
        wait: TrackerWait::Host,
        mc_timeout_ms: a.settle_timeout_ms.min(32_767) as u32,
        about: vec![format!("prrcal run --program, {} of {total} targets of {}", todo.len(), a.plan.display())],
        ..GalilOptions::default()
    };
    let program = galil_program(&moves, &opt).map_err(|e| BadInput(e.to_string()))?;
    let arrays = array_downloads(&moves, &opt).map_err(|e| BadInput(e.to_string()))?;
    let first_k = todo[0].0;
    let joints: Vec<Joints> = todo.iter().map(|t| t.2).collect();
    bench.prepare(&joints).map_err(|e| stopped(&a.session, session, validation, first_k, total, &e.to_string()))?;
    // Each move: the log line first (the joints read), then the wait for the host, when the
    // tracker's reading is paired.
    let cpm = a.counts_per_mm;
    let cancel = bench.cancel_flag();
    let mut made: Option<(usize, Joints)> = None;
    let mut failed_at = first_k;
    let mut pairer = bench.pairer.take();
    let mut on_event = |ev: ProgramEvent| -> std::result::Result<(), String> {
        if cancel.load(std::sync::atomic::Ordering::Relaxed) {
            return Err("interrupted (Ctrl-C or a signal)".into());
        }
        match ev {
            ProgramEvent::Moved { n, counts } => {
                let Some((k, target, q)) = todo.get(n.wrapping_sub(1)).copied() else {
                    return Err(format!("the program logged target {n}; it was given {}", todo.len()));
                };
                failed_at = k;
                let read = Joints(counts.map(|c| c as f64 / cpm));
                if pairer.is_none() {
                    let cap = StopCapture {
                        q_read: read,
                        pre_read: read,
                        points: Vec::new(),
                        evidence: None,
                        stats: Vec::new(),
                    };
                    record(store, session, sets, target, q, &cap, &a.session).map_err(|e| format!("{e:#}"))?;
                    println!("move {}/{total} {target}: joints read {read} (no tracker)", k + 1);
                    failed_at = k + 1;
                } else {
                    made = Some((n, read));
                }
            }
            ProgramEvent::Waiting { n } => {
                let Some((k, target, q)) = todo.get(n.wrapping_sub(1)).copied() else {
                    return Err(format!("the program waits at target {n}; it was given {}", todo.len()));
                };
                let Some(p) = pairer.as_mut() else { return Ok(()) };
                let read = match made.take() {
                    Some((m, read)) if m == n => read,
                    _ => return Err(format!("the program waits at target {n} before logging it")),
                };
                // The program's pre-position: its command, each joint short of the target.
                let pre = Approach::FromBelow.pre_position(&q);
                let cancelled = || cancel.load(std::sync::atomic::Ordering::Relaxed);
                let got = p
                    .pair(&StopMade { q: pre, near: target }, &StopMade { q: read, near: target }, None, &cancelled)
                    .map_err(|e| format!("tracker: {e}"))?;
                let cap = StopCapture {
                    q_read: read,
                    pre_read: pre,
                    points: got.points,
                    evidence: Some(got.evidence),
                    stats: Vec::new(),
                };
                record(store, session, sets, target, q, &cap, &a.session).map_err(|e| format!("{e:#}"))?;
                println!(
                    "move {}/{total} {target}: joints read {read}{}",
                    k + 1,
                    cap.evidence.as_ref().map_or(String::new(), evidence_words)
                );
                failed_at = k + 1;
            }
        }
        Ok(())
    };
    let silence = Duration::from_secs_f64(a.tracker_timeout_s)
        + Duration::from_millis(a.settle_timeout_ms)
        + Duration::from_secs(30);
    let moves = bench.moves().ok_or_else(|| anyhow::anyhow!("the controller's link was lost before the program"))?;
    let r = follow(moves, &program, &arrays, silence, &mut on_event);
    bench.pairer = pairer;
    match r {
        Ok(n) => {
            let made = format!(
                "the program ran its {n} targets; the plan's {total} {} moves are captured in {}",
                if validation { "validation" } else { "grid" },
                a.session.display()
            );
            finished(session, &a.session, &made);
            Ok(())
        }
        Err(e) => {
            let k = failed_at.min(total.saturating_sub(1));
            Err(stopped(&a.session, session, validation, k, total, &e.to_string()).into())
        }
    }
}

/// The message of a run that stopped at move `k` (0-based) of `total`.
fn stopped(path: &std::path::Path, s: &Session, validation: bool, k: usize, total: usize, why: &str) -> BenchStopped {
    let kept = if validation { s.captures.validation.len() } else { s.captures.grid.len() };
    BenchStopped(format!(
        "move {} of {total}: {why}. The session {} keeps its {kept} {} captures; run the same command again to resume at move {}",
        k + 1,
        path.display(),
        if validation { "validation" } else { "grid" },
        k + 1
    ))
}
