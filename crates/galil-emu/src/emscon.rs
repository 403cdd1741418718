//! The simulated tracker served as Leica's emScon server serves a tracker (TPI V3.6, the
//! packets of [`crate::bench::emscon::wire`]), on the emulator's stage: where the beam is
//! pointed (`ES_C_GoPosition`), `ES_C_FindReflector` locks the nearest reflector nest within
//! the search radius (the platform's P, C1, C2, C3 where the stage stands now, the fixed W and
//! assistant nests), and `ES_C_StartMeasurement` measures it now, with the noise of
//! `simulate`. It starts in metres and radians and not initialised, as a server another client
//! may have left, so a client that assumes its own settings is caught; it holds one client at a
//! time. Faults on request at the Nth measurement: a broken beam, a busy server, a slow answer,
//! a dropped connection, a malformed packet.

use crate::bench::emscon::wire::{self, Command, SingleMeas, SystemStatus, status};
use std::io::{ErrorKind, Read, Write};
use std::net::{Shutdown, SocketAddr, TcpListener, TcpStream};
use std::str::FromStr;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::Duration;

/// What the simulated tracker can do wrong at its Nth measurement (1-based, every
/// `ES_C_StartMeasurement` counted).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EmsconFaultKind {
    /// The beam is broken: an `ErrorResponseT` (`ES_RS_NoStationaryResult`), no result.
    Beam,
    /// As `Beam`, the `ErrorResponseT` sent before the command's (OK) answer, which comes
    /// late: the header fixes no order between the two.
    BeamErrorFirst,
    /// `ES_RS_ServerBusy`.
    Busy,
    /// The result comes after the client's time (`slow_ms`, real time).
    Slow,
    /// The connection is closed instead of the result.
    Drop,
    /// A result 4 bytes short of `SingleMeasResultT`, its `lPacketSize` saying so.
    Malformed,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EmsconFault {
    pub kind: EmsconFaultKind,
    pub at: usize,
}

impl FromStr for EmsconFault {
    type Err = String;
    fn from_str(s: &str) -> Result<EmsconFault, String> {
        let (k, n) = s.split_once('@').ok_or_else(|| format!("`{s}`: expected KIND@N, such as beam@40"))?;
        let kind = match k {
            "beam" => EmsconFaultKind::Beam,
            "beam-error-first" => EmsconFaultKind::BeamErrorFirst,
            "busy" => EmsconFaultKind::Busy,
            "slow" => EmsconFaultKind::Slow,
            "drop" => EmsconFaultKind::Drop,
            "malformed" => EmsconFaultKind::Malformed,
            _ => return Err(format!("`{k}`: expected beam, beam-error-first, busy, slow, drop or malformed")),
        };
        let at = n
            .parse::<usize>()
            .ok()
            .filter(|n| *n > 0)
            .ok_or_else(|| format!("`{n}` in `{s}`: expected the measurement's number, 1 or more"))?;
        Ok(EmsconFault { kind, at })
    }
}

impl std::fmt::Display for EmsconFault {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let k = match self.kind {
            EmsconFaultKind::Beam => "beam",
            EmsconFaultKind::BeamErrorFirst => "beam-error-first",
            EmsconFaultKind::Busy => "busy",
            EmsconFaultKind::Slow => "slow",
            EmsconFaultKind::Drop => "drop",
            EmsconFaultKind::Malformed => "malformed",
        };
        write!(f, "{k}@{}", self.at)
    }
}

/// The simulated tracker's settings.
#[derive(Debug, Clone, PartialEq)]
pub struct EmsconConfig {
    pub listen: SocketAddr,
    pub faults: Vec<EmsconFault>,
    /// Simulated time of a `GoPosition` slew, a search, a measurement's own time is the
    /// client's `lMeasTime` (ms).
    pub slew_ms: f64,
    pub search_ms: f64,
    /// The `slow` fault's delay (ms, real time).
    pub slow_ms: u64,
    /// Air temperature at start (deg C) and its drift (K per simulated hour).
    pub temperature_c: f64,
    pub temperature_k_per_h: f64,
}

impl EmsconConfig {
    pub fn new(listen: SocketAddr) -> EmsconConfig {
        EmsconConfig {
            listen,
            faults: Vec::new(),
            slew_ms: 300.0,
            search_ms: 200.0,
            slow_ms: 3_000,
            temperature_c: 20.4,
            temperature_k_per_h: 0.3,
        }
    }
}

