//! The encoder log a grid program prints (what the controller's message port receives,
//! saved by the terminal or the host): `PRR T n a b c` after each settled move, target
//! `n` of the plan (1-based) and the encoder positions of the three axes in counts; framed
//! by `PRR BEGIN N` and `PRR END N`; `PRR ERR ...` when a handler stopped the run, followed
//! by `PRR HALT n` (the target it stopped at) as the program ends. Any other
//! line (the controller's `:` prompts, other messages) is ignored, so a whole terminal
//! capture can be given as it is. Numbers are read as the controller formats them
//! (`{F10.0}`: leading zeros, a sign, a trailing `.` or decimals).

use crate::files::FileError;
use crate::measure::GridObservation;
use crate::model::Joints;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// One logged target.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Reading {
    /// 1-based line of the log.
    pub line: usize,
    /// Encoder positions of chains 1, 2, 3 (counts).
    pub counts: [i64; 3],
}

/// A read encoder log.
#[derive(Debug, Clone, PartialEq)]
pub struct EncoderLog {
    pub path: PathBuf,
    /// By target number (1-based).
    pub readings: BTreeMap<usize, Reading>,
    /// Targets the program announced (`PRR BEGIN N`).
    pub begin: Option<usize>,
    /// The run's end (`PRR END N`) was logged.
    pub ended: bool,
    /// `PRR ERR ...` lines: (line, text).
    pub errors: Vec<(usize, String)>,
}

/// A count as the controller prints it: an integer, possibly with leading zeros, a sign, a
/// trailing `.` or a zero fraction.
fn parse_count(t: &str) -> Option<i64> {
    let v: f64 = t.parse().ok()?;
    (v.is_finite() && v.fract() == 0.0 && v.abs() < 2_147_483_648.0).then_some(v as i64)
}

/// Parse a log. Errors name the file, the line and what was expected.
pub fn parse_encoder_log(path: &Path, text: &str) -> Result<EncoderLog, FileError> {
    let mut log = EncoderLog {
        path: path.to_path_buf(),
        readings: BTreeMap::new(),
        begin: None,
        ended: false,
        errors: Vec::new(),
    };
    let mut problems = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        // The controller's prompt (`:`) may precede a message on the same line.
        let t = raw.trim().trim_start_matches(':').trim();
        let Some(rest) = t.strip_prefix("PRR ") else { continue };
        let tok: Vec<&str> = rest.split_whitespace().collect();
        match tok.first().copied() {
            Some("T") => {
                let field_of = ["target", "encoder 1", "encoder 2", "encoder 3"];
                if tok.len() != 5 {
                    problems.push(FileError::bad(
                        path,
                        Some(line),
                        None,
                        format!("`{t}`: expected PRR T n a b c (target and three encoder counts)"),
                    ));
                    continue;
                }
                let v: Vec<Option<i64>> = tok[1..].iter().map(|s| parse_count(s)).collect();
                if let Some(k) = v.iter().position(Option::is_none) {
                    problems.push(FileError::bad(
                        path,
                        Some(line),
                        Some(field_of[k]),
                        format!("`{}` is not a whole number of counts", tok[k + 1]),
                    ));
                    continue;
                }
                let n = v[0].unwrap_or(0);
                if n < 1 {
                    problems.push(FileError::bad(path, Some(line), Some("target"), format!("{n}: expected 1 or more")));
                    continue;
                }
                let counts = [v[1].unwrap_or(0), v[2].unwrap_or(0), v[3].unwrap_or(0)];
                if let Some(first) = log.readings.insert(n as usize, Reading { line, counts }) {
                    problems.push(FileError::bad(
                        path,
                        Some(line),
                        Some("target"),
                        format!("target {n} logged again (first on line {}); keep one run per log", first.line),
                    ));
                }
            }
            Some("BEGIN") => log.begin = tok.get(1).and_then(|s| parse_count(s)).map(|v| v.max(0) as usize),
            Some("END") => log.ended = true,
            Some("ERR") => log.errors.push((line, t.to_string())),
            // A halt without its handler's report (a capture cut short) still stops the run.
            Some("HALT") if log.errors.is_empty() => log.errors.push((line, t.to_string())),
            Some("HALT") => {}
            _ => {}
        }
    }
    match problems.len() {
        0 => Ok(log),
        1 => Err(problems.remove(0)),
        _ => Err(FileError::Many(problems)),
    }
}

