//! The run's arguments, phases and its stop.

use clap::{Args, ValueEnum};
use std::path::PathBuf;

/// The moves stopped at the bench (exit code 3).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct BenchStopped(pub String);

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub enum RunPhase {
    /// grid moves, for identification
    #[default]
    Grid,
    /// validation moves (commanded with the calibrated parameters)
    Validation,
}

#[derive(Debug, Args)]
pub struct RunArgs {
    /// The Galil controller: HOST or HOST:PORT (Galil's port 23 when none is given)
    #[arg(long)]
    pub controller: String,
    /// The moves: a joint-command table (`prrcal plan -o`)
    #[arg(long)]
    pub plan: PathBuf,
    /// The tracker's export file, to which it appends its readings of P, C1, C2, C3 after each
    /// move, or `emscon:HOST[:PORT]`: a Leica tracker's emScon server (port 700), which prrcal
    /// points at each point and measures after the stop settled; without it the joints are
    /// recorded and the moves await their readings
    #[arg(long)]
    pub tracker: Option<PathBuf>,
    /// emScon: how long the tracker measures one point (ms, stationary mode)
    #[arg(long, default_value_t = 1000)]
    pub emscon_meas_time_ms: i32,
    /// The session to record into: continued when it exists, else started
    #[arg(long)]
    pub session: PathBuf,
    /// What the moves are
    #[arg(long, value_enum, default_value_t)]
    pub phase: RunPhase,
    /// Axis letters of chains 1, 2, 3
    #[arg(long, default_value = "ABC")]
    pub axes: String,
    /// Encoder counts per mm (the paper's encoders: 20000)
    #[arg(long, default_value_t = 20_000.0)]
    pub counts_per_mm: f64,
    #[arg(long, default_value_t = 2.0)]
    pub speed_mm_s: f64,
    #[arg(long, default_value_t = 20.0)]
    pub accel_mm_s2: f64,
    /// How long one reply of the controller may take (ms)
    #[arg(long, default_value_t = 2000)]
    pub reply_timeout_ms: u64,
    /// How long an axis may take to come into position after its profile ends (ms)
    #[arg(long, default_value_t = 5000)]
    pub settle_timeout_ms: u64,
    /// How long to wait for the tracker's reading after a move settled (s)
    #[arg(long, default_value_t = 30.0)]
    pub tracker_timeout_s: f64,
    /// A new session's stage (.ron or .csv); default the paper's
    #[arg(long)]
    pub nominal: Option<PathBuf>,
    /// A new session's tracker precision per coordinate (um)
    #[arg(long, default_value_t = 10.0)]
    pub tracker_um: f64,
    /// Program mode: download the grid program and its arrays and let the controller run the
    /// loop; each move is read from its log lines as it completes, and at each target it waits
    /// for prrcal (`PRR WAIT`) to pair the tracker's reading
    #[arg(long)]
    pub program: bool,
    /// Program mode: the program's wait after each move settles, before it logs (ms)
    #[arg(long, default_value_t = 100)]
    pub settle_ms: u32,
    /// Largest distance of a tracker reading from where the model puts its point at a stop
    /// (mm); below half the 0.22 mm between a pre-position's points and its target's
    /// (docs/galil.md, "A reading belongs to one stop")
    #[arg(long, default_value_t = 0.1)]
    pub pairing_tolerance_mm: f64,
}
