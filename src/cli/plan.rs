//! `prrcal plan [--radius MM] [--step MM] [--orientations DEG,..] [--params FILE] -o JOINTS.csv
//! [--galil PROG.dmc [--wait-input N [--trigger-output M] | --wait-host]] [--galil-ik IK.dmc]`:
//! a checked grid plan as a joint-command table, and on request a Galil DMC program (with
//! its target arrays in `PROG.arrays.qd`, the controller's `QD` downloads) and the
//! calibrated IK as DMC subroutines (inside the grid program when both are asked, so that
//! one download holds both). Nothing is written when anything is refused.

use super::args::params_arg;
use super::error::BadInput;
use super::output::write_atomic;
use anyhow::Result;
use clap::Args;
use prrcal::analysis::provenance::joints_about;
use prrcal::export::galil::ik::{dmc_ik, ik_routines};
use prrcal::export::galil::{
    DEFAULT_MC_TIMEOUT_MS, DMC40X0_ARRAY_ELEMENTS, GalilOptions, TrackerWait, galil_files, write_galil,
};
use prrcal::export::joints_table::joints_table_csv;
use prrcal::measure::grid_plan::{GridPlan, RejectedTarget};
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
    /// Also write a Galil DMC motion program here (its target arrays beside it as the
    /// controller's QD downloads, NAME.arrays.qd)
    #[arg(long)]
    pub galil: Option<PathBuf>,
    /// Encoder counts per mm for the Galil program (the paper's encoders: 20000)
    #[arg(long, default_value_t = 20_000.0)]
    pub counts_per_mm: f64,
    /// Axis letters of chains 1, 2, 3
    #[arg(long, default_value = "ABC")]
    pub axes: String,
    /// Wait after each move settles, before the encoders are logged (ms); without
    /// --wait-input or --wait-host the tracker's measuring time
    #[arg(long, default_value_t = 3000)]
    pub settle_ms: u32,
    /// Wait at each target for this digital input (the tracker's "done"): low, then high
    #[arg(long, conflicts_with = "wait_host")]
    pub wait_input: Option<u32>,
    /// With --wait-input: hold this output high while waiting (the tracker's trigger)
    #[arg(long, requires = "wait_input")]
    pub trigger_output: Option<u32>,
    /// Wait at each target until the host sends HOSTGO=1 (the program prints PRR WAIT n)
    #[arg(long)]
    pub wait_host: bool,
    /// Array elements of the controller (DMC-40x0: 24000)
    #[arg(long, default_value_t = DMC40X0_ARRAY_ELEMENTS)]
    pub array_elements: usize,
    /// How long MC waits for an axis in position after its profile ends (TW, ms; 1 to 32767)
    #[arg(long, default_value_t = DEFAULT_MC_TIMEOUT_MS)]
    pub mc_timeout_ms: u32,
    /// Also write the calibrated IK (of --params) as DMC subroutines #IKQ, #CALMOVE here (a
    /// program of its own; with --galil the grid program carries them too)
    #[arg(long)]
    pub galil_ik: Option<PathBuf>,
}