/// What the tracker sees: the reflector nests and readings of them.
pub trait Reflectors: Send + Sync + 'static {
    /// Every nest's true position now, tracker frame (mm), by label.
    fn nests(&self) -> Vec<(String, [f64; 3])>;
    /// A reading of `label` now (tracker frame, mm, with the tracker's noise), and the noise's
    /// standard deviation (mm).
    fn read(&self, label: &str) -> Option<([f64; 3], f64)>;
    /// Simulated time now (ms) and how much faster than real time it runs.
    fn now_ms(&self) -> f64;
    fn time_scale(&self) -> f64;
}

/// The server's state, across connections (a tracker stays initialised).
#[derive(Debug)]
struct TrackerState {
    initialized: bool,
    /// Length unit to mm, angle unit to rad; temperature in Celsius (the only unit simulated).
    length_mm: f64,
    units: [u32; 5],
    coord: u32,
    mode: u32,
    meas_time_ms: f64,
    search_radius_mm: f64,
    aimed_mm: Option<[f64; 3]>,
    locked: Option<String>,
    measurements: usize,
}

/// A running simulated emScon server.
pub struct EmsconServer {
    addr: SocketAddr,
    stop: Arc<AtomicBool>,
    measurements: Arc<AtomicUsize>,
    thread: Option<JoinHandle<()>>,
}

impl EmsconServer {
    pub fn start(cfg: EmsconConfig, field: Arc<dyn Reflectors>) -> std::io::Result<EmsconServer> {
        let listener = TcpListener::bind(cfg.listen)?;
        let addr = listener.local_addr()?;
        listener.set_nonblocking(true)?;
        let stop = Arc::new(AtomicBool::new(false));
        let measurements = Arc::new(AtomicUsize::new(0));
        let (s, m) = (stop.clone(), measurements.clone());
        let thread = std::thread::Builder::new()
            .name("emscon-accept".into())
            .spawn(move || accept(listener, cfg, field, s, m))?;
        Ok(EmsconServer { addr, stop, measurements, thread: Some(thread) })
    }

    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }

    /// `ES_C_StartMeasurement`s received.
    pub fn measurements(&self) -> usize {
        self.measurements.load(Ordering::Relaxed)
    }

    pub fn stop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for EmsconServer {
    fn drop(&mut self) {
        self.stop();
    }
}

fn accept(
    listener: TcpListener,
    cfg: EmsconConfig,
    field: Arc<dyn Reflectors>,
    stop: Arc<AtomicBool>,
    measurements: Arc<AtomicUsize>,
) {
    let held = Arc::new(AtomicBool::new(false));
    let state = Arc::new(Mutex::new(TrackerState {
        initialized: false,
        length_mm: 1000.0,
        units: [0; 5],
        coord: wire::value::CS_RHR,
        mode: wire::value::MM_STATIONARY,
        meas_time_ms: 2500.0,
        search_radius_mm: 5.0,
        aimed_mm: None,
        locked: None,
        measurements: 0,
    }));
    let mut children = Vec::new();
    while !stop.load(Ordering::Relaxed) {
        match listener.accept() {
            Ok((stream, _)) => {
                let _ = stream.set_nonblocking(false);
                let _ = stream.set_nodelay(true);
                if held.swap(true, Ordering::SeqCst) {
                    // One client at a time: the second's first command is refused.
                    children.push(std::thread::spawn(move || refuse(stream)));
                    continue;
                }
                let (cfg, field, stop, held, state, m) =
                    (cfg.clone(), field.clone(), stop.clone(), held.clone(), state.clone(), measurements.clone());
                children.push(std::thread::spawn(move || {
                    serve(stream, &cfg, field.as_ref(), &stop, &state, &m);
                    held.store(false, Ordering::SeqCst);
                }));
            }
            Err(e) if e.kind() == ErrorKind::WouldBlock => std::thread::sleep(Duration::from_millis(10)),
            Err(_) => std::thread::sleep(Duration::from_millis(10)),
        }
    }
    for c in children {
        let _ = c.join();
    }
}

fn read_packet(stream: &mut TcpStream, stop: &AtomicBool) -> Option<Vec<u8>> {
    let _ = stream.set_read_timeout(Some(Duration::from_millis(100)));
    let mut first = [0u8; 4];
    read_all(stream, &mut first, stop)?;
    let n = wire::packet_size(first).ok()?;
    let mut b = vec![0u8; n];
    b[..4].copy_from_slice(&first);
    read_all(stream, &mut b[4..], stop)?;
    Some(b)
}

