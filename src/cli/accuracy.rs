//! `prrcal accuracy [--campaigns N] [--scenario fig3|fig4|fig5|all] [--methods LIST] [--plan fig7|fig7x3]
//! [--imperfect [--after-h H]]`: the
//! Monte Carlo accuracy study of the identification methods on simulated campaigns.

use super::args::MethodArg;
use super::error::BadInput;
use anyhow::Result;
use clap::Args;
use prrcal::analysis::montecarlo::{StudyOptions, accuracy_study};
use prrcal::identify::Method;
use prrcal::model::nongeometric::{Imperfections, UseCase};
use prrcal::sim::Scenario;

#[derive(Debug, Args)]
pub struct AccuracyArgs {
    /// Simulated campaigns per scenario
    #[arg(long, default_value_t = 100)]
    pub campaigns: usize,
    /// fig3, fig4, fig5 or all
    #[arg(long, default_value = "all")]
    pub scenario: String,
    /// Comma-separated method names; default: every method
    #[arg(long, value_parser = MethodArg::parser(), value_delimiter = ',')]
    pub methods: Option<Vec<Method>>,
    /// Seed of the first campaign (campaign k uses seed + k)
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Evaluation lattice step (mm)
    #[arg(long, default_value_t = prrcal::sim::evaluate::EVAL_STEP_MM)]
    pub step: f64,
    /// Lattice step of each method's predicted figure (mm)
    #[arg(long, default_value_t = 1.0)]
    pub predict_step: f64,
    /// Grid plan of every campaign
    #[arg(long, value_enum, default_value_t)]
    pub plan: super::args::PlanArg,
    /// Simulate the stage with the default repeatability, reversal and drift (the ideal stage
    /// otherwise), and score it in use too: approached from above, --after-h after the grid
    #[arg(long)]
    pub imperfect: bool,
    /// With --imperfect: hours after the middle of the grid the stage in use is scored at
    #[arg(long, default_value_t = 1.0, requires = "imperfect")]
    pub after_h: f64,
}

pub fn run(a: &AccuracyArgs) -> Result<()> {
    let scenarios: Vec<Scenario> = match a.scenario.as_str() {
        "all" => Scenario::ALL.to_vec(),
        s => vec![
            Scenario::from_name(s)
                .ok_or_else(|| BadInput(format!("--scenario `{s}`: expected fig3, fig4, fig5 or all")))?,
        ],
    };
    let methods: Vec<Method> = a.methods.clone().unwrap_or_else(|| Method::ALL.to_vec());
    if a.campaigns == 0 {
        return Err(BadInput("--campaigns is 0; expected at least 1".into()).into());
    }
    for (name, v) in [("--step", a.step), ("--predict-step", a.predict_step)] {
        if !(v.is_finite() && v >= 0.05) {
            return Err(BadInput(format!("{name} is {v}; expected at least 0.05 mm")).into());
        }
    }
    if !(a.after_h.is_finite() && a.after_h >= 0.0) {
        return Err(BadInput(format!("--after-h is {}; expected hours >= 0", a.after_h)).into());
    }
    let opts = StudyOptions {
        stage: if a.imperfect { Imperfections::default() } else { Imperfections::ideal() },
        use_case: UseCase { from_above: true, hours_after_grid: a.after_h },
        first_seed: a.seed,
        eval_step_mm: a.step,
        predict_step_mm: a.predict_step,
        plan: a.plan.grid_plan(),
    };
    for (k, s) in scenarios.iter().enumerate() {
        if k > 0 {
            println!();
        }
        print!("{}", accuracy_study(*s, a.campaigns, &methods, &opts));
    }
    Ok(())
}
