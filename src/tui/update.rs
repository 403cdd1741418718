//! `update(&mut App, Action)`: the only place the App changes. Side effects are a save
//! through the App's store (after every capture) and jobs pushed to `app.pending` for the
//! run loop (or a test) to start.

use super::action::Action;
use super::app::{App, MoveStep, MoveTarget, Phase, PointStep, Running, Tone, plan_fields, session_fields};
use super::bench::{BenchKind, BenchPort};
use super::derive::{self, IdentifyInput};
use super::form::{Field, Form, FormEvent};
use super::step::Step;
use super::view_model::ValidateView;
use super::worker::{Job, JobKind, Work, WorkerMsg};
use crate::export::galil::{GalilOptions, galil_program};
use crate::export::joints_table::joints_table_csv;
use crate::export::params_file::load_params;
use crate::measure::{GridObservation, TrackerPoint};
use crate::model::{Joints, Pose, home, inverse};
use crate::sim::{Bench, Scenario, SimStage, stream_seed};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

/// The simulated stage as the TUI's bench.
struct SimBench(SimStage);

impl BenchPort for SimBench {
    fn move_to(&mut self, q: &Joints, expected: &Pose) -> anyhow::Result<Joints> {
        Ok(self.0.move_to(q, expected)?)
    }

    fn measure(&mut self, label: &str) -> anyhow::Result<TrackerPoint> {
        Ok(self.0.measure(label)?)
    }
}

/// The simulated stage of a session: the same truth and tracker as `prrcal simulate`
/// with this scenario and seed.
pub fn simulated_stage(scenario: Scenario, seed: u64, tracker_um: f64) -> anyhow::Result<SimStage> {
    let truth = scenario.truth(stream_seed(seed, 100));
    Ok(SimStage::new(truth, stream_seed(seed, 101), tracker_um)?)
}

/// Apply one action.
pub fn update(app: &mut App, action: Action) {
    match action {
        Action::Tick => {
            if let Some(r) = &mut app.running {
                r.ticks += 1;
            }
            return;
        }
        Action::Worker(msg) => return on_worker(app, msg),
        Action::Watched(points) => return on_watched(app, points),
        Action::WatchError(e) => return app.say(Tone::Bad, e),
        _ => {}
    }
    if app.help {
        // Any key closes the overlay; Quit still quits.
        app.help = false;
        if action != Action::Quit {
            return;
        }
    }
    match action {
        Action::Help => app.help = true,
        Action::Save => save(app, true),
        Action::Quit => quit(app),
        Action::NextStep => go_to(app, app.step.next()),
        Action::PrevStep => go_to(app, app.step.prev()),
        Action::GoTo(s) => go_to(app, s),
        other => match app.step {
            Step::Session => session_step(app, other),
            Step::WorldFrame | Step::Assist => point_step(app, other),
            Step::Plan => plan_step(app, other),
            Step::Moves | Step::Validate => move_step(app, other),
            Step::Identify => identify_step(app, other),
            Step::Export => export_step(app, other),
        },
    }
}

fn save(app: &mut App, announce: bool) {
    let store = std::mem::replace(&mut app.store, Box::new(super::store::MemoryStore::default()));
    let mut store = store;
    let r = store.save(app);
    app.store = store;
    match r {
        Ok(()) => {
            app.dirty = false;
            if announce {
                let to = app.store.path().map(|p| format!(" to {}", p.display())).unwrap_or_default();
                app.say(Tone::Good, format!("saved{to}"));
            }
        }
        Err(e) => {
            app.dirty = true;
            app.say(Tone::Bad, format!("save failed: {e:#}"));
        }
    }
}

fn quit(app: &mut App) {
    if let Some(r) = &app.running {
        r.cancel.store(true, Ordering::Relaxed);
    }
    save(app, false);
    // A failed save keeps the TUI open so that nothing is lost without the operator knowing.
    if !app.dirty {
        app.quit = true;
    }
}

fn go_to(app: &mut App, step: Step) {
    if app.editing() {
        cancel_edit(app);
    }
    app.step = step;
    match step {
        Step::Moves => prepare_grid_moves(app),
        Step::Validate => prepare_validation(app),
        Step::Plan => {
            app.plan.visited = true;
            if app.plan.view.is_none() {
                refresh_plan(app);
            }
        }
        _ => {}
    }
}

fn cancel_edit(app: &mut App) {
    for f in [&mut app.session.form, &mut app.world.manual, &mut app.assist.manual, &mut app.plan.form] {
        f.cancel();
    }
    for m in [&mut app.moves.manual, &mut app.validate.manual].into_iter().flatten() {
        m.cancel();
    }
}

