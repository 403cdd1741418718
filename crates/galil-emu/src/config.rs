//! What a simulated controller is started with, and what can stop it starting.

use super::fault::Fault;
use super::tracker::TrackerBehaviour;
use crate::bench::BenchError;
use crate::sim::scenario::Scenario;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;
use thiserror::Error;

/// A simulated controller's settings.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerConfig {
    /// Where to listen. Only loopback (127.0.0.0/8, ::1) unless `allow_remote`.
    pub listen: SocketAddr,
    pub allow_remote: bool,
    pub scenario: Scenario,
    pub seed: u64,
    /// Tracker noise per coordinate (um).
    pub tracker_um: f64,
    /// Distance of W_csx and W_csy from W_cso (mm), as `simulate --w-axis-mm`.
    pub w_axis_mm: f64,
    pub counts_per_mm: f64,
    /// Simulated motion runs this many times faster than real time.
    pub time_scale: f64,
    /// Append the tracker's readings of each settled move here.
    pub tracker_out: Option<PathBuf>,
    /// How the tracker reads the stage: its stability time, delay, spacing between points,
    /// readings dropped or written twice, its log of which stop each row is.
    pub tracker: TrackerBehaviour,
    /// Rounds of every assistant label measured at home before the session (into
    /// `tracker_out`).
    pub assist_rounds: usize,
    pub faults: Vec<Fault>,
    /// The `slow` fault's delay per reply (ms, real time: it is the host's timeout that
    /// should see it).
    pub slow_ms: u64,
    /// The server stops by itself after this long (real time).
    pub max_runtime: Duration,
    /// Where `CF` points at start: `S` (the serial port, the power-up default) or a handle
    /// A-H, as a controller another client (or an earlier run) left routed to a handle.
    pub cf_at_start: char,
    /// Serve the tracker over emScon too, on the same stage.
    pub emscon: Option<super::emscon::EmsconConfig>,
}

impl ControllerConfig {
    /// The defaults of `prrcal simulate-controller` at `listen`.
    pub fn new(listen: SocketAddr, scenario: Scenario, seed: u64) -> ControllerConfig {
        ControllerConfig {
            listen,
            allow_remote: false,
            scenario,
            seed,
            tracker_um: crate::sim::stage::TRACKER_SD_UM,
            w_axis_mm: crate::sim::stage::W_AXIS_MM,
            counts_per_mm: 20_000.0,
            time_scale: 1.0,
            tracker_out: None,
            tracker: TrackerBehaviour::stable_point(300.0),
            assist_rounds: 0,
            faults: Vec::new(),
            slow_ms: 3_000,
            max_runtime: Duration::from_secs(3_600),
            cf_at_start: 'S',
            emscon: None,
        }
    }

    /// Every setting within its range, the address loopback unless allowed.
    pub fn check(&self) -> Result<(), ControllerError> {
        if !self.allow_remote && !self.listen.ip().is_loopback() {
            return Err(ControllerError::NotLoopback(self.listen));
        }
        let positive = [
            ("--time-scale", self.time_scale),
            ("--counts-per-mm", self.counts_per_mm),
            ("--w-axis-mm", self.w_axis_mm),
        ];
        for (what, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(ControllerError::Setting(format!("{what} is {v}; expected a positive number")));
            }
        }
        let t = &self.tracker;
        for (what, v) in [
            ("--tracker-um", self.tracker_um),
            ("--tracker-stable-ms", t.stable_ms),
            ("--tracker-delay-ms", t.delay_ms),
            ("--tracker-spacing-ms", t.spacing_ms),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(ControllerError::Setting(format!("{what} is {v}; expected 0 or more")));
            }
        }
        if !matches!(self.cf_at_start, 'S' | 'A'..='H') {
            return Err(ControllerError::Setting(format!(
                "--cf-at-start is {}; expected S (serial) or a handle A-H",
                self.cf_at_start
            )));
        }
        if self.max_runtime.is_zero() {
            return Err(ControllerError::Setting("--max-runtime-s is 0; expected 1 or more".into()));
        }
        Ok(())
    }
}

/// Why a simulated controller did not start.
#[derive(Debug, Error)]
pub enum ControllerError {
    #[error(
        "{0} is not a loopback address: the simulated controller listens on 127.0.0.0/8 or ::1 only \
         (--allow-remote to listen elsewhere)"
    )]
    NotLoopback(SocketAddr),
    #[error("{0}")]
    Setting(String),
    #[error("cannot listen on {addr}: {source}")]
    Listen { addr: SocketAddr, source: std::io::Error },
    #[error("the tracker file {}: {source}", path.display())]
    TrackerFile { path: PathBuf, source: std::io::Error },
    #[error("the simulated stage: {0}")]
    Stage(#[from] BenchError),
    #[error("cannot start the controller's threads: {0}")]
    Thread(std::io::Error),
}

impl ControllerError {
    /// The operator's input is at fault (a bad address or setting, a tracker file that
    /// cannot be written), not the machine.
    pub fn is_input_fault(&self) -> bool {
        matches!(
            self,
            ControllerError::NotLoopback(_) | ControllerError::Setting(_) | ControllerError::TrackerFile { .. }
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_loopback_unless_allowed() {
        let ok = ControllerConfig::new("127.0.0.1:0".parse().unwrap(), Scenario::Fig4, 1);
        assert!(ok.check().is_ok());
        assert!(ControllerConfig { listen: "127.3.2.1:0".parse().unwrap(), ..ok.clone() }.check().is_ok());
        assert!(ControllerConfig { listen: "[::1]:0".parse().unwrap(), ..ok.clone() }.check().is_ok());
        for far in ["0.0.0.0:0", "192.168.1.5:23", "[::]:0"] {
            let c = ControllerConfig { listen: far.parse().unwrap(), ..ok.clone() };
            let e = c.check().unwrap_err();
            assert!(e.to_string().contains("--allow-remote") && e.is_input_fault(), "{e}");
            assert!(ControllerConfig { allow_remote: true, ..c }.check().is_ok());
        }
        let e = ControllerConfig { time_scale: 0.0, ..ok.clone() }.check().unwrap_err().to_string();
        assert!(e.contains("--time-scale is 0"), "{e}");
        assert!(ControllerConfig { tracker_um: f64::NAN, ..ok }.check().is_err());
    }
}
