//! `prrcal plan [--radius MM] [--step MM] [--orientations DEG,..] [--params FILE] -o JOINTS.csv`:
//! a checked grid plan as a joint-command table (and a Galil DMC program on request).

use super::args::params_arg;
use super::error::BadInput;
use anyhow::{Context, Result};
use clap::Args;
use prrcal::export::galil::{GalilOptions, galil_program};
use prrcal::export::joints_table::joints_table_csv;
use prrcal::measure::grid_plan::GridPlan;
use prrcal::model::workspace::DEFAULT_MAX_COND;
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct PlanArgs {
    /// Radius of the circle of targets (mm)
    #[arg(long, default_value_t = 10.0)]
    pub radius: f64,
    /// Lattice step (mm)
    #[arg(long, default_value_t = 2.5)]
    pub step: f64,
    /// Platform orientations, absolute (deg), one layer each; e.g. 60,57,63
    #[arg(long, value_delimiter = ',', default_values_t = [60.0], allow_hyphen_values = true)]
    pub orientations: Vec<f64>,
    /// Parameters the joint commands are computed with (.ron or .csv); default: nominal
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// Largest J1 condition number accepted
    #[arg(long, default_value_t = DEFAULT_MAX_COND)]
    pub max_cond: f64,
    /// Joint-command table to write (CSV)
    #[arg(short = 'o', long = "out")]
    pub out: PathBuf,
    /// Also write a Galil DMC motion program here
    #[arg(long)]
    pub galil: Option<PathBuf>,
    /// Encoder counts per mm for the Galil program (the paper's encoders: 20000)
    #[arg(long, default_value_t = 20_000.0)]
    pub counts_per_mm: f64,
}

pub fn run(a: &PlanArgs) -> Result<()> {
    for (name, v) in [("--radius", a.radius), ("--step", a.step), ("--max-cond", a.max_cond)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(BadInput(format!("{name} is {v}; expected a positive number")).into());
        }
    }
    if let Some(t) = a.orientations.iter().find(|t| !t.is_finite()) {
        return Err(BadInput(format!("--orientations contains {t}; expected degrees")).into());
    }
    let params = params_arg(&a.params)?;
    let mut plan = GridPlan::new(a.radius, a.step, &a.orientations);
    plan.max_cond = a.max_cond;
    let report = plan.commands(&params);
    for r in &report.rejected {
        eprintln!("rejected target {} {}: {}", r.index + 1, r.target, r.reason);
    }
    if report.accepted.is_empty() {
        return Err(BadInput(format!(
            "none of the {} targets can be commanded (see the reasons above)",
            report.rejected.len()
        ))
        .into());
    }
    std::fs::write(&a.out, joints_table_csv(&report.accepted))
        .with_context(|| format!("writing {}", a.out.display()))?;
    if let Some(g) = &a.galil {
        let opt = GalilOptions { counts_per_mm: a.counts_per_mm, ..Default::default() };
        let prog = galil_program(&report.accepted, &opt).map_err(|e| BadInput(e.to_string()))?;
        std::fs::write(g, prog).with_context(|| format!("writing {}", g.display()))?;
    }
    println!(
        "{} targets commandable, {} rejected; longest joint move {:.3} mm; written to {}",
        report.accepted.len(),
        report.rejected.len(),
        report.longest_move_mm(),
        a.out.display()
    );
    Ok(())
}