/// Form keys common to every form. Returns what the form did.
fn form_key(form: &mut Form, action: &Action) -> Option<FormEvent> {
    match action {
        Action::Up => form.up(),
        Action::Down => form.down(),
        Action::Left => return Some(form.cycle(-1)),
        Action::Right => return Some(form.cycle(1)),
        Action::Confirm => return Some(form.confirm()),
        Action::Cancel => form.cancel(),
        Action::Input(c) => form.input(*c),
        Action::DeleteChar => form.delete_char(),
        _ => return None,
    }
    Some(FormEvent::Unchanged)
}

// ---- Step 1: session ----------------------------------------------------------------

fn session_step(app: &mut App, action: Action) {
    if app.session.confirmed {
        if matches!(action, Action::Confirm) {
            app.say(Tone::Info, "the session has started; its settings are fixed (Tab: next step)");
        }
        return;
    }
    if form_key(&mut app.session.form, &action) == Some(FormEvent::Activated) {
        let on_start = app.session.form.fields[app.session.form.cursor].label == session_fields::START;
        if on_start {
            start_session(app);
        }
    }
}

/// Build the bench from the settings, save, and move on to the world frame.
pub fn start_session(app: &mut App) {
    if apply_session_settings(app) {
        save(app, false);
        app.step = Step::WorldFrame;
        let kind = app.bench_kind();
        app.say(Tone::Good, format!("session started on the {}", kind.name()));
    }
}

/// Build the bench and checklists from the settings (no save: resuming uses it before the
/// captures are back). False, with the reason on the status line, when a setting is bad.
pub fn apply_session_settings(app: &mut App) -> bool {
    use session_fields::*;
    let f = &app.session.form;
    let stage = f.get(STAGE).text.clone();
    if !stage.starts_with('(') && !stage.is_empty() {
        match load_params(std::path::Path::new(&stage)) {
            Ok(p) => app.nominal = p,
            Err(e) => {
                app.say(Tone::Bad, format!("stage file: {e}"));
                return false;
            }
        }
    }
    let rounds = f.get(ROUNDS).value().unwrap_or(4.0).round().max(1.0) as usize;
    let tracker_um = f.get(TRACKER).value().unwrap_or(10.0);
    let scenario = Scenario::ALL[f.get(SCENARIO).choice_index()];
    let kind = app.bench_kind();
    let watch = PathBuf::from(&f.get(WATCH).text);
    if app.world.captured() == 0 && app.assist.captured() == 0 {
        app.world = PointStep::new(&super::app::WORLD_LABELS, rounds);
        app.assist = PointStep::new(&super::app::ASSIST_LABELS, rounds);
    }
    match kind {
        BenchKind::Simulated => match simulated_stage(scenario, app.config.seed, tracker_um) {
            Ok(s) => app.bench = Some(Arc::new(Mutex::new(Box::new(SimBench(s))))),
            Err(e) => {
                app.say(Tone::Bad, format!("simulated stage: {e:#}"));
                return false;
            }
        },
        BenchKind::Manual => app.bench = None,
        BenchKind::Watched => {
            app.bench = None;
            app.watch = Some(super::app::WatchState { path: watch, offset: 0, lines: 0, columns: None });
        }
    }
    app.session.confirmed = true;
    refresh_plan(app);
    true
}

// ---- Steps 2 and 3: labelled points -------------------------------------------------

fn phase_of(step: Step) -> Phase {
    match step {
        Step::WorldFrame => Phase::World,
        Step::Assist => Phase::Assist,
        Step::Validate => Phase::Validation,
        _ => Phase::Grid,
    }
}

fn points_mut(app: &mut App, phase: Phase) -> &mut PointStep {
    if phase == Phase::World { &mut app.world } else { &mut app.assist }
}

fn job_kind(phase: Phase) -> JobKind {
    match phase {
        Phase::World => JobKind::WorldPoints,
        Phase::Assist => JobKind::AssistPoints,
        Phase::Grid => JobKind::GridMoves,
        Phase::Validation => JobKind::ValidationMoves,
    }
}

fn needs_session(app: &mut App) -> bool {
    if !app.session.confirmed {
        app.say(Tone::Warn, "start the session first (step 1)");
        return true;
    }
    false
}

