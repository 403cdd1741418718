//! `prrcal map`: error distribution maps (paper Figs. 6, 8, 15) and error curves (Fig. 16),
//! as PNG and SVG files with a CSV of the values.

use super::args::{ImageFormat, RegionArg, UniformErrorsArg, params_arg, region_arg};
use super::error::BadInput;
use super::output::{fixed, write_atomic, write_figure};
use anyhow::{Context, Result};
use clap::Args;
use prrcal::analysis::figures::{DEFAULT_SIZE, Figure};
use prrcal::analysis::maps::orientations;
use prrcal::analysis::{ErrorCurves, ErrorMap, MapQuantity, ParamErrors, UniformErrors};
use prrcal::files::exact;
use prrcal::measure::GridObservation;
use prrcal::measure::grid_csv::read_grid_csv;
use prrcal::sim::Scenario;
use prrcal::sim::campaign::{CampaignConfig, simulate};
use std::path::{Path, PathBuf};

#[derive(Debug, Args)]
pub struct MapArgs {
    /// The paper's uniform errors, every angle error the same and every length error the same
    /// (fig6: alpha errors 0.01 deg only; fig8: angles 0.01 deg and lengths 0.01 mm; fig3,
    /// fig4, fig5 as in `prrcal gesi`). Default: fig8
    #[arg(long, conflicts_with_all = ["truth", "simulate", "grid"])]
    pub scenario: Option<UniformErrorsArg>,
    /// Measured maps and curves (Figs. 15-18) from a grid measurement file
    /// (target_x_mm,...,meas_theta_deg, as `prrcal simulate` writes)
    #[arg(long, conflicts_with_all = ["truth", "simulate"])]
    pub grid: Option<PathBuf>,
    /// Parameters the controller commands with (.ron or .csv); default: the paper's stage
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// True parameters of the stage (.ron or .csv): map the exact errors
    /// FK_truth(IK_params(X)) - X and the first-order prediction J(params) (truth - params)
    #[arg(long, conflicts_with = "simulate")]
    pub truth: Option<PathBuf>,
    /// Measured maps (Figs. 15, 16) from a simulated campaign with this seed: the paper's
    /// Fig. 7 plan commanded by nominal IK on a stage with hidden errors (--sim-scenario)
    #[arg(long)]
    pub simulate: Option<u64>,
    /// The simulated stage's hidden errors: one seeded draw of normal errors of the sizes of the
    /// paper's Figs. 3, 4, 5 (fig3, fig4, fig5; not --scenario's uniform errors)
    #[arg(long, default_value = "fig4", requires = "simulate")]
    pub sim_scenario: String,
    /// Over what: the paper's Fig. 7 grid (default) or the reachable workspace at theta0
    #[arg(long, value_enum, default_value_t = RegionArg::Grid)]
    pub region: RegionArg,
    /// Lattice step (mm) of the workspace region
    #[arg(long, default_value_t = 1.0)]
    pub step_mm: f64,
    /// Folder for the figures and CSV files (created if missing)
    #[arg(long)]
    pub out: PathBuf,
    #[arg(long, value_enum, default_value_t)]
    pub image: ImageFormat,
}

/// The values of a map as CSV: one row per node that holds a value.
pub fn map_csv(m: &ErrorMap) -> String {
    let mut s = String::from("x_mm,y_mm,theta_deg,dx_mm,dy_mm,dp_mm,dtheta_deg\n");
    for (x, y, e) in m.points() {
        s.push_str(&format!(
            "{},{},{},{},{},{},{}\n",
            exact(x),
            exact(y),
            exact(m.theta.to_degrees()),
            exact(e.dx_mm),
            exact(e.dy_mm),
            exact(e.dp_mm()),
            exact(e.dtheta.to_degrees())
        ));
    }
    s
}

