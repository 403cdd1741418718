//! `prrcal gesi`: which error source moves which output (paper Eq. 8, Figs. 3-5, Table 2).

use super::args::Format;
use super::args::{ImageFormat, RegionArg, UniformErrorsArg, params_arg, region_arg};
use super::error::BadInput;
use super::output::write_figure;
use anyhow::Result;
use clap::Args;
use prrcal::analysis::figures::{DEFAULT_SIZE, Figure};
use prrcal::analysis::gesi::{DEFAULT_SIGNED_MIN_FRACTION, Gesi, Output, gesi_with};
use prrcal::analysis::{ParamErrors, UniformErrors};
use prrcal::files::exact;
use prrcal::model::{N_PARAMS, PER_CHAIN, ParamKind, param_label};
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct GesiArgs {
    /// The paper's scenario (fig3: angles 0.1 deg, lengths 0.01 mm; fig4: 0.01, 0.01;
    /// fig5: 0.01, 0.1; fig6: alpha 0.01 deg only). Default: fig3, fig4 and fig5 in turn
    #[arg(long, value_parser = clap::value_parser!(UniformErrorsArg))]
    pub scenario: Option<UniformErrorsArg>,
    /// Every angle error (deg) of a scenario of your own (with --length-mm)
    #[arg(long, requires = "length_mm", conflicts_with = "scenario")]
    pub angle_deg: Option<f64>,
    /// Every length error (mm) of a scenario of your own (with --angle-deg)
    #[arg(long, requires = "angle_deg")]
    pub length_mm: Option<f64>,
    /// Also show the paper's signed ratio mean(J_ij dq_j / dX_i) (Eq. 8), which is
    /// unbounded where dX_i crosses zero: points with |dX_i| tiny are skipped and counted
    #[arg(long)]
    pub signed: bool,
    /// Over what: the reachable workspace at theta0 (default) or the paper's Fig. 7 grid
    #[arg(long, value_enum, default_value_t = RegionArg::Workspace)]
    pub region: RegionArg,
    /// Lattice step (mm) of the workspace region
    #[arg(long, default_value_t = 1.0)]
    pub step_mm: f64,
    /// Stage parameters (.ron or .csv); default: the paper's stage
    #[arg(long)]
    pub params: Option<PathBuf>,
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
    /// Also write the bar charts (Figs. 3-5) into this folder
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Image files to write with --out
    #[arg(long, value_enum, default_value_t)]
    pub image: ImageFormat,
}

fn kind_title(k: ParamKind) -> &'static str {
    match k {
        ParamKind::Alpha => "guideway angle error (delta alpha_i)",
        ParamKind::D0 => "encoder zero error (delta d_i)",
        ParamKind::Beta => "platform angle error (delta beta_i)",
        ParamKind::L3 => "platform circumradius error (delta L3_i)",
        ParamKind::Xa => "guideway origin x error (delta xA_i)",
        ParamKind::Ya => "guideway origin y error (delta yA_i)",
        ParamKind::L2 => "linkage length error (delta L2_i)",
    }
}

pub fn run(a: &GesiArgs) -> Result<()> {
    let p = params_arg(&a.params)?;
    let region = region_arg(a.region, a.step_mm)?;
    let scenarios: Vec<(String, ParamErrors)> = match (a.scenario, a.angle_deg, a.length_mm) {
        (Some(s), _, _) => vec![(s.0.name().to_string(), s.0.errors())],
        (None, Some(ang), Some(len)) => {
            let s = ParamErrors::uniform(ang, len).map_err(|e| BadInput(format!("--angle-deg/--length-mm: {e}")))?;
            vec![("custom".to_string(), s)]
        }
        _ => [UniformErrors::LargeAngles, UniformErrors::Small, UniformErrors::LargeLengths]
            .iter()
            .map(|s| (s.name().to_string(), s.errors()))
            .collect(),
    };
    let signed = if a.signed { SignedRatio::Shown } else { SignedRatio::Omitted };
    if a.format == Format::Csv {
        print_csv_header(signed);
    }
    for (key, s) in &scenarios {
        let g = gesi_with(&p, &region, &s.dq, DEFAULT_SIGNED_MIN_FRACTION)
            .map_err(|e| BadInput(format!("GESI of {}: {e}", s.name)))?;
        match a.format {
            Format::Table => print_table(s, &g, signed, &region.describe()),
            Format::Csv => print_csv(key, s, &g, signed),
        }
        if let Some(dir) = &a.out {
            let title = format!("GESI of each error source, {} ({})", s.name, region.describe());
            let fig = Figure::GesiBars { gesi: &g, signed: false, title };
            write_figure(dir, &format!("gesi_{key}"), &fig, a.image, DEFAULT_SIZE)?;
            if signed == SignedRatio::Shown {
                let title = format!("Paper's signed ratio (Eq. 8), {}", s.name);
                let fig = Figure::GesiBars { gesi: &g, signed: true, title };
                write_figure(dir, &format!("gesi_{key}_signed"), &fig, a.image, DEFAULT_SIZE)?;
            }
        }
    }
    if let Some(dir) = &a.out {
        eprintln!("figures written to {}", dir.display());
    }
    Ok(())
}

