//! Step 1's state: the session's settings form.

use super::bench::BenchKind;
use super::form::{Field, Form};
use super::settings::Settings;
use prrcal::model::nongeometric::Imperfections;
use prrcal::sim::Scenario;

/// The checklists' rounds before the operator changes them.
pub const DEFAULT_ROUNDS: usize = 4;

/// Step 1: the session's settings.
#[derive(Debug, Clone)]
pub struct SessionStep {
    pub form: Form,
    /// Confirmed: the bench is built and captures may start.
    pub confirmed: bool,
    /// The settings the form holds (read after each key on it) or a resumed file gave.
    pub settings: Settings,
}

/// The labels of the session form's fields.
pub mod session_fields {
    pub const STAGE: &str = "stage file";
    pub const BENCH: &str = "bench";
    pub const SCENARIO: &str = "scenario";
    pub const WATCH: &str = "tracker file";
    pub const CONTROLLER: &str = "controller";
    /// The tracker's emScon server (`HOST[:PORT]`), measuring each stop on request; empty:
    /// the stops' readings come through the tracker file.
    pub const EMSCON: &str = "emScon tracker";
    pub const AXES: &str = "axes";
    pub const TRACKER: &str = "tracker precision";
    pub const REPEATABILITY: &str = "repeatability";
    pub const REVERSAL: &str = "reversal";
    pub const DRIFT: &str = "drift";
    /// The encoders' counts per mm: the simulated stage's resolution, a controller's scale.
    pub const ENCODER: &str = "encoder scale";
    pub const PER_MOVE: &str = "time per move";
    pub const ROUNDS: &str = "rounds";
    pub const OPERATOR: &str = "operator";
    pub const START: &str = ">>";
}

impl SessionStep {
    /// The default settings, with the cursor on "start" so that Enter starts at once.
    pub fn new() -> SessionStep {
        use session_fields::*;
        let k = Imperfections::default();
        let mut form = Form::new(vec![
            Field::text(STAGE, "(paper's stage)"),
            Field::choice(BENCH, &BenchKind::ALL.map(|b| b.name()), 0),
            Field::choice(SCENARIO, &["fig3", "fig4", "fig5"], 0),
            Field::text(WATCH, "tracker.csv"),
            Field::text(CONTROLLER, "127.0.0.1:23"),
            Field::text(EMSCON, ""),
            Field::text(AXES, "ABC"),
            Field::number(TRACKER, 10.0, "um", 0.1, 1000.0),
            Field::number(REPEATABILITY, k.repeatability_um, "um per joint (1 sigma)", 0.0, 100.0),
            Field::number(REVERSAL, k.reversal_um, "um per joint", 0.0, 100.0),
            Field::number(DRIFT, k.drift_um_per_h, "um/h", 0.0, 1000.0),
            Field::number(ENCODER, k.counts_per_mm, "counts/mm (0: exact)", 0.0, 1e7),
            Field::number(PER_MOVE, k.seconds_per_move, "s at the bench", 0.0, 3600.0),
            Field::number(ROUNDS, DEFAULT_ROUNDS as f64, "rounds", 1.0, 10.0),
            Field::text(OPERATOR, ""),
            Field::choice(START, &["start the session"], 0),
        ]);
        form.cursor = form.fields.len() - 1;
        let settings = Settings::read(&form);
        let mut step = SessionStep { form, confirmed: false, settings };
        step.show_bench_fields();
        step
    }

    /// Show the fields the chosen bench uses (the simulated stage's scenario and knobs, a
    /// tracker file where one is read, a controller's address and axes), hide the others: every shown field matters.
    pub fn show_bench_fields(&mut self) {
        use session_fields::*;
        // The form's own choice: the fields follow it as the operator cycles it.
        let bench = BenchKind::ALL[self.form.get(BENCH).choice_index()];
        self.form.show_only(|label| match label {
            SCENARIO | REPEATABILITY | REVERSAL | DRIFT | PER_MOVE => bench == BenchKind::Simulated,
            CONTROLLER | AXES | EMSCON => bench == BenchKind::Galil,
            // The simulated stage's tracker is simulated, and manual entry types its readings:
            // only the watched file and the controller's bench read a tracker's file.
            WATCH => matches!(bench, BenchKind::Watched | BenchKind::Galil),
            ENCODER => matches!(bench, BenchKind::Simulated | BenchKind::Galil),
            _ => true,
        });
    }

    /// Read the form into the settings (after each key on it, and before the session starts).
    pub fn read_form(&mut self) {
        self.settings = Settings::read(&self.form);
        self.show_bench_fields();
    }

    /// Take these settings and show them in the form (a resumed file's, a command line's).
    pub fn show(&mut self, settings: Settings) {
        settings.show_in(&mut self.form);
        self.settings = settings;
        self.show_bench_fields();
    }

    /// The chosen bench.
    pub fn bench_kind(&self) -> BenchKind {
        self.settings.bench
    }

    /// The paper scenario the simulated stage follows.
    pub fn scenario(&self) -> Scenario {
        self.settings.scenario
    }

    /// The measurement rounds of the W and assistant points.
    pub fn rounds(&self) -> usize {
        self.settings.rounds
    }

    /// The simulated stage's imperfections as set.
    pub fn imperfections(&self) -> Imperfections {
        self.settings.imperfections
    }

    /// The tracker's precision (um).
    pub fn tracker_um(&self) -> f64 {
        self.settings.tracker_um
    }
}

impl Default for SessionStep {
    fn default() -> SessionStep {
        SessionStep::new()
    }
}
