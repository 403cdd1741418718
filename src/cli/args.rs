//! Command-line arguments shared by several subcommands: the stage's parameter file, a
//! campaign's files, the paper's scenarios, the region of an analysis and the picture formats.

use super::error::BadInput;
use anyhow::{Context, Result};
use clap::builder::{EnumValueParser, TypedValueParser};
use clap::{Args, ValueEnum};
use prrcal::analysis::{MapArea, UniformErrors};
use prrcal::export::params_file::load_params;
use prrcal::identify::Method;
use prrcal::measure::grid_plan::GridPlan;
use prrcal::model::{Params, THETA0_DEG};
use std::path::PathBuf;

/// The grid plans known by name (`--plan` of `advise`, `simulate`, `accuracy`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub enum PlanArg {
    /// the paper's Fig. 7: 10 mm circle, 2.5 mm step, theta0 (49 targets)
    #[default]
    Fig7,
    /// Fig. 7 at theta0 and theta0 -/+ 3 deg (147 targets; beta and l3 observable)
    Fig7x3,
}

impl PlanArg {
    pub fn grid_plan(self) -> GridPlan {
        match self {
            PlanArg::Fig7 => GridPlan::paper(),
            PlanArg::Fig7x3 => GridPlan::paper_three_orientations(),
        }
    }
}

/// The identification methods as `--method` and `--methods` spell them (kebab case), with
/// their help; each is the core's [`Method`] of the same name (the core knows no command line).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
#[value(rename_all = "kebab-case")]
pub enum MethodArg {
    /// The paper's Eq. 14: per chain, first-order, SVD pseudo-inverse.
    Decoupled,
    /// Eq. 14 re-linearised at the estimate until it converges.
    DecoupledIterated,
    /// Output-error least squares on the exact forward kinematics, identifiable parameters only.
    Nonlinear,
    /// alpha, beta from the assistant measurements; the rest re-identified with them fixed.
    Combined,
    /// The paper's literal procedure: alpha, beta of a decoupled result replaced (reproduction).
    PaperReplace,
    /// Exact model over all 21 with the assistant values as priors.
    Fused,
}

impl From<MethodArg> for Method {
    fn from(m: MethodArg) -> Method {
        match m {
            MethodArg::Decoupled => Method::Decoupled,
            MethodArg::DecoupledIterated => Method::DecoupledIterated,
            MethodArg::Nonlinear => Method::Nonlinear,
            MethodArg::Combined => Method::Combined,
            MethodArg::PaperReplace => Method::PaperReplace,
            MethodArg::Fused => Method::Fused,
        }
    }
}

impl MethodArg {
    /// The parser of a [`Method`] argument: [`MethodArg`]'s names and help, the value converted.
    pub fn parser() -> impl TypedValueParser<Value = Method> {
        EnumValueParser::<MethodArg>::new().map(Method::from)
    }
}

/// A grid of the operator's own instead of a named plan (`advise`, `simulate`).
#[derive(Debug, Clone, Args)]
pub struct OwnGrid {
    /// A grid of your own instead of --plan: radius of the circle of targets (mm)
    #[arg(long)]
    pub radius: Option<f64>,
    /// ... its lattice step (mm)
    #[arg(long)]
    pub step: Option<f64>,
    /// ... its orientations, absolute (deg), e.g. 60,57,63
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub orientations: Option<Vec<f64>>,
}

impl OwnGrid {
    /// `named` when none of the three is given; else the operator's grid, 10 mm, 2.5 mm and
    /// theta0 for what is not given, each checked.
    pub fn or(&self, named: prrcal::measure::grid_plan::GridPlan) -> Result<prrcal::measure::grid_plan::GridPlan> {
        if self.radius.is_none() && self.step.is_none() && self.orientations.is_none() {
            return Ok(named);
        }
        let r = positive("--radius", self.radius.unwrap_or(10.0))?;
        let step = positive("--step", self.step.unwrap_or(2.5))?;
        let thetas = self.orientations.clone().unwrap_or_else(|| vec![THETA0_DEG]);
        if let Some(t) = thetas.iter().find(|t| !t.is_finite()) {
            return Err(BadInput(format!("--orientations contains {t}; expected degrees")).into());
        }
        Ok(prrcal::measure::grid_plan::GridPlan::new(r, step, &thetas))
    }
}

