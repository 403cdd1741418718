//! The App: plain state, one struct per step. Views read it; only `update` changes it.

use super::bench::{BenchKind, SharedBench};
use super::form::{Field, Form};
use super::keys::Mode;
use super::step::{Step, StepState};
use super::store::Store;
use super::view_model::{AssistView, HeatMap, IdentifyView, PlanView, ValidateView, WorldView};
use super::worker::{Job, JobKind};
use crate::measure::platform_fit::PlatformTemplate;
use crate::measure::world_frame::WorldFrame;
use crate::measure::{AssistParams, GridObservation, TrackerPoint};
use crate::model::{Joints, Params, Pose};
use crate::session::schema::Withdrawn;
use crate::session::{Results, Timestamp};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

/// How the TUI is started (what `prrcal` with no arguments or `prrcal tui FILE` chose).
#[derive(Debug, Clone)]
pub struct RunConfig {
    /// Where the session is saved (and exports go beside it).
    pub session_path: PathBuf,
    /// The simulated stage's visible delay per move or measurement.
    pub move_delay: Duration,
    /// Seed of the simulated stage (hidden errors, tracker frame, noise).
    pub seed: u64,
}

/// The world-frame labels.
pub const WORLD_LABELS: [&str; 3] = ["W_cso", "W_csx", "W_csy"];

/// The assistant-point labels the checklist asks for (model.md).
pub const ASSIST_LABELS: [&str; 13] =
    ["X_L", "X_R", "Y_L", "Y_R", "Z_L", "Z_R", "B1", "B2", "B3", "C1", "C2", "C3", "P"];

/// Which capture phase a point or move belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Phase {
    World,
    Assist,
    Grid,
    Validation,
}

/// A status line message.
#[derive(Debug, Clone, PartialEq)]
pub struct Status {
    pub text: String,
    pub tone: Tone,
}

/// The meaning of a message or value (mapped to colours by the Theme).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tone {
    Info,
    Good,
    Warn,
    Bad,
}

/// Step 1: the session's settings.
#[derive(Debug, Clone)]
pub struct SessionStep {
    pub form: Form,
    /// Confirmed: the bench is built and captures may start.
    pub confirmed: bool,
}

pub mod session_fields {
    pub const STAGE: &str = "stage file";
    pub const BENCH: &str = "bench";
    pub const SCENARIO: &str = "scenario";
    pub const WATCH: &str = "tracker file";
    pub const TRACKER: &str = "tracker precision";
    pub const ROUNDS: &str = "rounds";
    pub const OPERATOR: &str = "operator";
    pub const START: &str = ">>";
}

/// When a capture was made and its number in the session (0: not captured).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Stamp {
    pub seq: u64,
    pub at: Option<Timestamp>,
}

/// One checklist entry: a label in a round.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckItem {
    pub label: String,
    /// 1-based round.
    pub round: usize,
    pub point: Option<TrackerPoint>,
    pub stamp: Stamp,
}

/// Steps 2 and 3: a checklist of labels x rounds.
#[derive(Debug, Clone)]
pub struct PointStep {
    pub items: Vec<CheckItem>,
    /// Items in the order they were captured (undo takes the last).
    pub order: Vec<usize>,
    /// Selected item (manual entry writes into it).
    pub cursor: usize,
    /// Manual entry of x, y, z.
    pub manual: Form,
}

impl PointStep {
    pub fn new(labels: &[&str], rounds: usize) -> PointStep {
        let items = (1..=rounds)
            .flat_map(|r| {
                labels.iter().map(move |l| CheckItem {
                    label: l.to_string(),
                    round: r,
                    point: None,
                    stamp: Stamp::default(),
                })
            })
            .collect();
        PointStep {
            items,
            order: Vec::new(),
            cursor: 0,
            manual: Form::new(vec![
                Field::number("x", 0.0, "mm", -1e7, 1e7),
                Field::number("y", 0.0, "mm", -1e7, 1e7),
                Field::number("z", 0.0, "mm", -1e7, 1e7),
            ]),
        }
    }

    pub fn captured(&self) -> usize {
        self.order.len()
    }

    /// Items still to capture, in checklist order.
    pub fn outstanding(&self) -> Vec<usize> {
        (0..self.items.len()).filter(|&i| self.items[i].point.is_none()).collect()
    }

    pub fn complete(&self) -> bool {
        !self.items.is_empty() && self.order.len() == self.items.len()
    }

    /// Every captured point, in capture order.
    pub fn points(&self) -> Vec<TrackerPoint> {
        self.order.iter().filter_map(|&i| self.items[i].point.clone()).collect()
    }
}

