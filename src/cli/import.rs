//! `prrcal import --nominal N.ron [--assist POINTS] [--assist-joints Q.csv]
//! [--assist-angles ROUNDS.csv] [--grid GRID.csv | --grid-points RAW --grid-plan JOINTS.csv]
//! [--validation V.csv | --validation-points RAW --validation-plan J.csv] -o SESSION.ron`:
//! a session from tracker exports (any dialect the tracker reader knows). Every row goes in
//! as a capture (readings with labels prrcal does not know too: kept, not used; grid moves
//! given as raw platform points are kept as points, their poses fitted on replay); the
//! derived results are computed and stored. The files carry no capture times, so the
//! captures have none (`at: None`).

use super::args::{CampaignFiles, MethodArg};
use super::replay::{recompute_session, report};
use anyhow::{Context, Result};
use clap::Args;
use prrcal::analysis::campaign_session::from_campaign;
use prrcal::export::galil::log::read_encoder_log;
use prrcal::export::params_file::{StageFile, parse_params_csv, parse_stage_ron};
use prrcal::files::read_text;
use prrcal::identify::Method;
use prrcal::measure::GridObservation;
use prrcal::measure::grid_csv::points::{join_plan, read_grid_points, read_plan};
use prrcal::measure::grid_csv::read_grid_csv;
use prrcal::measure::rounds::read_angle_rounds;
use prrcal::measure::tracker_csv::read_joints_csv;
use prrcal::model::Params;
use prrcal::session::record::{first_captures, record_assist, record_poses};
use prrcal::session::{Bench, Measured, Session, Store, Timestamp};
use prrcal::sim::Campaign;
use std::path::{Path, PathBuf};

