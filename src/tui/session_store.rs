//! The App and the session file (`crate::session`): the App holds every capture with its
//! number and time; each save writes the whole session atomically through the session
//! store, and resuming rebuilds the App from the file's raw captures.

use super::app::{App, CheckItem, MoveTarget, Phase, RunConfig, Stamp, WORLD_LABELS, plan_fields, session_fields};
use super::bench::BenchKind;
use super::store::Store;
use super::update;
use crate::export::params_file::StageFile;
use crate::measure::{GridObservation, TrackerPoint};
use crate::model::{Joints, Pose};
use crate::session::schema::{AssistJointsCapture, PlanChoice, Withdrawn};
use crate::session::{self, AssistPointCapture, Bench, Capture, Measured, PoseCapture, Session};
use anyhow::Context;
use std::path::{Path, PathBuf};

fn point_capture(it: &CheckItem) -> Option<AssistPointCapture> {
    Some(AssistPointCapture { seq: it.stamp.seq, at: it.stamp.at, round: it.round as u32, point: it.point.clone()? })
}

/// A target's capture: every target with a sequence number holds one (its raw points are
/// kept even when no pose could be fitted from them).
fn pose_capture(t: &MoveTarget) -> Option<PoseCapture> {
    if t.stamp.seq == 0 {
        return None;
    }
    let measured =
        if t.points.is_empty() { Measured::Pose(t.obs?.measured.into()) } else { Measured::Points(t.points.clone()) };
    let q = t.obs.map_or(t.q, |o| o.q);
    Some(PoseCapture { seq: t.stamp.seq, at: t.stamp.at, target: t.target.into(), q_mm: q.0, measured })
}

/// The capture an undo of this checklist item withdraws.
pub fn withdrawn_point(it: &CheckItem) -> Option<Withdrawn> {
    Some(Withdrawn { at: Some(session::Timestamp::now()), capture: Capture::AssistPoint(point_capture(it)?) })
}

/// The capture an undo or redo of this target withdraws.
pub fn withdrawn_move(phase: Phase, t: &MoveTarget) -> Option<Withdrawn> {
    let c = pose_capture(t)?;
    let capture = if phase == Phase::Validation { Capture::Validation(c) } else { Capture::Grid(c) };
    Some(Withdrawn { at: Some(session::Timestamp::now()), capture })
}

/// The session file's bench description of the App's settings.
fn bench_of(app: &App) -> Bench {
    let f = &app.session.form;
    match app.bench_kind() {
        BenchKind::Simulated => {
            Bench::Simulated { scenario: f.get(session_fields::SCENARIO).text.clone(), seed: app.config.seed }
        }
        BenchKind::Manual => Bench::Manual,
        BenchKind::Watched => Bench::TrackerFile { path: f.get(session_fields::WATCH).text.clone() },
    }
}

/// The whole session as the App holds it.
pub fn to_session(app: &App) -> Session {
    let f = &app.session.form;
    let mut s = Session::new(
        StageFile::from_params("nominal", &app.nominal),
        bench_of(app),
        f.get(session_fields::TRACKER).value().unwrap_or(10.0),
        &f.get(session_fields::OPERATOR).text,
        app.created,
    );
    let c = &mut s.captures;
    for step in [&app.world, &app.assist] {
        c.assist_points.extend(step.order.iter().filter_map(|&i| point_capture(&step.items[i])));
    }
    if let Some(q) = app.assist_joints {
        let st = app.assist_joints_stamp;
        // The stage stays parked at the assistant pose for every round.
        c.assist_joints.push(AssistJointsCapture { seq: st.seq, at: st.at, round: 1, q_mm: q.0 });
    }
    c.grid.extend(app.moves.targets.iter().filter_map(pose_capture));
    c.validation.extend(app.validate.targets.iter().filter_map(pose_capture));
    c.grid.sort_by_key(|p| p.seq);
    c.validation.sort_by_key(|p| p.seq);
    c.assist_points.sort_by_key(|p| p.seq);
    c.withdrawn = app.withdrawn.clone();
    c.next_seq = app.next_seq;
    s.choices.method = Some(super::derive::METHODS[app.identify.method].name().to_string());
    s.choices.assist_params = app.identify.take_assist.iter().map(|&j| crate::model::param_label(j)).collect();
    s.choices.plan = Some(update::plan_choice(app));
    s.results = app.results.clone();
    s
}