/// Step 4: the plan settings and the checked plan.
#[derive(Debug, Clone)]
pub struct PlanStep {
    pub form: Form,
    pub view: Option<PlanView>,
    /// Where the joint-command table was written.
    pub exported: Option<PathBuf>,
    /// The operator has looked at the plan (it is checked before, but not "done").
    pub visited: bool,
    /// The plan advisor's figures for the current settings (cleared when they change).
    pub advice: Option<Vec<super::derive::Advice>>,
    /// The methods the advisor compares.
    pub advice_methods: Vec<crate::identify::Method>,
}

pub mod plan_fields {
    pub const RADIUS: &str = "radius";
    pub const STEP: &str = "step";
    pub const THETAS: &str = "orientations";
}

/// One target of a move step.
#[derive(Debug, Clone, PartialEq)]
pub struct MoveTarget {
    pub target: Pose,
    /// The joints commanded.
    pub q: Joints,
    pub obs: Option<GridObservation>,
    pub skipped: bool,
    /// The error in display units (computed when the pose is recorded).
    pub err: Option<PoseErr>,
    /// The raw platform points measured there (tracker frame), or empty for a typed pose.
    pub points: Vec<TrackerPoint>,
    /// Why the last attempt failed, if it did.
    pub failed: Option<String>,
    pub stamp: Stamp,
}

/// A pose error in the units people read.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseErr {
    pub dx_um: f64,
    pub dy_um: f64,
    pub dtheta_arcsec: f64,
    pub dp_um: f64,
}

impl PoseErr {
    pub fn of(o: &GridObservation) -> PoseErr {
        let e = o.error();
        PoseErr {
            dx_um: e[0] * 1e3,
            dy_um: e[1] * 1e3,
            dtheta_arcsec: e[2].to_degrees() * 3600.0,
            dp_um: e[0].hypot(e[1]) * 1e3,
        }
    }
}

/// Steps 5 and 7: move to each target, measure, record.
#[derive(Debug, Clone, Default)]
pub struct MoveStep {
    pub targets: Vec<MoveTarget>,
    pub order: Vec<usize>,
    /// The current target (the next one to measure, or the selected one).
    pub cursor: usize,
    /// Manual entry of the measured pose.
    pub manual: Option<Form>,
    /// |dp| over the grid, refreshed after each capture.
    pub map: Option<HeatMap>,
    /// The parameter set the joints were commanded with (label for the screen).
    pub commanded_with: String,
}

impl MoveStep {
    pub fn measured(&self) -> usize {
        self.order.len()
    }

    pub fn skipped(&self) -> usize {
        self.targets.iter().filter(|t| t.skipped).count()
    }

    /// Targets still to measure (not measured, not skipped), in plan order.
    pub fn outstanding(&self) -> Vec<usize> {
        (0..self.targets.len()).filter(|&i| self.targets[i].obs.is_none() && !self.targets[i].skipped).collect()
    }

    pub fn complete(&self) -> bool {
        !self.targets.is_empty() && self.outstanding().is_empty() && self.measured() > 0
    }

    /// Share of the targets measured or skipped, 0..1.
    pub fn progress(&self) -> f64 {
        if self.targets.is_empty() {
            0.0
        } else {
            ((self.measured() + self.skipped()) as f64 / self.targets.len() as f64).clamp(0.0, 1.0)
        }
    }

    pub fn observations(&self) -> Vec<GridObservation> {
        self.order.iter().filter_map(|&i| self.targets[i].obs).collect()
    }
}

/// Step 6.
#[derive(Debug, Clone, Default)]
pub struct IdentifyStep {
    /// Index into the method list.
    pub method: usize,
    pub view: Option<IdentifyView>,
    pub error: Option<String>,
    /// The selected row of the parameter table (a parameter index, 0..21).
    pub cursor: usize,
    /// Parameters the operator takes from the assistant measurement instead of the
    /// identification (the session's `choices.assist_params`).
    pub take_assist: std::collections::BTreeSet<usize>,
}

/// Step 7's results (the captures are in `App::validate`).
#[derive(Debug, Clone, Default)]
pub struct ValidateResults {
    pub view: Option<ValidateView>,
}

/// Step 8: what was written.
#[derive(Debug, Clone, Default)]
pub struct ExportStep {
    pub cursor: usize,
    pub written: Vec<(String, PathBuf)>,
    pub error: Option<String>,
}

