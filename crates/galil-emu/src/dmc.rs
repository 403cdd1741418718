//! The simulated DMC controller: host commands, program thread 0 with its trippoints and
//! automatic subroutines, four axes in simulated time, and the faults. No I/O: the server
//! feeds it commands and moves its clock; the instant test harness (`emu`) runs programs
//! with trippoints completing at once.
//!
//! Sources: the Galil DMC-41x3 command reference (`read_file` id 53751207785; entries named
//! in the comments below), which lists DMC4000 for every command used here, and the
//! DMC-4040 user manual's communication pages (team/galil-digest.md, [UM-56], [UM-p83]).
//! Where the documents are silent the choice is stated where it is made and listed in
//! docs/galil.md, "The simulated controller".

use super::axes::{Armed, Axis, accel_value};
use super::expr::{self, ONE, Operands, Route, checked, default_format, eval, integer_report, split_top};
use super::fault::{Fault, FaultKind};
use super::plant::{AxisNow, Plant};
use super::program::{Program, ProgramLimits, is_word};
use crate::bench::galil::codes::{self, DmcError};
use std::collections::BTreeMap;
use std::net::SocketAddr;

/// Axis letters.
pub const AXIS_LETTERS: &[u8; 8] = b"ABCDEFGH";

/// Where unsolicited output goes (`CF`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Port {
    /// The main serial port (`CF S`, the power-up default): not on Ethernet, so lost here.
    Serial,
    /// Ethernet handle A-H (0-7).
    Handle(usize),
}

impl Port {
    pub fn letter(self) -> char {
        match self {
            Port::Serial => 'S',
            Port::Handle(h) => AXIS_LETTERS[h] as char,
        }
    }
}

/// Unsolicited output: program `MG`, data a program's commands return, program errors.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Unsolicited {
    pub port: Port,
    /// The text with its line end (CR LF unless `{N}`).
    pub text: String,
    /// `CW 1` was in force: every character goes out with its top bit set.
    pub top_bit: bool,
}

/// The answer to one host command.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Reply {
    /// `:`.
    Ok,
    /// The data, CR LF, `:` (user manual [UM-56]: "the data followed by a carriage return,
    /// line feed and :").
    Data(String),
    /// Data with no line end before the `:` (`MG ...{N}`).
    Text(String),
    /// `?`; the code is kept for `TC`.
    Error(DmcError),
}

impl Reply {
    /// The bytes on the wire.
    pub fn bytes(&self) -> Vec<u8> {
        match self {
            Reply::Ok => b":".to_vec(),
            Reply::Data(d) => format!("{d}\r\n:").into_bytes(),
            Reply::Text(d) => format!("{d}:").into_bytes(),
            Reply::Error(_) => b"?".to_vec(),
        }
    }
}

/// Something the server must do for the controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Event {
    /// Close this handle's connection now (the `drop` fault).
    CloseHandle(usize),
    /// Delay every reply to this handle until it closes (the `slow` fault).
    SlowHandle(usize),
}

/// A connected handle, for `TH`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct HandleInfo {
    pub local: SocketAddr,
    pub peer: SocketAddr,
}

/// The controller's fixed configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct DmcConfig {
    /// Axes A.. (a DMC-4040: 4).
    pub n_axes: usize,
    /// The axes that move the stage together (chains 1, 2, 3).
    pub chain_axes: Vec<usize>,
    /// `^R^V`'s answer.
    pub revision: String,
    /// Simulated time a program statement takes (ms). The documents give no execution
    /// rate; 0.5 ms keeps a polling loop from spinning the host's CPU at a high time scale.
    pub statement_ms: f64,
    /// The tracker's notion of a stage in position (counts): |TE| at or below it. Not `MC`'s,
    /// which waits for the encoder to reach or pass the target, however far past.
    pub in_position_counts: i64,
    pub limits: ProgramLimits,
    /// Array memory: elements in all, arrays, variables.
    pub array_elements: usize,
    pub arrays: usize,
    pub variables: usize,
    pub faults: Vec<Fault>,
    /// Where `CF` points at start (`Port::Serial` at power-up; a handle for a controller
    /// another client left routed there: CF is one setting of the whole controller).
    pub cf_at_start: Port,
}

/// A DMC-4040's memory: 24,000 array elements in at most 30 arrays (DMC-40x0 user manual,
/// memory specification, as docs/galil.md cites it), 510 variables (not stated for the
/// 40x0; the label count's 510 is taken), 4,000 lines of 80 characters.
pub const DMC4040_ARRAY_ELEMENTS: usize = 24_000;
pub const DMC4040_ARRAYS: usize = 30;
pub const DMC4040_VARIABLES: usize = 510;

/// The `stall` fault's shortfall (counts).
pub const STALL_COUNTS: i64 = 1_000;
/// How far beyond ER the `poserr` fault's error jumps (counts).
pub const POSERR_BEYOND_COUNTS: i64 = 4_096;

impl DmcConfig {
    /// A DMC-4040 driving chains 1, 2, 3 on A, B, C.
    pub fn dmc4040(revision: String, faults: Vec<Fault>) -> DmcConfig {
        DmcConfig {
            n_axes: 4,
            chain_axes: vec![0, 1, 2],
            revision,
            statement_ms: 0.5,
            // A few counts of settle error (the bench plant's +-5) sit inside it; the stall
            // fault's 1,000 counts do not.
            in_position_counts: 10,
            limits: ProgramLimits::DMC40X0,
            array_elements: DMC4040_ARRAY_ELEMENTS,
            arrays: DMC4040_ARRAYS,
            variables: DMC4040_VARIABLES,
            faults,
            cf_at_start: Port::Serial,
        }
    }
}

/// A place in the program.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Pc {
    pub line: usize,
    pub stmt: usize,
}

/// A trippoint thread 0 waits at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Wait {
    /// `WT`: until this time (ms).
    Wt(f64),
    /// `MC`: these axes (bit mask) profile-complete and in position.
    Mc(u8),
    /// `AM`: these axes profile-complete.
    Am(u8),
    /// `AI`: an input at a level.
    Ai { input: usize, high: bool },
}

/// The automatic subroutines.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AutoSub {
    PosErr,
    LimSwi,
    McTime,
    CmdErr,
}

impl AutoSub {
    pub fn label(self) -> &'static str {
        match self {
            AutoSub::PosErr => "POSERR",
            AutoSub::LimSwi => "LIMSWI",
            AutoSub::McTime => "MCTIME",
            AutoSub::CmdErr => "CMDERR",
        }
    }

    /// The documented ending: `RE` for #POSERR and #LIMSWI, `EN` for #MCTIME and #CMDERR
    /// (EN entry: "The EN command is used to end the automatic subroutines #MCTIME #COMINT
    /// and #CMDERR. Use the RE command to end the #POSERR and #LIMSWI subroutines").
    pub fn ends_with_re(self) -> bool {
        matches!(self, AutoSub::PosErr | AutoSub::LimSwi)
    }
}

#[derive(Debug, Clone, PartialEq)]
enum Frame {
    Call { ret: Pc },
    Auto { sub: AutoSub, ret: Option<Pc>, trip: Option<(Pc, Wait)> },
}

#[derive(Debug, Clone, PartialEq)]
struct Thread {
    pc: Pc,
    stack: Vec<Frame>,
    wait: Option<(Pc, Wait)>,
    ready_at: f64,
    /// The handle that started it (XQ), for the `drop` and `slow` faults.
    handle: Option<usize>,
}

/// What thread 0 did in one step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Step {
    /// Not running.
    Idle,
    /// Executed a statement (or moved to the next line).
    Ran,
    /// Waiting at a trippoint.
    Blocked,
    /// Its next statement is due later (statement time).
    Busy,
}

/// Counters for the test harness.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    pub waits_ms: i64,
    pub inputs_waited: usize,
    pub outputs_set: usize,
}

/// A program error: where and what.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ProgramError {
    /// Program line (0-based, as the controller numbers them).
    pub line: usize,
    pub text: String,
    pub error: DmcError,
    /// A #CMDERR routine took it.
    pub handled: bool,
}

/// Who executes a statement.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Ctx {
    Host(usize),
    Program,
}

/// What a statement does to the flow of thread 0.
#[derive(Debug, Clone, PartialEq)]
enum Flow {
    Next,
    Jump(Pc),
    Call(Pc),
    Wait(Wait),
    /// EN: the value of n0.
    En(i64),
    /// RE: the value of n.
    Re(i64),
    /// AB, HX, ST from the host: the thread stops.
    Halt,
}

struct Done {
    data: Option<String>,
    newline: bool,
    flow: Flow,
    route: Route,
}

impl Done {
    fn ok() -> Done {
        Done { data: None, newline: true, flow: Flow::Next, route: Route::Default }
    }
    fn data(s: String) -> Done {
        Done { data: Some(s), ..Done::ok() }
    }
    fn flow(flow: Flow) -> Done {
        Done { flow, ..Done::ok() }
    }
}

fn err(code: u16, detail: impl Into<String>) -> DmcError {
    DmcError::new(code, detail)
}

