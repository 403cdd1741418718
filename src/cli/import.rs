//! `prrcal import --nominal N.ron [--assist POINTS.csv] [--assist-joints Q.csv]
//! [--assist-angles ROUNDS.csv] [--grid GRID.csv] [--validation V.csv] -o SESSION.ron`:
//! a session from tracker exports. Every row goes in as a capture (readings with labels
//! prrcal does not know too: kept, not used); the derived results are computed and stored.
//! The files carry no capture times, so the captures have none (`at: None`).

use super::replay::{recompute_session, report};
use anyhow::{Context, Result};
use clap::Args;
use prrcal::export::galil::log::read_encoder_log;
use prrcal::export::params_file::{StageFile, parse_params_csv, parse_stage_ron};
use prrcal::files::read_text;
use prrcal::identify::Method;
use prrcal::measure::GridObservation;
use prrcal::measure::grid_csv::read_grid_csv;
use prrcal::measure::rounds::read_angle_rounds;
use prrcal::measure::tracker_csv::{read_joints_csv, read_tracker_csv};
use prrcal::model::Params;
use prrcal::session::record::{first_captures, from_campaign, record_assist, record_poses};
use prrcal::session::{Bench, Session, Store, Timestamp};
use prrcal::sim::Campaign;
use std::path::{Path, PathBuf};

#[derive(Debug, Args)]
pub struct ImportArgs {
    /// The stage as designed (.ron stage file or .csv parameter table)
    #[arg(long)]
    pub nominal: PathBuf,
    /// Assistant points, `label,x_mm,y_mm[,z_mm]` (a label read n times: n rounds)
    #[arg(long)]
    pub assist: Option<PathBuf>,
    /// Joint readings at the assistant pose, `q1_mm,q2_mm,q3_mm`, one row per round
    #[arg(long)]
    pub assist_joints: Option<PathBuf>,
    /// Directly measured angles per round (`round,alpha_1_deg,...`, like the paper's Table 7)
    #[arg(long)]
    pub assist_angles: Option<PathBuf>,
    /// Grid moves `target_x_mm,target_y_mm,target_theta_deg,q1_mm,q2_mm,q3_mm,meas_x_mm,meas_y_mm,meas_theta_deg`
    #[arg(long)]
    pub grid: Option<PathBuf>,
    /// Validation moves (same columns as the grid)
    #[arg(long)]
    pub validation: Option<PathBuf>,
    /// The Galil grid program's encoder log (`PRR T n a b c` lines): the joints the grid
    /// moves reached, target n for the n-th move of --grid
    #[arg(long, requires = "grid")]
    pub galil_log: Option<PathBuf>,
    /// The encoder log of the validation run, for the moves of --validation
    #[arg(long, requires = "validation")]
    pub validation_galil_log: Option<PathBuf>,
    /// Encoder counts per mm of the logs
    #[arg(long, default_value_t = 20_000.0)]
    pub log_counts_per_mm: f64,
    /// Largest distance between a logged joint and the commanded one (mm) before the log
    /// is taken for another run or order
    #[arg(long, default_value_t = 0.05)]
    pub log_tolerance_mm: f64,
    /// Proceed without grid rows that do not parse (each is listed)
    #[arg(long)]
    pub skip_bad_rows: bool,
    /// Tracker precision per coordinate (um)
    #[arg(long, default_value_t = 10.0)]
    pub tracker_um: f64,
    #[arg(long, default_value = "")]
    pub operator: String,
    /// Identification method to record as the session's choice
    #[arg(long, value_parser = |s: &str| s.parse::<Method>())]
    pub method: Option<Method>,
    /// Parameters that take their assistant values, e.g. alpha_1,alpha_2,alpha_3
    #[arg(long, value_delimiter = ',')]
    pub assist_params: Vec<String>,
    #[arg(long, default_value = "")]
    pub notes: String,
    /// The session file to write (refused if it exists)
    #[arg(short = 'o', long = "out")]
    pub out: PathBuf,
}

/// The stage file as given (a `.ron` stage file is kept as written; a CSV table becomes
/// explicit parameters).
fn stage_file(path: &Path) -> Result<StageFile> {
    let text = read_text(path)?;
    let sf = if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("csv")) {
        StageFile::from_params(&path.display().to_string(), &parse_params_csv(path, &text, &Params::nominal())?)
    } else {
        parse_stage_ron(path, &text)?
    };
    sf.params(path)?;
    Ok(sf)
}

