//! The headless command line: one module per subcommand, `anyhow` at this edge.
//! Exit codes: 0 success, 2 bad input (a message names what is wrong), 3 the bench stopped
//! (`run`: a fault at a named move, the motors made safe), 1 otherwise.

mod accuracy;
mod advise;
mod args;
mod assist;
mod calibrate;
#[cfg(feature = "test-support")]
mod capture_run;
mod check;
mod check_replay;
mod diff;
mod error;
mod evaluate;
mod gesi;
mod history;
mod import;
mod kin;
mod map;
mod output;
mod perf;
mod plan;
pub(crate) mod replay;
mod report;
mod run;
mod shortest;
mod simulate;
mod simulate_controller;
#[cfg(feature = "test-support")]
pub(crate) mod soak;
mod tui;

use clap::{Parser, Subcommand};
use error::{BadInput, is_bad_input};
use std::process::ExitCode;

/// prrcal: calibration workbench for a 3PRR planar parallel stage.
#[derive(Debug, Parser)]
#[command(name = "prrcal", version, about, long_about = None, args_conflicts_with_subcommands = true)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
    /// With no subcommand: a session file to open, as `prrcal tui SESSION.ron`.
    pub session: Option<std::path::PathBuf>,
    /// With no subcommand (the workbench on a new session): the simulated stage's visible
    /// delay per move or measurement (ms), as `prrcal tui --delay-ms N`.
    #[arg(long, default_value_t = 120)]
    pub delay_ms: u64,
    /// With no subcommand: the seed of the simulated stage, as `prrcal tui --seed N`.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// With no subcommand: a new session on the Galil controller at HOST[:PORT], as `prrcal
    /// tui --controller`.
    #[arg(long)]
    pub controller: Option<String>,
    /// With --controller: the tracker's export file.
    #[arg(long, requires = "controller")]
    pub tracker: Option<std::path::PathBuf>,
    /// With --controller: the tracker's emScon server, as `prrcal tui --emscon`.
    #[arg(long, requires = "controller")]
    pub emscon: Option<String>,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Inverse kinematics: joint readings q1 q2 q3 (mm) for a pose.
    #[command(allow_negative_numbers = true)]
    Ik(kin::IkArgs),
    /// Forward kinematics: the pose (x_mm y_mm theta_deg) reached with joints q1 q2 q3 (mm).
    #[command(allow_negative_numbers = true)]
    Fk(kin::FkArgs),
    /// Timings (the perf harness): median and spread of the work people wait for.
    Perf(perf::PerfArgs),
    /// A long synthetic capture run saving after every capture (for the kill test).
    #[cfg(feature = "test-support")]
    #[command(hide = true)]
    CaptureRun(capture_run::CaptureRunArgs),
    /// A whole simulated calibration through the workbench's state machine, acknowledging
    /// each save (for the TUI kill soak).
    #[cfg(feature = "test-support")]
    #[command(hide = true)]
    TuiRun(TuiRunArgs),
    /// The long runs: SIGKILLs of the workbench, every reader fuzzed (release build).
    #[cfg(feature = "test-support")]
    #[command(hide = true)]
    Soak(soak::SoakArgs),
    /// Which error source moves which output: GESI per parameter (paper Eq. 8, Figs. 3-5).
    Gesi(gesi::GesiArgs),
    /// Error distribution maps and curves (paper Figs. 6, 8, 15, 16) as PNG, SVG and CSV.
    Map(map::MapArgs),
    /// Before measuring: what a plan will give, which parameters it misses, better plans.
    Advise(advise::AdviseArgs),
    /// Two calibrations of one stage side by side, with differences in units of uncertainty.
    Diff(diff::DiffArgs),
    /// The calibration report of a session: HTML (self-contained) and markdown with figures.
    Report(report::ReportArgs),
    /// Assistant measurements: derived parameters with uncertainty and consistency warnings.
    Assist(assist::AssistArgs),
    /// A checked grid plan as a joint-command table (and a Galil DMC program).
    #[command(allow_negative_numbers = true)]
    Plan(plan::PlanArgs),
    /// Simulate a whole campaign on the simulated stage (writes CSV files and the truth).
    Simulate(simulate::SimulateArgs),
    /// The simulated stage served over TCP as a Galil DMC-4040 serves its axes (a tracker
    /// file beside it; faults on request), for the controller link and CI.
    SimulateController(simulate_controller::SimulateControllerArgs),
    /// True residual error of calibrated parameters against a simulation's truth.
    Evaluate(evaluate::EvaluateArgs),
    /// Identify the 21 parameters from grid (and assistant) measurements; print the reports.
    Calibrate(calibrate::CalibrateArgs),
    /// Monte Carlo accuracy of every identification method on simulated campaigns.
    Accuracy(accuracy::AccuracyArgs),
    /// A session file from tracker exports (assistant points, joints, angle rounds, grid, validation).
    Import(Box<import::ImportArgs>),
    /// Is the stage still calibrated? Re-measure a few poses with a session's chosen
    /// parameters: still calibrated, recalibrate (and why) or cannot tell.
    Check(check::CheckArgs),
    /// Every calibration and check of one stage: changes, drift rates, the next check.
    History(history::HistoryArgs),
    /// Recompute every result of a session from its raw captures; --check compares with the stored ones.
    Replay(replay::ReplayArgs),
    /// The bench without the workbench: every move of a plan on a Galil controller, the
    /// encoders read, each move paired with the tracker's reading, recorded into a session.
    Run(run::RunArgs),
    /// The step-by-step workbench (also what `prrcal` with no arguments opens): resume
    /// SESSION.ron, or start it on the simulated stage.
    Tui(tui::TuiArgs),
}

