//! Step 4's state: the grid plan's settings and the checked plan.

use super::form::{Field, Form};
use super::views::{Advice, PlanView};
use prrcal::identify::Method;
use prrcal::measure::grid_plan::GridPlan;
use prrcal::session::schema::PlanChoice;
use std::path::PathBuf;

/// The validation set's default stride: every second point of the interleaved lattice (13 of
/// the default plan's 52: the fewest that keep 12 poses, `advise --shortest`).
pub const DEFAULT_VALIDATION_STRIDE: u32 = 2;

/// The validation strides offered, in words (stride = position + 1).
pub const STRIDE_WORDS: [&str; 4] = ["every point", "every 2nd point", "every 3rd point", "every 4th point"];

/// Step 4: the plan settings and the checked plan.
#[derive(Debug, Clone)]
pub struct PlanStep {
    /// The plan settings' editor; `choice` holds what it says.
    pub form: Form,
    /// The settings as values (read from the form after each key on it, or a resumed file's).
    choice: PlanChoice,
    pub view: Option<PlanView>,
    /// Where the joint-command table was written.
    pub exported: Option<PathBuf>,
    /// The operator has looked at the plan (it is checked before, but not "done").
    pub visited: bool,
    /// Enter on "accept" took the plan (or its grid moves have started): only then is the step done.
    pub accepted: bool,
    /// The plan advisor's figures for the current settings (cleared when they change).
    pub advice: Option<Vec<Advice>>,
    /// The methods the advisor compares.
    pub advice_methods: Vec<Method>,
    /// The whole calibration's bench time with these settings, in words.
    pub bench: Option<String>,
}

/// The labels of the plan form's fields.
pub mod plan_fields {
    pub const RADIUS: &str = "radius";
    pub const STEP: &str = "step";
    pub const THETAS: &str = "orientations";
    pub const VALIDATION_EVERY: &str = "validate every";
    pub const ACCEPT: &str = ">>";
}

impl PlanStep {
    pub fn new() -> PlanStep {
        let mut form = Form::new(vec![
            Field::number(plan_fields::RADIUS, 10.0, "mm", 0.5, 30.0),
            Field::number(plan_fields::STEP, 2.5, "mm", 0.25, 20.0),
            Field::number_list(plan_fields::THETAS, "60", "deg", -180.0, 180.0),
            // Every point of the interleaved lattice (1), or every second, third, fourth in x
            // and y: the validation set's size, and so its bench time (`advise --shortest`).
            Field::choice(plan_fields::VALIDATION_EVERY, &STRIDE_WORDS, DEFAULT_VALIDATION_STRIDE as usize - 1),
            Field::choice(plan_fields::ACCEPT, &["accept"], 0),
        ]);
        // On "accept": one Enter takes the suggested plan (Up edits it).
        form.cursor = form.fields.len() - 1;
        PlanStep {
            choice: read_choice(&form),
            form,
            view: None,
            exported: None,
            visited: false,
            accepted: false,
            advice: None,
            advice_methods: vec![Method::Fused, Method::Combined, Method::Nonlinear, Method::Decoupled],
            bench: None,
        }
    }

    /// The settings as the session saves them (`choices.plan`); the session save, the plan,
    /// the validation set and the export all read them here.
    pub fn choice(&self) -> PlanChoice {
        self.choice.clone()
    }

    /// Read the form into the settings (after each key on it).
    pub fn read_form(&mut self) {
        self.choice = read_choice(&self.form);
    }

    /// Take these settings (checked by the caller against the form's ranges) and show them
    /// in the form, as if typed.
    pub fn show(&mut self, plan: PlanChoice) {
        let f = &mut self.form;
        let list: Vec<String> = plan.orientations_deg.iter().map(|x| format!("{x}")).collect();
        f.set_text(plan_fields::RADIUS, format!("{}", plan.radius_mm));
        f.set_text(plan_fields::STEP, format!("{}", plan.step_mm));
        f.set_text(plan_fields::THETAS, list.join(","));
        if let Some(words) = (plan.validation_stride as usize).checked_sub(1).and_then(|k| STRIDE_WORDS.get(k)) {
            f.set_choice(plan_fields::VALIDATION_EVERY, words);
        }
        self.choice = plan;
    }

    /// The plan the settings describe.
    pub fn grid_plan(&self) -> GridPlan {
        self.choice().grid_plan()
    }

    /// The validation set's plan: the grid interleaved, thinned by the stride.
    pub fn validation_plan(&self) -> GridPlan {
        self.choice().validation_plan()
    }
}

/// The plan settings a form holds (a default where a number field is empty).
fn read_choice(f: &Form) -> PlanChoice {
    PlanChoice {
        radius_mm: f.get(plan_fields::RADIUS).value().unwrap_or(10.0),
        step_mm: f.get(plan_fields::STEP).value().unwrap_or(2.5),
        orientations_deg: f.get(plan_fields::THETAS).values(),
        validation_stride: f.get(plan_fields::VALIDATION_EVERY).choice_index() as u32 + 1,
    }
}

impl Default for PlanStep {
    fn default() -> PlanStep {
        PlanStep::new()
    }
}
