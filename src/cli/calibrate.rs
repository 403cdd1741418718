//! `prrcal calibrate --nominal N.ron --assist POINTS.csv --assist-joints Q.csv --grid GRID.csv
//! [--validation V.csv] [--method NAME] --export OUT.csv|OUT.ron`: identify the parameters
//! and print the identification, identifiability and validation reports.

use super::args::{CampaignFiles, MethodArg, positive};
use super::error::BadInput;
use anyhow::{Context, Result};
use clap::Args;
use prrcal::export::params_file::{load_params, save_params};
use prrcal::files::FileError;
use prrcal::identify::{IdentifyError, IdentifyInput, MIN_POSES, Method, PoseSigma, identify, tolerance, validate};
use prrcal::identify::{identifiability_text, identification_text, pose_problem, validation_text};
use prrcal::measure::assist::{AssistInput, AssistOptions, assist};
use prrcal::measure::grid_csv::{GridFile, read_grid_csv};
use prrcal::measure::tracker_csv::read_joints_csv;
use prrcal::model::Params;
use prrcal::model::kinematics::Prepared;
use std::path::{Path, PathBuf};

#[derive(Debug, Args)]
pub struct CalibrateArgs {
    #[command(flatten)]
    pub files: CampaignFiles,
    /// Grid measurements (target, joints commanded, measured pose)
    #[arg(long)]
    pub grid: PathBuf,
    /// decoupled, decoupled-iterated, nonlinear, combined, paper-replace or fused
    #[arg(long, value_parser = MethodArg::parser(), default_value_t)]
    pub method: Method,
    /// Where to write the identified parameters (.csv or .ron)
    #[arg(long)]
    pub export: PathBuf,
    /// Manufacturing tolerance (1 sigma) of the angles, for the predicted error (deg)
    #[arg(long, default_value_t = 0.1)]
    pub tolerance_deg: f64,
    /// Manufacturing tolerance (1 sigma) of the lengths, for the predicted error (mm)
    #[arg(long, default_value_t = 0.1)]
    pub tolerance_mm: f64,
    /// The stage's per-joint repeatability, 1 sigma (um): its scatter through the kinematics
    /// weighs the grid poses beside the tracker's noise (as a session of `simulate
    /// --repeatability-um` does). 0: the tracker alone
    #[arg(long, default_value_t = 0.0)]
    pub repeatability_um: f64,
}

fn export_kind(p: &Path) -> Result<()> {
    match p.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
        Some("csv" | "ron") => Ok(()),
        _ => Err(BadInput(format!("--export {}: expected a .csv or .ron file name", p.display())).into()),
    }
}

/// An identification error as the CLI reports it: the input's fault (exit 2) or not (1).
fn map_identify_error(e: IdentifyError, grid: &Path, assist: Option<&Path>) -> anyhow::Error {
    match e {
        IdentifyError::TooFewPoses { .. } => BadInput(format!("{}: {e}", grid.display())).into(),
        IdentifyError::NeedsAssist { .. } => BadInput(format!("{e}: give --assist POINTS.csv")).into(),
        // A bad assistant value comes from the --assist file: name that file, not the grid.
        IdentifyError::BadInput { ref what } if what.starts_with("assistant") && assist.is_some() => {
            BadInput(format!("{}: {e}", assist.unwrap_or(grid).display())).into()
        }
        IdentifyError::BadInput { .. } => BadInput(e.to_string()).into(),
        other => anyhow::Error::new(other).context(format!("identifying from {}", grid.display())),
    }
}