/// The parameters settable per axis with `m=` forms (`PAA=`, `SPB=`, `TWA=`).
const AXIS_PARAMS: [&str; 9] = ["PA", "PR", "SP", "AC", "DC", "TW", "ER", "OE", "DP"];
/// Trippoints and flow commands: "Most trippoints cannot be issued as discrete commands, and
/// are only valid in programs" (command reference legend). Refused from the host with code 2
/// (the conservative reading: a host polls `_BG`/`TS` instead).
const PROGRAM_ONLY: [&str; 12] = ["MC", "AM", "WT", "AI", "JP", "JS", "EN", "RE", "ZS", "IF", "ELSE", "ENDIF"];

/// The simulated controller.
pub struct Dmc<P: Plant> {
    cfg: DmcConfig,
    plant: P,
    now: f64,
    pub axes: Vec<Axis>,
    pub vars: BTreeMap<String, i64>,
    pub arrays: BTreeMap<String, Vec<i64>>,
    program: Program,
    thread: Option<Thread>,
    inputs: [bool; 97],
    outputs: [bool; 17],
    cf: Port,
    cw: u8,
    tc: u16,
    ed_line: i64,
    moves: usize,
    fired: Vec<bool>,
    handles: [Option<HandleInfo>; 8],
    outbox: Vec<Unsolicited>,
    events: Vec<Event>,
    lost: usize,
    limswi_pending: bool,
    notes: Vec<String>,
    stats: Stats,
    last_error: Option<ProgramError>,
}

impl<P: Plant> Dmc<P> {
    /// A controller at power-up: the encoders read `encoders` (one per axis), every motor
    /// off, `CF` as `cfg.cf_at_start` (`S` at power-up), `CW 1` (what Galil's own software
    /// sets; the DMC-41x3 reference marks CW 2 as default and the DMC-40x0 manual states
    /// none, so a client must not rely on either, and starting at CW 1 catches one that
    /// takes unsolicited bytes for plain text).
    pub fn new(cfg: DmcConfig, plant: P, encoders: &[i64]) -> Dmc<P> {
        let axes = (0..cfg.n_axes).map(|k| Axis::new(encoders.get(k).copied().unwrap_or(0))).collect();
        let fired = vec![false; cfg.faults.len()];
        let cf = cfg.cf_at_start;
        Dmc {
            cfg,
            plant,
            now: 0.0,
            axes,
            vars: BTreeMap::new(),
            arrays: BTreeMap::new(),
            program: Program::default(),
            thread: None,
            // Inputs read high when nothing drives them (the reference's `MG @IN[1]` example
            // gives 1.0000): a wait for "high" passes at once unless something lowered it.
            inputs: [true; 97],
            outputs: [false; 17],
            cf,
            cw: 1,
            tc: 0,
            ed_line: 0,
            moves: 0,
            fired,
            handles: [None; 8],
            outbox: Vec::new(),
            events: Vec::new(),
            lost: 0,
            limswi_pending: false,
            notes: Vec::new(),
            stats: Stats::default(),
            last_error: None,
        }
    }

    // ----- state for the server, the harness and tests -----

    pub fn now_ms(&self) -> f64 {
        self.now
    }
    pub fn plant(&self) -> &P {
        &self.plant
    }
    pub fn plant_mut(&mut self) -> &mut P {
        &mut self.plant
    }
    /// BGs executed since power-up.
    pub fn moves(&self) -> usize {
        self.moves
    }
    pub fn program_running(&self) -> bool {
        self.thread.is_some()
    }
    /// The line thread 0 is at (`_XQ0`).
    pub fn program_line(&self) -> Option<usize> {
        self.thread.as_ref().map(|t| t.pc.line)
    }
    pub fn program(&self) -> &Program {
        &self.program
    }
    pub fn cf(&self) -> Port {
        self.cf
    }
    pub fn cw(&self) -> u8 {
        self.cw
    }
    pub fn error_code(&self) -> u16 {
        self.tc
    }
    /// Unsolicited messages that went nowhere (`CF S`, or a handle not connected).
    pub fn lost_unsolicited(&self) -> usize {
        self.lost
    }
    /// What the emulator noticed that a real controller would not say (a routine ended the
    /// undocumented way, a fault that found nothing to act on).
    pub fn notes(&self) -> &[String] {
        &self.notes
    }
    pub fn stats(&self) -> Stats {
        self.stats
    }
    /// The last program error (handled by #CMDERR or not).
    pub fn last_program_error(&self) -> Option<&ProgramError> {
        self.last_error.as_ref()
    }
    pub fn take_unsolicited(&mut self) -> Vec<Unsolicited> {
        std::mem::take(&mut self.outbox)
    }
    pub fn take_events(&mut self) -> Vec<Event> {
        std::mem::take(&mut self.events)
    }
    /// The input thread 0 waits for (`AI`), if it does.
    pub fn waiting_for_input(&self) -> Option<(usize, bool)> {
        match self.thread.as_ref()?.wait? {
            (_, Wait::Ai { input, high }) => Some((input, high)),
            _ => None,
        }
    }
    /// Drive a digital input (the tracker's "measured" line, a test).
    pub fn set_input(&mut self, n: usize, high: bool) {
        if let Some(i) = self.inputs.get_mut(n) {
            *i = high;
        }
    }
    pub fn input(&self, n: usize) -> bool {
        self.inputs.get(n).copied().unwrap_or(false)
    }
    pub fn output(&self, n: usize) -> bool {
        self.outputs.get(n).copied().unwrap_or(false)
    }
    pub fn tp(&self, axis: usize) -> i64 {
        self.axes[axis].tp_at(self.now)
    }
    pub fn te(&self, axis: usize) -> i64 {
        self.axes[axis].te_at(self.now)
    }

    /// A handle connected.
    pub fn connect(&mut self, handle: usize, info: HandleInfo) {
        self.handles[handle] = Some(info);
    }
    /// A handle closed.
    pub fn disconnect(&mut self, handle: usize) {
        self.handles[handle] = None;
    }

    // ----- time -----

    /// The earliest thing due after now (ms).
    pub fn next_event(&self) -> Option<f64> {
        let now = self.now;
        let mut t = f64::INFINITY;
        // Only what is still ahead (what is due now is handled by process_events).
        let mut at = |x: f64| {
            if x > now {
                t = t.min(x);
            }
        };
        for ax in &self.axes {
            if let Some(p) = &ax.profile {
                at(p.end());
                if matches!(ax.armed, Some(Armed::Limit | Armed::PosErr(_))) {
                    at(halfway(p));
                }
            }
        }
        if let Some(d) = self.plant.tracker_next() {
            at(d);
        }
        if let Some(th) = &self.thread {
            match th.wait {
                Some((_, Wait::Wt(until))) => at(until),
                Some((_, Wait::Mc(mask))) => {
                    for (k, ax) in self.axes.iter().enumerate() {
                        if mask & (1 << k) != 0 && !ax.profiling() && ax.params.tw_ms >= 0 {
                            at(ax.profile_done_ms + ax.params.tw_ms as f64);
                        }
                    }
                }
                Some(_) => {}
                None => at(th.ready_at),
            }
        }
        t.is_finite().then_some(t)
    }

    /// Run the controller to simulated time `t` (ms): every event before it in order, the
    /// program's statements at their pace.
    pub fn advance_to(&mut self, t: f64) {
        let mut guard = 0usize;
        loop {
            self.process_events();
            self.run_thread(100_000);
            guard += 1;
            match self.next_event() {
                Some(e) if e <= t && guard < 10_000_000 => self.now = e,
                _ => break,
            }
        }
        if t > self.now {
            self.now = t;
            self.process_events();
            self.run_thread(100_000);
        }
    }

    /// Move the clock to `t` and handle what is due there, without running thread 0 (the
    /// instant harness steps it itself).
    pub fn jump_to(&mut self, t: f64) {
        if t > self.now {
            self.now = t;
        }
        self.process_events();
    }

    /// A command refused before it reached the controller proper (a line too long).
    pub fn refuse(&mut self, e: DmcError) -> Reply {
        self.tc = e.code;
        Reply::Error(e)
    }

    /// Everything due at or before now: faults halfway through a move, profiles ending,
    /// servos settling, the tracker, off-on-error, automatic subroutines.
    fn process_events(&mut self) {
        let now = self.now;
        for k in 0..self.axes.len() {
            let due = match (&self.axes[k].profile, self.axes[k].armed) {
                (Some(p), Some(a)) if !matches!(a, Armed::Stall(_)) && halfway(p) <= now => Some(a),
                _ => None,
            };
            if let Some(a) = due {
                self.axes[k].armed = None;
                self.fire_halfway(k, a);
            }
        }
        for ax in &mut self.axes {
            if ax.profile.as_ref().is_some_and(|p| p.end() <= now) {
                ax.end_profile(now);
            }
        }
        self.settle();
        self.plant.tracker_advance(now);
        // OE 1 or 3: "Motor shut off by position error" (OE entry), stop code 8.
        for ax in &mut self.axes {
            if !ax.motor_off && ax.params.oe & 1 == 1 && ax.over_error_limit(now) {
                ax.abort(now, 8);
                ax.end_profile(now);
                ax.motor_off = true;
            }
        }
        self.settle();
        self.check_auto();
    }

