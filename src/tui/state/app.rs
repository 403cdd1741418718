//! The App: the whole state of the workbench, one struct per step. Views read it; only
//! `update` changes it.

use super::bench::{BenchKind, BenchLink, SharedBench};
use super::capture::{Phase, Stamp};
use super::export::ExportStep;
use super::form::Form;
use super::identify::IdentifyStep;
use super::job::{Job, JobKind, Running};
use super::moves::{MoveStep, ValidateResults};
use super::plan::PlanStep;
use super::points::PointStep;
use super::session::{DEFAULT_ROUNDS, SessionStep};
use super::status::{Status, Tone};
use super::step::{Mode, Step, StepState};
use super::store::{SaveFailure, Store};
use super::views::{AssistView, WorldView};
use prrcal::analysis::verdict::{NoVerdict, Verdict};
use prrcal::measure::labels::{ASSIST_LABELS, WORLD_LABELS};
use prrcal::measure::platform_fit::PlatformTemplate;
use prrcal::measure::world_frame::WorldFrame;
use prrcal::measure::{AssistParams, TrackerPoint};
use prrcal::model::{Joints, Params};
use prrcal::session::{Results, Session, Timestamp};
use std::path::PathBuf;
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

impl RunConfig {
    /// An export file beside the session: `NAME.ron` gives `NAME.{suffix}`.
    pub fn beside_session(&self, suffix: &str) -> PathBuf {
        let p = &self.session_path;
        let stem = p.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "session".into());
        p.with_file_name(format!("{stem}.{suffix}"))
    }
}

/// The watched tracker file: where we are in it.
#[derive(Debug, Clone, PartialEq)]
pub struct WatchState {
    /// The file, followed as the bench follows it (read again only when it changed).
    pub file: prrcal::bench::TrackerFile,
    /// Data rows already read (taken, offered or refused as bad).
    pub lines: usize,
}

impl WatchState {
    /// A tracker file not read yet.
    pub fn new(path: &std::path::Path) -> WatchState {
        WatchState { file: prrcal::bench::TrackerFile::new(path), lines: 0 }
    }

    pub fn path(&self) -> &std::path::Path {
        self.file.path()
    }
}

/// The whole state of the workbench.
pub struct App {
    pub config: RunConfig,
    pub step: Step,
    pub help: bool,
    /// Rows the help overlay is scrolled by (Up/Down while it is open; the view wraps it).
    pub help_scroll: i64,
    /// Pages the current step's details panel is turned by (PgDn/PgUp; the view cycles
    /// through the pages), back to the first on every step change.
    pub details_scroll: i64,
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
    /// The ISO 9283 test of step 7: its stops as targets.
    pub iso: MoveStep,
    pub validate_results: ValidateResults,
    pub export: ExportStep,
    pub bench: Option<SharedBench>,
    /// The controller's link as last reported (Galil bench only), for the title.
    pub bench_link: Option<BenchLink>,
    /// The emScon tracker's address and what its server said of itself, once connected.
    pub tracker_info: Option<String>,
    /// Jobs `update` asked for; the run loop (or a test) starts them.
    pub pending: Vec<Job>,
    pub running: Option<Running>,
    /// An automatic run was paused by the operator.
    pub paused: bool,
    pub store: Box<dyn Store>,
    /// Unsaved changes (a save failed or none was asked for yet).
    pub dirty: bool,
    /// The last save failed: captures stop until a save succeeds.
    pub save_failure: Option<SaveFailure>,
    /// `next_seq` at the last save that reached the file (captures numbered from here on
    /// are in memory only while a save fails).
    pub saved_seq: u64,
    /// The world frame built from the W points.
    pub world_frame: Option<WorldFrame>,
    /// The as-built platform template from the assistant points.
    pub template: Option<PlatformTemplate>,
    /// The watched tracker file, when that is the bench.
    pub watch: Option<WatchState>,
    /// Platform points from the watched file not yet assigned to a target.
    pub watch_pending: Vec<TrackerPoint>,
    /// Rows of the watched file that were there before the step reading it started (in the
    /// file when the session started or resumed, or appended while no step read it):
    /// offered, never taken unless the operator takes them (`t`).
    pub watch_offered: Vec<TrackerPoint>,
    /// A failure that ends the run (a worker panicked).
    pub fatal: Option<String>,
    /// The session's record: every capture, appended through `Session::record_*` as it is
    /// made and withdrawn through `Session::withdraw` (never deleted), with the settings
    /// and choices as written. A save writes it; a resume loads it and derives the steps.
    pub record: Session,
    /// The derived results as the session's replay computes them (stored with the session).
    pub results: Results,
    /// The operator's verdict on those results (analysis::verdict), refreshed after every
    /// change; with why there is none yet.
    pub verdict: Result<Verdict, NoVerdict>,
    /// Why the identification, the validation and the export are stale (empty: current).
    pub stale: Staleness,
    /// The session file exists on disk (the title says "saved" only then).
    pub on_disk: bool,
    /// The settings and choices last put into the record (`session_file::settings_session`;
    /// `None`: none yet, a new session): only what the operator changed since goes in, so
    /// that a resumed record keeps them as its file wrote them (the stage's design and name,
    /// `method: None`, a missing plan).
    pub settings_seen: Option<Box<Session>>,
    /// What the session file holds now (as loaded, or as last written): a save that would
    /// write the same captures and choices is not made (opening and quitting leaves the file
    /// byte for byte as it was).
    pub written: Option<Box<Session>>,
    /// `session::derive::results_key` of the captures and choices `results` were computed
    /// for: a save of other captures marks its results pending instead.
    pub results_key: Option<u64>,
    /// `q` was pressed while the session could not be saved: the next `q` (or Ctrl-C)
    /// quits without it.
    pub quit_armed: bool,
    /// What was not saved when the run ended (said after the terminal is restored).
    pub unsaved_at_exit: Option<String>,
}

