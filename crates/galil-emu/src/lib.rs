//! The simulated Galil controller: the simulated stage served over TCP as a Galil DMC-4040
//! serves its axes, so that the client code a real bench runs is exercised against it.
//!
//! - `dmc`: the controller (host commands, program thread 0, trippoints, automatic
//!   subroutines, faults); `axes`: the motion model; `expr`, `program`: the
//!   language and program memory (the error codes are the product's, `bench::galil::codes`); `emu`: the same interpreter with an instant
//!   clock for tests of emitted programs.
//! - `bench_plant`: the stage, servo and tracker behind it; `tracker`: how the tracker
//!   reads (stability time, delay, spacing, dropped or repeated readings, its log of stops);
//!   `tracker_out`: the tracker's export file; `fault`: the injected faults.
//! - `server`, `framing`: TCP, handles, the byte stream.
//!
//! In-process: `SimController::start(ControllerConfig::new("127.0.0.1:0".parse()?, Scenario::Fig4, 5))`,
//! then `local_addr()`; `state()` reads motors, moves and the program; `stop()` (or drop).

#![forbid(unsafe_code)]

// The layers below, by the names the code has always used (`crate::model::Params`).
use prrcal_bench as bench;
use prrcal_core::{files, measure, model, rng};
use prrcal_sim as sim;

pub mod axes;
pub mod bench_plant;
pub mod config;
pub mod dmc;
pub mod emscon;
pub mod emu;
pub mod expr;
pub mod fault;
pub mod framing;
pub mod plant;
pub mod program;
pub mod server;
pub mod tracker;
pub mod tracker_out;

pub use config::{ControllerConfig, ControllerError};
pub use fault::{Fault, FaultKind};
pub use tracker::TrackerBehaviour;

use crate::model::Pose;
use bench_plant::BenchPlant;
use dmc::{Dmc, DmcConfig};
use server::Shared;
use std::net::{SocketAddr, TcpListener};
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::thread::JoinHandle;
use std::time::Instant;

/// What a test can read of the controller.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerState {
    /// Per axis A-D.
    pub motors_off: [bool; 4],
    pub encoders: [i64; 4],
    pub position_errors: [i64; 4],
    pub stop_codes: [u8; 4],
    pub moving: [bool; 4],
    pub forward_limits: [bool; 4],
    pub reverse_limits: [bool; 4],
    /// BGs executed since start.
    pub moves: usize,
    pub program_running: bool,
    pub program_line: Option<usize>,
    /// Letters of the connected handles.
    pub handles: Vec<char>,
    /// `CF`'s port letter (`S` at power-up) and `CW`'s mode.
    pub unsolicited_port: char,
    pub cw: u8,
    /// The error code `TC` would give.
    pub error_code: u16,
    pub unsolicited_lost: usize,
    /// Moves the tracker measured, rows in its file, its last write failure.
    pub tracker_measurements: usize,
    pub tracker_rows: usize,
    pub tracker_error: Option<String>,
    /// The platform's true pose (for scoring).
    pub true_pose: Pose,
    /// What the emulator noticed that a controller would not report.
    pub notes: Vec<String>,
    /// Simulated time since start (ms).
    pub sim_time_ms: f64,
}

/// A running simulated controller.
pub struct SimController {
    addr: SocketAddr,
    revision: String,
    shared: Arc<Shared<BenchPlant>>,
    threads: Vec<JoinHandle<()>>,
    /// The tracker served over emScon on the same stage, when asked for.
    emscon: Option<emscon::EmsconServer>,
}

/// The emulator's stage as the emScon tracker sees it.
impl emscon::Reflectors for Shared<BenchPlant> {
    fn nests(&self) -> Vec<(String, [f64; 3])> {
        self.controller().plant().reflector_nests()
    }
    fn read(&self, label: &str) -> Option<([f64; 3], f64)> {
        self.controller().plant_mut().reflector_reading(label)
    }
    fn now_ms(&self) -> f64 {
        self.sim_now_ms()
    }
    fn time_scale(&self) -> f64 {
        self.scale()
    }
}