    /// Servos settle: an axis whose profile ended reads where the plant puts it; the chain
    /// axes settle together once none of them is profiling (the stage moves once per move).
    fn settle(&mut self) {
        let chain = &self.cfg.chain_axes;
        let chain_moving = chain.iter().any(|&k| self.axes[k].profiling());
        let settling: Vec<bool> = (0..self.axes.len())
            .map(|k| {
                let ax = &self.axes[k];
                let held = chain.contains(&k) && chain_moving;
                !(ax.profiling() || ax.settled || held)
            })
            .collect();
        if !settling.iter().any(|s| *s) {
            return;
        }
        let now = self.now;
        let axes: Vec<AxisNow> = self
            .axes
            .iter()
            .zip(&settling)
            .map(|(ax, &s)| {
                let commanded = ax.rp.round() as i64;
                let short = match ax.armed {
                    Some(Armed::Stall(n)) if s => n * if ax.dir < 0.0 { -1 } else { 1 },
                    _ => 0,
                };
                AxisNow {
                    settling: s,
                    commanded,
                    proposed: if s { commanded - ax.lag - short } else { ax.tp_at(now) },
                    before: ax.before,
                    zero: ax.zero,
                }
            })
            .collect();
        let move_no = self.axes.iter().zip(&settling).filter(|(_, s)| **s).map(|(a, _)| a.move_no).max().unwrap_or(0);
        let reading = self.plant.settle(move_no, &axes);
        for (k, ax) in self.axes.iter_mut().enumerate() {
            if settling[k] {
                ax.tp = reading.get(k).copied().unwrap_or(axes[k].proposed);
                // On its way to rest the encoder follows the profile to its end less what
                // holds it back (a lag, the stall's shortfall), then the servo rings about
                // where it got to and rests. It reached or passed the target when it rests at
                // or past it, or when nothing held it back and it rests within the servo's
                // few counts short (it crossed the target first).
                let path_short = (axes[k].commanded - axes[k].proposed) as f64 * ax.dir;
                let rest_short = (axes[k].commanded - ax.tp) as f64 * ax.dir;
                let band = self.cfg.in_position_counts as f64;
                ax.reached = ax.dir == 0.0 || rest_short <= 0.0 || (path_short <= 0.0 && rest_short <= band);
                ax.settled = true;
                if matches!(ax.armed, Some(Armed::Stall(_))) {
                    ax.armed = None;
                }
            }
        }
        // The tracker measures a stage that settled in position and stays still.
        let chain_settled = chain.iter().any(|&k| settling[k]);
        let in_position = chain.iter().all(|&k| self.axes[k].te_at(now).abs() <= self.cfg.in_position_counts);
        if chain_settled && in_position {
            self.plant.still(now);
        }
    }

    fn fire_halfway(&mut self, k: usize, a: Armed) {
        let now = self.now;
        let ax = &mut self.axes[k];
        let dir = ax.profile.as_ref().map_or(0.0, |p| p.direction());
        match a {
            Armed::Limit => {
                // A limit switch tripped during motion toward it: "the controller will issue
                // ST on the axis" (#LIMSWI entry); OE 2 or 3 turns the motor off instead.
                let forward = dir >= 0.0;
                if forward {
                    ax.forward_limit = true;
                } else {
                    ax.reverse_limit = true;
                }
                let code = if forward { 2 } else { 3 };
                if ax.params.oe & 2 == 2 {
                    ax.abort(now, code);
                    ax.end_profile(now);
                    ax.motor_off = true;
                } else {
                    ax.stop(now, code);
                }
                if dir != 0.0 {
                    self.limswi_pending = true;
                }
            }
            Armed::PosErr(beyond) => {
                let sign = if dir < 0.0 { -1 } else { 1 };
                ax.lag = sign * (ax.params.er.max(0) + beyond);
            }
            Armed::Stall(_) => {}
        }
    }

    /// Start an automatic subroutine that is due: #POSERR while a servoed axis' error is
    /// beyond ER (level: it runs again after RE if the error is still there, as the RE
    /// entry warns), #LIMSWI after a limit tripped during motion toward it. One at a time;
    /// "Code does not need to be running in thread 0" for either.
    fn check_auto(&mut self) {
        if self.thread.as_ref().is_some_and(|t| t.stack.iter().any(|f| matches!(f, Frame::Auto { .. }))) {
            return;
        }
        let now = self.now;
        let poserr = self.axes.iter().any(|a| !a.motor_off && a.over_error_limit(now));
        let sub = if self.limswi_pending && self.program.label("LIMSWI").is_some() {
            self.limswi_pending = false;
            Some(AutoSub::LimSwi)
        } else if poserr && self.program.label("POSERR").is_some() {
            Some(AutoSub::PosErr)
        } else {
            None
        };
        if let Some(sub) = sub {
            self.interrupt(sub, None);
        }
        if self.program.label("LIMSWI").is_none() {
            self.limswi_pending = false;
        }
    }

    /// Thread 0 jumps to an automatic subroutine (started if it was not running).
    fn interrupt(&mut self, sub: AutoSub, ret_override: Option<Pc>) {
        let Some(line) = self.program.label(sub.label()) else { return };
        let now = self.now;
        let to = Pc { line, stmt: 0 };
        match &mut self.thread {
            Some(th) => {
                let trip = th.wait.take();
                let ret = ret_override.unwrap_or(th.pc);
                th.stack.push(Frame::Auto { sub, ret: Some(ret), trip });
                th.pc = to;
                th.ready_at = now;
            }
            None => {
                self.thread = Some(Thread {
                    pc: to,
                    stack: vec![Frame::Auto { sub, ret: None, trip: None }],
                    wait: None,
                    ready_at: now,
                    handle: None,
                });
            }
        }
    }

    /// Run thread 0 until it blocks, waits for its statement time, ends, or `max` steps.
    fn run_thread(&mut self, max: usize) {
        for _ in 0..max {
            match self.step_thread() {
                Step::Ran => {}
                _ => return,
            }
        }
    }

    /// Start thread 0 at a label (`XQ #label` without the host's checks), for the harness.
    pub fn start(&mut self, label: &str, handle: Option<usize>) -> Result<(), DmcError> {
        if self.thread.is_some() {
            return Err(err(codes::ALREADY_EXECUTING, "thread 0 is running"));
        }
        let line =
            self.program.label(label).ok_or_else(|| err(codes::UNDEFINED_LABEL, format!("no label #{label}")))?;
        self.thread =
            Some(Thread { pc: Pc { line, stmt: 0 }, stack: Vec::new(), wait: None, ready_at: self.now, handle });
        Ok(())
    }

    /// One step of thread 0.
    pub fn step_thread(&mut self) -> Step {
        let now = self.now;
        let Some(th) = &self.thread else { return Step::Idle };
        if let Some((_, w)) = th.wait {
            match self.wait_state(w) {
                WaitState::Waiting => return Step::Blocked,
                WaitState::Done => {
                    if let Some(th) = &mut self.thread {
                        th.wait = None;
                    }
                }
                WaitState::TimedOut(mask) => {
                    // MC entry: "When a timeout occurs, the trippoint will clear and the stop
                    // code will be set to 99. Thread 0 of the DMC program will also jump to
                    // the special label #MCTIME, if present."
                    for (k, ax) in self.axes.iter_mut().enumerate() {
                        if mask & (1 << k) != 0 {
                            ax.stop_code = 99;
                        }
                    }
                    if let Some(th) = &mut self.thread {
                        th.wait = None;
                    }
                    if self.program.label("MCTIME").is_some() {
                        self.interrupt(AutoSub::McTime, None);
                    }
                    return Step::Ran;
                }
            }
        }
        let Some(th) = &self.thread else { return Step::Idle };
        if th.ready_at > now {
            return Step::Busy;
        }
        let pc = th.pc;
        let Some(line) = self.program.line(pc.line) else {
            // Past the last line: the program ends.
            self.thread = None;
            return Step::Ran;
        };
        if pc.stmt >= line.stmts.len() {
            if let Some(th) = &mut self.thread {
                th.pc = Pc { line: pc.line + 1, stmt: 0 };
            }
            return Step::Ran;
        }
        let stmt = line.stmts[pc.stmt].clone();
        let next = Pc { line: pc.line, stmt: pc.stmt + 1 };
        if let Some(th) = &mut self.thread {
            th.pc = next;
            th.ready_at = now + self.cfg.statement_ms;
        }
        match self.exec(&stmt, Ctx::Program) {
            Ok(done) => {
                if let Some(d) = done.data {
                    self.unsolicited(done.route, d, done.newline);
                }
                self.flow(pc, done.flow);
            }
            Err(e) => self.program_error(pc, e),
        }
        Step::Ran
    }

    fn thread_mut(&mut self) -> &mut Thread {
        self.thread.as_mut().expect("called while thread 0 runs")
    }