/// Which results no longer match what they were computed from, and why.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Staleness {
    pub identify: Option<String>,
    pub validate: Option<String>,
    pub export: Option<String>,
    /// Why the chosen parameters have no measured after (shown before exporting them).
    pub unvalidated: Option<String>,
}

impl App {
    /// What an emScon tracker adds to a run of `stops` stops, when the bench has one.
    pub fn tracker_cost(&self, stops: usize) -> Option<String> {
        (self.bench_kind() == BenchKind::Galil && !self.session.settings.emscon.is_empty())
            .then(|| prrcal::bench::emscon::cost_words(stops, 4, &prrcal::bench::emscon::EmsconSettings::default()))
    }

    /// A new session with default settings.
    pub fn new(config: RunConfig, store: Box<dyn Store>) -> App {
        App {
            config,
            step: Step::Session,
            help: false,
            help_scroll: 0,
            details_scroll: 0,
            quit: false,
            status: None,
            nominal: Params::nominal(),
            session: SessionStep::new(),
            world: PointStep::new(&WORLD_LABELS, DEFAULT_ROUNDS),
            world_view: None,
            assist: PointStep::new(&ASSIST_LABELS, DEFAULT_ROUNDS),
            assist_joints: None,
            assist_joints_stamp: Stamp::default(),
            assist_view: None,
            assist_params: None,
            plan: PlanStep::new(),
            moves: MoveStep::default(),
            identify: IdentifyStep::default(),
            validate: MoveStep::default(),
            iso: MoveStep::default(),
            validate_results: ValidateResults::default(),
            export: ExportStep::new(prrcal::export::galil::PAPER_COUNTS_PER_MM),
            bench: None,
            bench_link: None,
            tracker_info: None,
            pending: Vec::new(),
            running: None,
            paused: false,
            store,
            dirty: false,
            save_failure: None,
            saved_seq: 1,
            world_frame: None,
            template: None,
            watch: None,
            watch_pending: Vec::new(),
            watch_offered: Vec::new(),
            fatal: None,
            record: Session::new(
                prrcal::export::params_file::StageFile::from_params("nominal", &Params::nominal()),
                prrcal::session::Bench::Manual,
                0.0,
                "",
                Timestamp::now(),
            ),
            results: Results::default(),
            verdict: Err(NoVerdict("no identification yet".into())),
            stale: Staleness::default(),
            on_disk: false,
            settings_seen: None,
            written: None,
            results_key: None,
            quit_armed: false,
            unsaved_at_exit: None,
        }
    }

    /// Does the bench move the stage through the ISO 9283 test's stops by itself (the
    /// simulated stage, a connected-on-demand Galil controller)?
    pub fn bench_runs_iso(&self) -> bool {
        self.bench.is_some() && matches!(self.bench_kind(), BenchKind::Simulated | BenchKind::Galil)
    }

    /// The chosen bench.
    pub fn bench_kind(&self) -> BenchKind {
        self.session.bench_kind()
    }

    /// The input mode (for the key dispatch and the footer).
    pub fn mode(&self) -> Mode {
        if self.help {
            Mode::Help
        } else if self.editing() {
            Mode::Editing
        } else if self.save_failure.is_some() {
            Mode::SaveFailed
        } else {
            Mode::Normal(self.step)
        }
    }

    /// Is a field of the current step being edited?
    pub fn editing(&self) -> bool {
        if let Some(f) = &self.save_failure {
            return f.prompt.is_some();
        }
        match self.step {
            Step::Session => self.session.form.is_editing(),
            Step::WorldFrame => self.world.manual.is_editing(),
            Step::Assist => self.assist.manual.is_editing(),
            Step::Plan => self.plan.form.is_editing(),
            Step::Moves => self.moves.is_editing(),
            Step::Validate => self.validate.is_editing(),
            Step::Export => self.export.form.is_editing(),
            _ => false,
        }
    }