fn point_step(app: &mut App, action: Action) {
    let phase = phase_of(app.step);
    let manual = app.bench_kind() == BenchKind::Manual;
    match action {
        Action::Up | Action::Down if !points_mut(app, phase).manual.is_editing() => {
            let s = points_mut(app, phase);
            let n = s.items.len();
            s.cursor = if action == Action::Up { s.cursor.saturating_sub(1) } else { (s.cursor + 1).min(n - 1) };
        }
        Action::Confirm | Action::Input(_) | Action::DeleteChar | Action::Cancel if manual => {
            if needs_session(app) {
                return;
            }
            manual_point(app, phase, action)
        }
        Action::Confirm => {
            if needs_session(app) || app.running.is_some() {
                return;
            }
            match app.bench_kind() {
                BenchKind::Simulated => start_points(app, phase),
                _ => {
                    let file = app.watch.as_ref().map(|w| w.path.display().to_string()).unwrap_or_default();
                    app.say(Tone::Info, format!("waiting for new rows in {file}"))
                }
            }
        }
        Action::Pause => pause(app, |app| start_points(app, phase)),
        Action::Cancel => stop_job(app),
        Action::Undo => {
            if app.running.is_some() {
                return app.say(Tone::Warn, "pause (p) before undoing");
            }
            let s = points_mut(app, phase);
            if let Some(i) = s.order.pop() {
                let label = s.items[i].label.clone();
                let round = s.items[i].round;
                let withdrawn = super::session_store::withdrawn_point(&s.items[i]);
                s.items[i].point = None;
                s.items[i].stamp = Default::default();
                s.cursor = i;
                app.withdrawn.extend(withdrawn);
                refresh_points(app, phase);
                save(app, false);
                app.say(Tone::Info, format!("withdrew {label} (round {round})"));
            }
        }
        _ => {}
    }
}

fn pause(app: &mut App, resume: impl FnOnce(&mut App)) {
    if let Some(r) = &app.running {
        r.cancel.store(true, Ordering::Relaxed);
        app.paused = true;
        app.say(Tone::Info, "pausing after the current measurement");
    } else if app.paused {
        app.paused = false;
        resume(app);
    }
}

fn stop_job(app: &mut App) {
    if let Some(r) = &app.running {
        r.cancel.store(true, Ordering::Relaxed);
        app.paused = true;
        app.say(Tone::Info, "stopping after the current measurement");
    }
}

fn start_points(app: &mut App, phase: Phase) {
    let Some(bench) = app.bench.clone() else { return };
    let s = points_mut(app, phase);
    let items: Vec<(usize, String)> = s.outstanding().into_iter().map(|i| (i, s.items[i].label.clone())).collect();
    if items.is_empty() {
        return app.say(Tone::Info, "every point of this step is captured (u: undo the last)");
    }
    // The assistant points are taken at home, commanded by nominal IK; the joint readings
    // there give d0.
    let park = if phase == Phase::Assist && app.assist_joints.is_none() {
        inverse(&app.nominal, &home()).ok().map(|q| (q, home()))
    } else {
        None
    };
    let total = items.len();
    push_job(app, job_kind(phase), total, Work::Points { bench, phase, items, park });
}

fn push_job(app: &mut App, kind: JobKind, total: usize, work: Work) {
    let cancel = Arc::new(AtomicBool::new(false));
    app.running = Some(Running { kind, done: 0, total, cancel: cancel.clone(), ticks: 0 });
    app.paused = false;
    app.pending.push(Job { kind, cancel, work, total });
}

fn manual_point(app: &mut App, phase: Phase, action: Action) {
    let s = points_mut(app, phase);
    let Some(target) =
        (if s.items[s.cursor].point.is_none() { Some(s.cursor) } else { s.outstanding().first().copied() })
    else {
        return app.say(Tone::Info, "every point of this step is captured");
    };
    s.cursor = target;
    let ev = form_key(&mut s.manual, &action);
    if let Some(FormEvent::Changed(i)) = ev {
        if i + 1 < s.manual.fields.len() {
            // Straight on to the next coordinate.
            s.manual.cursor = i + 1;
            s.manual.editing = Some(String::new());
        } else {
            let v: Vec<f64> = s.manual.fields.iter().filter_map(Field::value).collect();
            let label = s.items[target].label.clone();
            let point = TrackerPoint { label, x_mm: v[0], y_mm: v[1], z_mm: v[2] };
            s.manual.cursor = 0;
            record_point(app, phase, target, point);
        }
    }
    // Enter on a fresh form starts typing x at once.
    let s = points_mut(app, phase);
    if action == Action::Confirm && ev == Some(FormEvent::Unchanged) && s.manual.editing.as_deref() == Some("0") {
        s.manual.editing = Some(String::new());
    }
}

fn record_point(app: &mut App, phase: Phase, item: usize, point: TrackerPoint) {
    let s = points_mut(app, phase);
    if item >= s.items.len() || s.items[item].point.is_some() {
        return;
    }
    let stamp = app.stamp();
    let s = points_mut(app, phase);
    s.items[item].stamp = stamp;
    s.items[item].point = Some(point);
    s.order.push(item);
    s.cursor = s.outstanding().first().copied().unwrap_or(item);
    refresh_points(app, phase);
    save(app, false);
}