    fn flow(&mut self, pc: Pc, flow: Flow) {
        if self.thread.is_none() {
            return;
        }
        match flow {
            Flow::Next => {}
            Flow::Jump(to) => self.thread_mut().pc = to,
            Flow::Call(to) => {
                if self.thread_mut().stack.len() >= 16 {
                    // JS entry: "JS can be nested, called up to 16 deep".
                    self.program_error(pc, err(codes::SUB_TOO_DEEP, "JS more than 16 deep"));
                    return;
                }
                let th = self.thread_mut();
                th.stack.push(Frame::Call { ret: th.pc });
                th.pc = to;
            }
            Flow::Wait(w) => self.thread_mut().wait = Some((pc, w)),
            Flow::Halt => self.thread = None,
            Flow::En(n0) => match self.thread_mut().stack.pop() {
                None => self.thread = None,
                Some(Frame::Call { ret }) => self.thread_mut().pc = ret,
                Some(Frame::Auto { sub, ret, trip }) => {
                    if sub.ends_with_re() {
                        self.notes.push(format!("#{} ended with EN; the reference says RE", sub.label()));
                    }
                    self.return_from(ret, trip, n0 == 1);
                }
            },
            Flow::Re(n) => match self.thread_mut().stack.pop() {
                Some(Frame::Auto { sub, ret, trip }) => {
                    if !sub.ends_with_re() {
                        self.notes.push(format!("#{} ended with RE; the reference says EN", sub.label()));
                    }
                    self.return_from(ret, trip, n == 1);
                }
                other => {
                    if let Some(f) = other {
                        self.thread_mut().stack.push(f);
                    }
                    self.program_error(pc, err(codes::OPERAND, "RE outside an automatic subroutine"));
                }
            },
        }
    }

    /// Back from an automatic subroutine: where thread 0 left off, the interrupted
    /// trippoint restored (RE 1, EN 1) or cleared (RE, RE 0, EN).
    fn return_from(&mut self, ret: Option<Pc>, trip: Option<(Pc, Wait)>, restore: bool) {
        let Some(ret) = ret else {
            self.thread = None;
            return;
        };
        if let Some(th) = &mut self.thread {
            th.pc = ret;
            th.wait = if restore { trip } else { None };
        }
    }

    fn program_error(&mut self, pc: Pc, e: DmcError) {
        let text = self.program.line(pc.line).map_or(String::new(), |l| l.text.clone());
        self.tc = e.code;
        self.ed_line = pc.line as i64;
        let in_cmderr = self
            .thread
            .as_ref()
            .is_some_and(|t| t.stack.iter().any(|f| matches!(f, Frame::Auto { sub: AutoSub::CmdErr, .. })));
        let handled = self.program.label("CMDERR").is_some() && !in_cmderr && self.thread.is_some();
        self.last_error = Some(ProgramError { line: pc.line, text: text.clone(), error: e, handled });
        if handled {
            // #CMDERR entry: "the EN command in the #CMDERR routine will restart thread 0
            // where it left off" (here: at the statement after the one that failed).
            let ret = self.thread.as_ref().map(|t| t.pc);
            self.interrupt(AutoSub::CmdErr, ret);
        } else {
            // "Without #CMDERR defined, if an error ... occurs in an application program ...
            // the program (and all threads) will stop." The error goes out as unsolicited
            // text, as gclib's GMessage page shows one ("?55 i=var": the line and its code).
            self.thread = None;
            self.unsolicited(Route::Default, format!("?{} {}", pc.line, text), true);
        }
    }

    fn unsolicited(&mut self, route: Route, text: String, newline: bool) {
        let port = match route {
            Route::Default => self.cf,
            Route::Handle(h) => Port::Handle(h),
            Route::Serial => Port::Serial,
        };
        let delivered = matches!(port, Port::Handle(h) if self.handles[h].is_some());
        if !delivered {
            self.lost += 1;
        }
        let text = if newline { text + "\r\n" } else { text };
        self.outbox.push(Unsolicited { port, text, top_bit: self.cw == 1 });
    }

    fn wait_state(&self, w: Wait) -> WaitState {
        let now = self.now;
        match w {
            Wait::Wt(until) => {
                if now >= until {
                    WaitState::Done
                } else {
                    WaitState::Waiting
                }
            }
            Wait::Am(mask) => {
                if self.in_mask(mask).any(|k| self.axes[k].profiling()) {
                    WaitState::Waiting
                } else {
                    WaitState::Done
                }
            }
            Wait::Mc(mask) => {
                // MC entry: "both the motion profiler has completed motion AND that the motor
                // encoder has reached the specified position"; #MCTIME entry: "does not reach
                // or pass the target": passed counts, however far (no band).
                let open: Vec<usize> = self
                    .in_mask(mask)
                    .filter(|&k| {
                        let a = &self.axes[k];
                        a.profiling() || !a.settled || !a.reached
                    })
                    .collect();
                if open.is_empty() {
                    return WaitState::Done;
                }
                // The chain's axes settle together once none profiles (the stage moves once
                // per move): an axis held so has not had its TW yet.
                let chain_moving = self.cfg.chain_axes.iter().any(|&k| self.axes[k].profiling());
                if chain_moving {
                    return WaitState::Waiting;
                }
                let timed_out: u8 = open
                    .iter()
                    .filter(|&&k| {
                        let a = &self.axes[k];
                        !a.profiling() && a.params.tw_ms >= 0 && now >= a.profile_done_ms + a.params.tw_ms as f64
                    })
                    .fold(0, |m, &k| m | (1 << k));
                if timed_out != 0 { WaitState::TimedOut(timed_out) } else { WaitState::Waiting }
            }
            Wait::Ai { input, high } => {
                if self.inputs[input] == high {
                    WaitState::Done
                } else {
                    WaitState::Waiting
                }
            }
        }
    }