/// The session file behind the App.
pub struct SessionFile {
    path: PathBuf,
    store: Option<session::Store>,
}

impl SessionFile {
    /// A new session file at `path`, created at the first save (it must not exist).
    pub fn create(path: &Path) -> anyhow::Result<SessionFile> {
        if path.exists() {
            anyhow::bail!("{}: already exists; `prrcal tui {}` resumes it", path.display(), path.display());
        }
        Ok(SessionFile { path: path.to_path_buf(), store: None })
    }
}

impl Store for SessionFile {
    fn save(&mut self, app: &App) -> anyhow::Result<()> {
        let s = to_session(app);
        match &mut self.store {
            Some(st) => st.save(&s)?,
            None => self.store = Some(session::Store::create(&self.path, &s)?),
        }
        Ok(())
    }

    fn path(&self) -> Option<PathBuf> {
        Some(self.path.clone())
    }
}

/// Open a session file and rebuild the App from its raw captures.
pub fn resume(path: &Path, config: RunConfig) -> anyhow::Result<App> {
    let (store, s) = session::Store::open(path)?;
    let file = SessionFile { path: path.to_path_buf(), store: Some(store) };
    let mut app = App::new(config, Box::new(file));
    from_session(&mut app, &s).with_context(|| format!("resuming {}", path.display()))?;
    Ok(app)
}

fn set_choice(app: &mut App, label: &str, value: &str) {
    let form = &mut app.session.form;
    if let Some(f) = form.fields.iter_mut().find(|f| f.label == label)
        && let super::form::FieldKind::Choice { options, index } = &mut f.kind
        && let Some(i) = options.iter().position(|o| o == value)
    {
        *index = i;
        f.text = value.to_string();
    }
}

fn set_text(app: &mut App, label: &str, value: String) {
    if let Some(f) = app.session.form.fields.iter_mut().find(|f| f.label == label) {
        f.text = value;
    }
}

/// The plan step's settings from the session into its form, each checked as the form checks
/// a typed value.
fn set_plan(app: &mut App, plan: &PlanChoice) -> anyhow::Result<()> {
    let list = |v: &[f64]| v.iter().map(|x| format!("{x}")).collect::<Vec<_>>().join(",");
    let values = [
        (plan_fields::RADIUS, "radius_mm", format!("{}", plan.radius_mm)),
        (plan_fields::STEP, "step_mm", format!("{}", plan.step_mm)),
        (plan_fields::THETAS, "orientations_deg", list(&plan.orientations_deg)),
    ];
    for (label, name, text) in values {
        let field =
            app.plan.form.fields.iter_mut().find(|f| f.label == label).context("the plan form has the field")?;
        field.text = field.validate(&text).map_err(|why| anyhow::anyhow!("choices.plan.{name}: {why}"))?;
    }
    // The plan itself is derived from these by apply_session_settings.
    Ok(())
}

fn stamp(seq: u64, at: Option<session::Timestamp>) -> Stamp {
    Stamp { seq, at }
}

