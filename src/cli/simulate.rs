//! `prrcal simulate --scenario fig3|fig4|fig5 --seed N [--plan ...] --out DIR`: a whole
//! simulated campaign as the files a real bench would give, plus the truth.

use super::error::BadInput;
use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use prrcal::analysis::campaign_session::from_campaign;
use prrcal::export::params_file::load_params;
use prrcal::export::params_file::params_csv;
use prrcal::measure::grid_csv::grid_csv;
use prrcal::measure::grid_plan::GridPlan;
use prrcal::measure::iso9283::IsoPlan;
use prrcal::measure::tracker_csv::{joints_csv, tracker_csv};
use prrcal::model::Params;
use prrcal::model::gauge::guide_gauge;
use prrcal::model::nongeometric::{self as imperfection, Imperfections};
use prrcal::session::Timestamp;
use prrcal::sim::{Campaign, CampaignConfig, Scenario, simulate};
use std::path::PathBuf;

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ScenarioArg {
    /// angles 0.1 deg, lengths 0.01 mm (paper Fig. 3)
    Fig3,
    /// angles 0.01 deg, lengths 0.01 mm (Fig. 4)
    Fig4,
    /// angles 0.01 deg, lengths 0.1 mm (Fig. 5)
    Fig5,
}

impl From<ScenarioArg> for Scenario {
    fn from(s: ScenarioArg) -> Scenario {
        match s {
            ScenarioArg::Fig3 => Scenario::Fig3,
            ScenarioArg::Fig4 => Scenario::Fig4,
            ScenarioArg::Fig5 => Scenario::Fig5,
        }
    }
}

#[derive(Debug, Args)]
pub struct SimulateArgs {
    #[arg(long, value_enum)]
    pub scenario: ScenarioArg,
    #[arg(long)]
    pub seed: u64,
    /// Grid plan
    #[arg(long, value_enum, default_value_t)]
    pub plan: super::args::PlanArg,
    #[command(flatten)]
    pub grid: super::args::OwnGrid,
    /// The validation set: the grid interleaved, every N-th point in x and y kept (1: every
    /// point, as the workbench measures it; `advise --shortest` names the sparsest that tells)
    #[arg(long, default_value_t = 1)]
    pub validation_stride: usize,
    /// Rounds of assistant measurements
    #[arg(long, default_value_t = 4)]
    pub rounds: usize,
    /// Tracker noise per coordinate (um)
    #[arg(long, alias = "tracker-sd-um", default_value_t = 10.0)]
    pub tracker_um: f64,
    /// Distance of W_csx and W_csy from W_cso (mm); the paper's 20
    #[arg(long, default_value_t = 20.0)]
    pub w_axis_mm: f64,
    /// Directory to write the campaign's files into (created if missing)
    #[arg(long, required_unless_present = "session")]
    pub out: Option<PathBuf>,
    /// Record the campaign as a session file (docs/session.md); refused if it exists
    #[arg(long)]
    pub session: Option<PathBuf>,
    /// With --session: record only the first N captures (a calibration interrupted there)
    #[arg(long, requires = "session")]
    pub stop_after: Option<u64>,
    /// Command the validation moves with these calibrated parameters (.csv or .ron, e.g. what
    /// `prrcal calibrate --export` wrote from this campaign): same hidden stage, same noise.
    /// Without it, --out's validation.csv is commanded with the nominal parameters (no
    /// measured after), and --session's with the session's own calibration, as the TUI does.
    #[arg(long)]
    pub validate_with: Option<PathBuf>,
    /// The stage's per-joint repeatability: settle scatter the encoders do not see, 1 sigma
    /// (um). 0 with the other knobs at 0: the ideal stage
    #[arg(long, default_value_t = imperfection::DEFAULT_REPEATABILITY_UM)]
    pub repeatability_um: f64,
    /// Per-joint reversal error (backlash, friction hysteresis): approached from above minus
    /// from below (um)
    #[arg(long, default_value_t = imperfection::DEFAULT_REVERSAL_UM)]
    pub reversal_um: f64,
    /// Growth of every linkage per hour of the stage's clock (um/h)
    #[arg(long, default_value_t = imperfection::DEFAULT_DRIFT_UM_PER_H)]
    pub drift_um_per_h: f64,
    /// Encoder counts per mm (the paper's Renishaw Tonic: 20000, 0.05 um); 0: an exact encoder
    #[arg(long, default_value_t = imperfection::DEFAULT_COUNTS_PER_MM)]
    pub counts_per_mm: f64,
    /// Bench time per commanded move (s): the stage's clock for the drift, and the cost of
    /// an ISO 9283 test
    #[arg(long, default_value_t = imperfection::DEFAULT_SECONDS_PER_MOVE)]
    pub seconds_per_move: f64,
    /// With --session: an ISO 9283 pose test after the validation set, POSESxCYCLES (5x10:
    /// P1 the centre and four poses on the diagonals, 10 cycles from alternating sides),
    /// commanded with the session's calibration
    #[arg(long, requires = "session", value_parser = IsoPlan::parse)]
    pub iso9283: Option<IsoPlan>,
}

