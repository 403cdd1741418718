//! Resuming: a fresh App rebuilt from a session file's settings and raw captures, then
//! everything derived from them, as if the captures had just been made.

use super::assist::refresh_assist;
use super::moves::{prepare_grid_moves, refresh_moves};
use super::points::refresh_points;
use super::session::apply_session_settings;
use super::validate::{prepare_validation, refresh_validation};
use crate::tui::compute;
use crate::tui::session_file::{SessionFile, settings_session, to_session};
use crate::tui::state::{
    App, CheckItem, DeviationUm, ExportBasis, MoveTarget, Phase, RunConfig, STRIDE_WORDS, Stamp, Step, StepState, Tone,
    plan_fields,
};
use anyhow::Context;
use prrcal::measure::labels::WORLD_LABELS;
use prrcal::measure::{GridObservation, TrackerPoint};
use prrcal::model::{Joints, N_PARAMS, Pose, param_label};
use prrcal::session::derive::results_key;
use prrcal::session::schema::{IsoCapture, PlanChoice};
use prrcal::session::{Bench, Capture, Measured, PoseCapture, Session};
use std::path::Path;

/// Open a session file and rebuild the App from its raw captures. Nothing is written: the
/// file stays byte for byte as it was until something changes (or Ctrl-S).
pub fn resume(path: &Path, config: RunConfig) -> anyhow::Result<App> {
    let (file, session) = SessionFile::open(path)?;
    let migrated = file.migrated_from();
    let mut app = App::new(config, Box::new(file));
    from_session(&mut app, &session).with_context(|| format!("resuming {}", path.display()))?;
    if let Some(v) = migrated {
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        app.say(
            Tone::Info,
            format!(
                "resumed: {} captures; the file is schema version {v}: it is written as version {} at the first \
                 save (Ctrl-S or a capture), its text kept as {name}.v{v}",
                session.capture_count(),
                prrcal::session::VERSION
            ),
        );
    }
    Ok(app)
}

/// The simulated stage as it stood when the session stopped: every move and measurement the
/// captures record (withdrawn ones too), made again in their order. The stage's state (its
/// joints, its pose, the position of its noise streams) is a function of the calls made on it,
/// so the resumed session measures exactly what the uninterrupted one would have.
fn restore_stage(app: &App, session: &Session) {
    let Some(bench) = &app.bench else { return };
    if !matches!(session.bench, Bench::Simulated { .. }) {
        return;
    }
    let mut b = bench.lock().unwrap_or_else(|p| p.into_inner());
    prrcal::session::remake::remake_calls(&mut **b, session);
}

/// The identification of the file's captures, now (not as a job: the validation set is
/// commanded with its result, and a resume must not save).
fn identify_now(app: &mut App, session: &Session) {
    let method = app.identify.method;
    let input = crate::tui::state::ReplayRequest { session: session.clone(), method };
    match compute::identify(&input) {
        Ok((view, results)) => {
            app.identify.view = Some(view);
            app.identify.view_inputs = Some(compute::identify_inputs(app));
            app.identify.queued_inputs = app.identify.view_inputs;
            app.results = results;
            app.results_key = Some(results_key(session, Some(method)));
        }
        Err(e) => app.identify.error = Some(format!("{e:#}")),
    }
}

/// The plan step's settings from the session, each checked as the form checks a typed
/// value (an error names the file's field).
fn plan_of(app: &App, plan: &PlanChoice) -> anyhow::Result<PlanChoice> {
    let form = &app.plan.form;
    let check = |label: &str, name: &str, v: f64| {
        form.get(label).check_number(v).map_err(|why| anyhow::anyhow!("choices.plan.{name}: {why}"))
    };
    check(plan_fields::RADIUS, "radius_mm", plan.radius_mm)?;
    check(plan_fields::STEP, "step_mm", plan.step_mm)?;
    if plan.orientations_deg.is_empty() {
        anyhow::bail!("choices.plan.orientations_deg: empty; expected at least one number");
    }
    for &theta in &plan.orientations_deg {
        check(plan_fields::THETAS, "orientations_deg", theta)?;
    }
    if !(1..=STRIDE_WORDS.len()).contains(&(plan.validation_stride as usize)) {
        anyhow::bail!(
            "choices.plan.validation_stride: {}; expected 1 to {}",
            plan.validation_stride,
            STRIDE_WORDS.len()
        );
    }
    Ok(plan.clone())
}