/// Recompute what the point steps show (and the frame and template they give).
pub fn refresh_points(app: &mut App, phase: Phase) {
    let (view, frame) = derive::world_view(&app.world);
    app.world_view = (app.world.captured() > 0).then_some(view);
    app.world_frame = frame;
    let pts = app.assist.points();
    app.template = app.world_frame.as_ref().and_then(|w| derive::platform_template(&pts, w));
    if phase == Phase::Assist || app.assist.captured() > 0 {
        refresh_assist(app);
    }
}

/// The assistant derivation on every point so far (measure::assist), live.
pub fn refresh_assist(app: &mut App) {
    use crate::measure::assist::{AssistInput, AssistOptions, assist};
    if app.assist.captured() == 0 {
        app.assist_view = None;
        app.assist_params = None;
        return;
    }
    let mut pts = app.world.points();
    pts.extend(app.assist.points());
    let opt = AssistOptions {
        nominal: app.nominal,
        tracker_sd_um: app.session.form.get(session_fields::TRACKER).value().unwrap_or(10.0),
        ..AssistOptions::default()
    };
    match assist(&AssistInput::from_points(&pts, app.assist_joints.into_iter().collect()), &opt) {
        Ok(r) => {
            app.assist_view = Some(derive::assist_view(&r));
            app.assist_params = Some(r.assist);
        }
        Err(e) => {
            app.assist_params = None;
            app.assist_view = Some(super::view_model::AssistView {
                rows: Vec::new(),
                internal_beta_deg: [None; 3],
                warnings: Vec::new(),
                notes: vec![format!("not derivable yet: {e}")],
            });
        }
    }
}

// ---- Step 4: the grid plan ----------------------------------------------------------

fn plan_step(app: &mut App, action: Action) {
    match action {
        Action::Export => export_joint_table(app),
        Action::Advise => {
            if app.running.is_some() {
                return app.say(Tone::Warn, "wait for the running job (or pause it)");
            }
            let f = &app.session.form;
            let input = derive::AdviseInput {
                plan: current_plan(app),
                nominal: app.nominal,
                scenario: Scenario::ALL[f.get(session_fields::SCENARIO).choice_index()],
                tracker_um: f.get(session_fields::TRACKER).value().unwrap_or(10.0),
                seed: app.config.seed,
                methods: app.plan.advice_methods.clone(),
            };
            push_job(app, JobKind::Advise, 1, Work::Advise(Box::new(input)));
        }
        a => {
            if let Some(FormEvent::Changed(_)) = form_key(&mut app.plan.form, &a) {
                refresh_plan(app);
            }
        }
    }
}

/// The plan step's settings (what the session saves as `choices.plan`).
pub fn plan_choice(app: &App) -> crate::session::schema::PlanChoice {
    let f = &app.plan.form;
    crate::session::schema::PlanChoice {
        radius_mm: f.get(plan_fields::RADIUS).value().unwrap_or(10.0),
        step_mm: f.get(plan_fields::STEP).value().unwrap_or(2.5),
        orientations_deg: f.get(plan_fields::THETAS).values(),
    }
}

/// The plan the step's settings describe.
fn current_plan(app: &App) -> crate::measure::grid_plan::GridPlan {
    let c = plan_choice(app);
    derive::grid_plan(c.radius_mm, c.step_mm, &c.orientations_deg)
}

/// Recheck the plan from its settings.
pub fn refresh_plan(app: &mut App) {
    let plan = current_plan(app);
    app.plan.view = Some(derive::plan_view(&plan, &app.nominal));
    app.plan.advice = None;
}

fn beside_session(app: &App, suffix: &str) -> PathBuf {
    let p = &app.config.session_path;
    let stem = p.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "session".into());
    p.with_file_name(format!("{stem}.{suffix}"))
}

fn export_joint_table(app: &mut App) {
    let Some(v) = &app.plan.view else { return };
    let path = beside_session(app, "joints.csv");
    match std::fs::write(&path, joints_table_csv(&v.moves)) {
        Ok(()) => {
            app.say(Tone::Good, format!("joint-command table written to {}", path.display()));
            app.plan.exported = Some(path);
        }
        Err(e) => app.say(Tone::Bad, format!("{}: {e}", path.display())),
    }
}

// ---- Steps 5 and 7: moves -----------------------------------------------------------