/// A grid file with every fault named at once: bad cells, rows the nominal stage cannot
/// reach from their joints, and, because of them, too few poses left. Without
/// `skip_bad_rows` bad cells are refused; unusable rows are left out either way, and each
/// left-out row is listed with its line and why.
fn checked_grid(path: &Path, nominal: &Params, skip_bad_rows: bool) -> Result<GridFile> {
    let mut file = read_grid_csv(path, true)?;
    let kinematics = Prepared::new(nominal);
    let mut unusable = Vec::new();
    let mut kept = GridFile { observations: Vec::new(), lines: Vec::new(), skipped: Vec::new() };
    for (o, &line) in file.observations.iter().zip(&file.lines) {
        // A target the stage cannot reach was never commanded as planned: its joints are
        // not the plan's, whatever they are.
        let problem = pose_problem(&kinematics, o).or_else(|| {
            prrcal::model::inverse(nominal, &o.target).err().map(|e| format!("the target is out of reach: {e}"))
        });
        match problem {
            Some(why) => unusable.push(FileError::bad(path, Some(line), None, format!("target {}: {why}", o.target))),
            None => {
                kept.observations.push(*o);
                kept.lines.push(line);
            }
        }
    }
    let cells = std::mem::take(&mut file.skipped);
    let n = kept.observations.len();
    let too_few = n < MIN_POSES;
    if too_few || (!skip_bad_rows && !cells.is_empty()) {
        let mut all: Vec<FileError> = cells.into_iter().chain(unusable).collect();
        let left_out = all.len();
        let summary = if too_few {
            format!(
                "{n} usable poses, at least {MIN_POSES} needed (each chain has seven parameters, paper Eq. 14); {left_out} fault(s) above"
            )
        } else {
            format!(
                "{left_out} fault(s) above; fix the bad cells or pass --skip-bad-rows to proceed without those rows"
            )
        };
        all.push(FileError::bad(path, None, None, summary));
        return Err(BadInput(FileError::Many(all).to_string()).into());
    }
    for e in cells.iter().chain(&unusable) {
        eprintln!("warning: left out {e}");
    }
    kept.skipped = cells.into_iter().chain(unusable).collect();
    Ok(kept)
}

pub fn run(a: &CalibrateArgs) -> Result<()> {
    let f = &a.files;
    let tracker_um = f.tracker_um()?;
    positive("--tolerance-deg", a.tolerance_deg)?;
    positive("--tolerance-mm", a.tolerance_mm)?;
    export_kind(&a.export)?;
    let nominal =
        load_params(&f.nominal).with_context(|| format!("reading the nominal stage from {}", f.nominal.display()))?;
    let grid = checked_grid(&a.grid, &nominal, f.skip_bad_rows)?;
    let report = match &f.assist {
        Some(points) => {
            let file = super::assist::read_points(
                points,
                "assistant points (--assist)",
                AssistOptions::default().w_axis_mm,
                &nominal,
            )?;
            let joints = match &f.assist_joints {
                Some(p) => read_joints_csv(p)?,
                None => Vec::new(),
            };
            let opt = AssistOptions { nominal, tracker_sd_um: tracker_um, ..AssistOptions::default() };
            let r = assist(&AssistInput::from_file(&file, joints), &opt)
                .map_err(|e| BadInput(format!("{}: {e}", points.display())))?;
            for m in &r.missing {
                eprintln!("warning: assistant points: {m}");
            }
            for w in &r.warnings {
                eprintln!("warning: assistant points: {w}");
            }
            for n in &r.notes {
                eprintln!("note: assistant points: {n}");
            }
            super::assist::refuse_inconsistent(&r.failures, f.accept_inconsistent, points)?;
            Some(r)
        }
        None => {
            if f.assist_joints.is_some() {
                return Err(BadInput("--assist-joints given without --assist POINTS.csv".into()).into());
            }
            None
        }
    };
    if !(a.repeatability_um.is_finite() && a.repeatability_um >= 0.0) {
        return Err(BadInput(format!("--repeatability-um is {}; expected a number >= 0", a.repeatability_um)).into());
    }
    let knobs = prrcal::model::nongeometric::Imperfections {
        repeatability_um: a.repeatability_um,
        ..prrcal::model::nongeometric::Imperfections::ideal()
    };
    let tracker = PoseSigma::tracker_um(tracker_um, nominal.chains[0].l3);
    let precision =
        knobs.pose_covariance(&nominal, &prrcal::model::home()).map_or(tracker, |c| tracker.with_scatter(&c));
    let mut input = IdentifyInput::new(nominal, &grid.observations, report.as_ref().map(|r| &r.assist), precision);
    input.tolerance = tolerance(a.tolerance_deg, a.tolerance_mm);
    let id = identify(&input, a.method).map_err(|e| map_identify_error(e, &a.grid, f.assist.as_deref()))?;

    print!("{}", identification_text(&id, &nominal));
    println!();
    print!("{}", identifiability_text(&id.identifiability));
    if let Some(vpath) = &f.validation {
        let vfile = checked_grid(vpath, &nominal, f.skip_bad_rows)?;
        let v = validate(&id.params, id.covariance.as_ref(), &nominal, &vfile.observations, &precision)
            .map_err(|e| map_identify_error(e, vpath, None))
            .with_context(|| format!("validating on {}", vpath.display()))?;
        println!();
        print!("{}", validation_text(&v));
    }
    let name = format!("identified by prrcal calibrate --method {} from {}", id.method, a.grid.display());
    save_params(&a.export, &name, &id.params).with_context(|| format!("writing {}", a.export.display()))?;
    println!();
    println!("identified parameters written to {}", a.export.display());
    Ok(())
}
