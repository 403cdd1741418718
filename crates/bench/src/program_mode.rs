//! Program mode: the controller runs the grid loop itself (`export::galil::program`) and the
//! host follows it. The program is downloaded with `DL` (its lines, ended by `\`: command
//! reference, `DL`; `REM` lines left out first, as Galil's software does, "REM is NOT a
//! controller command"), `#DIMS` run, the target arrays downloaded with `QD` (one array each,
//! comma-separated, ended by `\`), then `XQ #GRID`. Its `PRR` lines arrive on the message
//! handle as each move completes: `PRR T n a b c` is a move made (the encoders in counts),
//! `PRR WAIT n` the program waiting for the host (the tracker's reading is paired, then
//! `HOSTGO=1` lets it go on), `PRR ERR ...` and `PRR HALT n` a handler's stop (the program
//! has stopped the axes and turned the motors off), `PRR END n` the plan done.

use super::galil::link::LinkError;
use super::host_moves::{BenchFault, HostMoves, Safety, Stopped};
use crate::export::galil::ArrayDownload;
use std::time::{Duration, Instant};

/// What the program reports, line by line.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ProgramEvent {
    /// Target `n` (1-based, of the downloaded plan) reached; the encoders in counts.
    Moved { n: usize, counts: [i64; 3] },
    /// The program waits at target `n` for `HOSTGO=1`.
    Waiting { n: usize },
}

/// Why the program stopped before its end.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProgramError {
    #[error("a program is running on the controller already (thread 0 at line {line}); stop it (HX) first")]
    Busy { line: i64 },
    #[error("the program stopped at target {target}: {report}")]
    Handler { target: usize, report: String },
    #[error("no line from the program for {waited_s:.0} s (last: target {last}): {state}")]
    Silent { waited_s: f64, last: usize, state: String },
    #[error("controller: {0}")]
    Link(#[from] LinkError),
    #[error("{0}")]
    Host(String),
}

/// The lines a controller is sent of a program: its `REM` lines left out (gclib's
/// preprocessor, level 0: "Remove lines starting with REM"), and refused if a line holds the
/// download's terminator `\`.
pub fn download_text(program: &str) -> Result<String, String> {
    let lines: Vec<&str> = program.lines().filter(|l| !l.trim_start().starts_with("REM")).collect();
    if let Some(l) = lines.iter().find(|l| l.contains('\\')) {
        return Err(format!("the program line `{l}` holds `\\`, which ends a download"));
    }
    Ok(lines.join("\r"))
}

fn number(link_reply: &str) -> Option<f64> {
    super::galil::reply::numbers(link_reply).and_then(|v| v.first().copied())
}

/// Download `program` and `arrays`, run `#GRID`, and hand each event to `on_event` (which
/// pairs the tracker's reading and records the capture; its error stops the run). Returns
/// when the program logs its end. `silence` is how long the program may say nothing.
pub fn run_program(
    moves: &mut HostMoves,
    program: &str,
    arrays: &[ArrayDownload],
    silence: Duration,
    on_event: &mut dyn FnMut(ProgramEvent) -> Result<(), String>,
) -> Result<usize, Stopped> {
    let r = run_inner(moves, program, arrays, silence, on_event);
    r.map_err(|e| match e {
        // The program's own handler stopped the axes and turned the motors off; confirm it.
        ProgramError::Handler { .. } => {
            let safety = match moves.controller().status() {
                Ok(st) if st.iter().all(|s| s.motor_off()) => Safety::MotorsOff,
                _ => moves.stop(BenchFault::Program(e.to_string())).safety,
            };
            Stopped { fault: BenchFault::Program(e.to_string()), safety }
        }
        ProgramError::Link(l) => {
            let _ = moves.controller().link.command("HX");
            moves.stop(BenchFault::Link(l))
        }
        other => {
            let _ = moves.controller().link.command("HX");
            moves.stop(BenchFault::Program(other.to_string()))
        }
    })
}

