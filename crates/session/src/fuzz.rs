//! Every reader on arbitrary input: mutations of valid files and random bytes fed to the
//! readers the commands use, and what the commands do next with what they read (the
//! assistant derivation and its prior, the unit check, the plan join, the session's replay).
//! No input may panic, and a refusal must say where the input is wrong (a line, byte, column,
//! field or version). `prrcal soak fuzz` runs a million inputs in a release build; the tests
//! run a bounded share.

use crate::export::params_file::{params_csv, parse_params_csv, parse_stage_ron};
use crate::files::FileError;
use crate::identify::{AssistPrior, Correlations};
use crate::measure::assist::{AssistInput, AssistOptions, assist};
use crate::measure::grid_csv::parse_grid_csv;
use crate::measure::grid_csv::points::{join_plan, parse_grid_points, parse_plan};
use crate::measure::rounds::parse_angle_rounds;
use crate::measure::tracker_csv::scale::check_scale;
use crate::measure::tracker_csv::{parse_joints_csv, parse_tracker_csv};
use crate::model::Params;
use crate::{Session, parse_session, session_ron, soak};
use std::collections::BTreeMap;
use std::path::Path;

/// Tokens the RON and CSV readers treat specially.
pub const TOKENS: &[&str] = &[
    "(",
    ")",
    "[",
    "]",
    ",",
    ":",
    "\"",
    "\n",
    "NaN",
    "inf",
    "-inf",
    "-",
    "1e999",
    "0x1F",
    "version: 9",
    "version: 1",
    "None",
    "Some(",
    "#",
    "\\",
    "//",
    "/*",
    "r#\"",
    "\u{feff}",
    "\u{0}",
    "é",
    "-0.0",
    "18446744073709551616",
    "*",
    ";",
    "\t",
    " ",
    "Units: Inches",
    "W_CSO",
    "X_L*",
    "1,234.5",
    "::",
    "'",
    "SP",
];

/// One edit of a file's bytes.
#[derive(Debug, Clone)]
pub enum Edit {
    Flip(usize, u8),
    Delete(usize, usize),
    Insert(usize, usize),
    Truncate(usize),
    Duplicate(usize, usize),
}

/// `base` with `edits` applied (positions wrap around the length).
pub fn mutate(base: &[u8], edits: &[Edit]) -> Vec<u8> {
    let mut b = base.to_vec();
    for e in edits {
        let len = b.len().max(1);
        match *e {
            Edit::Flip(i, v) if !b.is_empty() => b[i % len] = v,
            Edit::Delete(i, n) if !b.is_empty() => {
                let s = i % len;
                b.drain(s..(s + n).min(b.len()));
            }
            Edit::Insert(i, t) => {
                let s = i % (b.len() + 1);
                b.splice(s..s, TOKENS[t % TOKENS.len()].bytes());
            }
            Edit::Truncate(i) => b.truncate(i % len),
            Edit::Duplicate(i, n) if !b.is_empty() => {
                let s = i % len;
                let chunk: Vec<u8> = b[s..(s + n).min(b.len())].to_vec();
                b.splice(s..s, chunk);
            }
            _ => {}
        }
    }
    b
}

/// A valid session with every kind of capture.
pub fn valid_session_text() -> String {
    let mut s = soak::start();
    for seq in 1..=24 {
        soak::record(&mut s, seq);
    }
    s.choices.method = Some(crate::identify::Method::Fused);
    s.notes = "bench 2, \"quoted\" note".into();
    session_ron(&s)
}