fn move_targets(plan: &[(Pose, Joints)]) -> Vec<MoveTarget> {
    plan.iter()
        .map(|(target, q)| MoveTarget {
            target: *target,
            q: *q,
            obs: None,
            err: None,
            skipped: false,
            points: Vec::new(),
            failed: None,
            stamp: Default::default(),
        })
        .collect()
}

pub fn prepare_grid_moves(app: &mut App) {
    if app.moves.measured() > 0 {
        return;
    }
    let Some(v) = &app.plan.view else { return };
    let cmds: Vec<(Pose, Joints)> =
        v.accepted.iter().filter_map(|&i| Some((v.targets[i].pose, v.targets[i].q?))).collect();
    app.moves = MoveStep { targets: move_targets(&cmds), commanded_with: "nominal".into(), ..MoveStep::default() };
    app.moves.manual = manual_pose_form(app.bench_kind());
    app.moves.map = Some(derive::move_map("|dp| before", &app.moves));
}

fn prepare_validation(app: &mut App) {
    if app.validate.measured() > 0 {
        return;
    }
    let Some(id) = &app.identify.view else {
        app.validate.targets.clear();
        return app.say(Tone::Warn, "identify first (step 6): the validation set is commanded with the result");
    };
    let chosen = id.chosen;
    let plan = current_plan(app).interleaved();
    let v = derive::plan_view(&plan, &chosen);
    let cmds: Vec<(Pose, Joints)> =
        v.accepted.iter().filter_map(|&i| Some((v.targets[i].pose, v.targets[i].q?))).collect();
    app.validate = MoveStep { targets: move_targets(&cmds), commanded_with: id.method.clone(), ..MoveStep::default() };
    app.validate.manual = manual_pose_form(app.bench_kind());
    app.validate.map = Some(derive::move_map("|dp| after", &app.validate));
}

fn manual_pose_form(kind: BenchKind) -> Option<Form> {
    (kind == BenchKind::Manual).then(|| {
        Form::new(vec![
            Field::number("x", 0.0, "mm", -100.0, 100.0),
            Field::number("y", 0.0, "mm", -100.0, 100.0),
            Field::number("theta", 60.0, "deg", -360.0, 360.0),
        ])
    })
}

fn moves_mut(app: &mut App, phase: Phase) -> &mut MoveStep {
    if phase == Phase::Validation { &mut app.validate } else { &mut app.moves }
}