/// Write a map: its four heatmaps, the paper's four-panel figure and its CSV; print ranges.
fn write_map(dir: &Path, stem: &str, title: &str, m: &ErrorMap, image: ImageFormat) -> Result<()> {
    for q in MapQuantity::ALL {
        let fig = Figure::Heatmap { field: m.field(q), title: format!("{title}: {}", q.label()), overlays: vec![] };
        write_figure(dir, &format!("{stem}_{}", q.name()), &fig, image, DEFAULT_SIZE)?;
    }
    write_figure(
        dir,
        &format!("{stem}_panels"),
        &Figure::MapPanels { map: m, title: title.to_string() },
        image,
        DEFAULT_SIZE,
    )?;
    write_atomic(&dir.join(format!("{stem}.csv")), map_csv(m).as_bytes())?;
    println!("{title} ({} points)", m.len());
    println!("  {:<12} {:>10} {:>10} {:>10}   smallest at (x, y mm)", "", "min", "max", "origin");
    for q in MapQuantity::ALL {
        let (lo, hi) = m.range(q).unwrap_or((0.0, 0.0));
        let origin = m.at(0.0, 0.0).map_or("-".to_string(), |e| fixed(q.value(&e), 4));
        let at = m.argmin(q).map_or(String::new(), |(x, y, _)| format!("({x:.1}, {y:.1})"));
        let name = format!("{} ({})", q.name(), q.unit());
        println!("  {name:<12} {:>10} {:>10} {origin:>10}   {at}", fixed(lo, 4), fixed(hi, 4));
    }
    Ok(())
}

/// Maps per orientation and the curves along the grid order of measured observations.
fn write_measured(dir: &Path, obs: &[GridObservation], source: &str, image: ImageFormat) -> Result<()> {
    for (k, theta) in orientations(obs).into_iter().enumerate() {
        let m = ErrorMap::measured(obs, theta)?;
        let stem = if k == 0 { "measured".to_string() } else { format!("measured_{k}") };
        let title = format!("Measured errors ({source}), theta {:.2} deg", theta.to_degrees());
        write_map(dir, &stem, &title, &m, image)?;
    }
    let curves = ErrorCurves::from_observations(obs)?;
    let title = format!("Measured error curves along the grid order ({source})");
    write_figure(dir, "measured_curves", &Figure::Curves { curves: &curves, title }, image, DEFAULT_SIZE)?;
    println!(
        "along the grid order ({} points): |dx| up to {:.4} mm, |dy| up to {:.4} mm, |dtheta| up to {:.4} deg",
        obs.len(),
        curves.max_abs(MapQuantity::Dx),
        curves.max_abs(MapQuantity::Dy),
        curves.max_abs(MapQuantity::Dtheta)
    );
    Ok(())
}

pub fn run(a: &MapArgs) -> Result<()> {
    let p = params_arg(&a.params)?;
    let region = region_arg(a.region, a.step_mm)?;
    let where_ = region.describe();
    if let Some(path) = &a.grid {
        let f = read_grid_csv(path, false)?;
        write_measured(&a.out, &f.observations, &path.display().to_string(), a.image)?;
    } else if let Some(seed) = a.simulate {
        let sc = Scenario::from_name(&a.sim_scenario)
            .ok_or_else(|| BadInput(format!("--sim-scenario `{}`; expected fig3, fig4 or fig5", a.sim_scenario)))?;
        let c = simulate(&CampaignConfig::paper(sc, seed)).context("simulating the campaign")?;
        write_measured(&a.out, &c.grid, &format!("simulated {sc}, seed {seed}"), a.image)?;
    } else if let Some(tp) = &a.truth {
        let truth = params_arg(&Some(tp.clone()))?;
        let s = ParamErrors::between(&p, &truth).map_err(|e| BadInput(format!("{}: {e}", tp.display())))?;
        let exact_map = ErrorMap::exact(&p, &truth, &region)?;
        write_map(&a.out, "exact", &format!("Exact errors of the true stage, {where_}"), &exact_map, a.image)?;
        let lin = ErrorMap::predicted(&p, &region, &s.dq)?;
        write_map(&a.out, "predicted", &format!("First-order prediction J dq, {where_}"), &lin, a.image)?;
    } else {
        let sc = a.scenario.map_or(UniformErrors::SmallMapped, |s| s.0);
        let s = sc.errors();
        let m = ErrorMap::predicted(&p, &region, &s.dq)?;
        write_map(&a.out, sc.name(), &format!("Predicted error distribution, {}, {where_}", s.name), &m, a.image)?;
    }
    eprintln!("figures written to {}", a.out.display());
    Ok(())
}
