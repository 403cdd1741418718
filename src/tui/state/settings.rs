//! Step 1's settings as values: what the session form is read into, what a resumed file
//! gives, and what the bench, the plan, the identification and the save read. The form is
//! only their editor: a resume puts the file's values here and shows them in the form, it
//! does not pass them through the form as text.

use super::bench::BenchKind;
use super::form::Form;
use super::session::{DEFAULT_ROUNDS, session_fields};
use prrcal::model::nongeometric::Imperfections;
use prrcal::session::{Bench, Session};
use prrcal::sim::Scenario;
use std::path::PathBuf;

/// A controller's encoder scale when the form says 0 (the simulated stage's exact encoder,
/// which is no scale for a controller).
const CONTROLLER_COUNTS_PER_MM: f64 = 20_000.0;

/// The session's settings.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// The nominal stage's parameter file; None: the paper's stage (or a resumed file's own).
    pub stage_file: Option<PathBuf>,
    pub bench: BenchKind,
    /// The paper scenario the simulated stage follows.
    pub scenario: Scenario,
    /// The tracker's export file (the watched file, the controller bench's readings).
    pub tracker_file: PathBuf,
    /// The controller's address as typed (`HOST[:PORT]`).
    pub controller: String,
    /// The tracker's emScon server (`HOST[:PORT]`); empty: none.
    pub emscon: String,
    /// The axis letters of chains 1, 2, 3 (upper case).
    pub axes: String,
    pub tracker_um: f64,
    /// The simulated stage's imperfections (its `counts_per_mm` is the form's encoder scale,
    /// which a controller bench reads as its scale).
    pub imperfections: Imperfections,
    /// The measurement rounds of the W and assistant points (at least 1).
    pub rounds: usize,
    pub operator: String,
}

impl Settings {
    /// The settings the form holds (its committed texts, each checked when it was typed;
    /// a default where a number field is empty).
    pub fn read(form: &Form) -> Settings {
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
    pub fn of_session(session: &Session, base: &Settings, form: &Form) -> Result<Settings, String> {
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
    pub fn show_in(&self, form: &mut Form) {
        use session_fields::*;
        let k = &self.imperfections;
        form.set_choice(BENCH, self.bench.name());
        form.set_choice(SCENARIO, self.scenario.name());
        if let Some(p) = &self.stage_file {
            form.set_text(STAGE, p.display().to_string());
        }
        form.set_text(WATCH, self.tracker_file.display().to_string());
        form.set_text(CONTROLLER, self.controller.clone());
        form.set_text(EMSCON, self.emscon.clone());
        form.set_text(AXES, self.axes.clone());
        form.set_text(TRACKER, format!("{}", self.tracker_um));
        form.set_text(REPEATABILITY, format!("{}", k.repeatability_um));
        form.set_text(REVERSAL, format!("{}", k.reversal_um));
        form.set_text(DRIFT, format!("{}", k.drift_um_per_h));
        form.set_text(ENCODER, format!("{}", k.counts_per_mm));
        form.set_text(PER_MOVE, format!("{}", k.seconds_per_move));
        form.set_text(ROUNDS, format!("{}", self.rounds));
        form.set_text(OPERATOR, self.operator.clone());
    }

    /// The encoders' counts per mm a controller bench uses (0, the simulated stage's exact
    /// encoder, is no scale for one).
    pub fn controller_counts_per_mm(&self) -> f64 {
        Some(self.imperfections.counts_per_mm).filter(|v| *v > 0.0).unwrap_or(CONTROLLER_COUNTS_PER_MM)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tui::state::session::SessionStep;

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
        s.show_in(&mut step.form);
        assert_eq!(Settings::read(&step.form), s);
    }

    #[test]
    fn a_controller_bench_reads_an_exact_encoder_as_its_default_scale() {
        let mut s = Settings::read(&SessionStep::new().form);
        s.imperfections.counts_per_mm = 0.0;
        assert_eq!(s.controller_counts_per_mm(), CONTROLLER_COUNTS_PER_MM);
        s.imperfections.counts_per_mm = 1000.0;
        assert_eq!(s.controller_counts_per_mm(), 1000.0);
    }
}