pub fn run(a: &ImportArgs) -> Result<()> {
    if !(a.tracker_um.is_finite() && a.tracker_um > 0.0) {
        return Err(super::BadInput(format!("--tracker-um {}: expected a positive number of um", a.tracker_um)).into());
    }
    let stage = stage_file(&a.nominal).with_context(|| format!("reading the stage {}", a.nominal.display()))?;
    let files: Vec<String> = [Some(&a.nominal), a.assist.as_ref(), a.assist_joints.as_ref(), a.assist_angles.as_ref()]
        .into_iter()
        .chain([a.grid.as_ref(), a.validation.as_ref()])
        .flatten()
        .map(|p| p.display().to_string())
        .collect();
    let mut s = Session::new(stage, Bench::Imported { files }, a.tracker_um, &a.operator, Timestamp::now());
    s.notes = a.notes.clone();
    s.choices.method = a.method.map(|m| m.name().to_string());
    s.choices.assist_params = a.assist_params.iter().map(|p| p.trim().to_string()).collect();
    let mut no_time = || None;
    let points = match &a.assist {
        Some(p) => {
            let f = read_tracker_csv(p)?;
            for w in &f.warnings {
                eprintln!("warning: {w}");
            }
            // Unknown labels too, in file order: kept in the session, not used.
            let mut all: Vec<_> = f.readings.iter().chain(&f.set_aside).collect();
            all.sort_by_key(|r| r.line);
            all.into_iter().map(|r| r.point.clone()).collect()
        }
        None => Vec::new(),
    };
    let joints = match &a.assist_joints {
        Some(p) => read_joints_csv(p)?,
        None => Vec::new(),
    };
    record_assist(&mut s, &points, &joints, &mut no_time);
    if let Some(p) = &a.assist_angles {
        let r = read_angle_rounds(p)?;
        for (k, row) in r.rounds.iter().enumerate() {
            let values = r.names.iter().cloned().zip(row.iter().copied()).collect();
            s.record_assist_angles(k as u32 + 1, values, None);
        }
    }
    for (file, validation) in [(&a.grid, false), (&a.validation, true)] {
        if let Some(p) = file {
            let g = read_grid_csv(p, a.skip_bad_rows)?;
            for e in &g.skipped {
                eprintln!("skipped: {e}");
            }
            let moves = reached_joints(a, validation, &g.observations)?;
            record_poses(&mut s, &moves, validation, &mut no_time);
        }
    }
    if s.capture_count() == 0 {
        return Err(super::BadInput(
            "nothing to import: give at least one of --assist, --assist-angles, --grid, --validation".into(),
        )
        .into());
    }
    let r = recompute_session(&s, None, &a.out)?;
    s.results = r.results.clone();
    Store::create(&a.out, &s)?;
    print!("{}", report(&a.out, &s, &r));
    println!("wrote {} ({} captures)", a.out.display(), s.capture_count());
    Ok(())
}

/// The grid (or validation) moves with the joints their encoder log says they reached, when
/// a log is given; the moves as read otherwise.
fn reached_joints(a: &ImportArgs, validation: bool, moves: &[GridObservation]) -> Result<Vec<GridObservation>> {
    let log = if validation { &a.validation_galil_log } else { &a.galil_log };
    let Some(path) = log else { return Ok(moves.to_vec()) };
    for (name, v) in [("--log-counts-per-mm", a.log_counts_per_mm), ("--log-tolerance-mm", a.log_tolerance_mm)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(super::BadInput(format!("{name} {v}: expected a positive number")).into());
        }
    }
    let log = read_encoder_log(path)?;
    let (out, notes) = log.apply(moves, a.log_counts_per_mm, a.log_tolerance_mm, a.skip_bad_rows)?;
    for n in &notes {
        eprintln!("skipped: {n}");
    }
    eprintln!("{}: joints of {} moves from the encoder log", path.display(), out.len());
    Ok(out)
}

/// `prrcal simulate --session`: a simulated campaign as a session, every capture stamped
/// when it is recorded; with `stop_after`, only the first N captures (a calibration
/// interrupted there, to resume). The derived results are computed and stored.
pub fn write_campaign_session(c: &Campaign, path: &Path, stop_after: Option<u64>) -> Result<()> {
    let mut s = from_campaign(c, "simulate", Timestamp::now(), || Some(Timestamp::now()));
    if let Some(n) = stop_after {
        let total = s.capture_count();
        s = first_captures(&s, n);
        s.notes += &format!(
            "\nInterrupted after {} of the campaign's {total} captures (simulate --stop-after {n}): to resume.",
            s.capture_count()
        );
    }
    let r = recompute_session(&s, None, path)?;
    s.results = r.results.clone();
    Store::create(path, &s)?;
    print!("{}", report(path, &s, &r));
    println!("wrote {} ({} captures)", path.display(), s.capture_count());
    Ok(())
}