    fn in_mask(&self, mask: u8) -> impl Iterator<Item = usize> + '_ {
        (0..self.axes.len()).filter(move |k| mask & (1 << k) != 0)
    }

    // ----- the host -----

    /// One host command from handle `handle` (0 = A); a `;`-separated line is split by the
    /// server, each command answered.
    pub fn host_command(&mut self, handle: usize, cmd: &str) -> Reply {
        let cmd = cmd.trim();
        let result = if cmd.is_empty() {
            Ok(Done::ok())
        } else if cmd == "\u{12}\u{16}" {
            // ^R^V: "The Revision Information command causes the controller to return the
            // firmware revision information."
            Ok(Done::data(self.cfg.revision.clone()))
        } else {
            self.exec(cmd, Ctx::Host(handle))
        };
        match result {
            Ok(done) => {
                if done.flow == Flow::Halt {
                    self.thread = None;
                }
                match (done.data, done.route) {
                    (Some(d), Route::Handle(h)) => {
                        self.unsolicited(Route::Handle(h), d, done.newline);
                        Reply::Ok
                    }
                    (Some(d), _) if done.newline => Reply::Data(d),
                    (Some(d), _) => Reply::Text(d),
                    (None, _) => Reply::Ok,
                }
            }
            Err(e) => {
                self.tc = e.code;
                Reply::Error(e)
            }
        }
    }

    /// `DL` from the host: may a download start? (`DL` or `DL #`: append.)
    pub fn begin_download(&mut self, cmd: &str) -> Result<bool, DmcError> {
        let r = (|| {
            let args = cmd.trim().strip_prefix("DL").ok_or_else(|| err(codes::UNRECOGNIZED, "not DL"))?.trim();
            if self.thread.is_some() {
                // TC 17: "ED, BN and DL not valid while program running".
                return Err(err(codes::DL_WHILE_RUNNING, "a program is running"));
            }
            match args {
                "" => Ok(false),
                "#" => Ok(true),
                _ => Err(err(codes::OPERAND, format!("DL {args}: only DL and DL # are emulated"))),
            }
        })();
        if let Err(e) = &r {
            self.tc = e.code;
        }
        r
    }

    /// The downloaded text (up to the terminator): stored, or refused whole (code 60 for a
    /// line too long or too many lines) leaving program memory empty.
    pub fn download(&mut self, text: &str, append: bool) -> Reply {
        let r = if append {
            self.program.append(text, self.cfg.limits)
        } else {
            Program::load(text, self.cfg.limits).map(|p| self.program = p)
        };
        match r {
            Ok(()) => Reply::Ok,
            Err(e) => {
                self.program = Program::default();
                self.tc = e.code;
                Reply::Error(e)
            }
        }
    }

    /// `QD name[],first,last` and its data (up to the `\`): QD entry, "The array elements
    /// may be separated by a comma ( , ), a carriage return (\r), or a carriage return and
    /// line feed (\r\n). Do not use spaces." A bad value is code 83, more values than the
    /// range 84 (the data is consumed to its `\` either way, one reply for the whole).
    pub fn array_download(&mut self, cmd: &str, data: &str) -> Reply {
        let r = self.qd(cmd, data);
        match r {
            Ok(()) => Reply::Ok,
            Err(e) => {
                self.tc = e.code;
                Reply::Error(e)
            }
        }
    }

    fn qd(&mut self, cmd: &str, data: &str) -> Result<(), DmcError> {
        let args = cmd.trim().strip_prefix("QD").ok_or_else(|| err(codes::UNRECOGNIZED, "not QD"))?.trim();
        let parts = split_top(args, ',');
        let name = parts[0].trim();
        let name = name
            .strip_suffix("[]")
            .ok_or_else(|| err(codes::MISSING_BRACKET, format!("QD {name}: expected name[]")))?;
        let len = self
            .arrays
            .get(name)
            .map(Vec::len)
            .ok_or_else(|| err(codes::UNDEFINED_ARRAY, format!("no array {name}")))?;
        let env = Env { dmc: self, handle: None };
        let num = |s: Option<&String>, default: i64| -> Result<i64, DmcError> {
            match s.map(|s| s.trim()).filter(|s| !s.is_empty()) {
                None => Ok(default),
                Some(s) => Ok(eval(s, &env)? >> 16),
            }
        };
        let first = num(parts.get(1), 0)?;
        let last = num(parts.get(2), len as i64 - 1)?;
        if first < 0 || last >= len as i64 || first > last {
            return Err(err(codes::INDEX, format!("QD {name}[] {first} to {last}: the array has {len} elements")));
        }
        let mut values = Vec::new();
        for v in data.split([',', '\r', '\n']).filter(|v| !v.is_empty()) {
            let bad = || err(codes::NOT_A_NUMBER, format!("QD value `{v}`"));
            if v.contains(' ') || v.contains('\t') {
                return Err(bad());
            }
            let x: f64 = v.parse().map_err(|_| bad())?;
            if !x.is_finite() {
                return Err(bad());
            }
            values.push(checked((x * ONE as f64).round() as i128)?);
        }
        if values.len() as i64 > last - first + 1 {
            return Err(err(
                codes::TOO_MANY_ELEMENTS,
                format!("{} values for {} elements", values.len(), last - first + 1),
            ));
        }
        let a = self.arrays.get_mut(name).expect("checked above");
        for (i, v) in values.into_iter().enumerate() {
            a[first as usize + i] = v;
        }
        Ok(())
    }

    // ----- statements -----

    fn exec(&mut self, stmt: &str, ctx: Ctx) -> Result<Done, DmcError> {
        let s = stmt.trim();
        if s.is_empty() {
            // An empty line executed (gclib's preprocessor comments blank lines out; TC 10 is
            // "Empty program line or undefined label").
            return Err(err(codes::UNDEFINED_LABEL, "empty program line"));
        }
        if s.starts_with('#') && ctx == Ctx::Program {
            return Ok(Done::ok());
        }
        if s.starts_with('\'') || is_word(s, "NO") {
            return Ok(Done::ok());
        }
        if is_word(s, "REM") {
            // REM entry: "The REM statement is NOT a controller command. Rather, it is
            // recognized by Galil PC software, which strips away the REM lines before
            // downloading".
            return Err(err(
                codes::UNRECOGNIZED,
                "REM is not a controller command (Galil's software strips REM lines)",
            ));
        }
        if let Some(rest) = s.strip_prefix("SIMIN") {
            // Not a Galil command: the simulation's own input line for tests and a simulated
            // tracker (SIMIN n,level).
            if ctx == Ctx::Program {
                return Err(err(codes::UNRECOGNIZED, "SIMIN is the simulator's host command"));
            }
            let v = split_top(rest, ',');
            let env = Env { dmc: self, handle: None };
            let n = eval(v.first().map_or("", |s| s.as_str()), &env)? >> 16;
            let level = eval(v.get(1).map_or("", |s| s.as_str()), &env)? != 0;
            let n = self.input_index(n)?;
            self.inputs[n] = level;
            return Ok(Done::ok());
        }
        // Assignments: `name=expr`, `name[i]=expr`, `PAA=expr`.
        let ident: String = s.chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '_').collect();
        let after = &s[ident.len()..];
        if !ident.is_empty() && (after.trim_start().starts_with('=') || after.starts_with('[')) {
            return self.assign(&ident, after, ctx);
        }
        for kw in ["ENDIF", "ELSE"] {
            if s == kw {
                if ctx != Ctx::Program {
                    return Err(err(codes::ONLY_IN_PROGRAM, format!("{kw} from the host")));
                }
                return if kw == "ELSE" { self.skip_to_endif(true) } else { Ok(Done::ok()) };
            }
        }
        let b = s.as_bytes();
        if b.len() < 2 || !b[0].is_ascii_uppercase() || !b[1].is_ascii_uppercase() {
            return Err(err(codes::UNRECOGNIZED, format!("`{s}`")));
        }
        let (cmd, args) = (&s[..2], s[2..].trim());
        if PROGRAM_ONLY.contains(&cmd) && matches!(ctx, Ctx::Host(_)) {
            return Err(err(codes::ONLY_IN_PROGRAM, format!("{cmd} is a program command; from the host poll _BG/TS")));
        }
        match cmd {
            "TP" | "TE" | "TS" | "SC" | "RP" => {
                let mask = self.mask(args)?;
                let now = self.now;
                let v: Vec<i64> = self
                    .in_mask(mask)
                    .map(|k| {
                        let a = &self.axes[k];
                        match cmd {
                            "TP" => a.tp_at(now),
                            "TE" => a.te_at(now),
                            "TS" => a.status(now),
                            "SC" => a.stop_code as i64,
                            _ => a.rp_at(now).round() as i64,
                        }
                    })
                    .collect();
                Ok(Done::data(integer_report(&v)))
            }
            "SH" => {
                let mask = self.mask(args)?;
                let now = self.now;
                for k in self.in_mask(mask).collect::<Vec<_>>() {
                    self.axes[k].servo_here(now);
                    self.axes[k].settled = true;
                }
                Ok(Done::ok())
            }
            "MO" => {
                // Conservative where the reference is silent: MO on a moving axis stops it at
                // once (an ultrasonic slider holds by friction unpowered), stop code 1.
                let mask = self.mask(args)?;
                let now = self.now;
                for k in self.in_mask(mask).collect::<Vec<_>>() {
                    let ax = &mut self.axes[k];
                    if ax.profiling() {
                        ax.abort(now, 1);
                        ax.end_profile(now);
                    }
                    ax.motor_off = true;
                }
                self.settle();
                Ok(Done::ok())
            }
            "BG" => self.begin(args, ctx),
            "ST" => {
                let mask = self.mask(args)?;
                let now = self.now;
                for k in self.in_mask(mask).collect::<Vec<_>>() {
                    self.axes[k].stop(now, 4);
                }
                // ST entry: "If ST is sent from the host without an axis specification,
                // program execution will stop in addition to motion."
                let halt = args.is_empty() && matches!(ctx, Ctx::Host(_));
                Ok(Done::flow(if halt { Flow::Halt } else { Flow::Next }))
            }
            "AB" => {
                // AB entry: "AB (Abort) stops motion instantly without a controlled
                // deceleration"; n = 0 (default) aborts the program too, n = 1 motion only;
                // OE turns the motors off.
                let n = if args.is_empty() { 0 } else { self.int_arg(args)? };
                let now = self.now;
                for ax in &mut self.axes {
                    if ax.profiling() {
                        ax.abort(now, 7);
                        ax.end_profile(now);
                    }
                    if ax.params.oe & 1 == 1 {
                        ax.motor_off = true;
                    }
                }
                self.settle();
                Ok(Done::flow(if n == 0 { Flow::Halt } else { Flow::Next }))
            }
            "PA" | "PR" | "SP" | "AC" | "DC" | "TW" | "ER" | "OE" | "DP" => {
                let fields = split_top(args, ',');
                if fields.len() > self.axes.len() {
                    return Err(err(
                        codes::ONLY_ABCD,
                        format!("{cmd}: {} values for {} axes", fields.len(), self.axes.len()),
                    ));
                }
                let mut out = Vec::new();
                for (k, f) in fields.iter().enumerate() {
                    let f = f.trim();
                    if f.is_empty() {
                        continue;
                    }
                    if f == "?" {
                        out.push(self.axis_param(cmd, k));
                    } else {
                        let v = eval(f, &Env { dmc: self, handle: ctx.handle() })?;
                        self.set_axis_param(cmd, k, v)?;
                    }
                }
                Ok(if out.is_empty() { Done::ok() } else { Done::data(integer_report(&out)) })
            }
            "MG" => {
                let m = expr::message(args, &Env { dmc: self, handle: ctx.handle() })?;
                Ok(Done { data: Some(m.text), newline: m.newline, flow: Flow::Next, route: m.route })
            }
            "TC" => {
                // TC entry: "n=0 returns the numerical code only (Default); n=1 returns the
                // numerical code and human-readable message"; "After TC has been read, the
                // error code is set to zero."
                let n = if args.is_empty() || args == "?" { 0 } else { self.int_arg(args)? };
                let code = self.tc;
                self.tc = 0;
                Ok(Done::data(match n {
                    1 if code != 0 => format!("{code} {}", codes::tc_text(code)),
                    0 | 1 => code.to_string(),
                    _ => return Err(err(codes::OUT_OF_RANGE, "TC 0 or 1")),
                }))
            }
            "TB" => Ok(Done::data(self.tb().to_string())),
            "TI" => {
                let n = if args.is_empty() { 0 } else { self.int_arg(args)? };
                if n != 0 {
                    return Err(err(codes::OUT_OF_RANGE, "TI 0 only on a 4-axis controller"));
                }
                Ok(Done::data(self.ti().to_string()))
            }
            "WH" => {
                // WH entry: handles A-H answer "IHA".."IHH".
                match ctx {
                    Ctx::Host(h) => Ok(Done::data(format!("IH{}", AXIS_LETTERS[h] as char))),
                    Ctx::Program => Err(err(codes::NOT_IN_PROGRAM, "WH from a program")),
                }
            }
            "TH" => Ok(Done::data(self.th())),
            "CF" => {
                // CF entry: m = A-H, S (main serial), T (aux serial), I ("Set the port that
                // sent the command as the unsolicited message port", "Not valid in program").
                self.cf = match (args, ctx) {
                    ("I", Ctx::Host(h)) => Port::Handle(h),
                    ("I", Ctx::Program) => return Err(err(codes::NOT_IN_PROGRAM, "CF I in a program")),
                    ("S" | "T", _) => Port::Serial,
                    (a, _) if a.len() == 1 && (b'A'..=b'H').contains(&a.as_bytes()[0]) => {
                        Port::Handle((a.as_bytes()[0] - b'A') as usize)
                    }
                    _ => return Err(err(codes::OPERAND, format!("CF {args}: expected A-H, S, T or I"))),
                };
                Ok(Done::ok())
            }
            "CW" => {
                let f = split_top(args, ',');
                let n0 = f[0].trim();
                if n0.is_empty() || n0 == "?" || n0 == "0" {
                    return Ok(Done::data("prrcal simulated controller (not Galil firmware)".into()));
                }
                match self.int_arg(n0)? {
                    n @ (1 | 2) => self.cw = n as u8,
                    _ => return Err(err(codes::OUT_OF_RANGE, "CW 1 or 2")),
                }
                Ok(Done::ok())
            }
            // EO entry: "The EO command is accepted over the serial port only. The ethernet
            // port will not echo commands": accepted, no effect.
            "EO" => Ok(Done::ok()),
            "XQ" => self.xq(args, ctx),
            "HX" => {
                let n = if args.is_empty() { 0 } else { self.int_arg(args)? };
                if n != 0 {
                    return Err(err(codes::OPERAND, "only thread 0 is emulated"));
                }
                Ok(Done::flow(Flow::Halt))
            }
            "DM" => self.dm(args),
            "DA" => self.da(args),
            "LA" => Ok(Done::data(
                self.arrays.iter().map(|(n, a)| format!("{n}[{}]", a.len())).collect::<Vec<_>>().join("\r\n"),
            )),
            "LV" => Ok(Done::data(
                self.vars.iter().map(|(n, v)| format!("{n} = {:.4}", expr::to_f(*v))).collect::<Vec<_>>().join("\r\n"),
            )),
            "LS" => Ok(Done::data(
                (0..self.program.len())
                    .filter_map(|k| self.program.line(k).map(|l| format!("{k} {}", l.text)))
                    .collect::<Vec<_>>()
                    .join("\r\n"),
            )),
            "SB" | "CB" => {
                let n = self.int_arg(args)?;
                let n = self.output_index(n)?;
                self.outputs[n] = cmd == "SB";
                self.stats.outputs_set += 1;
                Ok(Done::ok())
            }
            "OB" => {
                let f = split_top(args, ',');
                let n = self.int_arg(&f[0])?;
                let n = self.output_index(n)?;
                let v = eval(f.get(1).map_or("", |s| s.as_str()), &Env { dmc: self, handle: ctx.handle() })?;
                self.outputs[n] = v != 0;
                self.stats.outputs_set += 1;
                Ok(Done::ok())
            }
            "DL" | "QD" => Err(err(codes::NOT_IN_PROGRAM, format!("{cmd} in a program"))),
            "WT" => {
                let ms = self.int_arg(args)?;
                if ms < 0 {
                    return Err(err(codes::OUT_OF_RANGE, "WT below 0"));
                }
                self.stats.waits_ms += ms;
                Ok(Done::flow(Flow::Wait(Wait::Wt(self.now + ms as f64))))
            }
            "AM" => {
                let mask = self.mask(args)?;
                Ok(Done::flow(Flow::Wait(Wait::Am(mask))))
            }
            "MC" => {
                // MC entry: "If the MC command is issued for an axis which is not profiling
                // motion, the trippoint will immediately clear."
                let mask = self.mask(args)?;
                let profiling = self.in_mask(mask).filter(|&k| self.axes[k].profiling()).fold(0u8, |m, k| m | (1 << k));
                Ok(Done::flow(if profiling == 0 { Flow::Next } else { Flow::Wait(Wait::Mc(profiling)) }))
            }
            "AI" => {
                // AI entry: "+n = High trigger. -n = low trigger"; "halts execution until
                // specified input is at desired logic level" (a level, not an edge).
                let n = self.int_arg(args)?;
                let input = self.input_index(n.abs())?;
                self.stats.inputs_waited += 1;
                Ok(Done::flow(Flow::Wait(Wait::Ai { input, high: n > 0 })))
            }
            "JP" | "JS" => {
                let (target, cond) = match args.split_once(',') {
                    Some((t, c)) => (t.trim(), Some(c)),
                    None => (args, None),
                };
                let go = match cond {
                    Some(c) => eval(c, &Env { dmc: self, handle: None })? != 0,
                    None => true,
                };
                if !go {
                    return Ok(Done::ok());
                }
                let name = target.trim_start_matches('#');
                let line =
                    self.program.label(name).ok_or_else(|| err(codes::UNDEFINED_LABEL, format!("no label #{name}")))?;
                let to = Pc { line, stmt: 0 };
                Ok(Done::flow(if cmd == "JP" { Flow::Jump(to) } else { Flow::Call(to) }))
            }
            "EN" => {
                let n0 = split_top(args, ',')[0].trim().to_string();
                let n0 = if n0.is_empty() { 0 } else { self.int_arg(&n0)? };
                Ok(Done::flow(Flow::En(n0)))
            }
            "RE" => {
                let n = if args.is_empty() { 0 } else { self.int_arg(args)? };
                Ok(Done::flow(Flow::Re(n)))
            }
            "ZS" => {
                // ZS: zero the subroutine stack (ZS, ZS0), or one level (ZS1).
                let n = if args.is_empty() { 0 } else { self.int_arg(args)? };
                if let Some(th) = &mut self.thread {
                    if n == 0 {
                        th.stack.clear();
                    } else {
                        th.stack.pop();
                    }
                }
                Ok(Done::ok())
            }
            "IF" => {
                let v = eval(args, &Env { dmc: self, handle: None })?;
                if v != 0 { Ok(Done::ok()) } else { self.skip_to_endif(false) }
            }
            _ => Err(err(codes::UNRECOGNIZED, format!("`{s}` is not an emulated command"))),
        }
    }

    /// Skip forward from an untrue IF (to its ELSE or ENDIF) or from an ELSE reached after
    /// the true branch (to its ENDIF).
    fn skip_to_endif(&mut self, from_else: bool) -> Result<Done, DmcError> {
        let start = self.thread.as_ref().map(|t| t.pc).ok_or_else(|| err(codes::ONLY_IN_PROGRAM, "IF"))?;
        let mut depth = 0;
        let mut pc = start;
        while let Some(line) = self.program.line(pc.line) {
            while pc.stmt < line.stmts.len() {
                let s = line.stmts[pc.stmt].trim();
                pc.stmt += 1;
                if s.starts_with("IF") && !s.starts_with("IF=") {
                    depth += 1;
                } else if s == "ENDIF" {
                    if depth == 0 {
                        return Ok(Done::flow(Flow::Jump(pc)));
                    }
                    depth -= 1;
                } else if s == "ELSE" && depth == 0 && !from_else {
                    return Ok(Done::flow(Flow::Jump(pc)));
                }
            }
            pc = Pc { line: pc.line + 1, stmt: 0 };
        }
        Err(err(codes::IF_WITHOUT_ENDIF, "IF without ENDIF"))
    }

    fn assign(&mut self, ident: &str, after: &str, ctx: Ctx) -> Result<Done, DmcError> {
        // `PAA=`, `SPB=?`: a per-axis setting.
        if ident.len() == 3 && AXIS_PARAMS.contains(&&ident[..2]) && (b'A'..=b'H').contains(&ident.as_bytes()[2]) {
            let k = (ident.as_bytes()[2] - b'A') as usize;
            if k >= self.axes.len() {
                return Err(err(codes::ONLY_ABCD, format!("axis {}", &ident[2..])));
            }
            let rhs = after.trim_start().strip_prefix('=').unwrap_or("").trim();
            if rhs == "?" {
                return Ok(Done::data(integer_report(&[self.axis_param(&ident[..2], k)])));
            }
            let v = eval(rhs, &Env { dmc: self, handle: ctx.handle() })?;
            self.set_axis_param(&ident[..2], k, v)?;
            return Ok(Done::ok());
        }
        if !ident.as_bytes()[0].is_ascii_alphabetic() || ident.len() > 8 || ident.contains('_') {
            return Err(err(codes::VARIABLE, format!("`{ident}`: a name is 1-8 letters and digits, a letter first")));
        }
        let (index, rhs) = if let Some(rest) = after.strip_prefix('[') {
            let close = rest.find(']').ok_or_else(|| err(codes::MISSING_BRACKET, "missing ]"))?;
            (Some(rest[..close].to_string()), rest[close + 1..].trim_start().strip_prefix('=').unwrap_or("").trim())
        } else {
            (None, after.trim_start().strip_prefix('=').unwrap_or("").trim())
        };
        let env = Env { dmc: self, handle: ctx.handle() };
        match index {
            Some(i) => {
                let i = eval(&i, &env)? >> 16;
                let len = self
                    .arrays
                    .get(ident)
                    .map(Vec::len)
                    .ok_or_else(|| err(codes::UNDEFINED_ARRAY, format!("no array {ident}")))?;
                if rhs == "?" {
                    return Ok(Done::data(default_format(env.array(ident, i)?)));
                }
                let v = eval(rhs, &env)?;
                if i < 0 || i as usize >= len {
                    return Err(err(codes::INDEX, format!("{ident}[{i}]: the array has {len} elements")));
                }
                self.arrays.get_mut(ident).expect("checked above")[i as usize] = v;
                Ok(Done::ok())
            }
            None => {
                if rhs == "?" {
                    let v = env
                        .variable(ident)
                        .ok_or_else(|| err(codes::UNRECOGNIZED, format!("variable {ident} not defined")))?;
                    return Ok(Done::data(default_format(v)));
                }
                let v = eval(rhs, &env)?;
                if !self.vars.contains_key(ident) && self.vars.len() >= self.cfg.variables {
                    return Err(err(codes::TOO_MANY_NAMES, format!("more than {} variables", self.cfg.variables)));
                }
                self.vars.insert(ident.to_string(), v);
                Ok(Done::ok())
            }
        }
    }

    fn axis_param(&self, cmd: &str, k: usize) -> i64 {
        let a = &self.axes[k];
        match cmd {
            "PA" | "PR" => a.target,
            "SP" => a.params.sp as i64,
            "AC" => a.params.ac as i64,
            "DC" => a.params.dc as i64,
            "TW" => a.params.tw_ms,
            "ER" => a.params.er,
            "OE" => a.params.oe as i64,
            _ => a.tp_at(self.now),
        }
    }

    fn set_axis_param(&mut self, cmd: &str, k: usize, v: i64) -> Result<(), DmcError> {
        let x = expr::to_f(v);
        let whole = |lo: f64, hi: f64| -> Result<i64, DmcError> {
            if v % ONE != 0 || x < lo || x > hi {
                Err(err(codes::OUT_OF_RANGE, format!("{cmd} {x}: expected a whole number {lo} to {hi}")))
            } else {
                Ok(v >> 16)
            }
        };
        let now = self.now;
        match cmd {
            "PA" | "PR" => {
                // PA entry: "a new PA command may not be issued before the previous PA
                // command has finished executing".
                if self.axes[k].profiling() {
                    return Err(err(
                        codes::WHILE_RUNNING,
                        format!("{cmd} on axis {} while it moves", AXIS_LETTERS[k] as char),
                    ));
                }
                // Conservative: a fraction of a count is refused, not rounded (resolution 1).
                let n = whole(-2_147_483_648.0, 2_147_483_647.0)?;
                let ax = &mut self.axes[k];
                ax.target = if cmd == "PA" { n } else { ax.target + n };
            }
            "SP" => {
                let s = x.abs();
                if s > 15_000_000.0 {
                    return Err(err(codes::OUT_OF_RANGE, format!("SP {x}: at most 15,000,000")));
                }
                self.axes[k].params.sp = (s / 2.0).floor() * 2.0;
            }
            "AC" | "DC" => {
                let a = accel_value(x)
                    .ok_or_else(|| err(codes::OUT_OF_RANGE, format!("{cmd} {x}: 1,024 to 1,073,740,800")))?;
                if cmd == "AC" {
                    self.axes[k].params.ac = a;
                } else {
                    self.axes[k].params.dc = a;
                }
            }
            "TW" => self.axes[k].params.tw_ms = whole(-1.0, 32_767.0)?,
            "ER" => self.axes[k].params.er = whole(-1.0, 2_147_483_647.0)?,
            "OE" => self.axes[k].params.oe = whole(0.0, 3.0)? as u8,
            _ => {
                // DP entry: sets TP and RP, "The units are in quadrature counts".
                if self.axes[k].profiling() {
                    return Err(err(codes::WHILE_RUNNING, "DP while the axis moves"));
                }
                let n = whole(-2_147_483_648.0, 2_147_483_647.0)?;
                let ax = &mut self.axes[k];
                let tp = ax.tp_at(now);
                ax.zero += n - tp;
                ax.tp = n;
                ax.rp = (n + ax.lag) as f64;
                ax.target = n + ax.lag;
            }
        }
        Ok(())
    }

    /// BG: BG entry and TC 20-22.
    fn begin(&mut self, args: &str, ctx: Ctx) -> Result<Done, DmcError> {
        let mask = self.mask(args)?;
        let now = self.now;
        let ks: Vec<usize> = self.in_mask(mask).collect();
        for &k in &ks {
            let letter = AXIS_LETTERS[k] as char;
            let ax = &self.axes[k];
            if ax.motor_off {
                return Err(err(codes::BEGIN_MOTOR_OFF, format!("axis {letter} is off (SH first)")));
            }
            if ax.profiling() {
                return Err(err(codes::BEGIN_RUNNING, format!("axis {letter} is moving")));
            }
        }
        for &k in &ks {
            let ax = &self.axes[k];
            let d = ax.direction_to_target(now);
            if (d > 0.0 && ax.forward_limit) || (d < 0.0 && ax.reverse_limit) {
                return Err(err(codes::BEGIN_LIMIT, format!("axis {} at its limit switch", AXIS_LETTERS[k] as char)));
            }
        }
        self.moves += 1;
        let m = self.moves;
        for &k in &ks {
            self.axes[k].begin(now, m);
        }
        if self.cfg.chain_axes.iter().any(|k| ks.contains(k)) {
            self.plant.moving(now);
        }
        let handle = match ctx {
            Ctx::Host(h) => Some(h),
            Ctx::Program => self.thread.as_ref().and_then(|t| t.handle),
        };
        for i in 0..self.cfg.faults.len() {
            let f = self.cfg.faults[i];
            if f.at_move != m || self.fired[i] {
                continue;
            }
            self.fired[i] = true;
            let (axis, armed) = match f.kind {
                FaultKind::Stall => (0, Some(Armed::Stall(STALL_COUNTS))),
                FaultKind::Limit => (0, Some(Armed::Limit)),
                FaultKind::PosErr => (1, Some(Armed::PosErr(POSERR_BEYOND_COUNTS))),
                FaultKind::Drop | FaultKind::Slow => (0, None),
            };
            match armed {
                Some(a) if ks.contains(&axis) => self.axes[axis].armed = Some(a),
                Some(_) => {
                    self.notes.push(format!("fault {f}: axis {} is not in move {m}", AXIS_LETTERS[axis] as char))
                }
                None => match handle {
                    Some(h) => self.events.push(if f.kind == FaultKind::Drop {
                        Event::CloseHandle(h)
                    } else {
                        Event::SlowHandle(h)
                    }),
                    None => self.notes.push(format!("fault {f}: move {m} has no handle")),
                },
            }
        }
        Ok(Done::ok())
    }

    fn xq(&mut self, args: &str, ctx: Ctx) -> Result<Done, DmcError> {
        let f = split_top(args, ',');
        let target = f[0].trim();
        if f.get(1).is_some_and(|t| !t.trim().is_empty() && t.trim() != "0") {
            return Err(err(codes::OPERAND, "only thread 0 is emulated"));
        }
        if self.thread.is_some() {
            return Err(err(codes::ALREADY_EXECUTING, "thread 0 is running"));
        }
        let line = if target.is_empty() {
            if self.program.is_empty() {
                return Err(err(codes::UNDEFINED_LABEL, "no program"));
            }
            0
        } else if let Some(name) = target.strip_prefix('#') {
            self.program.label(name).ok_or_else(|| err(codes::UNDEFINED_LABEL, format!("no label #{name}")))?
        } else {
            let n = self.int_arg(target)?;
            if n < 0 || n as usize >= self.program.len() {
                return Err(err(codes::UNDEFINED_LABEL, format!("no line {n}")));
            }
            n as usize
        };
        self.thread = Some(Thread {
            pc: Pc { line, stmt: 0 },
            stack: Vec::new(),
            wait: None,
            ready_at: self.now,
            handle: ctx.handle(),
        });
        Ok(Done::ok())
    }

    /// DM entry: names 1-8 characters, "The first character of str must be alphabetic";
    /// 1-24,000 elements (firmware 1.2a and later). An array that exists already keeps its
    /// size and contents (conservative: a second plan that does not `DA` first reads its old
    /// data, as a real controller was seen to do).
    fn dm(&mut self, args: &str) -> Result<Done, DmcError> {
        let used: usize = self.arrays.values().map(Vec::len).sum();
        if args.trim() == "?" {
            return Ok(Done::data(format!(" {}", self.cfg.array_elements - used)));
        }
        let mut used = used;
        for a in split_top(args, ',') {
            let a = a.trim();
            let (name, size) = a.split_once('[').ok_or_else(|| err(codes::MISSING_BRACKET, format!("DM {a}")))?;
            let size = size.strip_suffix(']').ok_or_else(|| err(codes::MISSING_BRACKET, format!("DM {a}")))?;
            let size = eval(size, &Env { dmc: self, handle: None })? >> 16;
            if name.is_empty()
                || name.len() > 8
                || !name.as_bytes()[0].is_ascii_alphabetic()
                || !name.chars().all(|c| c.is_ascii_alphanumeric())
            {
                return Err(err(codes::VARIABLE, format!("array name `{name}`")));
            }
            if !(1..=24_000).contains(&size) {
                return Err(err(codes::OUT_OF_RANGE, format!("DM {name}[{size}]: 1 to 24,000 elements")));
            }
            if self.arrays.contains_key(name) {
                self.notes.push(format!("DM {name}[{size}]: {name} exists, kept as it was"));
                continue;
            }
            if self.arrays.len() >= self.cfg.arrays {
                return Err(err(codes::TOO_MANY_NAMES, format!("more than {} arrays", self.cfg.arrays)));
            }
            if used + size as usize > self.cfg.array_elements {
                return Err(err(codes::ARRAY_SPACE, format!("{} elements free", self.cfg.array_elements - used)));
            }
            used += size as usize;
            self.arrays.insert(name.to_string(), vec![0; size as usize]);
        }
        Ok(Done::ok())
    }

    /// DA entry: `name[]` or `name[0]` an array, `name` a variable, `*` every variable,
    /// `*[]` or `*[0]` every array.
    fn da(&mut self, args: &str) -> Result<Done, DmcError> {
        if args.trim() == "?" {
            return Ok(Done::data(format!(" {}", self.cfg.arrays - self.arrays.len())));
        }
        for a in split_top(args, ',') {
            let a = a.trim();
            match a.split_once('[') {
                Some(("*", _)) => self.arrays.clear(),
                Some((name, _)) => {
                    self.arrays.remove(name);
                }
                None if a == "*" => self.vars.clear(),
                None => {
                    self.vars.remove(a);
                }
            }
        }
        Ok(Done::ok())
    }

    /// Axes named in `args` (`ABC`, `A`, blank = every axis) as a bit mask.
    fn mask(&self, args: &str) -> Result<u8, DmcError> {
        let letters: String = args.chars().filter(|c| !c.is_whitespace()).collect();
        if letters.is_empty() {
            return Ok(((1u16 << self.axes.len()) - 1) as u8);
        }
        let mut m = 0u8;
        for c in letters.bytes() {
            if !(b'A'..=b'H').contains(&c) {
                return Err(err(codes::OPERAND, format!("`{args}`: expected axis letters")));
            }
            let k = (c - b'A') as usize;
            if k >= self.axes.len() {
                return Err(err(codes::ONLY_ABCD, format!("axis {}", c as char)));
            }
            m |= 1 << k;
        }
        Ok(m)
    }

    fn int_arg(&self, s: &str) -> Result<i64, DmcError> {
        let v = eval(s, &Env { dmc: self, handle: None })?;
        Ok(v >> 16)
    }

    /// Inputs of a controller with this many axes: 1-8 (9-16 on 5-8 axes) and the auxiliary
    /// encoder inputs from 81, two per axis (AI and TI entries).
    fn input_index(&self, n: i64) -> Result<usize, DmcError> {
        let general = if self.axes.len() > 4 { 16 } else { 8 };
        let aux = 80 + 2 * self.axes.len() as i64;
        if (1..=general).contains(&n) || (81..=aux).contains(&n) {
            Ok(n as usize)
        } else {
            Err(err(codes::OUT_OF_RANGE, format!("input {n}: 1-{general} or 81-{aux} on this controller")))
        }
    }

    /// Outputs: SB/CB "Max value is 8 for 1-4 axis controllers", else 16.
    fn output_index(&self, n: i64) -> Result<usize, DmcError> {
        let max = if self.axes.len() > 4 { 16 } else { 8 };
        if (1..=max).contains(&n) {
            Ok(n as usize)
        } else {
            Err(err(codes::OUT_OF_RANGE, format!("output {n}: 1-{max}")))
        }
    }

    fn tb(&self) -> i64 {
        if self.thread.is_some() { 128 } else { 0 }
    }

    fn ti(&self) -> i64 {
        (1..=8).filter(|&n| self.inputs[n]).fold(0, |b, n| b | (1 << (n - 1)))
    }

    /// TH entry's form: the controller, then one line per handle.
    fn th(&self) -> String {
        let ip = |a: &SocketAddr| match a.ip() {
            std::net::IpAddr::V4(v) => v.octets().iter().map(|o| o.to_string()).collect::<Vec<_>>().join(","),
            std::net::IpAddr::V6(v) => v.to_string(),
        };
        let own = self.handles.iter().flatten().next().map_or("127,0,0,1".to_string(), |h| ip(&h.local));
        let mut lines = vec![format!("CONTROLLER IP ADDRESS {own} ETHERNET ADDRESS 00-00-00-00-00-00 (simulated)")];
        for (k, h) in self.handles.iter().enumerate() {
            let l = AXIS_LETTERS[k] as char;
            lines.push(match h {
                Some(h) => {
                    format!("IH{l} TCP PORT {} TO IP ADDRESS {} PORT {}", h.local.port(), ip(&h.peer), h.peer.port())
                }
                None => format!("IH{l} AVAILABLE"),
            });
        }
        lines.join("\r\n")
    }
}