/// The kinds of file the readers take, each with valid files to mutate.
pub fn bases() -> Vec<(&'static str, Vec<u8>)> {
    let planar = "label,x_mm,y_mm\nW_cso,0,0\nW_csx,20,0.001\nW_csy,0.002,20\nP,1,2\n";
    let sa = "// SA version\n// Units: Millimeters\n// Collection Group Target X Y Z\nA R1 W_cso 10 20 30\nA R1 W_csx 30 20 30\n\
              A R1 W_csy 10 40 30\nA R1 X_L 1 2 30\nA R1 X_R 9 2 30\nA R2 W_cso* 10 20 30.01\nA R1 P 5 5 30\nA R1 C1 1 1 30\n";
    let joints = "q1_mm,q2_mm,q3_mm\n126.224,126.224,126.224\n126.3,126.1,126.2\n";
    let grid = "target_x_mm,target_y_mm,target_theta_deg,q1_mm,q2_mm,q3_mm,meas_x_mm,meas_y_mm,meas_theta_deg\n\
                0,0,60,126.224,126.224,126.224,0.001,-0.002,60.0001\n2.5,0,60,124.1,128.3,126.2,2.501,0.001,59.9999\n";
    let points = "move,label,x,y,z\n1,P,0,0,0\n1,C1,-24.2,-14,0\n1,C2,24.2,-14,0\n2,P,2.5,0,0\n2,C1,-21.7,-14,0\n";
    let plan = "target_x_mm,target_y_mm,target_theta_deg,q1_mm,q2_mm,q3_mm\n0,0,60,126.224,126.224,126.224\n\
                2.5,0,60,124.1,128.3,126.2\n";
    let log = "PRR BEGIN 2\nPRR T 1 2524480 2524480 2524480\nPRR T 2 2482000 2566000 2524000\nPRR END\n";
    vec![
        ("session", valid_session_text().into_bytes()),
        // A real calibration the workbench can resume (stopped mid-grid).
        ("session", include_bytes!("../../../sessions/fig5-seed2-interrupted.ron").to_vec()),
        ("stage", include_bytes!("../../../fixtures/nominal.ron").to_vec()),
        ("params", params_csv(&Params::nominal()).into_bytes()),
        ("tracker", include_bytes!("../../../fixtures/paper/table5.csv").to_vec()),
        ("tracker", planar.as_bytes().to_vec()),
        ("tracker", sa.as_bytes().to_vec()),
        ("joints", joints.as_bytes().to_vec()),
        ("rounds", include_bytes!("../../../fixtures/paper/table7_rounds.csv").to_vec()),
        ("grid", grid.as_bytes().to_vec()),
        ("points", points.as_bytes().to_vec()),
        ("plan", plan.as_bytes().to_vec()),
        ("log", log.as_bytes().to_vec()),
    ]
}

/// What one input did.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Read (and what follows ran); for a session, it is returned.
    Loaded(Option<Box<Session>>),
    /// Refused by the reader, with the message.
    Refused(String),
    /// Read, then refused by what the commands do next (the assistant derivation, the
    /// replay), with the message as the command gives it (naming the file).
    RefusedLater(String),
}

/// Does a refusal say where the input is wrong?
pub fn positioned(msg: &str) -> bool {
    [", line ", ", byte ", "column", "field `", "schema version"].iter().any(|p| msg.contains(p))
}

fn text_of<'a>(p: &Path, bytes: &'a [u8]) -> Result<&'a str, String> {
    std::str::from_utf8(bytes).map_err(|e| FileError::not_utf8(p, bytes, e).to_string())
}

