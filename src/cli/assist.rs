//! `prrcal assist POINTS [--joints Q.csv] [--accept-inconsistent] [--format table|csv]`: the
//! parameters the assistant measurements give, with their uncertainty and every consistency
//! warning. POINTS is a tracker export in any dialect `tracker_csv` reads; what was detected is
//! said in one line on stderr. Also the helpers `import` and `calibrate` read points with.

use super::args::Format;
use super::output::fixed;
use anyhow::{Context, Result};
use clap::Args;
use prrcal::files::exact;
use prrcal::measure::assist::GROSS_SIGMAS;
use prrcal::measure::assist::{AssistInput, AssistOptions, AssistReport, assist};
use prrcal::measure::tracker_csv::scale::check_scale;
use prrcal::measure::tracker_csv::{TrackerReadings, read_joints_csv, read_tracker_csv};
use prrcal::model::{N_CHAINS, ParamKind, Params, param_index};
use std::path::{Path, PathBuf};

#[derive(Debug, Args)]
pub struct AssistArgs {
    /// Tracker points: a tracker export (CSV, semicolon, tab or SpatialAnalyzer ASCII; see the
    /// README); repeated labels are rounds
    pub points: PathBuf,
    /// Joint readings at the assistant pose: `q1_mm,q2_mm,q3_mm` (one row per round); gives d0
    #[arg(long)]
    pub joints: Option<PathBuf>,
    /// Tracker noise per coordinate (um), used when the rounds cannot estimate it
    #[arg(long, alias = "tracker-sd-um", default_value_t = 10.0)]
    pub tracker_um: f64,
    /// Distance of W_csx and W_csy from W_cso the set-up was built with (mm)
    #[arg(long, default_value_t = 20.0)]
    pub w_axis_mm: f64,
    /// Use the points even when consistency checks fail far beyond their noise
    #[arg(long)]
    pub accept_inconsistent: bool,
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
}

/// Read a tracker export of assistant points: what was detected and whether the geometry
/// agrees with the unit, in one line on stderr (`what` names the file by its role). A scale that
/// another unit explains is refused (exit 2), naming the unit.
pub(super) fn read_points(path: &Path, what: &str, w_axis_mm: f64, nominal: &Params) -> Result<TrackerReadings> {
    let file = read_tracker_csv(path)?;
    let scale = check_scale(&file, path, w_axis_mm, nominal)?;
    let scale = scale.map_or_else(
        || "; the geometry cannot check the unit (no W, B-C or P-C pair)".to_string(),
        |s| format!("; {s}"),
    );
    // The path is not repeated here: an error after this line names it, once.
    eprintln!("read {what}: {}{scale}", file.detected);
    for w in &file.warnings {
        eprintln!("warning: {w}");
    }
    Ok(file)
}

/// Refuse points whose consistency checks fail far beyond their noise unless accepted.
pub(super) fn refuse_inconsistent(failures: &[String], accept: bool, path: &Path) -> Result<()> {
    if failures.is_empty() {
        return Ok(());
    }
    if accept {
        eprintln!("accepted: {} consistency failure(s) of {} (--accept-inconsistent)", failures.len(), path.display());
        return Ok(());
    }
    Err(super::error::BadInput(format!(
        "{}: {} consistency check(s) fail by more than {GROSS_SIGMAS} sigma of the point noise beyond their \
         tolerance: {}. Check those points (label, unit, the point measured); to use them anyway pass \
         --accept-inconsistent",
        path.display(),
        failures.len(),
        failures.join("; ")
    ))
    .into())
}

pub fn run(a: &AssistArgs) -> Result<()> {
    super::args::positive("--tracker-um", a.tracker_um)?;
    if !(a.w_axis_mm.is_finite() && a.w_axis_mm > 0.0) {
        return Err(
            super::error::BadInput(format!("--w-axis-mm is {}; expected a positive distance", a.w_axis_mm)).into()
        );
    }
    let opt = AssistOptions { tracker_sd_um: a.tracker_um, w_axis_mm: a.w_axis_mm, ..Default::default() };
    let file = read_points(&a.points, "assistant points", a.w_axis_mm, &opt.nominal)?;
    let joints = match &a.joints {
        Some(p) => read_joints_csv(p)?,
        None => vec![],
    };
    let r = assist(&AssistInput::from_file(&file, joints), &opt)
        .map_err(|e| super::error::BadInput(format!("{}: {e}", a.points.display())))
        .context("deriving the assistant parameters")?;
    match a.format {
        Format::Csv => {
            print!("{}", csv(&r));
            // The table prints its notes; the CSV is data only, so they go beside it.
            for n in &r.notes {
                eprintln!("note: {n}");
            }
        }
        Format::Table => print!("{}", table(&r)),
    }
    for m in &r.missing {
        eprintln!("warning: {m}");
    }
    for w in &r.warnings {
        eprintln!("warning: {w}");
    }
    refuse_inconsistent(&r.failures, a.accept_inconsistent, &a.points)
}