/// A job the worker is running.
#[derive(Debug, Clone)]
pub struct Running {
    pub kind: JobKind,
    pub done: usize,
    pub total: usize,
    pub cancel: Arc<AtomicBool>,
    /// Ticks since it started (a spinner for jobs without progress).
    pub ticks: u64,
}

/// The whole state of the workbench.
pub struct App {
    pub config: RunConfig,
    pub step: Step,
    pub help: bool,
    pub quit: bool,
    pub status: Option<Status>,
    pub nominal: Params,
    pub session: SessionStep,
    pub world: PointStep,
    pub world_view: Option<WorldView>,
    pub assist: PointStep,
    /// Joint readings when the assistant points were measured (for d0).
    pub assist_joints: Option<Joints>,
    pub assist_joints_stamp: Stamp,
    pub assist_view: Option<AssistView>,
    /// The parameters derived from the assistant points (priors for the fused method).
    pub assist_params: Option<AssistParams>,
    pub plan: PlanStep,
    pub moves: MoveStep,
    pub identify: IdentifyStep,
    pub validate: MoveStep,
    pub validate_results: ValidateResults,
    pub export: ExportStep,
    pub bench: Option<SharedBench>,
    /// Jobs `update` asked for; the run loop (or a test) starts them.
    pub pending: Vec<Job>,
    pub running: Option<Running>,
    /// An automatic run was paused by the operator.
    pub paused: bool,
    pub store: Box<dyn Store>,
    /// Unsaved changes (a save failed or none was asked for yet).
    pub dirty: bool,
    /// The world frame built from the W points.
    pub world_frame: Option<WorldFrame>,
    /// The as-built platform template from the assistant points.
    pub template: Option<PlatformTemplate>,
    /// The watched tracker file, when that is the bench.
    pub watch: Option<WatchState>,
    /// Platform points from the watched file not yet assigned to a target.
    pub watch_pending: Vec<TrackerPoint>,
    /// A failure that ends the run (a worker panicked).
    pub fatal: Option<String>,
    /// When the session was started.
    pub created: Timestamp,
    /// The sequence number the next capture gets.
    pub next_seq: u64,
    /// Captures the operator undid or redid: kept in the session, never deleted.
    pub withdrawn: Vec<Withdrawn>,
    /// The derived results as the session's replay computes them (stored with the session).
    pub results: Results,
}

/// The watched tracker file: where we are in it.
#[derive(Debug, Clone, PartialEq)]
pub struct WatchState {
    pub path: PathBuf,
    /// Bytes already read.
    pub offset: u64,
    /// Rows already read (1 = the header).
    pub lines: usize,
    /// Column positions of label, x_mm, y_mm, z_mm (z optional), from the header.
    pub columns: Option<[Option<usize>; 4]>,
}

impl App {
    /// A new session with default settings.
    pub fn new(config: RunConfig, store: Box<dyn Store>) -> App {
        use session_fields::*;
        let rounds = 4;
        let session = SessionStep {
            form: Form::new(vec![
                Field::text(STAGE, "(paper's stage)"),
                Field::choice(BENCH, &BenchKind::ALL.map(|b| b.name()), 0),
                Field::choice(SCENARIO, &["fig3", "fig4", "fig5"], 0),
                Field::text(WATCH, "tracker.csv"),
                Field::number(TRACKER, 10.0, "um", 0.1, 1000.0),
                Field::number(ROUNDS, rounds as f64, "", 1.0, 10.0),
                Field::text(OPERATOR, ""),
                Field::choice(START, &["start the session"], 0),
            ]),
            confirmed: false,
        };
        let mut session = session;
        // Enter on a fresh session starts it with the defaults.
        session.form.cursor = session.form.fields.len() - 1;
        let plan = PlanStep {
            form: Form::new(vec![
                Field::number(plan_fields::RADIUS, 10.0, "mm", 0.5, 30.0),
                Field::number(plan_fields::STEP, 2.5, "mm", 0.25, 20.0),
                Field::number_list(plan_fields::THETAS, "60", "deg", -180.0, 180.0),
            ]),
            view: None,
            exported: None,
            visited: false,
            advice: None,
            advice_methods: {
                use crate::identify::Method;
                vec![Method::Fused, Method::Combined, Method::Nonlinear, Method::Decoupled]
            },
        };
        App {
            config,
            step: Step::Session,
            help: false,
            quit: false,
            status: None,
            nominal: Params::nominal(),
            session,
            world: PointStep::new(&WORLD_LABELS, rounds),
            world_view: None,
            assist: PointStep::new(&ASSIST_LABELS, rounds),
            assist_joints: None,
            assist_joints_stamp: Stamp::default(),
            assist_view: None,
            assist_params: None,
            plan,
            moves: MoveStep::default(),
            identify: IdentifyStep::default(),
            validate: MoveStep::default(),
            validate_results: ValidateResults::default(),
            export: ExportStep::default(),
            bench: None,
            pending: Vec::new(),
            running: None,
            paused: false,
            store,
            dirty: false,
            world_frame: None,
            template: None,
            watch: None,
            watch_pending: Vec::new(),
            fatal: None,
            created: Timestamp::now(),
            next_seq: 1,
            withdrawn: Vec::new(),
            results: Results::default(),
        }
    }