/// Read `bytes` as a file of `kind` the way the commands do, and do with it what they do
/// next (a tracker file's assistant derivation, unit check and prior; a session's replay).
/// A refusal names the file (it starts with the path).
pub fn read_any(kind: &str, bytes: &[u8]) -> Outcome {
    let p = Path::new(if kind == "session" || kind == "stage" { "f.ron" } else { "f.csv" });
    let text = match text_of(p, bytes) {
        Ok(t) => t,
        Err(e) => return Outcome::Refused(e),
    };
    let nominal = Params::nominal();
    let refused = |e: &dyn std::fmt::Display| Outcome::Refused(e.to_string());
    match kind {
        "session" => read_session(p, text),
        "stage" => match parse_stage_ron(p, text).and_then(|sf| sf.params(p)) {
            Ok(_) => Outcome::Loaded(None),
            Err(e) => refused(&e),
        },
        "params" => match parse_params_csv(p, text, &nominal) {
            Ok(_) => Outcome::Loaded(None),
            Err(e) => refused(&e),
        },
        "tracker" => read_tracker(p, text, &nominal),
        "joints" => match parse_joints_csv(p, text) {
            Ok(_) => Outcome::Loaded(None),
            Err(e) => refused(&e),
        },
        "rounds" => match parse_angle_rounds(p, text) {
            Ok(r) => {
                let _ = r.stats();
                Outcome::Loaded(None)
            }
            Err(e) => refused(&e),
        },
        "grid" => match parse_grid_csv(p, text, false) {
            Ok(_) => Outcome::Loaded(None),
            Err(e) => refused(&e),
        },
        "points" => read_points(p, text),
        "plan" => match parse_plan(p, text) {
            Ok(_) => Outcome::Loaded(None),
            Err(e) => refused(&e),
        },
        "log" => match crate::export::galil::log::parse_encoder_log(p, text) {
            Ok(_) => Outcome::Loaded(None),
            Err(e) => refused(&e),
        },
        other => Outcome::Refused(format!("f: no reader of kind `{other}`")),
    }
}

/// A session, and what `replay` does with it: a refusal names the capture or field.
fn read_session(p: &Path, text: &str) -> Outcome {
    match parse_session(p, text) {
        Ok(s) => {
            if let Err(e) = crate::derive::recompute(&s, None) {
                return Outcome::RefusedLater(format!("f.ron: {e}"));
            }
            Outcome::Loaded(Some(Box::new(s)))
        }
        Err(e) => Outcome::Refused(e.to_string()),
    }
}

/// A tracker file, its unit check, the assistant derivation and its prior (never a NaN).
fn read_tracker(p: &Path, text: &str, nominal: &Params) -> Outcome {
    let f = match parse_tracker_csv(p, text) {
        Ok(f) => f,
        Err(e) => return Outcome::Refused(e.to_string()),
    };
    if let Err(e) = check_scale(&f, p, 20.0, nominal) {
        return Outcome::Refused(e.to_string());
    }
    match assist(&AssistInput::from_file(&f, Vec::new()), &AssistOptions::default()) {
        Ok(r) => {
            for c in [Correlations::Kept, Correlations::Dropped] {
                let prior = AssistPrior::measured(&r.assist, c);
                assert!(prior.whitening.iter().all(|v| !v.is_nan()), "a NaN in the prior");
            }
            Outcome::Loaded(None)
        }
        // The CLI names the file before the derivation's reason.
        Err(e) => Outcome::RefusedLater(format!("f.csv: {e}")),
    }
}

/// A grid points file, joined to a small plan as `import --grid-points` does.
fn read_points(p: &Path, text: &str) -> Outcome {
    let g = match parse_grid_points(p, text) {
        Ok(g) => g,
        Err(e) => return Outcome::Refused(e.to_string()),
    };
    let plan = parse_plan(
        Path::new("plan.csv"),
        "target_x_mm,target_y_mm,target_theta_deg,q1_mm,q2_mm,q3_mm\n0,0,60,126,126,126\n2.5,0,60,124,128,126\n",
    )
    .expect("the plan reads");
    match join_plan(&g, p, &plan, Path::new("plan.csv")) {
        Ok(_) => Outcome::Loaded(None),
        Err(e) => Outcome::Refused(e.to_string()),
    }
}

/// The counts of a run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Counts {
    pub inputs: u64,
    pub loaded: u64,
    pub refused: u64,
    /// Read, then refused by the derivation or replay that follows.
    pub refused_later: u64,
    pub panics: u64,
    /// Refusals whose message says no line, byte, column, field or version.
    pub unpositioned: u64,
    /// Refusals whose message does not start with the file's name.
    pub unnamed: u64,
    /// Inputs per kind.
    pub by_kind: BTreeMap<String, u64>,
    /// One example per kind of failure (panic or unpositioned refusal), by the message's shape.
    pub examples: BTreeMap<String, (u64, String)>,
}

