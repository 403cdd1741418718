//! A client of Leica's emScon server (TPI V3.6): one TCP connection (port 700 by default),
//! commands sent one at a time and each answered before the next, results, errors and status
//! changes that arrive between answers told apart by their type ([`super::wire`]).

use super::wire::{self, Command, Packet, SingleMeas, SystemStatus, WireError, command, status, value};
use std::collections::VecDeque;
use std::io::{ErrorKind, Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::time::{Duration, Instant};
use thiserror::Error;

/// emScon's TCP port.
pub const DEFAULT_PORT: u16 = 700;

/// How the link measures and how long it waits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EmsconSettings {
    pub connect_timeout: Duration,
    /// A command's answer (Initialize may take a minute on a cold tracker: it has its own).
    pub reply_timeout: Duration,
    pub initialize_timeout: Duration,
    /// From `ES_C_StartMeasurement` to its result.
    pub measure_timeout: Duration,
    /// Stationary mode: how long one point is measured (ms, `lMeasTime`).
    pub meas_time_ms: i32,
    /// `ES_C_FindReflector`'s search: radius (mm) and time (ms).
    pub search_radius_mm: f64,
    pub search_timeout_ms: i32,
}

impl Default for EmsconSettings {
    fn default() -> EmsconSettings {
        EmsconSettings {
            connect_timeout: Duration::from_secs(5),
            reply_timeout: Duration::from_secs(20),
            initialize_timeout: Duration::from_secs(120),
            measure_timeout: Duration::from_secs(30),
            meas_time_ms: 1000,
            search_radius_mm: 3.0,
            search_timeout_ms: 5000,
        }
    }
}

/// What the server said of itself on connect.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TrackerInfo {
    /// `ES_C_GetSystemSoftwareVersion`'s text.
    pub software: String,
    pub serial: i32,
    /// `ESVersionNumberT` of `ES_C_GetSystemStatus`.
    pub es_version: [i32; 3],
    /// The tracker was not initialised (`ES_TPS_Initialized`) and prrcal initialised it.
    pub initialized_here: bool,
}

impl TrackerInfo {
    /// One line, as the title and the session show it.
    pub fn text(&self) -> String {
        let v = self.es_version;
        format!("{} (emScon {}.{}.{}, tracker serial {})", self.software.trim(), v[0], v[1], v[2], self.serial)
    }
}

/// What a link can fail with.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum EmsconError {
    #[error("cannot connect to the emScon server at {addr}: {text}")]
    Connect { addr: SocketAddr, text: String },
    /// Only one client may hold the tracker.
    #[error(
        "the emScon server at {addr} refused this client: another program holds the tracker \
         (ES_RS_MultiConnectionsNotAllowed); close it (the tracker software, another prrcal) and connect again"
    )]
    Held { addr: SocketAddr },
    #[error("the emScon connection was lost ({0})")]
    Lost(String),
    #[error("no answer to {command} within {ms} ms")]
    Timeout { command: String, ms: u128 },
    #[error("emScon sent a malformed packet: {0}; the connection is closed")]
    Wire(#[from] WireError),
    /// The server answered the command with a status other than `ES_RS_AllOK`, or sent an
    /// `ErrorResponseT` for it.
    #[error("{command} failed: {}", status::name(*status))]
    Refused { command: String, status: u32 },
}

impl EmsconError {
    /// The link cannot be used again (closed, timed out mid-answer, out of step): connect anew.
    pub fn link_gone(&self) -> bool {
        matches!(self, EmsconError::Lost(_) | EmsconError::Timeout { .. } | EmsconError::Wire(_))
    }
}

/// One measured point with what the server said of it (units as set: mm, deg C, mbar, %RH).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    pub xyz_mm: [f64; 3],
    pub std_mm: [f64; 3],
    pub std_total_mm: f64,
    pub temperature_c: f64,
    pub pressure_mbar: f64,
    pub humidity_pct: f64,
}

impl From<SingleMeas> for Measurement {
    fn from(m: SingleMeas) -> Measurement {
        Measurement {
            xyz_mm: m.val,
            std_mm: m.std,
            std_total_mm: m.std_total,
            temperature_c: m.temperature,
            pressure_mbar: m.pressure,
            humidity_pct: m.humidity,
        }
    }
}

/// An open connection, set up for prrcal.
#[derive(Debug)]
pub struct EmsconLink {
    addr: SocketAddr,
    stream: TcpStream,
    settings: EmsconSettings,
    results: VecDeque<SingleMeas>,
    /// `SystemStatusChangeT`s received (`ES_SystemStatusChange` values), newest last.
    pub status_changes: Vec<u32>,
    /// `ErrorResponseT`s that came for no command in progress: (command, status).
    pub unsolicited_errors: Vec<(u32, u32)>,
    pub info: TrackerInfo,
    /// The body of the last answer read.
    last_body: Vec<u8>,
    /// Commands failed by an `ErrorResponseT` before their answer came: that answer, when it
    /// comes, is theirs and no other's (the header fixes no order between the two).
    stale: Vec<u32>,
    /// The command in progress has had its answer (a measurement's result may still come).
    answered: bool,
}

