//! Steps 5 and 7's captures: move to each target, measure the platform points (or type the
//! pose), fit and record; skip, redo and undo.

use super::capture::{no_run_going, pause, start_capture, stop, withdraw};
use super::effects::{push_job, save};
use super::input::{manual_entry, move_cursor};
use super::validate::refresh_validation;
use crate::tui::action::Action;
use crate::tui::compute;
use crate::tui::state::{App, BenchKind, DeviationUm, JobKind, MoveStep, MoveTarget, Phase, Stamp, Tone, Work};
use prrcal::bench::emscon::PointStats;
use prrcal::bench::{PairingEvidence, PointModel};
use prrcal::measure::approach::Approach;
use prrcal::measure::platform_fit::PlatformTemplate;
use prrcal::measure::{GridObservation, TrackerPoint};
use prrcal::model::{Joints, Pose};
use prrcal::session::{Measured, Session, Timestamp};

pub fn move_step(app: &mut App, action: Action) {
    let phase = Phase::of_step(app.step);
    if app.move_step_mut(phase).targets.is_empty() {
        if action == Action::Confirm {
            let why = if phase == Phase::Grid {
                "no targets: check the grid plan (step 4)"
            } else {
                "identify first (step 6)"
            };
            app.say(Tone::Warn, why);
        }
        return;
    }
    // A validation commanded with another parameter set: Enter measures it again.
    if phase == Phase::Validation
        && action == Action::Confirm
        && app.stale.validate.is_some()
        && app.running.is_none()
        && !app.validate.is_editing()
        && !super::validate::restart_validation(app)
    {
        return;
    }
    if app.move_step_mut(phase).targets.is_empty() {
        return;
    }
    let s = app.move_step_mut(phase);
    let (editing, manual) = (s.is_editing(), s.manual.is_some());
    match action {
        Action::Up | Action::Down if !editing => {
            let s = app.move_step_mut(phase);
            s.cursor = move_cursor(s.cursor, s.targets.len(), &action);
        }
        Action::Confirm | Action::Input(_) | Action::DeleteChar | Action::Cancel if manual => {
            manual_pose(app, phase, action)
        }
        Action::Confirm => start_capture(
            app,
            |app| start_moves(app, phase),
            |app| {
                let s = app.move_step(phase);
                let q = s.targets[s.cursor].q;
                format!("command q = {q} and let the tracker append P, C1, C2, C3 to the watched file")
            },
        ),
        Action::Pause => pause(app, |app| start_moves(app, phase)),
        Action::Cancel => stop(app),
        Action::Skip => skip_target(app, phase),
        Action::Redo => redo_target(app, phase),
        Action::Undo => undo_move(app, phase),
        _ => {}
    }
}

fn skip_target(app: &mut App, phase: Phase) {
    let s = app.move_step_mut(phase);
    let i = s.cursor;
    if s.targets[i].obs.is_none() {
        s.targets[i].skipped = true;
        s.cursor = s.outstanding().first().copied().unwrap_or(i);
        app.say(Tone::Info, format!("skipped target {}", i + 1));
    }
}

/// Make the selected target outstanding again (its capture, if any, is withdrawn).
fn redo_target(app: &mut App, phase: Phase) {
    if !no_run_going(app, "redoing a target") {
        return;
    }
    let s = app.move_step_mut(phase);
    let i = s.cursor;
    let t = &mut s.targets[i];
    t.skipped = false;
    t.failed = None;
    if t.obs.is_some() || t.stamp.seq != 0 {
        let stamp = t.stamp;
        t.clear_measurement();
        s.order.retain(|&k| k != i);
        withdraw(app, stamp, |app| refresh_moves(app, phase));
    }
    app.say(Tone::Info, format!("target {} will be measured again (Enter)", i + 1));
}

/// Withdraw the last capture of the step.
fn undo_move(app: &mut App, phase: Phase) {
    if !no_run_going(app, "undoing") {
        return;
    }
    let s = app.move_step_mut(phase);
    let Some(i) = s.order.pop() else { return };
    let stamp = s.targets[i].stamp;
    s.targets[i].clear_measurement();
    s.cursor = i;
    withdraw(app, stamp, |app| refresh_moves(app, phase));
    app.say(Tone::Info, format!("withdrew target {}", i + 1));
}