impl Counts {
    /// Nothing that must not happen happened.
    pub fn clean(&self) -> bool {
        self.panics == 0 && self.unpositioned == 0 && self.unnamed == 0
    }
}

/// Feed `inputs` inputs (seeded: the same run every time) to every reader in turn; each
/// loaded session goes to `on_session` too (the binary opens it in the workbench). Panics are
/// caught and counted (the panic hook is silenced meanwhile).
pub fn run(inputs: u64, seed: u64, mut on_session: impl FnMut(&Session, &[u8])) -> Counts {
    let bases = bases();
    let mut state = seed | 1;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let mut c = Counts::default();
    let note = |c: &mut Counts, msg: String| {
        let shape: String = msg.chars().filter(|ch| !ch.is_ascii_digit()).take(90).collect();
        c.examples.entry(shape).or_insert((0, msg)).0 += 1;
    };
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    for i in 0..inputs {
        let (kind, base) = &bases[(i % bases.len() as u64) as usize];
        let bytes = if next() % 10 == 0 {
            (0..next() % 300).map(|_| next() as u8).collect::<Vec<u8>>()
        } else {
            let edits: Vec<Edit> = (0..1 + next() % 5)
                .map(|_| match next() % 5 {
                    0 => Edit::Flip(next() as usize, next() as u8),
                    1 => Edit::Delete(next() as usize, 1 + (next() % 40) as usize),
                    2 => Edit::Insert(next() as usize, (next() % TOKENS.len() as u64) as usize),
                    3 => Edit::Truncate(next() as usize),
                    _ => Edit::Duplicate(next() as usize, 1 + (next() % 200) as usize),
                })
                .collect();
            mutate(base, &edits)
        };
        c.inputs += 1;
        *c.by_kind.entry(kind.to_string()).or_insert(0) += 1;
        match std::panic::catch_unwind(|| read_any(kind, &bytes)) {
            Err(p) => {
                c.panics += 1;
                let why = p
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| p.downcast_ref::<String>().cloned())
                    .unwrap_or_default();
                note(&mut c, format!("PANIC in {kind} ({why}): {:?}", String::from_utf8_lossy(&bytes)));
            }
            Ok(Outcome::Loaded(s)) => {
                c.loaded += 1;
                if let Some(s) = s {
                    on_session(&s, &bytes);
                }
            }
            Ok(Outcome::RefusedLater(msg)) => {
                c.refused_later += 1;
                if !msg.starts_with("f.") {
                    c.unnamed += 1;
                    note(&mut c, format!("{kind}, no file named: {msg}"));
                }
            }
            Ok(Outcome::Refused(msg)) => {
                c.refused += 1;
                if !msg.starts_with("f.") {
                    c.unnamed += 1;
                    note(&mut c, format!("{kind}, no file named: {msg}"));
                } else if !positioned(&msg) {
                    c.unpositioned += 1;
                    note(&mut c, format!("{kind}: {msg}"));
                }
            }
        }
    }
    std::panic::set_hook(hook);
    c
}

impl std::fmt::Display for Counts {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let kinds: Vec<String> = self.by_kind.iter().map(|(k, n)| format!("{k} {n}")).collect();
        writeln!(
            f,
            "reader fuzz: {} inputs ({}), {} loaded, {} refused by the reader, {} read and refused by the derivation \
             or replay after it; {} panics, {} reader refusals without a position, {} naming no file",
            self.inputs,
            kinds.join(", "),
            self.loaded,
            self.refused,
            self.refused_later,
            self.panics,
            self.unpositioned,
            self.unnamed
        )?;
        for (n, e) in self.examples.values() {
            writeln!(f, "  {n} x {e}")?;
        }
        Ok(())
    }
}