impl EmsconLink {
    /// Connect and set the tracker up: status read (initialised if it is not), units mm and
    /// degrees (never the server's), stationary mode with its time, the right-handed
    /// Cartesian system, the search parameters, the software version read.
    pub fn connect(addr: SocketAddr, settings: EmsconSettings) -> Result<EmsconLink, EmsconError> {
        let stream = TcpStream::connect_timeout(&addr, settings.connect_timeout)
            .map_err(|e| EmsconError::Connect { addr, text: e.to_string() })?;
        let _ = stream.set_nodelay(true);
        let mut link = EmsconLink {
            addr,
            stream,
            settings,
            results: VecDeque::new(),
            status_changes: Vec::new(),
            unsolicited_errors: Vec::new(),
            info: TrackerInfo { software: String::new(), serial: 0, es_version: [0; 3], initialized_here: false },
            last_body: Vec::new(),
            stale: Vec::new(),
            answered: false,
        };
        let held = |e: EmsconError| match e {
            EmsconError::Refused { status: status::MULTI_CONNECTIONS_NOT_ALLOWED, .. } => EmsconError::Held { addr },
            e => e,
        };
        let st = link.system_status().map_err(held)?;
        link.info.serial = st.tracker_serial_number;
        link.info.es_version = st.es_version;
        if st.tracker_processor_status != value::TPS_INITIALIZED {
            link.call_within(Command::Initialize, settings.initialize_timeout)?;
            link.info.initialized_here = true;
        }
        link.call(Command::SetUnits([
            value::LU_MILLIMETER,
            value::AU_DEGREE,
            value::TU_CELSIUS,
            value::PU_MBAR,
            value::HU_RH,
        ]))?;
        link.call(Command::SetMeasurementMode(value::MM_STATIONARY))?;
        // Results as SingleMeasResultT: another program may have left extended statistics on.
        link.call(Command::SetStatisticMode { stationary: value::SM_STANDARD, continuous: value::SM_STANDARD })?;
        link.call(Command::SetStationaryModeParams { meas_time_ms: settings.meas_time_ms, use_adm: false })?;
        link.call(Command::SetCoordinateSystemType(value::CS_RHR))?;
        link.call(Command::SetSearchParams {
            radius: settings.search_radius_mm,
            timeout_ms: settings.search_timeout_ms,
        })?;
        // A V3.6 command: an older server refuses it, and the status's version says enough.
        link.info.software = match link.call(Command::GetSystemSoftwareVersion) {
            Ok(v) => wire::utf16_text(&v),
            Err(EmsconError::Refused { .. }) => {
                let v = st.es_version;
                format!("emScon server {}.{}.{}", v[0], v[1], v[2])
            }
            Err(e) => return Err(e),
        };
        Ok(link)
    }

    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    pub fn system_status(&mut self) -> Result<SystemStatus, EmsconError> {
        let b = self.call(Command::GetSystemStatus)?;
        Ok(SystemStatus::decode_body(&b))
    }

    /// Point the beam at `xyz` (mm, the tracker's right-handed frame), search the reflector
    /// there and measure it in stationary mode: asked for now, the reading is of now.
    pub fn measure_at(&mut self, xyz: [f64; 3]) -> Result<Measurement, EmsconError> {
        self.call(Command::GoPosition { xyz, use_adm: false })?;
        let d = (xyz[0] * xyz[0] + xyz[1] * xyz[1] + xyz[2] * xyz[2]).sqrt();
        self.call(Command::FindReflector { approx_distance: d })?;
        self.measure()
    }

    /// Measure the reflector the tracker is locked on.
    pub fn measure(&mut self) -> Result<Measurement, EmsconError> {
        // A result of an earlier command is not this one's.
        self.results.clear();
        let cmd = Command::StartMeasurement;
        self.send(&cmd)?;
        let deadline = Instant::now() + self.settings.measure_timeout;
        loop {
            if self.answered
                && let Some(m) = self.results.pop_front()
            {
                if m.status != status::ALL_OK {
                    return Err(EmsconError::Refused { command: cmd.name(), status: m.status });
                }
                return Ok(m.into());
            }
            match self.next(deadline, &cmd)? {
                Some((st, size)) => {
                    wire::check_answer(&cmd, st, size)?;
                    if st != status::ALL_OK {
                        return Err(EmsconError::Refused { command: cmd.name(), status: st });
                    }
                    self.answered = true;
                }
                None => continue,
            }
        }
    }

