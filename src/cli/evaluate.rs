//! `prrcal evaluate --params P.csv --truth T.csv [--stage stage.ron --after-h H]`: the true
//! residual error of a stage calibrated with P, beside the nominal parameters, on dense
//! lattices; with the stage's knobs, also the stage in use (approached from above, later).

use super::args::Format;
use super::error::BadInput;
use super::output::fixed;
use anyhow::{Context, Result};
use clap::Args;
use prrcal::export::params_file::load_params;
use prrcal::files::exact;
use prrcal::model::Params;
use prrcal::model::nongeometric::{Imperfections, UseCase};
use prrcal::sim::evaluate::{EVAL_STEP_MM, RegionAccuracy};
use prrcal::sim::{EvalSet, evaluate, evaluate_against_nominal};
use std::path::{Path, PathBuf};

#[derive(Debug, Args)]
pub struct EvaluateArgs {
    /// Calibrated parameters (.csv or .ron)
    #[arg(long)]
    pub params: PathBuf,
    /// The true parameters (a simulation's truth.csv)
    #[arg(long)]
    pub truth: PathBuf,
    /// Lattice step (mm)
    #[arg(long, default_value_t = EVAL_STEP_MM)]
    pub step: f64,
    /// The simulated stage's non-geometric terms (the stage.ron `simulate --out` writes): the
    /// truth in use is reported too, approached from both sides, at the grid's time and later
    #[arg(long)]
    pub stage: Option<PathBuf>,
    /// With --stage: hours after the middle of the calibration grid for the later rows
    #[arg(long, default_value_t = 1.0, requires = "stage")]
    pub after_h: f64,
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
}

/// The stage's knobs from a stage.ron, checked.
fn load_stage(path: &Path) -> Result<Imperfections> {
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let k: Imperfections = prrcal::session::codec::from_ron(path, &text).map_err(|e| {
        BadInput(format!("{e}; expected the stage's knobs as `simulate --out` writes them (stage.ron)"))
    })?;
    k.check().map_err(|e| BadInput(format!("{}: {e}", path.display())))?;
    Ok(k)
}

pub fn run(a: &EvaluateArgs) -> Result<()> {
    if !(a.step.is_finite() && a.step >= 0.05) {
        return Err(BadInput(format!("--step is {}; expected at least 0.05 mm", a.step)).into());
    }
    if !(a.after_h.is_finite() && a.after_h >= 0.0) {
        return Err(BadInput(format!("--after-h is {}; expected hours >= 0", a.after_h)).into());
    }
    let stage = a.stage.as_deref().map(load_stage).transpose()?;
    let params = load_params(&a.params).with_context(|| format!("reading parameters from {}", a.params.display()))?;
    let truth = load_params(&a.truth).with_context(|| format!("reading the truth from {}", a.truth.display()))?;
    let set = EvalSet::with_step(a.step);
    let c = evaluate_against_nominal(&truth, &params, &set);
    let both: Vec<(&str, &RegionAccuracy)> = c
        .calibrated
        .regions
        .iter()
        .map(|r| ("calibrated", r))
        .chain(c.nominal.regions.iter().map(|r| ("nominal", r)))
        .collect();
    match a.format {
        Format::Csv => {
            println!("region,params,n,failed,rms_um,max_um,rms_arcsec,max_arcsec");
            for (who, r) in &both {
                let [rms, max, rms_t, max_t] = numbers(r).map(|v| v.map(exact).unwrap_or_default());
                println!("{},{who},{},{},{rms},{max},{rms_t},{max_t}", r.name, r.n, r.failed);
            }
        }
        Format::Table => {
            println!("true residual error, lattice step {} mm (calibrated | nominal)", a.step);
            println!(
                "{:<14} {:>6} {:>10} {:>10} {:>11} {:>11} | {:>10} {:>10} {:>11} {:>11}",
                "region",
                "n",
                "rms_um",
                "max_um",
                "rms_arcsec",
                "max_arcsec",
                "rms_um",
                "max_um",
                "rms_arcsec",
                "max_arcsec"
            );
            for (r, n) in c.calibrated.regions.iter().zip(&c.nominal.regions) {
                let ([r1, r2, r3, r4], [n1, n2, n3, n4]) = (cells(r), cells(n));
                println!(
                    "{:<14} {:>6} {r1:>10} {r2:>10} {r3:>11} {r4:>11} | {n1:>10} {n2:>10} {n3:>11} {n4:>11}",
                    r.name, r.n
                );
            }
            for (who, r) in &both {
                if r.failed > 0 {
                    println!(
                        "note: {} of {} targets of {} could not be run with the {who} parameters",
                        r.failed, r.n, r.name
                    );
                }
            }
        }
    }
    if let Some(k) = stage {
        print_in_use(a, &k, &truth, &params, &set);
    }
    Ok(())
}