#[derive(Debug, Args)]
pub struct ImportArgs {
    #[command(flatten)]
    pub files: CampaignFiles,
    /// Directly measured angles per round (`round,alpha_1_deg,...`, like the paper's Table 7)
    #[arg(long)]
    pub assist_angles: Option<PathBuf>,
    /// Grid moves `target_x_mm,target_y_mm,target_theta_deg,q1_mm,q2_mm,q3_mm,meas_x_mm,meas_y_mm,meas_theta_deg`
    #[arg(long)]
    pub grid: Option<PathBuf>,
    /// Grid moves as the tracker recorded them: P, C1, C2, C3 per move (tracker frame),
    /// numbered by a move column, a group per move (T001, ...) or names P_1, C1_1, ...
    #[arg(long, requires = "grid_plan", conflicts_with = "grid")]
    pub grid_points: Option<PathBuf>,
    /// The plan the grid moves were commanded from (`prrcal plan -o`, or a grid file): row k is move k
    #[arg(long, requires = "grid_points")]
    pub grid_plan: Option<PathBuf>,
    /// Validation moves as raw platform points (as --grid-points)
    #[arg(long, requires = "validation_plan", conflicts_with = "validation")]
    pub validation_points: Option<PathBuf>,
    /// The plan the validation moves were commanded from
    #[arg(long, requires = "validation_points")]
    pub validation_plan: Option<PathBuf>,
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
    #[arg(long, default_value = "")]
    pub operator: String,
    /// Identification method to record as the session's choice
    #[arg(long, value_parser = MethodArg::parser())]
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
pub(super) fn stage_file(path: &Path) -> Result<StageFile> {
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
    let f = &a.files;
    let tracker_um = f.tracker_um()?;
    let stage = stage_file(&f.nominal).with_context(|| format!("reading the stage {}", f.nominal.display()))?;
    let files: Vec<String> = [Some(&f.nominal), f.assist.as_ref(), f.assist_joints.as_ref(), a.assist_angles.as_ref()]
        .into_iter()
        .chain([a.grid.as_ref(), f.validation.as_ref()])
        .chain([a.grid_points.as_ref(), a.grid_plan.as_ref(), a.validation_points.as_ref(), a.validation_plan.as_ref()])
        .chain([a.galil_log.as_ref(), a.validation_galil_log.as_ref()])
        .flatten()
        .map(|p| p.display().to_string())
        .collect();
    let mut s = Session::new(stage, Bench::Imported { files }, tracker_um, &a.operator, Timestamp::now());
    s.notes = a.notes.clone();
    s.choices.method = a.method;
    s.choices.assist_params = a.assist_params.iter().map(|p| p.trim().to_string()).collect();
    let mut no_time = || None;
    let points = match &f.assist {
        Some(p) => assist_points(p, &s.stage.params(&f.nominal)?)?,
        None => Vec::new(),
    };
    let joints = match &f.assist_joints {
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
    for (file, validation) in [(&a.grid, false), (&f.validation, true)] {
        if let Some(p) = file {
            let g = read_grid_csv(p, f.skip_bad_rows)?;
            for e in &g.skipped {
                eprintln!("skipped: {e}");
            }
            let log = if validation { &a.validation_galil_log } else { &a.galil_log };
            if let (Some(log), false) = (log, g.skipped.is_empty()) {
                // The log numbers targets by their row in the plan: a row left out would shift
                // every later move onto the next target's readings.
                return Err(super::error::BadInput(format!(
                    "{}: {} row(s) left out (--skip-bad-rows), so the targets of the encoder log {} no longer \
                     match the moves; mend those rows, or import without the log",
                    p.display(),
                    g.skipped.len(),
                    log.display()
                ))
                .into());
            }
            let moves = reached_joints(a, validation, &g.observations)?;
            record_poses(&mut s, &moves, validation, &mut no_time);
        }
    }
    record_point_moves(&mut s, a, &mut no_time)?;
    if s.capture_count() == 0 {
        return Err(super::error::BadInput(
            "nothing to import: give at least one of --assist, --assist-angles, --grid, --grid-points, --validation, \
             --validation-points"
                .into(),
        )
        .into());
    }
    let r = recompute_session(&s, None, &a.out)?;
    if let (Some(p), Some(ar)) = (&f.assist, &r.assist) {
        // Nothing is written from points that no noise explains, unless accepted.
        super::assist::refuse_inconsistent(&ar.failures, f.accept_inconsistent, p)?;
    }
    s.results = r.results.clone();
    Store::create(&a.out, &s)?;
    print!("{}", report(&a.out, &s, &r));
    println!("wrote {} ({} captures)", a.out.display(), s.capture_count());
    Ok(())
}

/// The assistant points of a tracker export, every reading in file order (unknown labels too:
/// kept in the session, not used), the file's dialect said and its scale checked.
fn assist_points(path: &Path, nominal: &Params) -> Result<Vec<prrcal::measure::TrackerPoint>> {
    let w_axis = prrcal::measure::assist::AssistOptions::default().w_axis_mm;
    let f = super::assist::read_points(path, "assistant points (--assist)", w_axis, nominal)?;
    // Points that are not in the world frame with no W points to build it are refused here
    // too, not stored to be derived wrong (replay would only note them).
    use prrcal::measure::assist::{AssistError, AssistInput, AssistOptions, assist};
    let opt = AssistOptions { nominal: *nominal, ..AssistOptions::default() };
    if let Err(e @ AssistError::NoWorldFrame { .. }) = assist(&AssistInput::from_file(&f, Vec::new()), &opt) {
        return Err(super::error::BadInput(format!("{}: {e}", path.display())).into());
    }
    Ok(f.all_readings().into_iter().map(|r| r.point.clone()).collect())
}

/// Grid and validation moves given as raw platform points: each move of the points file joined
/// with its plan row (target, joints commanded) and recorded with its points; the poses are
/// fitted on replay in the world frame of the W points, to the as-built platform template.
fn record_point_moves(s: &mut Session, a: &ImportArgs, clock: &mut impl FnMut() -> Option<Timestamp>) -> Result<()> {
    for (points, plan, validation) in
        [(&a.grid_points, &a.grid_plan, false), (&a.validation_points, &a.validation_plan, true)]
    {
        let (Some(points), Some(plan)) = (points, plan) else { continue };
        if a.files.assist.is_none() {
            return Err(super::error::BadInput(format!(
                "{}: raw platform points need --assist (the W points give the world frame, P, C1 and C2 the \
                 platform template the poses are fitted to)",
                points.display()
            ))
            .into());
        }
        let g = read_grid_points(points)?;
        // The path is not repeated here: an error after this line names it, once.
        let what = if validation { "validation points (--validation-points)" } else { "grid points (--grid-points)" };
        eprintln!("read {what}: {}", g.summary());
        for w in &g.warnings {
            eprintln!("warning: {w}");
        }
        let (caps, notes) = join_plan(&g, points, &read_plan(plan)?, plan)?;
        for n in notes {
            eprintln!("note: {n}");
        }
        for c in caps {
            let m = Measured::Points(c.points);
            if validation {
                s.record_validation(c.target, c.q, m, clock());
            } else {
                s.record_grid(c.target, c.q, m, clock());
            }
        }
    }
    Ok(())
}

/// The grid (or validation) moves with the joints their encoder log says they reached, when
/// a log is given; the moves as read otherwise.
fn reached_joints(a: &ImportArgs, validation: bool, moves: &[GridObservation]) -> Result<Vec<GridObservation>> {
    let log = if validation { &a.validation_galil_log } else { &a.galil_log };
    let Some(path) = log else { return Ok(moves.to_vec()) };
    for (name, v) in [("--log-counts-per-mm", a.log_counts_per_mm), ("--log-tolerance-mm", a.log_tolerance_mm)] {
        super::args::positive(name, v)?;
    }
    let log = read_encoder_log(path)?;
    let (out, notes) = log.apply(moves, a.log_counts_per_mm, a.log_tolerance_mm, a.files.skip_bad_rows)?;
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