fn move_step(app: &mut App, action: Action) {
    let phase = phase_of(app.step);
    if moves_mut(app, phase).targets.is_empty() {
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
    let editing = moves_mut(app, phase).manual.as_ref().is_some_and(Form::is_editing);
    match action {
        Action::Up | Action::Down if !editing => {
            let s = moves_mut(app, phase);
            let n = s.targets.len();
            s.cursor = if action == Action::Up { s.cursor.saturating_sub(1) } else { (s.cursor + 1).min(n - 1) };
        }
        Action::Confirm | Action::Input(_) | Action::DeleteChar | Action::Cancel
            if moves_mut(app, phase).manual.is_some() =>
        {
            manual_pose(app, phase, action)
        }
        Action::Confirm => {
            if needs_session(app) || app.running.is_some() {
                return;
            }
            match app.bench_kind() {
                BenchKind::Simulated => start_moves(app, phase),
                _ => {
                    let s = moves_mut(app, phase);
                    let t = s.targets[s.cursor].clone();
                    app.say(
                        Tone::Info,
                        format!("command q = {} and let the tracker append P, C1, C2, C3 to the watched file", t.q),
                    )
                }
            }
        }
        Action::Pause => pause(app, |app| start_moves(app, phase)),
        Action::Cancel => stop_job(app),
        Action::Skip => {
            let s = moves_mut(app, phase);
            let i = s.cursor;
            if s.targets[i].obs.is_none() {
                s.targets[i].skipped = true;
                s.cursor = s.outstanding().first().copied().unwrap_or(i);
                app.say(Tone::Info, format!("skipped target {}", i + 1));
            }
        }
        Action::Redo => {
            if app.running.is_some() {
                return app.say(Tone::Warn, "pause (p) before redoing a target");
            }
            let s = moves_mut(app, phase);
            let i = s.cursor;
            s.targets[i].skipped = false;
            s.targets[i].failed = None;
            let withdrawn = super::session_store::withdrawn_move(phase, &s.targets[i]);
            if s.targets[i].obs.take().is_some() || s.targets[i].stamp.seq != 0 {
                s.targets[i].stamp = Default::default();
                s.targets[i].err = None;
                s.order.retain(|&k| k != i);
                s.targets[i].points.clear();
                app.withdrawn.extend(withdrawn);
                refresh_moves(app, phase);
                save(app, false);
            }
            app.say(Tone::Info, format!("target {} will be measured again (Enter)", i + 1));
        }
        Action::Undo => {
            if app.running.is_some() {
                return app.say(Tone::Warn, "pause (p) before undoing");
            }
            let s = moves_mut(app, phase);
            if let Some(i) = s.order.pop() {
                let withdrawn = super::session_store::withdrawn_move(phase, &s.targets[i]);
                s.targets[i].stamp = Default::default();
                s.targets[i].obs = None;
                s.targets[i].err = None;
                s.targets[i].points.clear();
                s.cursor = i;
                app.withdrawn.extend(withdrawn);
                refresh_moves(app, phase);
                save(app, false);
                app.say(Tone::Info, format!("withdrew target {}", i + 1));
            }
        }
        _ => {}
    }
}

fn start_moves(app: &mut App, phase: Phase) {
    let Some(bench) = app.bench.clone() else { return };
    if app.world_frame.is_none() {
        return app.say(Tone::Warn, "capture the world frame first (step 2): poses are measured in it");
    }
    let s = moves_mut(app, phase);
    let items: Vec<(usize, Pose, Joints)> =
        s.outstanding().into_iter().map(|i| (i, s.targets[i].target, s.targets[i].q)).collect();
    if items.is_empty() {
        return app.say(Tone::Info, "every target is measured or skipped (r: redo one)");
    }
    let total = items.len();
    push_job(app, job_kind(phase), total, Work::Moves { bench, phase, items });
}

fn manual_pose(app: &mut App, phase: Phase, action: Action) {
    let s = moves_mut(app, phase);
    let target = if s.targets[s.cursor].obs.is_none() && !s.targets[s.cursor].skipped {
        Some(s.cursor)
    } else {
        s.outstanding().first().copied()
    };
    let Some(i) = target else { return app.say(Tone::Info, "every target is measured or skipped") };
    s.cursor = i;
    let Some(form) = s.manual.as_mut() else { return };
    if let Some(FormEvent::Changed(k)) = form_key(form, &action) {
        if k + 1 < form.fields.len() {
            form.cursor = k + 1;
            form.editing = Some(String::new());
        } else {
            let v: Vec<f64> = form.fields.iter().filter_map(Field::value).collect();
            form.cursor = 0;
            let t = &s.targets[i];
            let obs = GridObservation { target: t.target, q: t.q, measured: Pose::from_deg(v[0], v[1], v[2]) };
            record_move(app, phase, i, obs, Vec::new());
        }
    }
}

fn record_move(app: &mut App, phase: Phase, index: usize, obs: GridObservation, points: Vec<TrackerPoint>) {
    let s = moves_mut(app, phase);
    if index >= s.targets.len() || s.targets[index].obs.is_some() {
        return;
    }
    let stamp = app.stamp();
    let s = moves_mut(app, phase);
    s.targets[index].stamp = stamp;
    s.targets[index].obs = Some(obs);
    s.targets[index].err = Some(super::app::PoseErr::of(&obs));
    s.targets[index].points = points;
    s.targets[index].failed = None;
    s.order.push(index);
    s.cursor = s.outstanding().first().copied().unwrap_or(index);
    refresh_moves(app, phase);
    save(app, false);
}

/// Recompute the live map (and the validation results).
pub fn refresh_moves(app: &mut App, phase: Phase) {
    if phase == Phase::Validation {
        app.validate.map = Some(derive::move_map("|dp| after", &app.validate));
        refresh_validation(app);
    } else {
        app.moves.map = Some(derive::move_map("|dp| before", &app.moves));
    }
}

fn refresh_validation(app: &mut App) {
    let after_obs = app.validate.observations();
    let Some(after) = derive::err_stats(&after_obs) else {
        app.validate_results.view = None;
        return;
    };
    let before_obs = app.moves.observations();
    app.validate_results.view = Some(ValidateView {
        before: derive::err_stats(&before_obs),
        after,
        predicted_rms_um: app.identify.view.as_ref().and_then(|v| v.predicted_rms_um),
        predicted_measured_rms_um: app.results.validation.as_ref().and_then(|v| v.predicted_dp_rms_um),
        map_before: app.moves.map.clone(),
        map_after: derive::move_map("|dp| after", &app.validate),
        curve_before_bars: derive::bars(&before_obs),
        curve_after_bars: derive::bars(&after_obs),
        curve_max: derive::bars(&before_obs).into_iter().chain(derive::bars(&after_obs)).max().unwrap_or(1).max(1),
    });
}

/// A target's platform points arrived: fit the pose and record it.
fn on_moved(app: &mut App, phase: Phase, index: usize, q: Joints, points: Vec<TrackerPoint>) {
    let Some(world) = app.world_frame else {
        return fail_target(app, phase, index, "no world frame (step 2)".into());
    };
    let template =
        app.template.unwrap_or_else(|| crate::measure::platform_fit::PlatformTemplate::from_params(&app.nominal));
    let Some(target) = moves_mut(app, phase).targets.get(index).map(|t| t.target) else { return };
    match derive::measured_pose(&points, &world, &template, &target) {
        Ok(measured) => record_move(app, phase, index, GridObservation { target, q, measured }, points),
        Err(e) => fail_target(app, phase, index, format!("{e:#}")),
    }
}

fn fail_target(app: &mut App, phase: Phase, index: usize, error: String) {
    if let Some(t) = moves_mut(app, phase).targets.get_mut(index) {
        t.failed = Some(error.clone());
    }
    app.say(Tone::Bad, format!("target {}: {error}", index + 1));
}

// ---- Step 6: identify ---------------------------------------------------------------

fn identify_step(app: &mut App, action: Action) {
    let n = derive::METHODS.len();
    match action {
        Action::Left => app.identify.method = (app.identify.method + n - 1) % n,
        Action::Right => app.identify.method = (app.identify.method + 1) % n,
        Action::Up => app.identify.cursor = app.identify.cursor.saturating_sub(1),
        Action::Down => app.identify.cursor = (app.identify.cursor + 1).min(crate::model::N_PARAMS - 1),
        Action::Assist => {
            let j = app.identify.cursor;
            let label = crate::model::param_label(j);
            if !app.identify.take_assist.remove(&j) {
                app.identify.take_assist.insert(j);
                app.say(Tone::Info, format!("{label} takes the assistant value (re-identifying)"));
            } else {
                app.say(Tone::Info, format!("{label} takes the identified value (re-identifying)"));
            }
            save(app, false);
            if app.identify.view.is_some() && app.running.is_none() {
                reidentify(app);
            }
        }
        Action::Confirm => {
            if app.running.is_some() {
                return;
            }
            if app.moves.measured() == 0 {
                return app.say(Tone::Warn, "no grid moves yet (step 5)");
            }
            let input = IdentifyInput {
                session: super::session_store::to_session(app),
                method: derive::METHODS[app.identify.method],
            };
            app.identify.error = None;
            push_job(app, JobKind::Identify, 1, Work::Identify(Box::new(input)));
        }
        _ => {}
    }
}

/// Run the chosen method again on the captures (a resumed session's screens).
pub fn reidentify(app: &mut App) {
    let input =
        IdentifyInput { session: super::session_store::to_session(app), method: derive::METHODS[app.identify.method] };
    push_job(app, JobKind::Identify, 1, Work::Identify(Box::new(input)));
}

// ---- Step 8: save and export --------------------------------------------------------

fn export_step(app: &mut App, action: Action) {
    match action {
        Action::Up => app.export.cursor = app.export.cursor.saturating_sub(1),
        Action::Down => app.export.cursor = (app.export.cursor + 1).min(2),
        Action::Confirm | Action::Export => export_all(app),
        _ => {}
    }
}

fn export_all(app: &mut App) {
    app.export.written.clear();
    app.export.error = None;
    save(app, false);
    if app.dirty {
        app.export.error = Some("the session could not be saved".into());
        return;
    }
    let session = app.store.path().unwrap_or_else(|| app.config.session_path.clone());
    app.export.written.push(("session".into(), session));
    let Some(id) = app.identify.view.clone() else {
        app.export.error = Some("nothing identified yet (step 6): only the session was saved".into());
        return;
    };
    let params = beside_session(app, "params.csv");
    if let Err(e) = crate::export::params_file::save_params(&params, "calibrated", &id.chosen) {
        app.export.error = Some(e.to_string());
        return;
    }
    app.export.written.push(("controller parameters".into(), params));
    let ron = beside_session(app, "params.ron");
    if let Err(e) = crate::export::params_file::save_params(&ron, "calibrated", &id.chosen) {
        app.export.error = Some(e.to_string());
        return;
    }
    app.export.written.push(("stage file (RON)".into(), ron));
    let v = derive::plan_view(&current_plan(app), &id.chosen);
    let joints = beside_session(app, "joints.csv");
    match std::fs::write(&joints, joints_table_csv(&v.moves)) {
        Ok(()) => app.export.written.push(("joint-command table (calibrated)".into(), joints)),
        Err(e) => app.export.error = Some(format!("{}: {e}", joints.display())),
    }
    let dmc = beside_session(app, "dmc");
    match galil_program(&v.moves, &GalilOptions::default()) {
        Ok(text) => match std::fs::write(&dmc, text) {
            Ok(()) => app.export.written.push(("Galil motion program".into(), dmc)),
            Err(e) => app.export.error = Some(format!("{}: {e}", dmc.display())),
        },
        Err(e) => app.export.error = Some(format!("Galil program: {e}")),
    }
    app.say(Tone::Good, "saved and exported");
}

// ---- Messages -----------------------------------------------------------------------

fn on_worker(app: &mut App, msg: WorkerMsg) {
    let progress = |app: &mut App| {
        if let Some(r) = &mut app.running {
            r.done += 1;
        }
    };
    match msg {
        WorkerMsg::Point { phase, item, point } => {
            progress(app);
            record_point(app, phase, item, point);
        }
        WorkerMsg::AssistJoints { q } => {
            app.assist_joints_stamp = app.stamp();
            app.assist_joints = Some(q);
            refresh_assist(app);
            save(app, false);
        }
        WorkerMsg::Moved { phase, index, q, points } => {
            progress(app);
            on_moved(app, phase, index, q, points);
        }
        WorkerMsg::Failed { phase, item, error } => {
            progress(app);
            if matches!(phase, Phase::Grid | Phase::Validation) {
                fail_target(app, phase, item, error);
            } else {
                app.say(Tone::Bad, error);
            }
        }
        WorkerMsg::Identified(r) => match r {
            Ok(v) => {
                let (v, results) = *v;
                app.identify.view = Some(v);
                app.results = results;
                app.identify.error = None;
                save(app, false);
                // A new result invalidates a validation commanded with the old one.
                if app.validate.measured() == 0 {
                    app.validate.targets.clear();
                }
            }
            Err(e) => app.identify.error = Some(e),
        },
        WorkerMsg::Advised(r) => match r {
            Ok(a) => app.plan.advice = Some(a),
            Err(e) => app.say(Tone::Bad, format!("plan advisor: {e}")),
        },
        WorkerMsg::Recomputed(r) => match r {
            Ok(results) => {
                app.results = *results;
                refresh_validation(app);
                save(app, false);
            }
            Err(e) => app.say(Tone::Bad, format!("recomputing the results: {e}")),
        },
        WorkerMsg::Finished { kind, cancelled } => {
            app.running = None;
            if !cancelled {
                app.paused = false;
                app.say(Tone::Good, format!("done {}", kind.name()));
                if kind == JobKind::ValidationMoves && app.identify.view.is_some() {
                    // The session's validation summary, as replay computes it.
                    let input = IdentifyInput {
                        session: super::session_store::to_session(app),
                        method: derive::METHODS[app.identify.method],
                    };
                    push_job(app, JobKind::Recompute, 1, Work::Recompute(Box::new(input)));
                }
            } else {
                app.say(Tone::Info, format!("paused {} (p: resume)", kind.name()));
            }
        }
        WorkerMsg::Panicked { kind, message } => {
            app.running = None;
            app.fatal = Some(format!("the worker {} panicked: {message}", kind.name()));
            save(app, false);
            app.quit = true;
        }
    }
}

/// Rows appended to the watched tracker file: each goes to the current step.
fn on_watched(app: &mut App, points: Vec<TrackerPoint>) {
    for p in points {
        match app.step {
            Step::WorldFrame | Step::Assist => {
                let phase = phase_of(app.step);
                let s = points_mut(app, phase);
                match s.outstanding().into_iter().find(|&i| s.items[i].label == p.label) {
                    Some(i) => record_point(app, phase, i, p),
                    None => {
                        app.say(Tone::Warn, format!("row `{}` is not outstanding in this step: kept aside", p.label))
                    }
                }
            }
            Step::Moves | Step::Validate => {
                let phase = phase_of(app.step);
                if !super::worker::PLATFORM_LABELS.contains(&p.label.as_str()) {
                    app.say(Tone::Warn, format!("row `{}` is not a platform point (P, C1..C3): kept aside", p.label));
                    continue;
                }
                app.watch_pending.retain(|q| q.label != p.label);
                app.watch_pending.push(p);
                if app.watch_pending.len() == super::worker::PLATFORM_LABELS.len() {
                    let pts = std::mem::take(&mut app.watch_pending);
                    let s = moves_mut(app, phase);
                    let Some(i) = (if s.targets[s.cursor].obs.is_none() {
                        Some(s.cursor)
                    } else {
                        s.outstanding().first().copied()
                    }) else {
                        continue;
                    };
                    let q = s.targets[i].q;
                    on_moved(app, phase, i, q, pts);
                }
            }
            _ => app.say(Tone::Warn, format!("row `{}` arrived outside a capture step: kept aside", p.label)),
        }
    }
}
