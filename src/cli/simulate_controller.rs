//! `prrcal simulate-controller --listen ADDR:PORT ...`: the simulated stage served over TCP
//! as a Galil DMC-4040 would serve it (docs/galil.md, "The simulated controller").

use super::error::BadInput;
use super::simulate::ScenarioArg;
use anyhow::{Context, Result};
use clap::Args;
use prrcal::galil_emu::emscon::{EmsconConfig, EmsconFault};
use prrcal::galil_emu::{ControllerConfig, ControllerError, Fault, SimController, TrackerBehaviour};
use std::io::Write;
use std::net::{SocketAddr, ToSocketAddrs};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

#[derive(Debug, Args)]
pub struct SimulateControllerArgs {
    /// Where to listen, ADDR:PORT (port 0 picks a free one; printed as `listening on ADDR:PORT`);
    /// loopback only unless --allow-remote
    #[arg(long)]
    pub listen: String,
    /// Listen on an address that is not loopback (a real operator's choice; not in tests)
    #[arg(long)]
    pub allow_remote: bool,
    /// The simulated stage's error scenario (as `prrcal simulate`)
    #[arg(long, value_enum, default_value = "fig4")]
    pub scenario: ScenarioArg,
    /// Seed of the simulated stage (as `prrcal simulate`: the same stage and tracker frame)
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Append the tracker's readings of P, C1, C2, C3 after each settled move to FILE
    #[arg(long)]
    pub tracker_out: Option<PathBuf>,
    /// A fault KIND@MOVE (stall, limit, poserr, drop, slow; MOVE = the Nth BG); repeatable
    #[arg(long = "fault")]
    pub faults: Vec<Fault>,
    /// Simulated motion runs this many times faster than real time
    #[arg(long, default_value_t = 1.0)]
    pub time_scale: f64,
    /// How long the stage must stay still before the tracker takes the stop (ms, simulated; 0:
    /// at once, every stop, pre-positions too)
    #[arg(long, default_value_t = 300.0)]
    pub tracker_stable_ms: f64,
    /// From measuring a point to its row in the file (ms, simulated), whatever the stage does
    /// meanwhile
    #[arg(long, default_value_t = 0.0)]
    pub tracker_delay_ms: f64,
    /// Between two points of one reading (ms, simulated): each point is of the stop the stage
    /// stands at when it is measured
    #[arg(long, default_value_t = 0.0)]
    pub tracker_spacing_ms: f64,
    /// The tracker's Nth reading (1-based, in the order it takes stops) is never written;
    /// repeatable
    #[arg(long = "tracker-drop")]
    pub tracker_drop: Vec<usize>,
    /// The tracker's Nth reading is written twice; repeatable
    #[arg(long = "tracker-twice")]
    pub tracker_twice: Vec<usize>,
    /// Log, for every row written to --tracker-out, which stop it is of (`line,label,reading,
    /// stop,a,b,c`: the stop's number and encoder counts)
    #[arg(long)]
    pub tracker_log: Option<PathBuf>,
    /// Rounds of every assistant point measured at home into --tracker-out at start-up
    #[arg(long, default_value_t = 0)]
    pub assist_rounds: usize,
    /// Tracker noise per coordinate (um)
    #[arg(long, default_value_t = 10.0)]
    pub tracker_um: f64,
    /// Distance of W_csx and W_csy from W_cso (mm), as `prrcal simulate --w-axis-mm`
    #[arg(long, default_value_t = 20.0)]
    pub w_axis_mm: f64,
    /// Encoder counts per mm of slider travel
    #[arg(long, default_value_t = 20_000.0)]
    pub counts_per_mm: f64,
    /// The `slow` fault's delay per reply (ms, real time)
    #[arg(long, default_value_t = 3_000)]
    pub slow_ms: u64,
    /// Stop by itself after this many seconds
    #[arg(long, default_value_t = 3_600)]
    pub max_runtime_s: u64,
    /// Where unsolicited messages go at start (CF): S, the serial port (power-up), or a
    /// handle A-H, as another client may have left the controller
    #[arg(long, default_value_t = 'S')]
    pub cf_at_start: char,
    /// Serve the stage's tracker as Leica's emScon server too, at ADDR:PORT (printed as
    /// `emscon listening on ADDR:PORT`): measured on request, as `prrcal run --tracker
    /// emscon:ADDR:PORT` asks
    #[arg(long)]
    pub emscon_listen: Option<String>,
    /// A fault of the emScon tracker KIND@N at its Nth measurement (beam, busy, slow, drop,
    /// malformed); repeatable
    #[arg(long = "emscon-fault")]
    pub emscon_faults: Vec<EmsconFault>,
    /// The emScon tracker's simulated time to slew the beam to a point (ms)
    #[arg(long, default_value_t = 300.0)]
    pub emscon_slew_ms: f64,
}