fn read_all(stream: &mut TcpStream, buf: &mut [u8], stop: &AtomicBool) -> Option<()> {
    let mut got = 0;
    while got < buf.len() {
        if stop.load(Ordering::Relaxed) {
            return None;
        }
        match stream.read(&mut buf[got..]) {
            Ok(0) => return None,
            Ok(k) => got += k,
            Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut | ErrorKind::Interrupted) => {}
            Err(_) => return None,
        }
    }
    Some(())
}

fn refuse(mut stream: TcpStream) {
    let never = AtomicBool::new(false);
    let _ = stream.set_read_timeout(Some(Duration::from_secs(5)));
    if let Some(b) = read_packet(&mut stream, &never) {
        let code = if b.len() >= 12 { u32::from_le_bytes([b[8], b[9], b[10], b[11]]) } else { 0 };
        let _ = stream.write_all(&wire::answer(code, status::MULTI_CONNECTIONS_NOT_ALLOWED, &[]));
    }
    let _ = stream.shutdown(Shutdown::Both);
}

fn lock(m: &Mutex<TrackerState>) -> std::sync::MutexGuard<'_, TrackerState> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// Wait `sim_ms` of simulated time.
fn wait(field: &dyn Reflectors, sim_ms: f64) {
    let real = sim_ms / field.time_scale().max(1e-6);
    if real > 0.0 {
        std::thread::sleep(Duration::from_secs_f64(real / 1e3));
    }
}

fn serve(
    mut stream: TcpStream,
    cfg: &EmsconConfig,
    field: &dyn Reflectors,
    stop: &AtomicBool,
    state: &Mutex<TrackerState>,
    measurements: &AtomicUsize,
) {
    while let Some(b) = read_packet(&mut stream, stop) {
        let code = if b.len() >= 12 { u32::from_le_bytes([b[8], b[9], b[10], b[11]]) } else { u32::MAX };
        let cmd = match Command::decode(&b) {
            Ok(Some(c)) => c,
            Ok(None) => {
                if stream.write_all(&wire::answer(code, status::NOT_IMPLEMENTED, &[])).is_err() {
                    return;
                }
                continue;
            }
            Err(_) => {
                if stream.write_all(&wire::answer(code, status::WRONG_PARAMETER, &[])).is_err() {
                    return;
                }
                continue;
            }
        };
        let out = match answer(cmd, cfg, field, state, measurements) {
            Some(packets) => packets,
            None => {
                let _ = stream.shutdown(Shutdown::Both);
                return;
            }
        };
        for (delay_real_ms, p) in out {
            if delay_real_ms > 0 {
                std::thread::sleep(Duration::from_millis(delay_real_ms));
            }
            if stream.write_all(&p).is_err() {
                return;
            }
        }
    }
}

/// Packets to send, each after a real-time delay (ms).
type Packets = Vec<(u64, Vec<u8>)>;

/// The command's answer `ES_RS_AllOK` with `body`, sent at once.
fn ok(code: u32, body: &[u8]) -> Packets {
    vec![(0, wire::answer(code, status::ALL_OK, body))]
}

/// The command's answer with the status `st` and no body, sent at once.
fn fail(code: u32, st: u32) -> Packets {
    vec![(0, wire::answer(code, st, &[]))]
}

/// The packets that answer `cmd` (each after a real-time delay); `None`: the connection drops.
fn answer(
    cmd: Command,
    cfg: &EmsconConfig,
    field: &dyn Reflectors,
    state: &Mutex<TrackerState>,
    measurements: &AtomicUsize,
) -> Option<Packets> {
    let code = cmd.code();
    let mut s = lock(state);
    let needs_init =
        matches!(cmd, Command::GoPosition { .. } | Command::FindReflector { .. } | Command::StartMeasurement);
    if needs_init && !s.initialized {
        return Some(fail(code, status::TRACKER_NOT_INITIALIZED));
    }
    Some(match cmd {
        Command::GetSystemStatus => ok(code, &system_status(&s).encode_body()),
        Command::GetSystemSoftwareVersion => ok(code, &wire::utf16_field("3.6.0 prrcal simulated AT901")),
        Command::Initialize => {
            drop(s);
            initialize(code, field, state)
        }
        Command::SetUnits(u) => set_units(code, &mut s, u),
        Command::StopMeasurement => ok(code, &[]),
        Command::SetStatisticMode { .. }
        | Command::SetMeasurementMode(_)
        | Command::SetCoordinateSystemType(_)
        | Command::SetStationaryModeParams { .. }
        | Command::SetSearchParams { .. } => set_mode(cmd, &mut s),
        Command::GoPosition { xyz, .. } => go_position(code, s, xyz, cfg, field),
        Command::FindReflector { .. } => find_reflector(code, s, cfg, field, state),
        Command::StartMeasurement => return start_measurement(code, s, cfg, field, measurements),
    })
}

