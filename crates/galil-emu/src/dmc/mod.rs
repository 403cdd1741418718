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

//!
//! The files: the statement and its table of command handlers (`statement`), one file per
//! group of commands (`motion`, `comm`, `memory`, `outputs`, `trippoints`), their operands
//! (`args`), what expressions read (`env`), host commands (`host`), thread 0 (`thread`) and
//! simulated time (`clock`).

mod args;
mod clock;
mod comm;
mod env;
mod host;
mod memory;
mod motion;
mod outputs;
mod statement;
mod thread;
mod trippoints;

use super::axes::Axis;
use super::expr::Route;
use super::fault::Fault;
use super::plant::Plant;
use super::program::{Program, ProgramLimits};
use crate::bench::galil::codes::DmcError;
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
    /// A command refused before it reached the controller proper (a line too long).
    pub fn refuse(&mut self, e: DmcError) -> Reply {
        self.tc = e.code;
        Reply::Error(e)
    }
}

impl Ctx {
    fn handle(self) -> Option<usize> {
        match self {
            Ctx::Host(h) => Some(h),
            Ctx::Program => None,
        }
    }
}