    /// Every form of the App, for cancelling an edit wherever it is.
    pub fn forms_mut(&mut self) -> impl Iterator<Item = &mut Form> {
        [
            &mut self.session.form,
            &mut self.world.manual,
            &mut self.assist.manual,
            &mut self.plan.form,
            &mut self.export.form,
        ]
        .into_iter()
        .chain([self.moves.manual.as_mut(), self.validate.manual.as_mut()].into_iter().flatten())
    }

    /// The checklist of a point phase (world or assistant).
    pub fn point_step_mut(&mut self, phase: Phase) -> &mut PointStep {
        if phase == Phase::World { &mut self.world } else { &mut self.assist }
    }

    /// The targets of a move phase (grid, validation or the ISO 9283 test).
    pub fn move_step(&self, phase: Phase) -> &MoveStep {
        match phase {
            Phase::Validation => &self.validate,
            Phase::Iso9283 => &self.iso,
            _ => &self.moves,
        }
    }

    pub fn move_step_mut(&mut self, phase: Phase) -> &mut MoveStep {
        match phase {
            Phase::Validation => &mut self.validate,
            Phase::Iso9283 => &mut self.iso,
            _ => &mut self.moves,
        }
    }

    /// Is a job of this kind running?
    pub fn is_running(&self, kind: JobKind) -> bool {
        self.running.as_ref().is_some_and(|r| r.kind == kind)
    }

    /// What the sidebar says of a step.
    pub fn step_state(&self, step: Step) -> StepState {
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
            Step::Assist => point_state(
                &self.assist,
                self.assist_view.as_ref().is_some_and(|v| !v.warnings.is_empty() || !v.failures.is_empty()),
            ),
            Step::Plan => match &self.plan.view {
                _ if !self.plan.visited && self.moves.measured() == 0 => StepState::ToDo,
                None => StepState::ToDo,
                Some(v) if v.accepted.is_empty() => StepState::NeedsAttention,
                Some(v) if !v.rejected.is_empty() => StepState::NeedsAttention,
                // Looked at, not yet accepted (Enter on "accept"), no grid move made with it.
                Some(_) if !self.plan.accepted && self.moves.measured() == 0 => StepState::InProgress,
                Some(_) => StepState::Done,
            },
            Step::Moves => move_state(&self.moves, self.is_running(JobKind::GridMoves)),
            Step::Identify => {
                if self.is_running(JobKind::Identify) {
                    StepState::InProgress
                } else if self.identify.error.is_some() {
                    StepState::NeedsAttention
                } else {
                    match &self.identify.view {
                        None => StepState::ToDo,
                        Some(v) if v.needs_attention() || self.stale.identify.is_some() => StepState::NeedsAttention,
                        Some(_) => StepState::Done,
                    }
                }
            }
            Step::Validate => match move_state(
                &self.validate,
                self.is_running(JobKind::ValidationMoves) || self.is_running(JobKind::IsoMoves),
            ) {
                StepState::Done | StepState::InProgress if self.stale.validate.is_some() => StepState::NeedsAttention,
                s => s,
            },
            Step::Export => {
                if self.export.error.is_some() || (self.stale.export.is_some() && !self.export.written.is_empty()) {
                    StepState::NeedsAttention
                } else if self.export.written.is_empty() {
                    StepState::ToDo
                } else {
                    StepState::Done
                }
            }
        }
    }

    /// Is this step's work done, so that Enter moves on instead of doing it again? A check
    /// that stands (a warning, a disagreement) is said on the step; doing the same work again
    /// would not change it, so Enter moves on all the same.
    pub fn enter_moves_on(&self) -> bool {
        if self.running.is_some() {
            return false;
        }
        match self.step {
            Step::Session => self.session.confirmed,
            Step::WorldFrame => self.world.complete(),
            // Every point, and the joints at the assistant pose where the bench reads them
            // (a controller whose tracker brought the points: Enter reads its joints first).
            Step::Assist => {
                self.assist.complete()
                    && (self.assist_joints.is_some() || self.bench.is_none() || self.bench_kind() != BenchKind::Galil)
            }
            Step::Moves => self.moves.complete(),
            // Validate: measured with the chosen set (a stale one is measured again).
            Step::Validate => self.validate.complete() && self.stale.validate.is_none(),
            // Identify: a current result (a stale or missing one is identified again).
            Step::Identify => {
                self.identify.view.is_some() && self.identify.error.is_none() && self.stale.identify.is_none()
            }
            Step::Plan | Step::Export => false,
        }
    }

    /// Undo the capture an item or target holds (`stamp`): withdrawn in the record, kept.
    pub fn withdraw(&mut self, stamp: Stamp) {
        if stamp.seq != 0 {
            self.record.withdraw(stamp.seq, Timestamp::now());
        }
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