pub fn start_moves(app: &mut App, phase: Phase) {
    let Some(bench) = app.bench.clone() else { return };
    if app.world_frame.is_none() {
        return app.say(Tone::Warn, "capture the world frame first (step 2): poses are measured in it");
    }
    let s = app.move_step_mut(phase);
    let items: Vec<(usize, Pose, Joints, Approach)> =
        s.outstanding().into_iter().map(|i| (i, s.targets[i].target, s.targets[i].q, s.targets[i].approach)).collect();
    if items.is_empty() {
        return app.say(Tone::Info, "every target is measured or skipped (r: redo one)");
    }
    let total = items.len();
    if app.bench_kind() == BenchKind::Galil
        && let Some(why) = refused_command(&app.nominal, &items)
    {
        return app.say(Tone::Bad, format!("{why}; nothing was sent to the controller"));
    }
    let template = app.template.unwrap_or_else(|| PlatformTemplate::from_params(&app.nominal));
    // A bench that pairs a tracker's rows checks each against where this model puts it.
    let points = app.assist.points();
    let model = app.world_frame.map(|world| {
        PointModel { params: app.nominal, world, template, home: None }.with_home(&points, app.assist_joints)
    });
    if let Ok(mut b) = bench.try_lock() {
        b.set_model(model);
    }
    push_job(app, JobKind::capturing(phase), total, Work::Moves { bench, phase, items });
    if let Some(words) = app.tracker_cost(total) {
        app.say(Tone::Info, format!("{total} stops: {words}"));
    }
}

/// The first target whose joints (or its pre-position's) may not be sent to a controller:
/// a number not finite, a target out of the nominal model's reach, a joint outside the
/// sliders' travel for its target. Every target is checked before the first move.
fn refused_command(nominal: &prrcal::model::Params, items: &[(usize, Pose, Joints, Approach)]) -> Option<String> {
    let checker = prrcal::model::workspace::Checker::new(nominal);
    items.iter().find_map(|(i, target, q, approach)| {
        let fault = checker.check_command(target, q).err().map(|f| (f, "")).or_else(|| {
            checker.check_command(target, &approach.pre_position(q)).err().map(|f| (f, " (its pre-position)"))
        });
        fault.map(|(f, pre)| format!("target {}{pre} of the plan is refused: {f}", i + 1))
    })
}

fn manual_pose(app: &mut App, phase: Phase, action: Action) {
    let s = app.move_step_mut(phase);
    let target = if s.targets[s.cursor].obs.is_none() && !s.targets[s.cursor].skipped {
        Some(s.cursor)
    } else {
        s.outstanding().first().copied()
    };
    let Some(i) = target else { return app.say(Tone::Info, "every target is measured or skipped") };
    s.cursor = i;
    let Some(form) = s.manual.as_mut() else { return };
    if let (_, Some(v)) = manual_entry(form, &action) {
        let t = &s.targets[i];
        let obs = GridObservation { target: t.target, q: t.q, measured: Pose::from_deg(v[0], v[1], v[2]) };
        record_move(app, phase, i, obs, Vec::new(), None, Vec::new());
    }
}

fn record_move(
    app: &mut App,
    phase: Phase,
    index: usize,
    obs: GridObservation,
    points: Vec<TrackerPoint>,
    pairing: Option<Box<PairingEvidence>>,
    stats: Vec<PointStats>,
) {
    let s = app.move_step_mut(phase);
    if index >= s.targets.len() || s.targets[index].obs.is_some() {
        return;
    }
    let at = Some(Timestamp::now());
    let t = s.targets[index].clone();
    let seq = record_capture(&mut app.record, phase, &t, &obs, &points, pairing.as_deref(), &stats, at);
    let s = app.move_step_mut(phase);
    let t = &mut s.targets[index];
    t.stamp = Stamp { seq, at };
    t.obs = Some(obs);
    t.err = Some(DeviationUm::of(&obs));
    t.points = points;
    t.pairing = pairing;
    t.stats = stats;
    t.failed = None;
    s.order.push(index);
    s.cursor = s.outstanding().first().copied().unwrap_or(index);
    refresh_moves(app, phase);
    save(app);
}

/// Record a move in the session's record, under its phase: what the tracker gave (the
/// raw points, or the pose typed), the joints as the bench read them, the command beside
/// them where it differs, and what proves the reading is this stop's.
#[allow(clippy::too_many_arguments)]
fn record_capture(
    record: &mut Session,
    phase: Phase,
    t: &MoveTarget,
    obs: &GridObservation,
    points: &[TrackerPoint],
    pairing: Option<&PairingEvidence>,
    stats: &[PointStats],
    at: Option<Timestamp>,
) -> u64 {
    let measured =
        if points.is_empty() { Measured::Pose(obs.measured.into()) } else { Measured::Points(points.to_vec()) };
    let commanded_mm = (obs.q != t.q).then_some(t.q.0);
    if phase == Phase::Iso9283 {
        let (pose, cycle) = t.iso.unwrap_or_default();
        let seq = record.record_iso(pose as u32 + 1, cycle as u32 + 1, t.approach, t.target, obs.q, measured, at);
        if let Some(c) = record.captures.iso9283.last_mut() {
            c.commanded_mm = commanded_mm;
            c.commanded_with = t.commanded_with.clone();
        }
        return seq;
    }
    let seq = if phase == Phase::Validation {
        record.record_validation(t.target, obs.q, measured, at)
    } else {
        record.record_grid(t.target, obs.q, measured, at)
    };
    let c = &mut record.captures;
    let last = if phase == Phase::Validation { c.validation.last_mut() } else { c.grid.last_mut() };
    if let Some(c) = last {
        c.commanded_mm = commanded_mm;
        c.commanded_with = t.commanded_with.clone();
        c.pairing = pairing.cloned();
        c.point_stats = stats.to_vec();
    }
    seq
}