/// `ES_C_GetSystemStatus`'s answer: initialised or not, the rest of a ready AT901.
fn system_status(s: &TrackerState) -> SystemStatus {
    SystemStatus {
        last_result_status: status::ALL_OK,
        tracker_processor_status: if s.initialized { wire::value::TPS_INITIALIZED } else { 4 },
        laser_status: 3,
        adm_status: 2,
        es_version: [3, 6, 0],
        weather_monitor_status: 2,
        flags: 0,
        tracker_serial_number: 390_117,
    }
}

/// `ES_C_Initialize`: the tracker's own time to initialise, then ready.
fn initialize(code: u32, field: &dyn Reflectors, state: &Mutex<TrackerState>) -> Packets {
    wait(field, 2000.0);
    lock(state).initialized = true;
    // Ready, told as the server tells a status change, before the answer.
    let mut v = vec![(0, wire::status_change_packet(27))];
    v.extend(ok(code, &[]));
    v
}

/// `ES_C_SetUnits`: the length units simulated (metre, millimetre, micrometre, inch), Celsius
/// and millibar only.
fn set_units(code: u32, s: &mut TrackerState, u: [u32; 5]) -> Packets {
    let length = match u[0] {
        0 => 1000.0,
        1 => 1.0,
        2 => 1e-3,
        5 => 25.4,
        _ => return fail(code, status::NOT_IMPLEMENTED),
    };
    if u[2] != wire::value::TU_CELSIUS || u[3] != wire::value::PU_MBAR {
        return fail(code, status::NOT_IMPLEMENTED);
    }
    s.length_mm = length;
    s.units = u;
    let mut v = vec![(0, wire::status_change_packet(6))];
    v.extend(ok(code, &[]));
    v
}

/// The settings of a measurement: statistic mode, measurement mode, coordinate system,
/// stationary time, search parameters (only what is simulated is accepted).
fn set_mode(cmd: Command, s: &mut TrackerState) -> Packets {
    let code = cmd.code();
    match cmd {
        Command::SetStatisticMode { stationary, .. } => {
            // Only the standard statistics (SingleMeasResultT) are simulated.
            if stationary != wire::value::SM_STANDARD {
                return fail(code, status::NOT_IMPLEMENTED);
            }
            ok(code, &[])
        }
        Command::SetMeasurementMode(m) => {
            s.mode = m;
            ok(code, &[])
        }
        Command::SetCoordinateSystemType(c) => {
            if c != wire::value::CS_RHR {
                return fail(code, status::NOT_IMPLEMENTED);
            }
            s.coord = c;
            ok(code, &[])
        }
        Command::SetStationaryModeParams { meas_time_ms, .. } => {
            if meas_time_ms <= 0 {
                return fail(code, status::WRONG_PARAMETER);
            }
            s.meas_time_ms = meas_time_ms as f64;
            ok(code, &[])
        }
        Command::SetSearchParams { radius, timeout_ms } => {
            if !(radius.is_finite() && radius > 0.0) || timeout_ms <= 0 {
                return fail(code, status::WRONG_PARAMETER);
            }
            s.search_radius_mm = radius * s.length_mm;
            ok(code, &[])
        }
        _ => fail(code, status::NOT_IMPLEMENTED),
    }
}

/// `ES_C_GoPosition`: the beam pointed at `xyz` (the length unit set), the lock lost, the
/// slew's time waited.
fn go_position(
    code: u32,
    mut s: MutexGuard<'_, TrackerState>,
    xyz: [f64; 3],
    cfg: &EmsconConfig,
    field: &dyn Reflectors,
) -> Packets {
    s.aimed_mm = Some(xyz.map(|v| v * s.length_mm));
    s.locked = None;
    drop(s);
    wait(field, cfg.slew_ms);
    // Busy while slewing, ready after: status changes between the answers.
    vec![
        (0, wire::status_change_packet(26)),
        (0, wire::answer(code, status::ALL_OK, &[])),
        (0, wire::status_change_packet(27)),
    ]
}

