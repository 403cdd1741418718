//! Step 1's state: the session's settings form.

use super::bench::BenchKind;
use super::form::{Field, Form};
use super::settings::Settings;
use prrcal::model::nongeometric::Imperfections;
use prrcal::session::{Bench, Session};
use prrcal::sim::Scenario;
use std::path::PathBuf;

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
        let settings = read_settings(&form);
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
        self.settings = read_settings(&self.form);
        self.show_bench_fields();
    }

    /// Take these settings and show them in the form (a resumed file's, a command line's).
    pub fn show(&mut self, settings: Settings) {
        show_settings(&settings, &mut self.form);
        self.settings = settings;
        self.show_bench_fields();
    }

    /// The settings a session file was captured with, checked against the ranges this form
    /// accepts (an error names the file's field); what the file does not say (another
    /// bench's fields) stays as these settings have it.
    pub fn settings_of(&self, session: &Session) -> Result<Settings, String> {
        settings_of_session(session, &self.settings, &self.form)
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

/// The settings the form holds (its committed texts, each checked when it was typed;
/// a default where a number field is empty).
fn read_settings(form: &Form) -> Settings {
    use session_fields::*;
    let d = Imperfections::default();
    let number = |label: &str, default: f64| form.get(label).value().unwrap_or(default);
    let text = |label: &str| form.get(label).text.trim().to_string();
    let stage = text(STAGE);
    let emscon = text(EMSCON);
    Settings {
        stage_file: (!stage.is_empty() && !stage.starts_with('(')).then(|| PathBuf::from(stage)),
        bench: BenchKind::ALL[form.get(BENCH).choice_index()],
        scenario: Scenario::ALL[form.get(SCENARIO).choice_index()],
        tracker_file: PathBuf::from(&form.get(WATCH).text),
        controller: text(CONTROLLER),
        emscon: emscon.strip_prefix("emscon:").unwrap_or(&emscon).to_string(),
        axes: text(AXES).to_ascii_uppercase(),
        tracker_um: number(TRACKER, 10.0),
        imperfections: Imperfections {
            repeatability_um: number(REPEATABILITY, d.repeatability_um),
            reversal_um: number(REVERSAL, d.reversal_um),
            drift_um_per_h: number(DRIFT, d.drift_um_per_h),
            counts_per_mm: number(ENCODER, d.counts_per_mm),
            seconds_per_move: number(PER_MOVE, d.seconds_per_move),
        },
        rounds: number(ROUNDS, DEFAULT_ROUNDS as f64).round().max(1.0) as usize,
        operator: form.get(OPERATOR).text.clone(),
    }
}

/// The settings a session file was captured with, checked against the ranges the form
/// accepts (an error names the file's field); what the file does not say (another
/// bench's fields) is taken from `base`, the form's defaults.
fn settings_of_session(session: &Session, base: &Settings, form: &Form) -> Result<Settings, String> {
    use session_fields::*;
    let check =
        |label: &str, name: &str, v: f64| form.get(label).check_number(v).map_err(|why| format!("{name}: {why}"));
    let mut s = base.clone();
    s.tracker_um = check(TRACKER, "tracker_sigma_um", session.tracker_sigma_um)?;
    s.operator = session.operator.clone();
    // The operator's choice, or (a file without it) the rounds captured; never fewer
    // than a capture's round.
    let captured = session.captures.assist_points.iter().map(|p| p.round as usize).max();
    s.rounds = match session.choices.rounds {
        Some(r) => (check(ROUNDS, "choices.rounds", f64::from(r))? as usize).max(captured.unwrap_or(0)),
        None => captured.unwrap_or(DEFAULT_ROUNDS).max(1),
    };
    match &session.bench {
        Bench::Simulated { scenario, stage, .. } => {
            s.bench = BenchKind::Simulated;
            s.scenario = Scenario::from_name(scenario).ok_or_else(|| {
                let names: Vec<&str> = Scenario::ALL.iter().map(|k| k.name()).collect();
                format!("bench.scenario: `{scenario}`; expected one of {}", names.join(", "))
            })?;
            // A file without imperfections was captured on the ideal stage: resume on it.
            s.imperfections = stage.unwrap_or_else(Imperfections::ideal);
        }
        Bench::Manual | Bench::Imported { .. } => s.bench = BenchKind::Manual,
        Bench::TrackerFile { path, .. } => {
            s.bench = BenchKind::Watched;
            s.tracker_file = PathBuf::from(path);
        }
        Bench::Galil { address, tracker_file, axes, counts_per_mm, emscon, .. } => {
            s.bench = BenchKind::Galil;
            s.controller = address.clone();
            // Stored as `ADDR: what the server said`; the address is the setting.
            if let Some(t) = emscon {
                s.emscon = t.split(": ").next().unwrap_or(t).to_string();
            }
            s.axes = axes.to_ascii_uppercase();
            s.imperfections.counts_per_mm = check(ENCODER, "bench.counts_per_mm", *counts_per_mm)?;
            if let Some(t) = tracker_file {
                s.tracker_file = PathBuf::from(t);
            }
        }
    }
    Ok(s)
}

/// Show these settings in the form (its texts and choices), as if typed.
fn show_settings(settings: &Settings, form: &mut Form) {
    use session_fields::*;
    let k = &settings.imperfections;
    form.set_choice(BENCH, settings.bench.name());
    form.set_choice(SCENARIO, settings.scenario.name());
    if let Some(p) = &settings.stage_file {
        form.set_text(STAGE, p.display().to_string());
    }
    form.set_text(WATCH, settings.tracker_file.display().to_string());
    form.set_text(CONTROLLER, settings.controller.clone());
    form.set_text(EMSCON, settings.emscon.clone());
    form.set_text(AXES, settings.axes.clone());
    form.set_text(TRACKER, format!("{}", settings.tracker_um));
    form.set_text(REPEATABILITY, format!("{}", k.repeatability_um));
    form.set_text(REVERSAL, format!("{}", k.reversal_um));
    form.set_text(DRIFT, format!("{}", k.drift_um_per_h));
    form.set_text(ENCODER, format!("{}", k.counts_per_mm));
    form.set_text(PER_MOVE, format!("{}", k.seconds_per_move));
    form.set_text(ROUNDS, format!("{}", settings.rounds));
    form.set_text(OPERATOR, settings.operator.clone());
}

impl Default for SessionStep {
    fn default() -> SessionStep {
        SessionStep::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settings_shown_in_the_form_read_back_the_same() {
        let mut step = SessionStep::new();
        let s = Settings {
            stage_file: Some(PathBuf::from("stage.ron")),
            bench: BenchKind::Galil,
            scenario: Scenario::Fig5,
            tracker_file: PathBuf::from("/data/at901.csv"),
            controller: "10.0.0.7:23".into(),
            emscon: "10.0.0.8".into(),
            axes: "BCD".into(),
            tracker_um: 2.5,
            imperfections: Imperfections {
                repeatability_um: 0.3,
                reversal_um: 1.25,
                drift_um_per_h: 0.1,
                counts_per_mm: 40_000.0,
                seconds_per_move: 7.5,
            },
            rounds: 6,
            operator: "ann".into(),
        };
        show_settings(&s, &mut step.form);
        assert_eq!(read_settings(&step.form), s);
    }
}