/// Rows: (chain, name, value in display units, unit, sigma, world-frame sigma) for every
/// derived value.
fn rows(r: &AssistReport) -> Vec<(usize, &'static str, f64, &'static str, f64, f64)> {
    let mut out = Vec::new();
    for i in 0..N_CHAINS {
        let d = &r.derived.chains[i];
        for kind in ParamKind::ALL {
            if let Some(v) = d.param(kind) {
                let j = param_index(i, kind);
                out.push((
                    i + 1,
                    kind.name(),
                    kind.to_display(v),
                    kind.display_unit(),
                    kind.to_display(r.assist.sigma[j]),
                    kind.to_display(r.world_frame_sigma(i, kind)),
                ));
            }
        }
        if let Some(v) = d.internal_beta {
            let fr = r.sigma_world_frame[i * 9 + 7];
            out.push((
                i + 1,
                "internal_beta",
                v.to_degrees(),
                "deg",
                r.internal_beta_sigma(i).to_degrees(),
                fr.to_degrees(),
            ));
        }
        if let Some(v) = d.slider_mm {
            out.push((i + 1, "slider_s", v, "mm", r.slider_sigma(i), r.sigma_world_frame[i * 9 + 8]));
        }
    }
    out
}

fn csv(r: &AssistReport) -> String {
    let mut s = String::from("chain,parameter,value,unit,sigma,sigma_world_frame\n");
    for (c, n, v, u, sg, fr) in rows(r) {
        s += &format!("{c},{n},{},{u},{},{}\n", exact(v), exact(sg), exact(fr));
    }
    s
}

fn table(r: &AssistReport) -> String {
    let mut s = String::new();
    for n in &r.notes {
        s += &format!("note: {n}\n");
    }
    s += &format!(
        "point noise {:.1} um per coordinate ({}); out of plane: rms {:.3} mm, max {:.3} mm ({})\n\n",
        r.point_sd_um,
        if r.point_sd_from_rounds { "from the rounds" } else { "assumed" },
        r.z_rms_mm,
        r.z_max_mm,
        r.z_max_label
    );
    s += &format!(
        "{:>5} {:<14} {:>14} {:<4} {:>12} {:>14}\n",
        "chain", "parameter", "value", "unit", "sigma", "world frame"
    );
    for (c, n, v, u, sg, fr) in rows(r) {
        let sig = |x: f64| if x.is_finite() { fixed(x, 5) } else { "-".into() };
        s += &format!("{c:>5} {n:<14} {:>14} {u:<4} {:>12} {:>14}\n", fixed(v, 4), sig(sg), sig(fr));
    }
    for m in &r.missing {
        for p in &m.params {
            let (name, chain) = p.rsplit_once('_').unwrap_or((p.as_str(), ""));
            s += &format!("{chain:>5} {name:<14} {:>14} ({} missing)\n", "not derived", m.label);
        }
    }
    s += "\nsigma: in the measured world frame (point noise and rounds); world frame: the W points' share, common to all\n";
    if r.per_round.len() >= 2 {
        s += "\nper round (deg), as paper Table 7:\nround   alpha_1   alpha_2   alpha_3  beta_int_1 beta_int_2 beta_int_3\n";
        for (k, d) in r.per_round.iter().enumerate() {
            let f = |v: Option<f64>| v.map(|x| fixed(x.to_degrees(), 4)).unwrap_or_else(|| "-".into());
            let c = &d.chains;
            s += &format!(
                "{:>5} {:>9} {:>9} {:>9} {:>11} {:>10} {:>10}\n",
                k + 1,
                f(c[0].alpha),
                f(c[1].alpha),
                f(c[2].alpha),
                f(c[0].internal_beta),
                f(c[1].internal_beta),
                f(c[2].internal_beta)
            );
        }
    }
    if !r.missing.is_empty() {
        let labels: Vec<&str> = r.missing.iter().map(|m| m.label.as_str()).collect();
        let params: Vec<&str> = r.missing.iter().flat_map(|m| m.params.iter().map(String::as_str)).collect();
        s += &format!("\nnot derived: {} (missing {}; also on stderr)\n", params.join(", "), labels.join(", "));
    }
    if r.warnings.is_empty() && r.missing.is_empty() {
        s += "\nconsistency checks: all passed\n";
    } else if r.warnings.is_empty() {
        s += "consistency checks: all passed on the points given\n";
    } else {
        s += &format!("\n{} consistency warning(s) (also on stderr)\n", r.warnings.len());
    }
    s
}
