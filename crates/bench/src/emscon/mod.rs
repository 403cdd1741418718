//! A Leica laser tracker driven over its emScon TPI (`--tracker emscon:HOST[:PORT]`): prrcal
//! points the tracker at where the model puts each platform point, finds the reflector there,
//! and measures it after the stop settled, so a reading is its stop's by construction (no
//! pairing from a file). `wire`: the header's packets; `client`: the connection and its set-up.

pub mod client;
pub mod wire;

pub use client::{DEFAULT_PORT, EmsconError, EmsconLink, EmsconSettings, Measurement, TrackerInfo};

use crate::measure::TrackerPoint;
use serde::{Deserialize, Serialize};
use std::net::{SocketAddr, ToSocketAddrs};

/// What the tracker said of one point beside its coordinates (stored per capture).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointStats {
    pub label: String,
    /// The server's standard deviations of x, y, z (um).
    pub std_um: [f64; 3],
    pub temperature_c: f64,
    pub pressure_mbar: f64,
    pub humidity_pct: f64,
    /// When it was measured (ms since 1970).
    pub unix_ms: i64,
}

/// The slew and search of one point (`ES_C_GoPosition`, `ES_C_FindReflector` over the few mm
/// between a platform's points), as the simulated tracker takes them (0.3 s + 0.2 s); a real
/// tracker's depend on its distance and search radius.
pub const GO_AND_FIND_S: f64 = 0.5;

/// The tracker's seconds for one stop of `points` points: go, find and measure per point (the
/// stationary measurement's `lMeasTime`).
pub fn seconds_per_stop(points: usize, settings: &EmsconSettings) -> f64 {
    (GO_AND_FIND_S + settings.meas_time_ms as f64 / 1e3) * points as f64
}

/// The tracker's time for `stops` stops of `points` points each, in words.
pub fn cost_words(stops: usize, points: usize, settings: &EmsconSettings) -> String {
    let per_point = GO_AND_FIND_S + settings.meas_time_ms as f64 / 1e3;
    let per_stop = seconds_per_stop(points, settings);
    format!(
        "the emScon tracker's {points} points a stop x {per_point:.1} s (go, find, measure) = {per_stop:.0} s a stop, \
         {} over {stops} stops",
        crate::measure::iso9283::duration_words(per_stop * stops as f64)
    )
}

/// `emscon:HOST[:PORT]` (port 700 when none is given).
pub fn parse_tracker_address(s: &str) -> Option<Result<SocketAddr, String>> {
    let rest = s.strip_prefix("emscon:")?;
    let with_port = if rest.rsplit_once(':').is_some_and(|(_, p)| p.parse::<u16>().is_ok()) && !rest.ends_with(']') {
        rest.to_string()
    } else {
        format!("{rest}:{DEFAULT_PORT}")
    };
    Some(
        with_port
            .to_socket_addrs()
            .map_err(|e| format!("`{s}`: {e}; expected emscon:HOST or emscon:HOST:PORT"))
            .and_then(|mut a| a.next().ok_or_else(|| format!("`{s}` names no address"))),
    )
}

/// A tracker on emScon, connected on demand; each point measured again once when it fails.
#[derive(Debug)]
pub struct EmsconTracker {
    addr: SocketAddr,
    pub settings: EmsconSettings,
    link: Option<EmsconLink>,
    /// Set once connected.
    pub info: Option<TrackerInfo>,
    /// Points measured, and measured again after a failure.
    pub measured: usize,
    pub remeasured: usize,
    /// prrcal closed its own link after a failure (a refusal soon after is its own).
    dropped: bool,
}

impl EmsconTracker {
    pub fn new(addr: SocketAddr, settings: EmsconSettings) -> EmsconTracker {
        EmsconTracker { addr, settings, link: None, info: None, measured: 0, remeasured: 0, dropped: false }
    }

    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// Open the link now (set up as [`EmsconLink::connect`] says).
    pub fn connect(&mut self) -> Result<&TrackerInfo, EmsconError> {
        if self.link.is_none() {
            let l = EmsconLink::connect(self.addr, self.settings)?;
            self.info = Some(l.info.clone());
            self.link = Some(l);
        }
        Ok(self.info.as_ref().expect("set on connect"))
    }

    fn once(&mut self, xyz: [f64; 3]) -> Result<Measurement, EmsconError> {
        self.connect_again()?;
        let link = self.link.as_mut().expect("connected just above");
        let r = link.measure_at(xyz);
        if let Err(e) = &r
            && e.link_gone()
            && let Some(l) = self.link.take()
        {
            l.close();
            self.dropped = true;
        }
        r
    }

    /// Connect; after prrcal closed its own link, a server that has not noticed yet may still
    /// refuse the new one as a second client: asked again for up to 10 s.
    fn connect_again(&mut self) -> Result<(), EmsconError> {
        let until = std::time::Instant::now() + std::time::Duration::from_secs(10);
        let dropped = self.dropped;
        loop {
            match self.connect().map(|_| ()) {
                Ok(()) => {
                    self.dropped = false;
                    return Ok(());
                }
                Err(EmsconError::Held { .. }) if dropped && std::time::Instant::now() < until => {
                    std::thread::sleep(std::time::Duration::from_millis(250));
                }
                Err(e) => return Err(e),
            }
        }
    }

    /// Point at `xyz` (tracker frame, mm), find, lock and measure `label`; a failure (broken
    /// beam, no reflector, busy, a lost or garbled connection) is measured again once, on a
    /// new connection when the old one is gone. Err: both failures, in words.
    pub fn measure_point(&mut self, label: &str, xyz: [f64; 3]) -> Result<(TrackerPoint, PointStats), String> {
        let m = match self.once(xyz) {
            Ok(m) => m,
            Err(EmsconError::Held { addr }) => return Err(EmsconError::Held { addr }.to_string()),
            Err(first) => {
                self.remeasured += 1;
                self.once(xyz).map_err(|again| format!("{label}: {first}; measured again: {again}"))?
            }
        };
        self.measured += 1;
        let point = TrackerPoint { label: label.to_string(), x_mm: m.xyz_mm[0], y_mm: m.xyz_mm[1], z_mm: m.xyz_mm[2] };
        let stats = PointStats {
            label: label.to_string(),
            std_um: m.std_mm.map(|s| s * 1e3),
            temperature_c: m.temperature_c,
            pressure_mbar: m.pressure_mbar,
            humidity_pct: m.humidity_pct,
            unix_ms: std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_millis() as i64),
        };
        Ok((point, stats))
    }
}