/// The calibrated stage in use: the truth as the grid saw it moved to each use case.
fn print_in_use(a: &EvaluateArgs, k: &Imperfections, truth: &Params, params: &Params, set: &EvalSet) {
    let cases = UseCase::four(a.after_h);
    let evals: Vec<_> = cases.iter().map(|u| evaluate(&k.in_use(truth, u), params, set)).collect();
    let scatter = |r: &prrcal::sim::evaluate::EvalRegion| k.scatter_rms(truth, &r.targets);
    match a.format {
        Format::Csv => {
            for (u, e) in cases.iter().zip(&evals) {
                let who =
                    format!("in_use_{}_{}h", if u.from_above { "above" } else { "below" }, exact(u.hours_after_grid));
                for r in &e.regions {
                    let [rms, max, rms_t, max_t] = numbers(r).map(|v| v.map(exact).unwrap_or_default());
                    println!("{},{who},{},{},{rms},{max},{rms_t},{max_t}", r.name, r.n, r.failed);
                }
            }
            for r in set.regions() {
                if let Some((um, arcsec)) = scatter(r) {
                    println!("{},scatter_of_one_move,{},0,{},,{},", r.name, r.targets.len(), exact(um), exact(arcsec));
                }
            }
        }
        Format::Table => {
            println!();
            println!(
                "the calibrated stage in use (truth in use: reversal {} um, drift {} um/h, repeatability {} um per joint)",
                k.reversal_um, k.drift_um_per_h, k.repeatability_um
            );
            println!(
                "{:<14} {:<36} {:>10} {:>10} {:>11} {:>11}",
                "  region", "approached", "rms_um", "max_um", "rms_arcsec", "max_arcsec"
            );
            for (k_region, region) in set.regions().iter().enumerate() {
                for (u, e) in cases.iter().zip(&evals) {
                    let [a, b, c, d] = cells(&e.regions[k_region]);
                    println!("  {:<12} {:<36} {a:>10} {b:>10} {c:>11} {d:>11}", region.name, u.words());
                }
            }
            let words: Vec<String> = set
                .regions()
                .iter()
                .filter_map(|r| {
                    scatter(r)
                        .map(|(um, arcsec)| format!("{} {} um, {} arcsec", r.name, fixed(um, 2), fixed(arcsec, 1)))
                })
                .collect();
            if !words.is_empty() {
                println!(
                    "each move also scatters about these (1 sigma, RMS over the region; not in the rows above): {}",
                    words.join("; ")
                );
            }
        }
    }
}

/// A region's rms_um, max_um, rms_arcsec, max_arcsec; `None` where none of its targets could be run.
fn numbers(r: &RegionAccuracy) -> [Option<f64>; 4] {
    let f = r.figure;
    [f.map(|f| f.rms_um), f.map(|f| f.max_um), f.map(|f| f.rms_arcsec), f.map(|f| f.max_arcsec)]
}

/// The same for the table: um to 2 decimals, arcsec to 1, "-" where none could be run.
fn cells(r: &RegionAccuracy) -> [String; 4] {
    let [a, b, c, d] = numbers(r);
    let opt = |v: Option<f64>, d: usize| v.map(|x| fixed(x, d)).unwrap_or_else(|| "-".into());
    [opt(a, 2), opt(b, 2), opt(c, 1), opt(d, 1)]
}