fn run_inner(
    moves: &mut HostMoves,
    program: &str,
    arrays: &[ArrayDownload],
    silence: Duration,
    on_event: &mut dyn FnMut(ProgramEvent) -> Result<(), String>,
) -> Result<usize, ProgramError> {
    let link = &mut moves.controller().link;
    let running = |link: &mut super::galil::Link| -> Result<i64, LinkError> {
        Ok(number(&link.command("MG _XQ0")?).unwrap_or(-1.0) as i64)
    };
    let line = running(link)?;
    if line >= 0 {
        return Err(ProgramError::Busy { line });
    }
    let text = download_text(program).map_err(ProgramError::Host)?;
    let mut bytes = b"DL\r".to_vec();
    bytes.extend_from_slice(text.as_bytes());
    bytes.extend_from_slice(b"\r\\");
    link.send_raw(&bytes, "DL (the grid program)", Duration::from_secs(10))?;
    link.command("XQ #DIMS")?;
    let start = Instant::now();
    while running(link)? >= 0 {
        if start.elapsed() > Duration::from_secs(5) {
            return Err(ProgramError::Host("#DIMS did not end within 5 s".into()));
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    for a in arrays {
        let mut bytes = a.command().into_bytes();
        bytes.push(b'\r');
        bytes.extend_from_slice(a.data().as_bytes());
        link.send_raw(&bytes, &a.command(), Duration::from_secs(10))?;
    }
    link.command("XQ #GRID")?;
    follow(moves, silence, on_event)
}

/// How often the message routing is checked while the program runs.
const CF_CHECK: Duration = Duration::from_secs(1);

/// `_CF` must still name this link's message handle (CF entry: "_CF contains the decimal
/// value of the ASCII letter"). `CF` is one setting of the controller: another client that
/// sends it takes every later line of the program, and the run would wait for lines that
/// went elsewhere.
fn check_routing(link: &mut super::galil::Link) -> Result<(), ProgramError> {
    let v = number(&link.command("MG _CF")?).unwrap_or(-1.0);
    let now = u8::try_from(v as i64).ok().filter(u8::is_ascii_uppercase).map(char::from);
    let ours = link.message_letter();
    if now == Some(ours) {
        return Ok(());
    }
    let now = match now {
        Some(c) if ('A'..='H').contains(&c) => format!("handle IH{c}"),
        Some(c) => format!("port {c} (serial)"),
        None => format!("`{v}`"),
    };
    Err(ProgramError::Link(LinkError::Rerouted { ours: link.message_handle.clone(), now }))
}

/// Read the running program's lines until its end or a stop.
fn follow(
    moves: &mut HostMoves,
    silence: Duration,
    on_event: &mut dyn FnMut(ProgramEvent) -> Result<(), String>,
) -> Result<usize, ProgramError> {
    let mut last = 0usize;
    let mut heard = Instant::now();
    let mut checked = Instant::now();
    loop {
        let link = &mut moves.controller().link;
        if checked.elapsed() >= CF_CHECK {
            check_routing(link)?;
            checked = Instant::now();
        }
        let Some(msg) = link.message(Duration::from_millis(200))? else {
            if heard.elapsed() > silence {
                check_routing(link)?;
                let line = number(&link.command("MG _XQ0")?).unwrap_or(-1.0) as i64;
                let state = if line < 0 {
                    "the program has ended without its last line".to_string()
                } else {
                    format!("thread 0 is still running, at line {line}")
                };
                return Err(ProgramError::Silent { waited_s: heard.elapsed().as_secs_f64(), last, state });
            }
            continue;
        };
        heard = Instant::now();
        let t = msg.trim().trim_start_matches(':').trim().to_string();
        let tok: Vec<&str> = t.split_whitespace().collect();
        let int = |s: &str| s.parse::<f64>().ok().filter(|v| v.fract() == 0.0).map(|v| v as i64);
        match tok.as_slice() {
            ["PRR", "T", n, a, b, c] => {
                let (Some(n), Some(a), Some(b), Some(c)) = (int(n), int(a), int(b), int(c)) else {
                    return Err(ProgramError::Host(format!("a log line I cannot read: `{t}`")));
                };
                last = n as usize;
                on_event(ProgramEvent::Moved { n: last, counts: [a, b, c] }).map_err(ProgramError::Host)?;
            }
            ["PRR", "WAIT", n] => {
                let n = int(n).unwrap_or(0) as usize;
                on_event(ProgramEvent::Waiting { n }).map_err(ProgramError::Host)?;
                moves.controller().link.command("HOSTGO=1")?;
            }
            ["PRR", "ERR", ..] => return Err(ProgramError::Handler { target: last + 1, report: t.clone() }),
            ["PRR", "HALT", n] => {
                return Err(ProgramError::Handler { target: int(n).unwrap_or(0) as usize, report: t.clone() });
            }
            ["PRR", "END", n] => return Ok(int(n).unwrap_or(0) as usize),
            _ => {}
        }
    }
}