impl SimController {
    /// Start listening and serving.
    pub fn start(cfg: ControllerConfig) -> Result<SimController, ControllerError> {
        cfg.check()?;
        let (plant, encoders) = BenchPlant::new(&cfg)?;
        let listener =
            TcpListener::bind(cfg.listen).map_err(|source| ControllerError::Listen { addr: cfg.listen, source })?;
        let addr = listener.local_addr().map_err(|source| ControllerError::Listen { addr: cfg.listen, source })?;
        let revision =
            format!("DMC4040 Rev 1.3h (prrcal simulated controller, {} seed {})", cfg.scenario.name(), cfg.seed);
        let mut dc = DmcConfig::dmc4040(revision.clone(), cfg.faults.clone());
        dc.cf_at_start = match cfg.cf_at_start {
            c @ 'A'..='H' => dmc::Port::Handle((c as u8 - b'A') as usize),
            _ => dmc::Port::Serial,
        };
        let dmc = Dmc::new(dc, plant, &encoders);
        let shared = Shared::new(dmc, cfg.time_scale, cfg.slow_ms);
        let threads = server::start(listener, shared.clone(), Instant::now() + cfg.max_runtime)
            .map_err(ControllerError::Thread)?;
        let emscon = match &cfg.emscon {
            Some(e) => Some(
                emscon::EmsconServer::start(e.clone(), shared.clone())
                    .map_err(|source| ControllerError::Listen { addr: e.listen, source })?,
            ),
            None => None,
        };
        Ok(SimController { addr, revision, shared, threads, emscon })
    }

    /// Where it listens (the port chosen for port 0).
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }

    /// Where the emScon tracker listens, when it was asked for.
    pub fn emscon_addr(&self) -> Option<SocketAddr> {
        self.emscon.as_ref().map(emscon::EmsconServer::local_addr)
    }

    /// `^R^V`'s answer.
    pub fn revision(&self) -> &str {
        &self.revision
    }

    /// Still serving (not stopped, not past its maximum runtime).
    pub fn is_running(&self) -> bool {
        !self.shared.stop.load(Ordering::Relaxed)
    }

    /// Drive a digital input, as the tracker's "measured" line would.
    pub fn set_input(&self, n: usize, high: bool) {
        self.shared.controller().set_input(n, high);
    }

    /// The controller's state now.
    pub fn state(&self) -> ControllerState {
        let handles = self.shared.connected();
        let d = self.shared.controller();
        let per = |f: &dyn Fn(usize) -> i64| -> [i64; 4] { [f(0), f(1), f(2), f(3)] };
        let ax = |k: usize| &d.axes[k];
        let plant = d.plant();
        let mut notes: Vec<String> = d.notes().to_vec();
        notes.extend(plant.notes().iter().cloned());
        ControllerState {
            motors_off: [0, 1, 2, 3].map(|k| ax(k).motor_off),
            encoders: per(&|k| d.tp(k)),
            position_errors: per(&|k| d.te(k)),
            stop_codes: [0, 1, 2, 3].map(|k| ax(k).stop_code),
            moving: [0, 1, 2, 3].map(|k| ax(k).profiling()),
            forward_limits: [0, 1, 2, 3].map(|k| ax(k).forward_limit),
            reverse_limits: [0, 1, 2, 3].map(|k| ax(k).reverse_limit),
            moves: d.moves(),
            program_running: d.program_running(),
            program_line: d.program_line(),
            handles,
            unsolicited_port: d.cf().letter(),
            cw: d.cw(),
            error_code: d.error_code(),
            unsolicited_lost: d.lost_unsolicited(),
            tracker_measurements: plant.measurements(),
            tracker_rows: plant.tracker_rows(),
            tracker_error: plant.tracker_error().map(str::to_string),
            true_pose: plant.stage().true_pose(),
            notes,
            sim_time_ms: d.now_ms(),
        }
    }

    /// Stop serving: every connection closed, every thread joined.
    pub fn stop(&mut self) {
        if let Some(e) = self.emscon.as_mut() {
            e.stop();
        }
        self.shared.stop.store(true, Ordering::Relaxed);
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }
}

impl Drop for SimController {
    fn drop(&mut self) {
        self.stop();
    }
}

#[cfg(test)]
mod tests;
