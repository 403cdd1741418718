//! `prrcal run --controller ADDR[:PORT] --plan JOINTS.csv [--tracker FILE] --session S.ron`:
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
use prrcal::bench::galil::{Axes, LinkTimeouts, parse_address};
use prrcal::bench::{CaptureError, GalilBench, HostMoves, MoveSettings, PairingRule, TrackerFile};
use prrcal::export::params_file::StageFile;
use prrcal::measure::grid_csv::points::read_plan;
use prrcal::measure::platform_fit::PlatformTemplate;
use prrcal::model::{Joints, Params, Pose};
use prrcal::session::{Bench, Measured, Session, Store, Timestamp};
use prrcal::sim::campaign::{platform_xy, world_from_points};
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
    /// move; without it the joints are recorded and the moves await their readings
    #[arg(long)]
    pub tracker: Option<PathBuf>,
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
    let plan = read_plan(&a.plan)?;
    let validation = a.phase == RunPhase::Validation;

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
                tracker_file: a.tracker.as_ref().map(|p| p.display().to_string()),
                axes: axes.text(),
                counts_per_mm: a.counts_per_mm,
                rows_read: 0,
            };
            (None, Session::new(stage, bench, a.tracker_um, "", Timestamp::now()))
        }
    };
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

    // The world frame and the as-built platform, from the session's assistant points when it
    // has them: the tracker's readings are then checked against each target.
    let assist: Vec<_> = session.captures.assist_points.iter().map(|c| c.point.clone()).collect();
    let world = world_from_points(&assist).ok();
    let template =
        world.and_then(|w| PlatformTemplate::from_world(platform_xy(&assist, &w)).ok()).unwrap_or_else(|| {
            PlatformTemplate::from_params(&session.stage.params(&a.session).unwrap_or_else(|_| Params::nominal()))
        });

    let settings = MoveSettings {
        counts_per_mm: a.counts_per_mm,
        speed_mm_s: a.speed_mm_s,
        accel_mm_s2: a.accel_mm_s2,
        settle_timeout: Duration::from_millis(a.settle_timeout_ms),
        ..MoveSettings::default()
    };
    let timeouts = LinkTimeouts { reply: Duration::from_millis(a.reply_timeout_ms), ..LinkTimeouts::default() };
    let moves = HostMoves::connect(addr, axes, settings, timeouts).context("connecting to the controller")?;
    println!(
        "controller at {addr}: {} (commands on {}, messages on {}); chains 1, 2, 3 on axes {}, {} counts/mm",
        moves.revision(),
        moves.handles().0,
        moves.handles().1,
        axes.text(),
        a.counts_per_mm
    );
    if let Bench::Galil { revision, .. } = &mut session.bench
        && revision.is_empty()
    {
        *revision = moves.revision().to_string();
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
    let tracker = a.tracker.as_ref().map(|p| TrackerFile::new(p));
    let mut bench = GalilBench::new(moves, tracker, template);
    bench.world = world;
    bench.rule = PairingRule { timeout: Duration::from_secs_f64(a.tracker_timeout_s), ..PairingRule::default() };
    if a.program {
        return run_program(a, &mut bench, &todo, total_of(&plan), &mut store, &mut session, validation);
    }
    let first_k = todo[0].0;
    let joints: Vec<Joints> = todo.iter().map(|t| t.2).collect();
    let read = bench
        .moves
        .prepare(&joints)
        .map_err(|e| stopped(&a.session, &session, validation, first_k, plan.len(), &e.to_string()))?;
    println!("servoed; the encoders read {read}");
    let total = plan.len();
    for (k, target, q) in todo {
        let n = k + 1;
        // Every target approached from below, as calibration practice does (a reversal error
        // then does not enter the identification): the pre-position first, with no reading.
        let pre = prrcal::measure::approach::Approach::FromBelow.pre_position(&q);
        let cap = match bench.moves.move_to(&pre) {
            Ok(_) => bench.capture(&q, &target, &|| false),
            Err(e) => Err(CaptureError::Stopped(e)),
        };
        let cap = match cap {
            Ok(c) => c,
            Err(e) => {
                if let CaptureError::Pairing(_) = e {
                    // The move was made; its reading could not be paired: stop safe too.
                    let _ = bench.moves.make_safe();
                }
                return Err(stopped(&a.session, &session, validation, k, total, &e.to_string()).into());
            }
        };
        record(&mut store, &mut session, validation, target, q, cap.moved.read, cap.points.clone(), &a.session)
            .with_context(|| format!("move {n}"))?;
        let settle = cap.moved.settle_um(a.counts_per_mm);
        println!(
            "move {n}/{total} {target}: joints read {}, settle {:.2} {:.2} {:.2} um{}",
            cap.moved.read,
            settle[0],
            settle[1],
            settle[2],
            if cap.early.is_empty() {
                String::new()
            } else {
                format!(" ({} rows refused: read while moving)", cap.early.len())
            }
        );
    }
    println!(
        "done: the plan's {total} {kind} moves are captured in {}; `prrcal replay {} --check` recomputes its results",
        a.session.display(),
        a.session.display()
    );
    Ok(())
}