enum WaitState {
    Waiting,
    Done,
    TimedOut(u8),
}

impl Ctx {
    fn handle(self) -> Option<usize> {
        match self {
            Ctx::Host(h) => Some(h),
            Ctx::Program => None,
        }
    }
}

fn halfway(p: &super::axes::Profile) -> f64 {
    p.start() + (p.end() - p.start()) / 2.0
}

/// What expressions read: the controller at its current time.
struct Env<'a, P: Plant> {
    dmc: &'a Dmc<P>,
    handle: Option<usize>,
}

impl<P: Plant> Operands for Env<'_, P> {
    fn variable(&self, name: &str) -> Option<i64> {
        self.dmc.vars.get(name).copied()
    }

    fn array(&self, name: &str, index: i64) -> Result<i64, DmcError> {
        let a = self.dmc.arrays.get(name).ok_or_else(|| err(codes::UNDEFINED_ARRAY, format!("no array {name}")))?;
        if index == -1 {
            return Ok((a.len() as i64) << 16);
        }
        usize::try_from(index)
            .ok()
            .and_then(|i| a.get(i).copied())
            .ok_or_else(|| err(codes::INDEX, format!("{name}[{index}] beyond {}", a.len())))
    }

    fn operand(&self, name: &str) -> Result<i64, DmcError> {
        let d = self.dmc;
        let now = d.now;
        let unknown = || err(codes::UNRECOGNIZED, format!("operand _{name} not emulated"));
        let int = |v: i64| Ok(v << 16);
        if name == "TIME" {
            // TIME entry: servo updates, about one per ms at TM 1000.
            return int(now as i64);
        }
        let b = name.as_bytes();
        let axis = if b.len() == 3 && (b'A'..=b'H').contains(&b[2]) { Some((b[2] - b'A') as usize) } else { None };
        if let Some(k) = axis {
            let a = d.axes.get(k).ok_or_else(|| err(codes::ONLY_ABCD, format!("axis {}", b[2] as char)))?;
            return match &name[..2] {
                "TP" => int(a.tp_at(now)),
                "TE" => int(a.te_at(now)),
                "TS" => int(a.status(now)),
                "SC" => int(a.stop_code as i64),
                "RP" => int(a.rp_at(now).round() as i64),
                // BG entry: "_BGm contains a '0' if motion complete on the specified axis
                // ... otherwise contains a '1'".
                "BG" => int(a.profiling() as i64),
                // MO entry: "_MOm contains 1.000 if the axis is in the motor off state".
                "MO" => int(a.motor_off as i64),
                // "_LFm = 0 when the limit switch state will not allow motion in the
                // positive direction."
                "LF" => int(!a.forward_limit as i64),
                "LR" => int(!a.reverse_limit as i64),
                "ER" => int(a.params.er),
                "PA" => int(a.target),
                "SP" => int(a.params.sp as i64),
                "AC" => int(a.params.ac as i64),
                "DC" => int(a.params.dc as i64),
                "TW" => int(a.params.tw_ms),
                "OE" => int(a.params.oe as i64),
                _ => Err(unknown()),
            };
        }
        match name {
            "TC" => int(d.tc as i64),
            // _ED entry: "_ED0 contains the line number of the last line to have an error";
            // "_ED1 returns -1 if no error has occurred".
            "ED" | "ED0" => int(d.ed_line),
            "ED1" => int(if d.last_error.is_some() { 0 } else { -1 }),
            // XQ entry: "_XQn contains the current line number of execution for thread n, and
            // -1 if thread t is not running."
            "XQ" | "XQ0" => int(d.thread.as_ref().map_or(-1, |t| t.pc.line as i64)),
            // HX entry: "0 Thread not running 1 Thread is running 2 Thread has stopped at
            // trippoint".
            "HX" | "HX0" => int(match &d.thread {
                None => 0,
                Some(t) if t.wait.is_some() => 2,
                Some(_) => 1,
            }),
            "NO" => int(d.thread.is_some() as i64),
            // CF entry: "_CF contains the decimal value of the ASCII letter".
            "CF" => int(d.cf.letter() as i64),
            "CW" => int(d.cw as i64),
            "WH" => int(self.handle.map_or(-1, |h| h as i64)),
            "BV" => int(d.axes.len() as i64),
            "DM" => int((d.cfg.array_elements - d.arrays.values().map(Vec::len).sum::<usize>()) as i64),
            "DA" => int((d.cfg.arrays - d.arrays.len()) as i64),
            "UL" => int((d.cfg.variables - d.vars.len()) as i64),
            "DL" => int((d.cfg.limits.labels - d.program.label_count()) as i64),
            "TB" => int(d.tb()),
            "TI" | "TI0" => int(d.ti()),
            _ => Err(unknown()),
        }
    }

    fn io(&self, function: &str, n: i64) -> Result<i64, DmcError> {
        if function == "IN" {
            let i = self.dmc.input_index(n)?;
            Ok((self.dmc.inputs[i] as i64) << 16)
        } else {
            let i = self.dmc.output_index(n)?;
            Ok((self.dmc.outputs[i] as i64) << 16)
        }
    }
}