/// The parameters named on the command line, or the paper's stage.
pub fn params_arg(path: &Option<PathBuf>) -> Result<Params> {
    match path {
        Some(p) => load_params(p).with_context(|| format!("reading parameters from {}", p.display())),
        None => Ok(Params::nominal()),
    }
}

/// The files of one campaign and how precise its tracker is, as `calibrate` and `import` read
/// them (each command adds its own `--grid` and outputs).
#[derive(Debug, clap::Args)]
pub struct CampaignFiles {
    /// The stage as designed (.ron stage file or .csv parameter table)
    #[arg(long)]
    pub nominal: PathBuf,
    /// Assistant tracker points, a tracker export in any dialect (a label read n times: n rounds)
    #[arg(long)]
    pub assist: Option<PathBuf>,
    /// Use assistant points whose consistency checks fail far beyond their noise
    #[arg(long)]
    pub accept_inconsistent: bool,
    /// Joint readings at the assistant pose `q1_mm,q2_mm,q3_mm`, one row per round (gives d0)
    #[arg(long)]
    pub assist_joints: Option<PathBuf>,
    /// Validation moves, the grid's columns: held out for before/after statistics
    #[arg(long)]
    pub validation: Option<PathBuf>,
    /// Leave out grid rows with bad cells (each is listed) instead of refusing the file
    #[arg(long)]
    pub skip_bad_rows: bool,
    /// Tracker precision per coordinate (um): weights of the residuals and assistant values
    #[arg(long, alias = "tracker-sd-um", default_value_t = 10.0)]
    pub tracker_um: f64,
}

impl CampaignFiles {
    /// The tracker precision, refused unless it is a positive number of um.
    pub fn tracker_um(&self) -> Result<f64> {
        positive("--tracker-um", self.tracker_um)
    }
}

/// `value` when it is a positive finite number; otherwise a bad-input error naming `flag`.
pub fn positive(flag: &str, value: f64) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(BadInput(format!("{flag} is {value}; expected a positive number")).into())
    }
}

/// A scenario named on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct UniformErrorsArg(pub UniformErrors);

impl std::str::FromStr for UniformErrorsArg {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        s.parse().map(UniformErrorsArg)
    }
}

/// Where an analysis looks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum RegionArg {
    /// Every commandable node of a lattice over the reachable workspace at theta0.
    Workspace,
    /// The paper's Fig. 7 mapping: circle of radius 10 mm, step 2.5 mm (49 points).
    Grid,
}

/// The region of an analysis from the command line.
pub fn region_arg(r: RegionArg, step_mm: f64) -> Result<MapArea> {
    if !(step_mm.is_finite() && step_mm >= 0.1) {
        return Err(BadInput(format!("--step-mm {step_mm}; expected a step of at least 0.1 mm")).into());
    }
    Ok(match r {
        RegionArg::Grid => MapArea::paper_grid(),
        RegionArg::Workspace => MapArea::workspace_with_step(THETA0_DEG.to_radians(), step_mm)
            .map_err(|e| BadInput(format!("--step-mm: {e}")))?,
    })
}

/// Output format of tables.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub enum Format {
    /// Aligned columns for people (micrometre resolution).
    #[default]
    Table,
    /// CSV with full round-trip precision.
    Csv,
}

/// Which picture files to write.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub enum ImageFormat {
    /// Both PNG and SVG.
    #[default]
    Both,
    Png,
    Svg,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn method_arg_spells_every_method_as_the_core_names_it() {
        let args = MethodArg::value_variants();
        assert_eq!(args.len(), Method::ALL.len());
        for (a, m) in args.iter().zip(Method::ALL) {
            assert_eq!(Method::from(*a), m);
            assert_eq!(a.to_possible_value().unwrap().get_name(), m.name());
            assert_eq!(MethodArg::from_str(m.name(), false), Ok(*a));
        }
    }
}