pub fn run(a: &PlanArgs) -> Result<()> {
    for (name, v) in [("--radius", a.radius), ("--step", a.step), ("--max-cond", a.max_cond)] {
        super::args::positive(name, v)?;
    }
    if let Some(t) = a.orientations.iter().find(|t| !t.is_finite()) {
        return Err(BadInput(format!("--orientations contains {t}; expected degrees")).into());
    }
    let params = params_arg(&a.params)?;
    let mut plan = GridPlan::new(a.radius, a.step, &a.orientations);
    plan.max_cond = a.max_cond;
    let report = plan.commands(&params);
    say_rejected(&report.rejected);
    let with = a.params.as_ref().map(|p| format!(" with the parameters of {}", p.display())).unwrap_or_default();
    if report.accepted.is_empty() {
        return Err(BadInput(format!(
            "none of the {} targets can be commanded{with} (see the reasons above)",
            report.rejected.len()
        ))
        .into());
    }
    let set = match &a.params {
        Some(p) => format!("the parameters of {}, by inverse kinematics", p.display()),
        None => "nominal: the paper's stage (fixtures/nominal.ron), by inverse kinematics (uncalibrated)".into(),
    };
    let about = joints_about(&set, None, &prrcal::session::Timestamp::now().to_string());
    // Everything is built and checked before anything is written: a refusal writes nothing.
    let theta0 = a.orientations.iter().sum::<f64>() / a.orientations.len().max(1) as f64;
    let ik = match &a.galil_ik {
        Some(_) => Some((
            dmc_ik(&params, theta0, a.counts_per_mm, &a.axes).map_err(|e| BadInput(e.to_string()))?,
            ik_routines(&params, theta0, a.counts_per_mm, &a.axes).map_err(|e| BadInput(e.to_string()))?,
        )),
        None => None,
    };
    let galil = a.galil.as_ref().map(|g| (g, galil_options(a, ik.as_ref().map(|(_, routines)| routines.clone()))));
    if let Some((_, opt)) = &galil {
        // A refusal (range, array memory) is the operator's to fix: exit 2 with the reason.
        galil_files(&report.accepted, opt).map_err(|e| BadInput(e.to_string()))?;
    }
    write_atomic(&a.out, joints_table_csv(&report.accepted, Some(&about)).as_bytes())?;
    if let Some((g, opt)) = galil {
        let written = write_galil(g, &report.accepted, &opt).map_err(|e| match e {
            prrcal::files::FileError::Bad { msg, .. } => anyhow::Error::from(BadInput(msg)),
            other => anyhow::Error::from(other),
        })?;
        for (what, p) in written {
            println!("{what}: {}", p.display());
        }
    }
    if let (Some(path), Some((alone, _))) = (&a.galil_ik, &ik) {
        write_atomic(path, alone.as_bytes())?;
        println!("calibrated IK subroutines (#IKQ, #CALMOVE about theta {theta0} deg): {}", path.display());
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

/// Every rejected target with its reason; many alike (a parameter file that reaches
/// nothing) in one line with their count.
fn say_rejected(rejected: &[RejectedTarget]) {
    let shape = |r: &str| r.chars().filter(|c| !c.is_ascii_digit() && *c != '.' && *c != '-').collect::<String>();
    let mut shown: Vec<(String, Vec<usize>)> = Vec::new();
    for r in rejected {
        let key = shape(&r.reason);
        match shown.iter_mut().find(|(k, _)| *k == key) {
            Some((_, v)) if v.len() >= 2 => v.push(r.index),
            Some((_, v)) => {
                v.push(r.index);
                eprintln!("rejected target {} {}: {}", r.index + 1, r.target, r.reason);
            }
            None => {
                shown.push((key, vec![r.index]));
                eprintln!("rejected target {} {}: {}", r.index + 1, r.target, r.reason);
            }
        }
    }
    for (_, v) in shown.iter().filter(|(_, v)| v.len() > 2) {
        eprintln!("rejected {} more target(s) for the same reason as target {}", v.len() - 2, v[0] + 1);
    }
}

/// The Galil program's options from the command line (`ik`: the calibrated IK routines it
/// carries, when asked).
fn galil_options(a: &PlanArgs, ik: Option<String>) -> GalilOptions {
    let wait = match (a.wait_input, a.wait_host) {
        (Some(input), _) => TrackerWait::Input { input, trigger: a.trigger_output },
        (None, true) => TrackerWait::Host,
        (None, false) => TrackerWait::Fixed,
    };
    GalilOptions {
        counts_per_mm: a.counts_per_mm,
        axes: a.axes.clone(),
        settle_ms: a.settle_ms,
        wait,
        array_elements: a.array_elements,
        mc_timeout_ms: a.mc_timeout_ms,
        about: vec![format!(
            "plan: r {} mm, step {} mm, theta {:?} deg, joints of {}",
            a.radius,
            a.step,
            a.orientations,
            a.params.as_ref().map_or("the nominal parameters".to_string(), |p| p.display().to_string())
        )],
        ik,
        ..Default::default()
    }
}