    /// Send `cmd` and wait for its answer: the RT's members after `BasicCommandRT`.
    pub fn call(&mut self, cmd: Command) -> Result<Vec<u8>, EmsconError> {
        self.call_within(cmd, self.settings.reply_timeout)
    }

    fn call_within(&mut self, cmd: Command, wait: Duration) -> Result<Vec<u8>, EmsconError> {
        self.send(&cmd)?;
        let deadline = Instant::now() + wait;
        loop {
            if let Some((st, size)) = self.next(deadline, &cmd)? {
                wire::check_answer(&cmd, st, size)?;
                if st != status::ALL_OK {
                    return Err(EmsconError::Refused { command: cmd.name(), status: st });
                }
                return Ok(std::mem::take(&mut self.last_body));
            }
        }
    }

    fn send(&mut self, cmd: &Command) -> Result<(), EmsconError> {
        // A late answer of this command sent before is indistinguishable from the new one's;
        // it is awaited while other commands are (the retry's GoPosition, FindReflector).
        self.stale.retain(|c| *c != cmd.code());
        self.answered = false;
        self.stream.write_all(&cmd.encode()).map_err(|e| EmsconError::Lost(e.to_string()))
    }

    /// Close the connection, asking the server first to stop a measurement in progress, so
    /// that it lets the tracker go at once (a new connection is refused while it holds it).
    pub fn close(mut self) {
        let _ = self.stream.write_all(&Command::StopMeasurement.encode());
        let _ = self.stream.shutdown(std::net::Shutdown::Both);
    }

    /// Read one packet: `Some((status, size))` when it is `cmd`'s answer (its body kept in
    /// `last_body`), `None` for anything else (kept or noted); an `ErrorResponseT` for `cmd`
    /// is its failure.
    fn next(&mut self, deadline: Instant, cmd: &Command) -> Result<Option<(u32, usize)>, EmsconError> {
        let b = self.read_packet(deadline, cmd)?;
        match wire::decode(&b)? {
            Packet::Answer { command, status, body, size } if command == cmd.code() => {
                self.last_body = body;
                Ok(Some((status, size)))
            }
            Packet::Answer { command, .. } if self.stale.contains(&command) => {
                self.stale.retain(|c| *c != command);
                Ok(None)
            }
            Packet::Answer { command, status, .. } => {
                // An answer to a command not in progress: the link is out of step.
                Err(EmsconError::Lost(format!(
                    "an answer to {} ({}) came while waiting for {}'s",
                    command::name(command),
                    status::name(status),
                    cmd.name()
                )))
            }
            Packet::Error { command, status } if command == cmd.code() => {
                if !self.answered {
                    self.stale.push(command);
                }
                Err(EmsconError::Refused { command: cmd.name(), status })
            }
            Packet::Error { command, status } => {
                self.unsolicited_errors.push((command, status));
                Ok(None)
            }
            Packet::SingleMeas(m) => {
                self.results.push_back(m);
                Ok(None)
            }
            Packet::StatusChange(c) => {
                self.status_changes.push(c);
                Ok(None)
            }
            Packet::Other { .. } => Ok(None),
        }
    }

    fn read_packet(&mut self, deadline: Instant, cmd: &Command) -> Result<Vec<u8>, EmsconError> {
        let mut first = [0u8; 4];
        self.read_exact(&mut first, deadline, cmd)?;
        let n = wire::packet_size(first)?;
        let mut b = vec![0u8; n];
        b[..4].copy_from_slice(&first);
        self.read_exact(&mut b[4..], deadline, cmd)?;
        Ok(b)
    }

    fn read_exact(&mut self, buf: &mut [u8], deadline: Instant, cmd: &Command) -> Result<(), EmsconError> {
        let mut got = 0;
        while got < buf.len() {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return Err(EmsconError::Timeout { command: cmd.name(), ms: self.wait_ms(cmd) });
            }
            let _ = self.stream.set_read_timeout(Some(left));
            match self.stream.read(&mut buf[got..]) {
                Ok(0) => return Err(EmsconError::Lost("the server closed the connection".into())),
                Ok(k) => got += k,
                Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => continue,
                Err(e) if e.kind() == ErrorKind::Interrupted => continue,
                Err(e) => return Err(EmsconError::Lost(e.to_string())),
            }
        }
        Ok(())
    }

    fn wait_ms(&self, cmd: &Command) -> u128 {
        match cmd {
            Command::StartMeasurement => self.settings.measure_timeout.as_millis(),
            Command::Initialize => self.settings.initialize_timeout.as_millis(),
            _ => self.settings.reply_timeout.as_millis(),
        }
    }
}