/// `ES_C_FindReflector`: after the search's time, the nest nearest the aim within the
/// search radius locked.
fn find_reflector(
    code: u32,
    s: MutexGuard<'_, TrackerState>,
    cfg: &EmsconConfig,
    field: &dyn Reflectors,
    state: &Mutex<TrackerState>,
) -> Packets {
    let Some(aim) = s.aimed_mm else { return fail(code, status::WRONG_PARAMETER) };
    let radius = s.search_radius_mm;
    drop(s);
    wait(field, cfg.search_ms);
    let d = |p: &[f64; 3]| ((p[0] - aim[0]).powi(2) + (p[1] - aim[1]).powi(2) + (p[2] - aim[2]).powi(2)).sqrt();
    let nearest = field
        .nests()
        .into_iter()
        .map(|(l, p)| (d(&p), l))
        .filter(|(d, _)| *d <= radius)
        .min_by(|a, b| a.0.total_cmp(&b.0));
    match nearest {
        Some((_, label)) => {
            lock(state).locked = Some(label);
            ok(code, &[])
        }
        None => fail(code, status::UNKNOWN),
    }
}

/// `ES_C_StartMeasurement`: counted, then the reflector locked read after the measurement's
/// time, or the fault asked for at this measurement; `None`: the connection drops.
fn start_measurement(
    code: u32,
    mut s: MutexGuard<'_, TrackerState>,
    cfg: &EmsconConfig,
    field: &dyn Reflectors,
    measurements: &AtomicUsize,
) -> Option<Packets> {
    s.measurements += 1;
    let n = s.measurements;
    measurements.store(n, Ordering::Relaxed);
    if s.mode != wire::value::MM_STATIONARY {
        return Some(fail(code, status::NOT_IMPLEMENTED));
    }
    let fault = cfg.faults.iter().find(|f| f.at == n).map(|f| f.kind);
    if fault == Some(EmsconFaultKind::Busy) {
        return Some(fail(code, status::SERVER_BUSY));
    }
    let Some(label) = s.locked.clone() else { return Some(fail(code, status::NO_STATIONARY_RESULT)) };
    let (length_mm, meas_ms) = (s.length_mm, s.meas_time_ms);
    drop(s);
    let answered = (0, wire::answer(code, status::ALL_OK, &[]));
    match fault {
        Some(EmsconFaultKind::Drop) => return None,
        Some(EmsconFaultKind::Beam) => {
            wait(field, meas_ms);
            return Some(vec![answered, (0, wire::error_packet(code, status::NO_STATIONARY_RESULT))]);
        }
        Some(EmsconFaultKind::BeamErrorFirst) => {
            wait(field, meas_ms);
            let late = (cfg.slew_ms / field.time_scale().max(1e-6)).round() as u64 / 2;
            return Some(vec![
                (0, wire::error_packet(code, status::NO_STATIONARY_RESULT)),
                (late.max(1), wire::answer(code, status::ALL_OK, &[])),
            ]);
        }
        _ => {}
    }
    wait(field, meas_ms);
    let Some((xyz, sd)) = field.read(&label) else { return Some(fail(code, status::NO_STATIONARY_RESULT)) };
    let mut bytes = single_meas(cfg, field, xyz, sd, length_mm).encode();
    let mut delay = 0;
    match fault {
        Some(EmsconFaultKind::Malformed) => {
            bytes.truncate(bytes.len() - 4);
            let n = bytes.len() as u32;
            bytes[..4].copy_from_slice(&n.to_le_bytes());
        }
        Some(EmsconFaultKind::Slow) => delay = cfg.slow_ms,
        _ => {}
    }
    // The result before the answer: the header allows either order.
    Some(vec![(delay, bytes), answered])
}

/// A stationary measurement's result: the reading `xyz` (mm) and its noise `sd` (mm) in the
/// length unit set, the air as simulated now.
fn single_meas(cfg: &EmsconConfig, field: &dyn Reflectors, xyz: [f64; 3], sd: f64, length_mm: f64) -> SingleMeas {
    let hours = field.now_ms() / 3.6e6;
    SingleMeas {
        status: status::ALL_OK,
        meas_mode: wire::value::MM_STATIONARY,
        is_try_mode: false,
        val: xyz.map(|v| v / length_mm),
        std: [sd / length_mm; 3],
        std_total: 3f64.sqrt() * sd / length_mm,
        pointing_error: [0.0; 3],
        apriori_std: [sd / length_mm; 3],
        apriori_std_total: 3f64.sqrt() * sd / length_mm,
        temperature: cfg.temperature_c + cfg.temperature_k_per_h * hours,
        pressure: 1013.2,
        humidity: 45.0,
    }
}

#[cfg(test)]
mod tests;