impl SimulateArgs {
    /// The stage's knobs as given, each checked.
    pub fn imperfections(&self) -> Result<Imperfections> {
        let k = Imperfections {
            repeatability_um: self.repeatability_um,
            reversal_um: self.reversal_um,
            counts_per_mm: self.counts_per_mm,
            drift_um_per_h: self.drift_um_per_h,
            seconds_per_move: self.seconds_per_move,
        };
        k.check().map_err(|e| {
            let flag = match e.field {
                "repeatability_um" => "--repeatability-um",
                "reversal_um" => "--reversal-um",
                "counts_per_mm" => "--counts-per-mm",
                "drift_um_per_h" => "--drift-um-per-h",
                _ => "--seconds-per-move",
            };
            BadInput(format!("{flag} is {}; expected {}", e.value, e.expected))
        })?;
        Ok(k)
    }
}

pub fn run(a: &SimulateArgs) -> Result<()> {
    check_flags(a)?;
    let mut cfg = campaign_config(a)?;
    let mut c = simulate(&cfg).context("simulating the campaign")?;
    let mut commanded_with = a.validate_with.as_ref().map(|p| format!("the calibrated parameters of {}", p.display()));
    if let Some(path) = &a.session {
        c = into_session(a, &mut cfg, c, path, &mut commanded_with)?;
    }
    let Some(out) = &a.out else { return Ok(()) };
    write_data_set(a, &cfg, &c, out, commanded_with.as_deref())
}

/// The flags no campaign can be simulated with, refused naming the flag.
fn check_flags(a: &SimulateArgs) -> Result<()> {
    if !(a.tracker_um.is_finite() && a.tracker_um >= 0.0) {
        return Err(BadInput(format!("--tracker-um is {}; expected a number >= 0", a.tracker_um)).into());
    }
    if !(a.w_axis_mm.is_finite() && a.w_axis_mm > 0.0) {
        return Err(BadInput(format!("--w-axis-mm is {}; expected a positive distance", a.w_axis_mm)).into());
    }
    if a.rounds == 0 {
        return Err(BadInput("--rounds is 0; expected at least 1".into()).into());
    }
    if a.validation_stride == 0 {
        return Err(BadInput("--validation-stride is 0; expected 1 (every point) or more".into()).into());
    }
    Ok(())
}

/// The campaign the flags describe: the paper's, with the operator's plan, rounds, tracker
/// and stage.
fn campaign_config(a: &SimulateArgs) -> Result<CampaignConfig> {
    let mut cfg = CampaignConfig::paper(a.scenario.into(), a.seed);
    cfg.plan = grid_plan(a)?;
    cfg.validation = cfg.plan.validation(a.validation_stride);
    cfg.rounds = a.rounds;
    cfg.tracker_sd_um = a.tracker_um;
    cfg.w_axis_mm = a.w_axis_mm;
    cfg.stage = a.imperfections()?;
    if let Some(p) = &a.validate_with {
        let params = load_params(p).with_context(|| format!("reading --validate-with {}", p.display()))?;
        cfg.validate_with = Some(params);
    }
    Ok(cfg)
}

/// The campaign as a session file at `path`: its validation moves (and ISO 9283 test)
/// commanded with the session's own calibration unless --validate-with gives one, as the
/// workbench's step 7 does (the campaign simulated again for them).
fn into_session(
    a: &SimulateArgs,
    cfg: &mut CampaignConfig,
    mut c: Campaign,
    path: &std::path::Path,
    commanded_with: &mut Option<String>,
) -> Result<Campaign> {
    if let Some(plan) = &a.iso9283 {
        // Said before the test runs, as the workbench says it before step 7's test.
        eprintln!("{} at the bench", plan.cost_words(cfg.stage.seconds_per_move));
        cfg.iso9283 = Some(*plan);
    }
    if cfg.validate_with.is_none() {
        // The session's validation moves (and ISO 9283 test) are commanded with its own
        // calibration (from its assistant points and grid moves), as the TUI's step 7 does.
        cfg.validate_with = Some(session_calibration(&c, path)?);
        c = simulate(cfg).context("simulating the campaign's validation moves")?;
        *commanded_with = Some(format!("the calibration of session {}", path.display()));
    } else if cfg.iso9283.is_some() {
        c = simulate(cfg).context("simulating the campaign's ISO 9283 test")?;
    }
    super::import::write_campaign_session(&c, path, a.stop_after)?;
    Ok(c)
}