/// Fill a fresh App from a session: settings, then captures in order, then everything
/// derived from them.
pub fn from_session(app: &mut App, session: &Session) -> anyhow::Result<()> {
    app.nominal = session.stage.params(Path::new("session stage"))?;
    // The record is the file's session: new captures are appended to it, nothing rebuilt.
    app.record = session.clone();
    take_settings(app, session)?;
    place_points(app, session);
    restore_stage(app, session);
    // Grid moves onto the plan's targets (a capture at a target the plan lacks is added).
    prepare_grid_moves(app);
    place_moves(app, Phase::Grid, &session.captures.grid);
    place_iso(app, &session.captures.iso9283);
    // Numbers are never reused, even where a file's `next_seq` lags its captures.
    let next = session.captures.next_seq.max(session.all_captures().iter().map(Capture::seq).max().unwrap_or(0) + 1);
    app.record.captures.next_seq = next;
    app.saved_seq = next;
    app.results = session.results.clone();
    app.results_key = (!session.results.pending).then(|| results_key(session, None));
    // What commanded the moves, for the screen (the replay tells it from the joints).
    if app.moves.commanded_with.is_empty() {
        app.moves.commanded_with = "nominal".into();
    }
    refresh_moves(app, Phase::Grid);
    // The identification is derived, not stored whole: computed again for the screens when
    // the session had one (a stored result, or validation moves commanded with one).
    let identified = app.results.identification.is_some() || !session.captures.validation.is_empty();
    if identified && app.moves.measured() > 0 {
        identify_now(app, session);
    }
    // The validation set the plan gives, commanded with that identification, and the moves
    // captured of it on their targets: the rest of it is offered, as if never stopped.
    if app.identify.view.is_some() {
        prepare_validation(app);
    }
    place_moves(app, Phase::Validation, &session.captures.validation);
    if let Some(v) = &app.results.validation {
        app.validate.commanded_with = v.commanded_with.clone();
    }
    app.validate.map = Some(compute::move_map("|dp| after", &app.validate));
    refresh_validation(app);
    super::validate::refresh_iso(app);
    app.plan.visited = app.moves.measured() > 0;
    app.plan.accepted = app.plan.visited;
    find_exports(app, session);
    // The stale marks and the verdict of what was placed (as `update` refreshes them).
    app.verdict = compute::verdict(app);
    app.stale = compute::staleness(app);
    app.step = opening_step(app, identified);
    app.dirty = false;
    app.on_disk = true;
    // The settings as the App made them of the file, to tell what the operator changes; and
    // the file as the App holds it, so that a save with nothing new writes nothing.
    app.settings_seen = Some(Box::new(settings_session(app)));
    app.written = Some(Box::new(to_session(app)));
    app.say(
        Tone::Good,
        format!(
            "resumed: {} captures; step {} {} is next",
            session.capture_count(),
            app.step.index() + 1,
            app.step.title()
        ),
    );
    // Rows the tracker appended while the workbench was closed: in the file before the step
    // reads it, so offered, not taken (read now, as the session's rows read from here on).
    if super::offered::offer_rows_in_file(app) > 0 {
        let words = super::offered::offered_words(app);
        app.say(Tone::Warn, words);
    }
    Ok(())
}

