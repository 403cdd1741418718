//! The instant harness: the controller's interpreter running a program to its end with
//! every trippoint completing at once (`WT` counted, `MC` at the profile's end, `AI`
//! answered by a tracker that raises or lowers the input as asked, `PRR WAIT` answered by a
//! host setting `HOSTGO=1`), so tests run the very program text a controller would get, at
//! the speed of a unit test.
//!
//! The program is prepared as Galil's software prepares a download (gclib "Program
//! Preprocessor", level 0: "Remove lines starting with REM", "Error on \ in buffer",
//! "Comment blank lines with '", "Remove white space ... in front of #"), then loaded with
//! the controller's limits. The controller is as an operator leaves it before `XQ`: homed
//! (the encoders read `pos`), motors servoed. Eight axes, so programs for axes E-H run too.

use super::dmc::{Dmc, DmcConfig, Reply, Step};
use super::expr::{ONE, to_f};
use super::plant::{AxisNow, Plant};
use super::program::ProgramLimits;
use crate::bench::galil::codes::DmcError;
use std::collections::BTreeMap;

/// What a program did.
#[derive(Debug, Default)]
pub struct Run {
    /// Its unsolicited lines (`MG`), in order, without line ends.
    pub output: Vec<String>,
    /// Milliseconds of `WT`.
    pub waits_ms: i64,
    /// `AI` trippoints executed.
    pub inputs_waited: usize,
    /// `SB`, `CB`, `OB` executed.
    pub outputs_set: usize,
    /// `BG`s executed (since the harness was made).
    pub moves: usize,
    /// Program errors a `#CMDERR` routine took (`line n \`text\`: error`).
    pub errors: Vec<String>,
}

/// The servo of the harness: where each chain axis settles for a commanded position.
struct ServoPlant<'a> {
    chain: [usize; 3],
    servo: Box<dyn FnMut(usize, usize, i64) -> i64 + 'a>,
}

impl Plant for ServoPlant<'_> {
    fn settle(&mut self, move_no: usize, axes: &[AxisNow]) -> Vec<i64> {
        let mut out: Vec<i64> = axes.iter().map(|a| a.proposed).collect();
        for (k, &ax) in self.chain.iter().enumerate() {
            if axes[ax].settling {
                out[ax] = (self.servo)(move_no, k, axes[ax].commanded);
            }
        }
        out
    }
}

/// The harness.
pub struct Emu<'a> {
    /// Variables and arrays (fixed point, 1/65536), read and written between runs.
    pub vars: BTreeMap<String, i64>,
    pub arrays: BTreeMap<String, Vec<i64>>,
    /// Encoders of chains 1, 2, 3 (fixed point counts), read and written between runs.
    pub pos: [i64; 3],
    pub run: Run,
    dmc: Dmc<ServoPlant<'a>>,
    chain: [usize; 3],
    load_error: Option<String>,
    partial: String,
}

/// Steps before a run is called a runaway.
const MAX_STEPS: usize = 5_000_000;

/// Galil's software's download preparation (gclib preprocessor level 0).
pub fn prepare(text: &str) -> Result<String, String> {
    let mut out = String::new();
    for line in text.lines() {
        let t = line.trim_start();
        if t.starts_with("REM") {
            continue;
        }
        if line.contains('\\') {
            return Err("a `\\` in the program ends a download early".into());
        }
        let line = if t.is_empty() {
            "'"
        } else if t.starts_with('#') {
            t.trim_end()
        } else {
            line.trim_end().trim_end_matches(';')
        };
        out += line;
        out.push('\r');
    }
    Ok(out)
}