/// Read a log file.
pub fn read_encoder_log(path: &Path) -> Result<EncoderLog, FileError> {
    parse_encoder_log(path, &crate::files::read_text(path)?)
}

impl EncoderLog {
    /// The joints (mm) logged for target `n` (1-based).
    pub fn joints(&self, n: usize, counts_per_mm: f64) -> Option<Joints> {
        self.readings.get(&n).map(|r| Joints(r.counts.map(|c| c as f64 / counts_per_mm)))
    }

    fn bad(&self, line: Option<usize>, msg: String) -> FileError {
        FileError::bad(&self.path, line, None, msg)
    }

    /// The grid moves with the joints the encoders read: move `k` of `moves` (in file order)
    /// is target `k + 1` of the log. Refused: a run a handler stopped, a log whose targets do
    /// not match the moves one to one, or a reading farther than `tol_mm` from the commanded
    /// joint (the log and the moves are not of the same run or order). With `partial`,
    /// moves the log lacks are dropped and listed instead of refused.
    pub fn apply(
        &self,
        moves: &[GridObservation],
        counts_per_mm: f64,
        tol_mm: f64,
        partial: bool,
    ) -> Result<(Vec<GridObservation>, Vec<String>), FileError> {
        let mut notes = Vec::new();
        if let Some((line, text)) = self.errors.first() {
            let e = self.bad(Some(*line), format!("the run was stopped: `{text}`"));
            if !partial {
                return Err(self.bad(
                    Some(*line),
                    format!(
                        "the run was stopped: `{text}`; rerun, or give --skip-bad-rows to import the targets before it"
                    ),
                ));
            }
            notes.push(e.to_string());
        }
        self.apply_readings(moves, counts_per_mm, tol_mm, partial, notes)
    }

    fn apply_readings(
        &self,
        moves: &[GridObservation],
        counts_per_mm: f64,
        tol_mm: f64,
        partial: bool,
        mut notes: Vec<String>,
    ) -> Result<(Vec<GridObservation>, Vec<String>), FileError> {
        if let Some((&n, r)) = self.readings.iter().find(|(n, _)| **n > moves.len()) {
            return Err(self.bad(
                Some(r.line),
                format!("target {n} logged, but only {} moves were given: not the same plan", moves.len()),
            ));
        }
        if let Some(b) = self.begin.filter(|b| *b != moves.len()) {
            return Err(
                self.bad(None, format!("the program announced {b} targets (PRR BEGIN), {} moves given", moves.len()))
            );
        }
        let mut out = Vec::with_capacity(moves.len());
        let mut missing = Vec::new();
        for (k, m) in moves.iter().enumerate() {
            let n = k + 1;
            let (Some(r), Some(q)) = (self.readings.get(&n), self.joints(n, counts_per_mm)) else {
                missing.push(n);
                continue;
            };
            if let Some(c) = (0..3).find(|&c| (q.0[c] - m.q.0[c]).abs() > tol_mm) {
                return Err(self.bad(
                    Some(r.line),
                    format!(
                        "target {n}: encoder {} reads {:.4} mm, the move commanded {:.4} mm (more than {tol_mm} mm \
                         apart): the log and the moves are not of the same run, or not in the same order",
                        c + 1,
                        q.0[c],
                        m.q.0[c]
                    ),
                ));
            }
            out.push(GridObservation { q, ..*m });
        }
        if !missing.is_empty() {
            let list = missing.iter().map(|n| n.to_string()).collect::<Vec<_>>().join(", ");
            let msg = format!("{} of {} targets not in the log: {list}", missing.len(), moves.len());
            if !partial {
                return Err(self.bad(None, format!("{msg}; give --skip-bad-rows to import without them")));
            }
            notes.push(format!("{}: {msg} (left out)", self.path.display()));
        }
        Ok((out, notes))
    }
}