/// The campaign's data set as the files a bench would give (and the truth beside them).
fn write_data_set(
    a: &SimulateArgs,
    cfg: &CampaignConfig,
    c: &Campaign,
    out: &std::path::Path,
    commanded_with: Option<&str>,
) -> Result<()> {
    if commanded_with.is_none() {
        eprintln!(
            "note: validation.csv is commanded with the NOMINAL parameters: it has no measured after. Calibrate, then \
             run this command again with --validate-with PARAMS to drive the validation moves with the calibration."
        );
    }
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let files = [
        ("assistant_points.csv", tracker_csv(&c.assistant_points)),
        ("assistant_joints.csv", joints_csv(&[c.assistant_joints])),
        ("grid.csv", grid_csv(&c.grid)),
        ("validation.csv", grid_csv(&c.validation)),
        ("validation_commanded_with.txt", validation_note(commanded_with)),
        // The gauges of docs/model.md#gauges include the frames: poses and points are expressed in the world
        // frame built from the measured W points (and the platform frame of the measured
        // template). The truth in those frames is what a calibration from this data set is
        // compared with, number by number and by `evaluate`.
        // With drift, the truth as the grid saw it (the linkages at the middle of the grid moves).
        ("truth.csv", params_csv(&guide_gauge(&c.floor_params()))),
        // The same stage in the frame of the W marks' true positions: the difference to
        // truth.csv is the floor that measuring the W points at the tracker's noise sets.
        ("truth_design_frame.csv", params_csv(&c.truth_during_grid())),
        // The stage's non-geometric terms, for `evaluate --stage`: the truth in use.
        ("stage.ron", stage_ron(&cfg.stage)?),
    ];
    for (name, text) in files {
        let p = out.join(name);
        super::output::write_atomic(&p, text.as_bytes())?;
    }
    println!(
        "{}, seed {}: {} assistant readings ({} rounds), {} grid poses, {} validation poses, {} targets rejected; written to {}",
        Scenario::from(a.scenario),
        a.seed,
        c.assistant_points.len(),
        a.rounds,
        c.grid.len(),
        c.validation.len(),
        c.grid_rejected.len() + c.validation_rejected.len(),
        out.display()
    );
    Ok(())
}

/// The grid: --plan, or one of the operator's own from --radius/--step/--orientations.
fn grid_plan(a: &SimulateArgs) -> Result<GridPlan> {
    a.grid.or(a.plan.grid_plan())
}

/// The parameters a session of this campaign would export (its chosen method, fused by
/// default), from its assistant points and grid moves alone.
fn session_calibration(c: &Campaign, path: &std::path::Path) -> Result<Params> {
    let mut s = from_campaign(c, "simulate", Timestamp::from_unix_ms(0), || None);
    s.captures.validation.clear();
    s.captures.iso9283.clear();
    let r = super::replay::recompute_session(&s, None, path)?;
    r.chosen
        .ok_or_else(|| anyhow::anyhow!("the simulated campaign gives no calibration: {}", r.results.notes.join("; ")))
}

/// The stage's knobs as RON (`evaluate --stage` reads them back).
fn stage_ron(k: &Imperfections) -> Result<String> {
    let text = ron::ser::to_string_pretty(k, ron::ser::PrettyConfig::default()).context("writing stage.ron")?;
    Ok(format!("// The simulated stage's non-geometric terms (prrcal evaluate --stage reads them)\n{text}\n"))
}

/// What validation.csv's joints were commanded with, for a reader of the folder.
fn validation_note(commanded_with: Option<&str>) -> String {
    match commanded_with {
        Some(w) => format!("validation.csv: moves commanded with {w}; measured - target is the measured after\n"),
        None => "validation.csv: moves commanded with the NOMINAL parameters; no measured after (use --validate-with PARAMS)\n"
            .to_string(),
    }
}