    /// The chosen bench.
    pub fn bench_kind(&self) -> BenchKind {
        BenchKind::ALL[self.session.form.get(session_fields::BENCH).choice_index()]
    }

    /// The input mode (for the key dispatch and the footer).
    pub fn mode(&self) -> Mode {
        if self.help {
            Mode::Help
        } else if self.editing() {
            Mode::Editing
        } else {
            Mode::Normal(self.step)
        }
    }

    /// Is a field of the current step being edited?
    pub fn editing(&self) -> bool {
        match self.step {
            Step::Session => self.session.form.is_editing(),
            Step::WorldFrame => self.world.manual.is_editing(),
            Step::Assist => self.assist.manual.is_editing(),
            Step::Plan => self.plan.form.is_editing(),
            Step::Moves => self.moves.manual.as_ref().is_some_and(Form::is_editing),
            Step::Validate => self.validate.manual.as_ref().is_some_and(Form::is_editing),
            _ => false,
        }
    }

    /// Is a job of this kind running?
    pub fn is_running(&self, kind: JobKind) -> bool {
        self.running.as_ref().is_some_and(|r| r.kind == kind)
    }

    /// What the sidebar says of a step.
    pub fn step_state(&self, step: Step) -> StepState {
        let running = |k| self.is_running(k);
        match step {
            Step::Session => {
                if self.session.confirmed {
                    StepState::Done
                } else if step == self.step {
                    StepState::InProgress
                } else {
                    StepState::ToDo
                }
            }
            Step::WorldFrame => {
                point_state(&self.world, self.world_view.as_ref().is_some_and(|v| !v.warnings.is_empty()))
            }
            Step::Assist => {
                point_state(&self.assist, self.assist_view.as_ref().is_some_and(|v| !v.warnings.is_empty()))
            }
            Step::Plan => match &self.plan.view {
                _ if !self.plan.visited && self.moves.measured() == 0 => StepState::ToDo,
                None => StepState::ToDo,
                Some(v) if v.accepted.is_empty() => StepState::NeedsAttention,
                Some(v) if !v.rejected.is_empty() => StepState::NeedsAttention,
                Some(_) => StepState::Done,
            },
            Step::Moves => move_state(&self.moves, running(JobKind::GridMoves)),
            Step::Identify => {
                if running(JobKind::Identify) {
                    StepState::InProgress
                } else if self.identify.error.is_some() {
                    StepState::NeedsAttention
                } else {
                    match &self.identify.view {
                        None => StepState::ToDo,
                        Some(v) if v.needs_attention() => StepState::NeedsAttention,
                        Some(_) => StepState::Done,
                    }
                }
            }
            Step::Validate => move_state(&self.validate, running(JobKind::ValidationMoves)),
            Step::Export => {
                if self.export.error.is_some() {
                    StepState::NeedsAttention
                } else if self.export.written.is_empty() {
                    StepState::ToDo
                } else {
                    StepState::Done
                }
            }
        }
    }

    /// Number the next capture.
    pub fn stamp(&mut self) -> Stamp {
        let seq = self.next_seq.max(1);
        self.next_seq = seq + 1;
        Stamp { seq, at: Some(Timestamp::now()) }
    }

    /// Set the status line.
    pub fn say(&mut self, tone: Tone, text: impl Into<String>) {
        self.status = Some(Status { text: text.into(), tone });
    }
}

fn point_state(s: &PointStep, warned: bool) -> StepState {
    if s.captured() == 0 {
        StepState::ToDo
    } else if warned {
        StepState::NeedsAttention
    } else if s.complete() {
        StepState::Done
    } else {
        StepState::InProgress
    }
}

fn move_state(s: &MoveStep, running: bool) -> StepState {
    if running {
        StepState::InProgress
    } else if s.targets.iter().any(|t| t.failed.is_some()) {
        StepState::NeedsAttention
    } else if s.complete() {
        StepState::Done
    } else if s.measured() > 0 {
        StepState::InProgress
    } else {
        StepState::ToDo
    }
}