/// The file's settings and choices, as values (each checked as the form checks one typed),
/// shown in the forms; the bench built from them.
fn take_settings(app: &mut App, session: &Session) -> anyhow::Result<()> {
    let settings = app.session.settings_of(session).map_err(|why| anyhow::anyhow!("{why}"))?;
    if let Bench::Simulated { seed, .. } = &session.bench {
        app.config.seed = *seed;
    }
    app.session.show(settings);
    if let Some(m) = session.choices.method {
        app.identify.method = m;
    }
    for label in &session.choices.assist_params {
        if let Some(j) = (0..N_PARAMS).find(|&j| param_label(j) == *label) {
            app.identify.take_assist.insert(j);
        }
    }
    let plan = match &session.choices.plan {
        Some(plan) => plan_of(app, plan)?,
        // A session written by a tool without a plan step (`simulate --session`, `import`)
        // validated on every point of the interleaved lattice.
        None => PlanChoice { validation_stride: 1, ..app.plan.choice() },
    };
    app.plan.show(plan);
    if !apply_session_settings(app) {
        anyhow::bail!("{}", app.status.as_ref().map(|status| status.text.clone()).unwrap_or_default());
    }
    // The watched file is read on from the row the session stopped at: its rows before were
    // captured (or set aside) already; rows written since are offered, below.
    if let (Bench::TrackerFile { rows_read, .. } | Bench::Galil { rows_read, .. }, Some(w)) =
        (&session.bench, app.watch.as_mut())
    {
        w.lines = *rows_read as usize;
    }
    Ok(())
}

/// The W and assistant points and the assistant joints, into their checklists.
fn place_points(app: &mut App, session: &Session) {
    // Assistant and W points, into their checklists by label and round (an unexpected
    // label gets its own row: nothing in the file is dropped).
    for c in &session.captures.assist_points {
        let step = if WORLD_LABELS.contains(&c.point.label.as_str()) { &mut app.world } else { &mut app.assist };
        let r = c.round as usize;
        let i = match step.items.iter().position(|it| it.label == c.point.label && it.round == r && it.point.is_none())
        {
            Some(i) => i,
            None => {
                step.items.push(CheckItem {
                    label: c.point.label.clone(),
                    round: r,
                    point: None,
                    stamp: Stamp::default(),
                });
                step.items.len() - 1
            }
        };
        step.items[i].point = Some(c.point.clone());
        step.items[i].stamp = Stamp { seq: c.seq, at: c.at };
        step.order.push(i);
    }
    for step in [&mut app.world, &mut app.assist] {
        step.cursor = step.outstanding().first().copied().unwrap_or(0);
    }
    if let Some(j) = session.captures.assist_joints.first() {
        app.assist_joints = Some(Joints(j.q_mm));
        app.assist_joints_stamp = Stamp { seq: j.seq, at: j.at };
    }
    refresh_points(app, Phase::Assist);
    refresh_assist(app);
}

/// Where a session opens: the first step not done (the identification counts as done when
/// the file holds its result), the last when every step is. The resume offer lists each
/// session at this step.
pub fn opening_step(app: &App, identified: bool) -> Step {
    Step::ALL
        .into_iter()
        .find(|&st| {
            let done = app.step_state(st) == StepState::Done;
            !(done || (st == Step::Identify && identified))
        })
        .unwrap_or(Step::Export)
}

/// The export step of a session is done when the parameter file beside it holds the
/// session's chosen parameters (written from an earlier state it does not count): then the
/// files beside it are the step's, and a later change marks them stale.
fn find_exports(app: &mut App, session: &Session) {
    let Some(chosen) = session.results.chosen.as_ref().map(|t| t.params()) else { return };
    let csv = app.config.beside_session("params.csv");
    let Ok(written) = prrcal::export::params_file::load_params(&csv) else { return };
    if !compute::changed_params(&written, &chosen).is_empty() {
        return;
    }
    let files = [
        ("session", app.config.session_path.clone()),
        ("controller parameters", csv),
        ("stage file (RON)", app.config.beside_session("params.ron")),
        ("joint-command table (calibrated)", app.config.beside_session(super::export::CALIBRATED_JOINTS)),
        ("Galil motion program", app.config.beside_session("dmc")),
        ("Galil target arrays (QD downloads)", app.config.beside_session("arrays.qd")),
    ];
    // The verdict the parameter file's header says, its action (up to the first ": ").
    let verdict = std::fs::read_to_string(&files[1].1).ok().and_then(|t| {
        t.lines().take_while(|l| l.starts_with('#')).find_map(|l| {
            let rest = l.strip_prefix("# verdict: ")?;
            Some(rest.split_once(": ").map_or(rest, |(a, _)| a).to_string())
        })
    });
    app.export.written = files.into_iter().filter(|(_, p)| p.exists()).map(|(w, p)| (w.to_string(), p)).collect();
    app.export.based_on = Some(ExportBasis {
        inputs: Some(compute::identify_inputs(app)),
        chosen: Some(chosen),
        validation_seqs: compute::validation_seqs(app),
        verdict,
    });
}