/// `prrcal tui-run SESSION [--seed N]` (hidden).
#[cfg(feature = "test-support")]
#[derive(Debug, clap::Args)]
pub struct TuiRunArgs {
    /// Session file (created, or resumed when it exists)
    pub session: std::path::PathBuf,
    /// Seed of the simulated stage
    #[arg(long, default_value_t = 7)]
    pub seed: u64,
}

/// Run the CLI with the process arguments.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Some(Command::Ik(a)) => kin::ik(&a),
        Some(Command::Fk(a)) => kin::fk(&a),
        Some(Command::Perf(a)) => perf::run(&a),
        #[cfg(feature = "test-support")]
        Some(Command::CaptureRun(a)) => capture_run::run(&a),
        #[cfg(feature = "test-support")]
        Some(Command::TuiRun(a)) => crate::tui::soak::run(&a.session, a.seed),
        #[cfg(feature = "test-support")]
        Some(Command::Soak(a)) => soak::run(&a),
        Some(Command::Gesi(a)) => gesi::run(&a),
        Some(Command::Map(a)) => map::run(&a),
        Some(Command::Diff(a)) => diff::run(&a),
        Some(Command::Advise(a)) => advise::run(&a),
        Some(Command::Report(a)) => report::run(&a),
        Some(Command::Assist(a)) => assist::run(&a),
        Some(Command::Plan(a)) => plan::run(&a),
        Some(Command::Simulate(a)) => simulate::run(&a),
        Some(Command::SimulateController(a)) => simulate_controller::run(&a),
        Some(Command::Evaluate(a)) => evaluate::run(&a),
        Some(Command::Calibrate(a)) => calibrate::run(&a),
        Some(Command::Accuracy(a)) => accuracy::run(&a),
        Some(Command::Import(a)) => import::run(&a),
        Some(Command::Replay(a)) => replay::run(&a),
        Some(Command::Check(a)) => check::run(&a),
        Some(Command::History(a)) => history::run(&a),
        Some(Command::Run(a)) => run::run(&a),
        Some(Command::Tui(a)) => tui::run(&a),
        // `prrcal FILE.ron` opens that session; any other word is a mistyped command, not a
        // new file to create.
        None if cli.session.as_ref().is_some_and(|p| p.extension().is_none_or(|e| e != "ron")) => {
            Err(BadInput(format!(
                "`{}` is neither a command nor a session file; expected a command (prrcal --help) or NAME.ron",
                cli.session.as_ref().map(|p| p.display().to_string()).unwrap_or_default()
            ))
            .into())
        }
        None => tui::run(&tui::TuiArgs {
            delay_ms: cli.delay_ms,
            seed: cli.seed,
            session: cli.session,
            new: false,
            controller: cli.controller,
            tracker: cli.tracker,
            emscon: cli.emscon,
        }),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // Not eprintln!: a terminal that went away fails the write, and eprintln! panics.
            use std::io::Write;
            let _ = writeln!(std::io::stderr(), "error: {}", prrcal::files::chain_text(&e));
            if is_bad_input(&e) {
                ExitCode::from(2)
            } else if e.chain().any(|c| c.is::<run::BenchStopped>()) {
                ExitCode::from(3)
            } else {
                ExitCode::from(1)
            }
        }
    }
}