/// Whether the tables carry the paper's signed ratio (Eq. 8) beside the robust shares.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum SignedRatio {
    Omitted,
    Shown,
}

fn dq_display(s: &ParamErrors, j: usize) -> (f64, &'static str) {
    let kind = ParamKind::ALL[j % PER_CHAIN];
    (kind.to_display(s.dq[j]), kind.display_unit())
}

fn print_table(s: &ParamErrors, g: &Gesi, signed: SignedRatio, region: &str) {
    println!("GESI, {} over {} ({} points)", s.name, region, g.n_points);
    println!("robust share: mean over the region of |J_ij dq_j| / sum_k |J_ik dq_k| (docs/model.md#gesi)");
    if signed == SignedRatio::Shown {
        println!(
            "signed: the paper's ratio mean of J_ij dq_j / dX_i (Eq. 8); points with |dX_i| < {} sum_k |J_ik dq_k| skipped: dx {}, dy {}, dtheta {}",
            g.signed_min_fraction, g.signed_skipped[0], g.signed_skipped[1], g.signed_skipped[2]
        );
    }
    let mut head = format!("{:<9} {:>12} {:>8} {:>8} {:>8}", "param", "dq", "dx", "dy", "dtheta");
    if signed == SignedRatio::Shown {
        head.push_str(&format!(" {:>10} {:>10} {:>10}", "signed_dx", "signed_dy", "signed_dth"));
    }
    println!("{head}");
    for j in 0..N_PARAMS {
        let (v, unit) = dq_display(s, j);
        let mut line = format!(
            "{:<9} {:>8} {:<3} {:>8.4} {:>8.4} {:>8.4}",
            param_label(j),
            format!("{v}"),
            unit,
            g.share[0][j],
            g.share[1][j],
            g.share[2][j]
        );
        if signed == SignedRatio::Shown {
            line.push_str(&format!(" {:>10.4} {:>10.4} {:>10.4}", g.signed[0][j], g.signed[1][j], g.signed[2][j]));
        }
        println!("{line}");
    }
    println!("by kind (summed over the three chains):");
    for (kind, share) in g.kind_ranking() {
        let per: Vec<String> =
            Output::ALL.iter().map(|&o| format!("{} {:.3}", o.name(), g.kind_share(o, kind))).collect();
        println!("  {:<6} mean {:.3}  ({})", kind.name(), share, per.join(", "));
    }
    let main = g.main_kind();
    let angles: f64 = Output::ALL.iter().map(|&o| g.angle_share(o)).sum::<f64>() / 3.0;
    println!(
        "main error source: {} ({}), mean share {:.3}; angles {:.3}, lengths {:.3}",
        main.name(),
        kind_title(main),
        g.kind_share_mean(main),
        angles,
        1.0 - angles
    );
    println!();
}

fn print_csv_header(signed: SignedRatio) {
    let mut h = String::from("scenario,param,dq,unit,share_dx,share_dy,share_dtheta");
    if signed == SignedRatio::Shown {
        h.push_str(",signed_dx,signed_dy,signed_dtheta,signed_points_dx,signed_points_dy,signed_points_dtheta");
    }
    println!("{h}");
}

fn print_csv(key: &str, s: &ParamErrors, g: &Gesi, signed: SignedRatio) {
    for j in 0..N_PARAMS {
        let (v, unit) = dq_display(s, j);
        let mut line = format!(
            "{key},{},{},{unit},{},{},{}",
            param_label(j),
            exact(v),
            exact(g.share[0][j]),
            exact(g.share[1][j]),
            exact(g.share[2][j])
        );
        if signed == SignedRatio::Shown {
            line.push_str(&format!(
                ",{},{},{},{},{},{}",
                exact(g.signed[0][j]),
                exact(g.signed[1][j]),
                exact(g.signed[2][j]),
                g.signed_points[0],
                g.signed_points[1],
                g.signed_points[2]
            ));
        }
        println!("{line}");
    }
}