/// What the resume offer says of a session file: the step it opens at and whether it is
/// finished (its export step done), from the same App the workbench would open.
pub fn open_state(path: &Path, session: &Session) -> anyhow::Result<(Step, StepState, bool)> {
    let config = RunConfig { session_path: path.to_path_buf(), move_delay: std::time::Duration::ZERO, seed: 1 };
    let mut app = App::new(config, Box::new(crate::tui::state::MemoryStore::default()));
    from_session(&mut app, session)?;
    let step = app.step;
    Ok((step, app.step_state(step), app.step_state(Step::Export) == StepState::Done))
}

/// The ISO 9283 stops captured, as targets of the test (its plan from the captures: the
/// stops not yet measured are added when the test is resumed with `i`).
fn place_iso(app: &mut App, caps: &[IsoCapture]) {
    if caps.is_empty() {
        return;
    }
    for c in caps {
        let target: Pose = c.target.into();
        let q = Joints(c.q_mm);
        let (measured, points) = measured_pose(app, &c.measured, &target);
        let mut t = MoveTarget::new(target, c.commanded_mm.map_or(q, Joints));
        t.commanded_with = c.commanded_with.clone();
        t.approach = c.approach;
        t.iso = Some((c.pose.saturating_sub(1) as usize, c.cycle.saturating_sub(1) as usize));
        t.points = points;
        t.stamp = Stamp { seq: c.seq, at: c.at };
        if let Some(m) = measured {
            let obs = GridObservation { target, q, measured: m };
            t.err = Some(DeviationUm::of(&obs));
            t.obs = Some(obs);
        }
        app.iso.targets.push(t);
        app.iso.order.push(app.iso.targets.len() - 1);
    }
    let poses = caps.iter().map(|c| c.pose as usize).max().unwrap_or(1).clamp(1, 5);
    let cycles = caps.iter().map(|c| c.cycle as usize).max().unwrap_or(2).max(2);
    let plan = &mut app.validate_results.iso_plan;
    plan.poses = poses.max(plan.poses.min(5));
    plan.cycles = cycles.max(plan.cycles);
}

/// A capture's measured pose (its platform points fitted in the App's frames, when it has
/// them) and its raw points.
fn measured_pose(app: &App, m: &Measured, target: &Pose) -> (Option<Pose>, Vec<TrackerPoint>) {
    match m {
        Measured::Pose(p) => (Some((*p).into()), Vec::new()),
        Measured::Points(pts) => {
            let m = match (app.world_frame, app.template) {
                (Some(w), Some(t)) => compute::measured_pose(pts, &w, &t, target).ok(),
                _ => None,
            };
            (m, pts.clone())
        }
        Measured::Pending => (None, Vec::new()),
    }
}

fn place_moves(app: &mut App, phase: Phase, caps: &[PoseCapture]) {
    for c in caps {
        let target: Pose = c.target.into();
        let q = Joints(c.q_mm);
        let (measured, points) = measured_pose(app, &c.measured, &target);
        let step = app.move_step_mut(phase);
        let close = |t: &MoveTarget| {
            let d = t.target.minus(&target);
            d.iter().all(|v| v.abs() < 1e-9) && t.obs.is_none()
        };
        let i = match step.targets.iter().position(close) {
            Some(i) => i,
            None => {
                step.targets.push(MoveTarget::new(target, q));
                step.targets.len() - 1
            }
        };
        let t = &mut step.targets[i];
        t.q = q;
        t.points = points;
        t.pairing = c.pairing.clone().map(Box::new);
        t.commanded_with = c.commanded_with.clone();
        t.stamp = Stamp { seq: c.seq, at: c.at };
        match measured {
            Some(m) => {
                let obs = GridObservation { target, q, measured: m };
                t.err = Some(DeviationUm::of(&obs));
                t.obs = Some(obs);
                step.order.push(i);
            }
            None => t.failed = Some("its platform points could not be fitted (world frame or template missing)".into()),
        }
        step.cursor = step.outstanding().first().copied().unwrap_or(0);
    }
}