/// `i` on step 7: run (or resume) the ISO 9283 test on a bench that moves the stage (the
/// simulated stage, a Galil controller: each stop approached through its pre-position).
pub fn start_iso(app: &mut App) {
    if app.running.is_some() {
        return app.say(Tone::Warn, "a run is going: wait for it (or p to pause)");
    }
    if !app.bench_runs_iso() {
        return app.say(
            Tone::Info,
            "the ISO 9283 test needs a bench that moves the stage (the simulated stage or a Galil controller); with \
             manual entry or a watched file, measure its stops at the bench (prrcal simulate --iso9283 shows the plan)",
        );
    }
    if !super::validate::prepare_iso(app) {
        return;
    }
    if app.iso.outstanding().is_empty() {
        return app.say(Tone::Info, "the ISO 9283 test is complete");
    }
    let cost = app.validate_results.iso_plan.cost_words(app.session.imperfections().seconds_per_move);
    let tracker = app.tracker_cost(app.iso.outstanding().len()).map_or(String::new(), |w| format!("; {w}"));
    app.say(Tone::Info, format!("running {cost} at the bench{tracker}"));
    start_moves(app, Phase::Iso9283);
}

/// Recompute the live map (and the validation results).
pub fn refresh_moves(app: &mut App, phase: Phase) {
    if phase == Phase::Iso9283 {
        super::validate::refresh_iso(app);
        if app.running.is_none() && app.identify.view.is_some() {
            let input = super::identify::replay_request(app);
            push_job(app, JobKind::Recompute, 1, Work::Recompute(input));
        }
    } else if phase == Phase::Validation {
        app.validate.map = Some(compute::move_map("|dp| after", &app.validate));
        refresh_validation(app);
        // A capture withdrawn or redone by hand (no run going): the session's validation
        // summary, and so the verdict, follow at once.
        if app.running.is_none() && app.identify.view.is_some() {
            let input = super::identify::replay_request(app);
            push_job(app, JobKind::Recompute, 1, Work::Recompute(input));
        }
    } else {
        app.moves.map = Some(compute::move_map("|dp| before", &app.moves));
    }
}

/// A target's platform points arrived: fit the pose and record it.
pub fn on_moved(
    app: &mut App,
    phase: Phase,
    index: usize,
    q: Joints,
    points: Vec<TrackerPoint>,
    pairing: Option<Box<PairingEvidence>>,
    stats: Vec<PointStats>,
) {
    let Some(world) = app.world_frame else {
        return fail_target(app, phase, index, "no world frame (step 2)".into());
    };
    let template = app.template.unwrap_or_else(|| PlatformTemplate::from_params(&app.nominal));
    let Some(target) = app.move_step_mut(phase).targets.get(index).map(|t| t.target) else { return };
    match compute::measured_pose(&points, &world, &template, &target) {
        Ok(measured) => record_move(app, phase, index, GridObservation { target, q, measured }, points, pairing, stats),
        Err(e) => fail_target(app, phase, index, prrcal::files::chain_text(&e)),
    }
}

pub fn fail_target(app: &mut App, phase: Phase, index: usize, error: String) {
    if let Some(t) = app.move_step_mut(phase).targets.get_mut(index) {
        t.failed = Some(error.clone());
    }
    app.say(Tone::Bad, format!("target {}: {error}", index + 1));
}

/// The grid moves from the checked plan, commanded with the nominal parameters (kept once
/// any is measured).
pub fn prepare_grid_moves(app: &mut App) {
    if app.moves.measured() > 0 {
        return;
    }
    let Some(v) = &app.plan.view else { return };
    let manual_entry = app.bench_kind() == BenchKind::Manual;
    app.moves = MoveStep::commanded(&v.commands(), "nominal", manual_entry);
    app.moves.map = Some(compute::move_map("|dp| before", &app.moves));
}