fn total_of(plan: &[(Pose, Joints)]) -> usize {
    plan.len()
}

/// Record one move into the session and save it.
#[allow(clippy::too_many_arguments)]
fn record(
    store: &mut Store,
    session: &mut Session,
    validation: bool,
    target: Pose,
    commanded: Joints,
    read: Joints,
    points: Option<Vec<prrcal::measure::TrackerPoint>>,
    path: &std::path::Path,
) -> Result<()> {
    let measured = match points {
        Some(p) => Measured::Points(p),
        None => Measured::Pending,
    };
    let at = Timestamp::now();
    if validation {
        session.record_validation(target, read, measured, at);
    } else {
        session.record_grid(target, read, measured, at);
    }
    let list = if validation { &mut session.captures.validation } else { &mut session.captures.grid };
    if let Some(c) = list.last_mut() {
        c.commanded_mm = Some(commanded.0);
    }
    refresh_results(session);
    store.save(session).with_context(|| format!("saving into {}", path.display()))?;
    Ok(())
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
/// `PRR T` line is a move made, each `PRR WAIT` the moment to pair the tracker's reading.
fn run_program(
    a: &RunArgs,
    bench: &mut GalilBench,
    todo: &[(usize, Pose, Joints)],
    total: usize,
    store: &mut Store,
    session: &mut Session,
    validation: bool,
) -> Result<()> {
    use prrcal::bench::program_mode::{ProgramEvent, run_program as follow};
    use prrcal::export::galil::{GalilOptions, TrackerWait, array_downloads, galil_program};
    use prrcal::measure::grid_plan::PlannedMove;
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
    bench
        .moves
        .prepare(&joints)
        .map_err(|e| stopped(&a.session, session, validation, first_k, total, &e.to_string()))?;
    // Each move: the log line first (the joints read), then the wait for the host, when the
    // tracker's reading is paired.
    let cpm = a.counts_per_mm;
    let mut made: Option<(usize, Joints)> = None;
    let mut marks = match bench.tracker.as_mut() {
        Some(t) => Some(t.mark()?),
        None => None,
    };
    let mut failed_at = first_k;
    let mut on_event = |ev: ProgramEvent| -> std::result::Result<(), String> {
        match ev {
            ProgramEvent::Moved { n, counts } => {
                let Some((k, target, q)) = todo.get(n.wrapping_sub(1)).copied() else {
                    return Err(format!("the program logged target {n}; it was given {}", todo.len()));
                };
                failed_at = k;
                let read = Joints(counts.map(|c| c as f64 / cpm));
                if bench.tracker.is_none() {
                    record(store, session, validation, target, q, read, None, &a.session)
                        .map_err(|e| format!("{e:#}"))?;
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
                let Some(tracker) = bench.tracker.as_mut() else { return Ok(()) };
                let read = match made.take() {
                    Some((m, read)) if m == n => read,
                    _ => return Err(format!("the program waits at target {n} before logging it")),
                };
                let settled = tracker.mark().map_err(|e| e.to_string())?;
                let began = marks.unwrap_or(settled);
                let expected = prrcal::bench::Expected { target, world: bench.world, template: bench.template };
                let p = prrcal::bench::pairing::pair(tracker, began, settled, &expected, None, &bench.rule, &|| false)
                    .map_err(|e| format!("tracker: {e}"))?;
                record(store, session, validation, target, q, read, Some(p.points), &a.session)
                    .map_err(|e| format!("{e:#}"))?;
                println!("move {}/{total} {target}: joints read {read}, tracker lines {:?}", k + 1, p.lines);
                failed_at = k + 1;
                marks = Some(tracker.mark().map_err(|e| e.to_string())?);
            }
        }
        Ok(())
    };
    let silence = Duration::from_secs_f64(a.tracker_timeout_s)
        + Duration::from_millis(a.settle_timeout_ms)
        + Duration::from_secs(30);
    match follow(&mut bench.moves, &program, &arrays, silence, &mut on_event) {
        Ok(n) => {
            println!(
                "done: the program ran its {n} targets; the plan's {total} {} moves are captured in {}",
                if validation { "validation" } else { "grid" },
                a.session.display()
            );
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
