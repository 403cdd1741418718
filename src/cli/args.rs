//! Command-line arguments shared by several subcommands: the stage's parameter file, the
//! paper's scenarios, the region of an analysis and the picture formats.

use super::BadInput;
use anyhow::{Context, Result};
use clap::ValueEnum;
use prrcal::analysis::{PaperScenario, Region};
use prrcal::export::params_file::load_params;
use prrcal::model::{Params, THETA0_DEG};
use std::path::PathBuf;

/// The parameters named on the command line, or the paper's stage.
pub fn params_arg(path: &Option<PathBuf>) -> Result<Params> {
    match path {
        Some(p) => load_params(p).with_context(|| format!("reading parameters from {}", p.display())),
        None => Ok(Params::nominal()),
    }
}

/// A scenario named on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PaperScenarioArg(pub PaperScenario);

impl std::str::FromStr for PaperScenarioArg {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        s.parse().map(PaperScenarioArg)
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
pub fn region_arg(r: RegionArg, step_mm: f64) -> Result<Region> {
    if !(step_mm.is_finite() && step_mm >= 0.1) {
        return Err(BadInput(format!("--step-mm {step_mm}; expected a step of at least 0.1 mm")).into());
    }
    Ok(match r {
        RegionArg::Grid => Region::paper_grid(),
        RegionArg::Workspace => Region::workspace_with_step(THETA0_DEG.to_radians(), step_mm)
            .map_err(|e| BadInput(format!("--step-mm: {e}")))?,
    })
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