impl<'a> Emu<'a> {
    /// `text` run on axes `axes` (chains 1, 2, 3: `"ABC"`); `servo(move, chain, counts)`
    /// gives where a chain axis settles for a commanded position.
    pub fn new(text: &str, axes: &str, servo: impl FnMut(usize, usize, i64) -> i64 + 'a) -> Emu<'a> {
        let mut chain = [0, 1, 2];
        let letters: Vec<u8> = axes.bytes().collect();
        let good = letters.len() == 3 && letters.iter().all(|c| (b'A'..=b'H').contains(c));
        if good {
            for (k, c) in letters.iter().enumerate() {
                chain[k] = (c - b'A') as usize;
            }
        }
        let cfg = DmcConfig {
            n_axes: 8,
            chain_axes: chain.to_vec(),
            revision: "prrcal instant harness".into(),
            statement_ms: 0.0,
            in_position_counts: 10,
            limits: ProgramLimits::DMC40X0,
            array_elements: super::dmc::DMC4040_ARRAY_ELEMENTS,
            arrays: super::dmc::DMC4040_ARRAYS,
            variables: super::dmc::DMC4040_VARIABLES,
            faults: Vec::new(),
            cf_at_start: super::dmc::Port::Serial,
        };
        let mut dmc = Dmc::new(cfg, ServoPlant { chain, servo: Box::new(servo) }, &[0; 8]);
        dmc.host_command(0, "SH");
        let mut load_error = (!good).then(|| format!("axis letters `{axes}`: expected three of A-H"));
        match prepare(text) {
            Ok(t) => {
                if let Reply::Error(e) = dmc.download(&t, false) {
                    load_error.get_or_insert(format!("download refused: {e}"));
                }
            }
            Err(e) => {
                load_error.get_or_insert(e);
            }
        }
        Emu {
            vars: BTreeMap::new(),
            arrays: BTreeMap::new(),
            pos: [0; 3],
            run: Run::default(),
            dmc,
            chain,
            load_error,
            partial: String::new(),
        }
    }

    pub fn set(&mut self, name: &str, v: f64) {
        self.vars.insert(name.into(), (v * ONE as f64).round() as i64);
    }

    pub fn get(&self, name: &str) -> Option<f64> {
        self.vars.get(name).map(|v| to_f(*v))
    }

    /// Run from a label until the program ends (`EN` outside a call, `AB`, the last line).
    /// An error no `#CMDERR` took is `Err` naming the line.
    pub fn exec(&mut self, label: &str) -> Result<(), String> {
        if let Some(e) = &self.load_error {
            return Err(e.clone());
        }
        std::mem::swap(&mut self.vars, &mut self.dmc.vars);
        std::mem::swap(&mut self.arrays, &mut self.dmc.arrays);
        for (k, &ax) in self.chain.iter().enumerate() {
            let a = &mut self.dmc.axes[ax];
            if !a.profiling() {
                let c = self.pos[k] >> 16;
                a.tp = c;
                a.rp = c as f64;
                a.target = c;
            }
        }
        let result = self.run_thread(label);
        for (k, &ax) in self.chain.iter().enumerate() {
            self.pos[k] = self.dmc.tp(ax) << 16;
        }
        std::mem::swap(&mut self.vars, &mut self.dmc.vars);
        std::mem::swap(&mut self.arrays, &mut self.dmc.arrays);
        let st = self.dmc.stats();
        self.run.waits_ms = st.waits_ms;
        self.run.inputs_waited = st.inputs_waited;
        self.run.outputs_set = st.outputs_set;
        self.run.moves = self.dmc.moves();
        result
    }

    fn run_thread(&mut self, label: &str) -> Result<(), String> {
        let seen = self.dmc.last_program_error().cloned();
        self.dmc.start(label, None).map_err(|e: DmcError| e.detail)?;
        let mut steps = 0usize;
        let mut settled_now = false;
        loop {
            let step = self.dmc.step_thread();
            self.collect();
            match step {
                Step::Idle => break,
                Step::Ran => {
                    settled_now = false;
                    steps += 1;
                    if steps > MAX_STEPS {
                        self.dmc.host_command(0, "HX");
                        return Err(format!("runaway program at line {}", self.dmc.program_line().unwrap_or(0)));
                    }
                }
                Step::Blocked | Step::Busy => {
                    if let Some((input, high)) = self.dmc.waiting_for_input() {
                        self.dmc.set_input(input, high);
                        continue;
                    }
                    match self.dmc.next_event() {
                        Some(t) => self.dmc.jump_to(t),
                        // What is due now first (a move of no length ends where it starts).
                        None if !settled_now => {
                            settled_now = true;
                            let now = self.dmc.now_ms();
                            self.dmc.jump_to(now);
                        }
                        None => {
                            let at = self.dmc.program_line().unwrap_or(0);
                            self.dmc.host_command(0, "HX");
                            return Err(format!("the program waits forever at line {at}"));
                        }
                    }
                }
            }
        }
        match self.dmc.last_program_error() {
            Some(e) if Some(e) != seen.as_ref() => {
                let msg = format!("line {} `{}`: {}", e.line, e.text, e.error.detail);
                if e.handled {
                    self.run.errors.push(msg);
                    Ok(())
                } else {
                    Err(msg)
                }
            }
            _ => Ok(()),
        }
    }

    /// Unsolicited output into lines; a host that answers `PRR WAIT` at once.
    fn collect(&mut self) {
        for u in self.dmc.take_unsolicited() {
            self.partial += &u.text;
            while let Some(end) = self.partial.find("\r\n") {
                let line: String = self.partial[..end].to_string();
                self.partial.drain(..end + 2);
                if line.starts_with("PRR WAIT") {
                    self.dmc.vars.insert("HOSTGO".into(), ONE);
                }
                self.run.output.push(line);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn exact(_: usize, _: usize, c: i64) -> i64 {
        c
    }

    #[test]
    fn trippoints_complete_at_once_and_are_counted() {
        let text = "REM a comment the software strips\n#A\nSH ABC\nPA 100,200,300\nBG ABC\nMC ABC\nWT 250\n\
                    SB 2\nAI 3\nAI -3\nCB 2\nMG \"AT \",_TPA{F5.0},\" \",_TPB{F5.0},\" \",_TPC{F5.0}\nEN\n";
        let mut e = Emu::new(text, "ABC", |m, k, c| c + (m + k) as i64);
        e.exec("A").unwrap();
        assert_eq!(e.run.output, ["AT 00101 00202 00303"]);
        assert_eq!((e.run.moves, e.run.waits_ms, e.run.inputs_waited, e.run.outputs_set), (1, 250, 2, 2));
        assert_eq!(e.pos, [101 << 16, 202 << 16, 303 << 16]);
    }

    #[test]
    fn errors_name_the_line_and_cmderr_takes_them() {
        let mut e = Emu::new("#T\nA=40000*60000\nEN\n", "ABC", exact);
        assert!(e.exec("T").unwrap_err().contains("range"));
        let text = "#T\nA=40000*60000\nMG \"after\"\nEN\n#CMDERR\nMG \"CMDERR \",_TC{F3.0}\nEN\n";
        let mut e = Emu::new(text, "ABC", exact);
        e.exec("T").unwrap();
        assert_eq!(e.run.output, ["CMDERR 006", "after"], "EN returns after the failing line");
        assert_eq!(e.run.errors.len(), 1);
        assert!(Emu::new("#T\nEN\n", "ABC", exact).exec("X").unwrap_err().contains("no label #X"));
        let mut e = Emu::new("#T\nAI 20\nEN\n", "ABC", exact);
        assert!(e.exec("T").is_err(), "input 20 is not on the controller");
        let mut e = Emu::new("#T\n#L\nJP #L\n", "ABC", exact);
        assert!(e.exec("T").unwrap_err().contains("runaway"));
    }

    #[test]
    fn the_download_is_checked_as_the_controller_would() {
        let long = format!("#T\nMG \"{}\"\nEN\n", "x".repeat(78));
        assert!(Emu::new(&long, "ABC", exact).exec("T").unwrap_err().contains("60"));
        assert!(Emu::new("#T\nEN\n#T\nEN\n", "ABC", exact).exec("T").unwrap_err().contains("61"));
        assert_eq!(prepare("REM x\n  #A\n\nSH;\n").unwrap(), "#A\r'\rSH\r");
    }

    #[test]
    fn other_axes_and_host_waits() {
        let text = "#G\nPAE=10\nPAF=20\nPAG=30\nBG EFG\nMC EFG\nHOSTGO=0\nMG \"PRR WAIT 1\"\n#W\nJP #W,HOSTGO=0\n\
                    MG _TPE{F3.0},_TPF{F3.0},_TPG{F3.0}\nEN\n";
        let mut e = Emu::new(text, "EFG", exact);
        e.exec("G").unwrap();
        assert_eq!(e.run.output, ["PRR WAIT 1", "010020030"]);
    }
}