/// ADDR:PORT, a name resolved to its first address (`localhost:0`).
fn listen_addr(s: &str) -> Result<SocketAddr> {
    if let Ok(a) = s.parse() {
        return Ok(a);
    }
    let mut addrs = s
        .to_socket_addrs()
        .map_err(|e| BadInput(format!("--listen `{s}`: {e}; expected ADDR:PORT such as 127.0.0.1:0")))?;
    addrs.next().ok_or_else(|| BadInput(format!("--listen `{s}` names no address; expected ADDR:PORT")).into())
}

pub fn run(a: &SimulateControllerArgs) -> Result<()> {
    let mut cfg = ControllerConfig::new(listen_addr(&a.listen)?, a.scenario.into(), a.seed);
    cfg.allow_remote = a.allow_remote;
    cfg.tracker_um = a.tracker_um;
    cfg.w_axis_mm = a.w_axis_mm;
    cfg.counts_per_mm = a.counts_per_mm;
    cfg.time_scale = a.time_scale;
    cfg.tracker_out = a.tracker_out.clone();
    cfg.tracker = TrackerBehaviour {
        stable_ms: a.tracker_stable_ms,
        delay_ms: a.tracker_delay_ms,
        spacing_ms: a.tracker_spacing_ms,
        drop: a.tracker_drop.clone(),
        twice: a.tracker_twice.clone(),
        log: a.tracker_log.clone(),
    };
    cfg.assist_rounds = a.assist_rounds;
    cfg.faults = a.faults.clone();
    cfg.slow_ms = a.slow_ms;
    cfg.max_runtime = Duration::from_secs(a.max_runtime_s);
    cfg.cf_at_start = a.cf_at_start.to_ascii_uppercase();
    if let Some(l) = &a.emscon_listen {
        let listen = listen_addr(l).map_err(|e| BadInput(format!("--emscon-listen: {e}")))?;
        if !a.allow_remote && !listen.ip().is_loopback() {
            return Err(
                BadInput(format!("--emscon-listen {listen} is not loopback; give --allow-remote to serve it")).into()
            );
        }
        if !(a.emscon_slew_ms.is_finite() && a.emscon_slew_ms >= 0.0) {
            return Err(BadInput(format!("--emscon-slew-ms {}: expected 0 or more", a.emscon_slew_ms)).into());
        }
        cfg.emscon = Some(EmsconConfig {
            faults: a.emscon_faults.clone(),
            slew_ms: a.emscon_slew_ms,
            slow_ms: a.slow_ms,
            ..EmsconConfig::new(listen)
        });
    }
    let mut ctl = match SimController::start(cfg) {
        Ok(c) => c,
        Err(e) if e.is_input_fault() => return Err(BadInput(e.to_string()).into()),
        Err(e @ ControllerError::Listen { .. }) => return Err(BadInput(e.to_string()).into()),
        Err(e) => return Err(e).context("starting the simulated controller"),
    };
    // SIGTERM and Ctrl-C stop the server cleanly (every connection closed, the tracker file
    // whole).
    let signalled = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGTERM, signal_hook::consts::SIGINT] {
        signal_hook::flag::register(sig, signalled.clone()).context("installing the signal handler")?;
    }
    let mut out = std::io::stdout();
    writeln!(out, "listening on {}", ctl.local_addr())?;
    if let Some(e) = ctl.emscon_addr() {
        writeln!(out, "emscon listening on {e}")?;
    }
    out.flush()?;
    let faults: Vec<String> = a.faults.iter().map(ToString::to_string).collect();
    eprintln!(
        "{}; time scale {}x; faults: {}; tracker file: {}",
        ctl.revision(),
        a.time_scale,
        if faults.is_empty() { "none".into() } else { faults.join(", ") },
        a.tracker_out.as_ref().map_or("none".into(), |p| p.display().to_string())
    );
    while ctl.is_running() && !signalled.load(Ordering::Relaxed) {
        std::thread::sleep(Duration::from_millis(50));
    }
    let state = ctl.state();
    ctl.stop();
    eprintln!("stopped after {} moves ({:.1} s simulated)", state.moves, state.sim_time_ms / 1e3);
    Ok(())
}