/// Fill a fresh App from a session: settings, then captures in order, then everything
/// derived from them.
pub fn from_session(app: &mut App, s: &Session) -> anyhow::Result<()> {
    use session_fields::*;
    app.nominal = s.stage.params(Path::new("session stage"))?;
    app.created = s.created;
    let rounds = s.captures.assist_points.iter().map(|p| p.round as usize).max().unwrap_or(4).max(1);
    set_text(app, TRACKER, format!("{}", s.tracker_sigma_um));
    set_text(app, OPERATOR, s.operator.clone());
    set_text(app, ROUNDS, format!("{rounds}"));
    match &s.bench {
        Bench::Simulated { scenario, seed } => {
            set_choice(app, BENCH, BenchKind::Simulated.name());
            set_choice(app, SCENARIO, scenario);
            app.config.seed = *seed;
        }
        Bench::Manual | Bench::Imported { .. } => set_choice(app, BENCH, BenchKind::Manual.name()),
        Bench::TrackerFile { path } => {
            set_choice(app, BENCH, BenchKind::Watched.name());
            set_text(app, WATCH, path.clone());
        }
    }
    if let Some(m) = &s.choices.method
        && let Some(i) = super::derive::METHODS.iter().position(|x| x.name() == m)
    {
        app.identify.method = i;
    }
    for label in &s.choices.assist_params {
        if let Some(j) = (0..crate::model::N_PARAMS).find(|&j| crate::model::param_label(j) == *label) {
            app.identify.take_assist.insert(j);
        }
    }
    if let Some(plan) = &s.choices.plan {
        set_plan(app, plan)?;
    }
    if !update::apply_session_settings(app) {
        anyhow::bail!("{}", app.status.as_ref().map(|s| s.text.clone()).unwrap_or_default());
    }
    // Assistant and W points, into their checklists by label and round (an unexpected
    // label gets its own row: nothing in the file is dropped).
    for c in &s.captures.assist_points {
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
        step.items[i].stamp = stamp(c.seq, c.at);
        step.order.push(i);
    }
    for step in [&mut app.world, &mut app.assist] {
        step.cursor = step.outstanding().first().copied().unwrap_or(0);
    }
    if let Some(j) = s.captures.assist_joints.first() {
        app.assist_joints = Some(Joints(j.q_mm));
        app.assist_joints_stamp = stamp(j.seq, j.at);
    }
    update::refresh_points(app, Phase::Assist);
    update::refresh_assist(app);
    // Grid moves onto the plan's targets (a capture at a target the plan lacks is added).
    update::prepare_grid_moves(app);
    place_moves(app, Phase::Grid, &s.captures.grid);
    place_moves(app, Phase::Validation, &s.captures.validation);
    app.withdrawn = s.captures.withdrawn.clone();
    app.next_seq = s.captures.next_seq.max(s.all_captures().iter().map(Capture::seq).max().unwrap_or(0) + 1);
    app.results = s.results.clone();
    update::refresh_moves(app, Phase::Grid);
    update::refresh_moves(app, Phase::Validation);
    // The identification is derived, not stored whole: run it again (off the UI thread)
    // for the screens; the resumed step counts it done when the file has its result.
    let identified = app.results.identification.is_some();
    if identified && app.moves.measured() > 0 {
        update::reidentify(app);
    }
    app.plan.visited = app.moves.measured() > 0;
    app.step = super::step::Step::ALL
        .into_iter()
        .find(|&st| {
            let done = app.step_state(st) == super::step::StepState::Done;
            !(done || (st == super::step::Step::Identify && identified))
        })
        .unwrap_or(super::step::Step::Export);
    app.dirty = false;
    app.say(super::app::Tone::Good, format!("resumed: {} captures", s.capture_count()));
    Ok(())
}

fn place_moves(app: &mut App, phase: Phase, caps: &[PoseCapture]) {
    let world = app.world_frame;
    let template = app.template;
    for c in caps {
        let target: Pose = c.target.into();
        let q = Joints(c.q_mm);
        let (measured, points): (Option<Pose>, Vec<TrackerPoint>) = match &c.measured {
            Measured::Pose(p) => (Some((*p).into()), Vec::new()),
            Measured::Points(pts) => {
                let m = match (world, template) {
                    (Some(w), Some(t)) => super::derive::measured_pose(pts, &w, &t, &target).ok(),
                    _ => None,
                };
                (m, pts.clone())
            }
        };
        let step = if phase == Phase::Validation { &mut app.validate } else { &mut app.moves };
        let close = |t: &MoveTarget| {
            let d = t.target.minus(&target);
            d.iter().all(|v| v.abs() < 1e-9) && t.obs.is_none()
        };
        let i = match step.targets.iter().position(close) {
            Some(i) => i,
            None => {
                step.targets.push(MoveTarget {
                    target,
                    q,
                    obs: None,
                    err: None,
                    skipped: false,
                    points: Vec::new(),
                    failed: None,
                    stamp: Stamp::default(),
                });
                step.targets.len() - 1
            }
        };
        let t = &mut step.targets[i];
        t.q = q;
        t.points = points;
        t.stamp = stamp(c.seq, c.at);
        match measured {
            Some(m) => {
                let obs = GridObservation { target, q, measured: m };
                t.err = Some(super::app::PoseErr::of(&obs));
                t.obs = Some(obs);
                step.order.push(i);
            }
            None => t.failed = Some("its platform points could not be fitted (world frame or template missing)".into()),
        }
        step.cursor = step.outstanding().first().copied().unwrap_or(0);
    }
}
