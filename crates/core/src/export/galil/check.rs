//! The rules a DMC program prrcal writes must obey, checked on the text: what a DMC-40x0
//! would reject or misread, and what the bench needs from the program.
//!
//! - every line at most 80 characters; at most 4,000 lines (the program memory);
//! - no `;` anywhere (a command separator to the controller, even inside a comment);
//! - comments as `REM` or `'` lines, never `NO` (whose text the controller parses);
//! - labels `#NAME` alone on their line, 1-7 characters, a letter first, then letters or
//!   digits, each defined once; every `JP`/`JS` target defined;
//! - variable and array names at most 8 characters, a letter first;
//! - commands in upper case outside strings; every string closed on its line;
//! - numeric literals with at most 4 decimals, below 2^31 in magnitude;
//! - `IF` and `ENDIF` balanced;
//! - `DM` arrays: at most 30, at most 24,000 elements in all (DMC-40x0); every `DM` after a
//!   `DA` in the same routine (a second plan must not find the first one's arrays);
//! - axis commands (`PA`, `SP`, `AC`, `DC`, `TW`, `ER`) in their `m=` form: a comma list maps
//!   to axes A, B, C, D whatever axes the chains are on;
//! - a program that moves (`BG`) has the four handlers `#POSERR`, `#LIMSWI`, `#MCTIME`,
//!   `#CMDERR`, each of which stops the axes (`ST`), turns the motors off (`MO`), reports
//!   (`MG`), never uses `AB` (no controlled deceleration, motors left servoed), and ends as
//!   the command reference says (`RE` for `#POSERR` and `#LIMSWI`, `EN` for `#MCTIME` and
//!   `#CMDERR`); every `MC` has a `TW` timeout set and is followed by the stop check
//!   ([`super::handlers::stop_check`]); it logs the encoders of the three axes (`MG` of
//!   `_TP`) outside the handlers;
//! - every variable a handler reads is assigned at the start of each routine a host starts
//!   (a label nothing jumps to), before anything can fail;
//! - `AI n` (wait for input n high) comes after `AI -n` (wait for it low): a level wait
//!   alone passes at once on a signal still high from the last target.

use super::handlers::{ENDINGS, stop_check};
use super::options::{DMC_LINE_CHARS, DMC40X0_ARRAY_ELEMENTS, DMC40X0_ARRAYS, DMC40X0_PROGRAM_LINES};
use std::collections::{HashMap, HashSet};

/// Longest label (characters after `#`).
pub const MAX_LABEL: usize = 7;
/// Longest variable or array name.
pub const MAX_NAME: usize = 8;

fn is_name(s: &str, max: usize) -> bool {
    let mut c = s.chars();
    c.next().is_some_and(|f| f.is_ascii_uppercase())
        && c.all(|ch| ch.is_ascii_uppercase() || ch.is_ascii_digit())
        && s.len() <= max
}

/// The line with every string's contents blanked (`"..."` -> `""`), or `None` when a
/// string is not closed.
fn without_strings(line: &str) -> Option<String> {
    let mut out = String::new();
    let mut inside = false;
    for ch in line.chars() {
        if ch == '"' {
            inside = !inside;
            out.push('"');
        } else if !inside {
            out.push(ch);
        }
    }
    (!inside).then_some(out)
}

/// Every rule the text breaks, one message each naming the line (empty: the program is fine).
pub fn check_program(text: &str) -> Vec<String> {
    let lines: Vec<&str> = text.lines().collect();
    let mut scan = Scan::default();
    if lines.len() > DMC40X0_PROGRAM_LINES {
        scan.bad.push(format!("{} lines: the program memory holds {DMC40X0_PROGRAM_LINES}", lines.len()));
    }
    for (i, raw) in lines.iter().enumerate() {
        scan.line(i + 1, raw);
    }
    scan.finish(&lines)
}

/// The line-by-line pass over a program: the problems found so far, the labels (name, line),
/// the jumps (line, target), the `IF` depth, the arrays dimensioned and their elements, and
/// the routine each line is under.
#[derive(Default)]
struct Scan {
    bad: Vec<String>,
    labels: HashMap<String, usize>,
    jumps: Vec<(usize, String)>,
    depth_if: i64,
    arrays: usize,
    elements: usize,
    handler_of_line: Vec<Option<String>>,
    current: Option<String>,
}

impl Scan {
    /// Line `n`: its length, `;`, `NO`; a comment passed over, a label taken, a statement
    /// checked.
    fn line(&mut self, n: usize, raw: &str) {
        let bad = &mut self.bad;
        let line = raw.trim_end_matches('\r');
        if line.chars().count() > DMC_LINE_CHARS {
            bad.push(format!("line {n}: {} characters, more than {DMC_LINE_CHARS}", line.chars().count()));
        }
        if line.contains(';') {
            bad.push(format!("line {n}: `;` (a command separator to the controller)"));
        }
        let t = line.trim();
        if t == "NO" || t.starts_with("NO ") {
            bad.push(format!("line {n}: `NO` comment; use REM"));
        }
        if t.starts_with("REM") || t.starts_with('\'') {
            self.handler_of_line.push(self.current.clone());
            return;
        }
        if let Some(name) = t.strip_prefix('#') {
            self.label(n, name);
            return;
        }
        self.handler_of_line.push(self.current.clone());
        let Some(code) = without_strings(t) else {
            self.bad.push(format!("line {n}: a string is not closed"));
            return;
        };
        self.statement(n, &code);
    }

    /// The label `#name` on line `n`: its form, defined once; the routine of the lines after.
    fn label(&mut self, n: usize, name: &str) {
        if !is_name(name, MAX_LABEL) {
            self.bad
                .push(format!("line {n}: label `#{name}`: expected 1-{MAX_LABEL} letters or digits, a letter first"));
        }
        if let Some(first) = self.labels.insert(name.to_string(), n) {
            self.bad.push(format!("line {n}: label #{name} defined again (first on line {first})"));
        }
        self.current = Some(name.to_string());
        self.handler_of_line.push(self.current.clone());
    }

    /// The statement of line `n` (strings blanked): case, jumps, `IF`/`ENDIF`, `DM`, the name
    /// assigned, its literals.
    fn statement(&mut self, n: usize, code: &str) {
        if code.chars().any(|c| c.is_ascii_lowercase()) {
            self.bad.push(format!("line {n}: lower case outside a string"));
        }
        for op in ["JP", "JS"] {
            if let Some(rest) = code.strip_prefix(op) {
                let target = rest.trim_start().strip_prefix('#').unwrap_or("");
                let name: String = target.chars().take_while(|c| c.is_ascii_alphanumeric()).collect();
                self.jumps.push((n, name));
            }
        }
        if code == "IF" || code.starts_with("IF ") || code.starts_with("IF(") {
            self.depth_if += 1;
        }
        if code == "ENDIF" {
            self.depth_if -= 1;
            if self.depth_if < 0 {
                self.bad.push(format!("line {n}: ENDIF without IF"));
            }
        }
        if let Some(rest) = code.strip_prefix("DM ") {
            self.dimensions(n, rest);
        }
        // Assignments `NAME=` and `NAME[..]=` at the start of the statement.
        let head: String = code.chars().take_while(|c| c.is_ascii_alphanumeric()).collect();
        let after = &code[head.len()..];
        if !head.is_empty() && (after.starts_with('=') || after.starts_with('[')) && !is_name(&head, MAX_NAME) {
            self.bad.push(format!("line {n}: name `{head}`: at most {MAX_NAME} characters, a letter first"));
        }
        self.bad.extend(literal_problems(code).into_iter().map(|m| format!("line {n}: {m}")));
    }

    /// The arrays of the `DM` on line `n` (`rest`, after `DM `): each name and size, counted.
    fn dimensions(&mut self, n: usize, rest: &str) {
        for a in rest.split(',') {
            let a = a.trim();
            let (name, size) = match a.split_once('[') {
                Some((nm, s)) => (nm, s.trim_end_matches(']').trim().parse::<usize>().ok()),
                None => (a, None),
            };
            if !is_name(name, MAX_NAME) {
                self.bad.push(format!("line {n}: array name `{name}`: at most {MAX_NAME} characters, a letter first"));
            }
            match size {
                Some(s) => {
                    self.arrays += 1;
                    self.elements += s;
                }
                None => self.bad.push(format!("line {n}: array `{a}` without a size")),
            }
        }
    }

    /// After the last line: the jumps' targets, `IF` balance, the arrays' memory, then the
    /// rules of the whole program (and of a program that moves). Every problem, in order.
    fn finish(self, lines: &[&str]) -> Vec<String> {
        let Scan { mut bad, labels, jumps, depth_if, arrays, elements, handler_of_line, .. } = self;
        let jumps_to: HashSet<String> = jumps.iter().map(|(_, t)| t.clone()).collect();
        for (n, target) in jumps {
            if !labels.contains_key(&target) {
                bad.push(format!("line {n}: jump to #{target}, which is not defined"));
            }
        }
        if depth_if > 0 {
            bad.push(format!("{depth_if} IF without ENDIF"));
        }
        if arrays > DMC40X0_ARRAYS || elements > DMC40X0_ARRAY_ELEMENTS {
            bad.push(format!(
                "{arrays} arrays of {elements} elements: a DMC-40x0 holds {DMC40X0_ARRAYS} arrays, \
                 {DMC40X0_ARRAY_ELEMENTS} elements"
            ));
        }
        let moves = lines.iter().any(|l| l.trim().starts_with("BG "));
        let stmts = statements(lines, &handler_of_line);
        bad.extend(axis_list_problems(&stmts));
        bad.extend(dm_without_da(&stmts));
        bad.extend(edge_problems(&stmts));
        if moves {
            bad.extend(handler_problems(&stmts));
            bad.extend(trippoint_problems(&stmts));
            bad.extend(entry_problems(&stmts, &labels, &jumps_to));
            // The log of the moves, not the report of an error handler.
            let logs = stmts
                .iter()
                .any(|s| !s.in_handler() && s.code.starts_with("MG ") && s.code.matches("_TP").count() >= 3);
            if !logs {
                bad.push("no MG of the three encoders (_TP) after the moves".into());
            }
        }
        bad
    }
}

/// Numeric literals of a statement (strings removed) that the controller cannot hold.
fn literal_problems(code: &str) -> Vec<String> {
    let mut out = Vec::new();
    let b = code.as_bytes();
    let mut i = 0;
    let mut seen = HashSet::new();
    while i < b.len() {
        let starts = b[i].is_ascii_digit() || (b[i] == b'.' && i + 1 < b.len() && b[i + 1].is_ascii_digit());
        // A digit inside a name (`QA2`, `_TPA`) or a format (`{F5.0}`) is not a literal.
        let in_word = i > 0 && (b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_' || b[i - 1] == b'.');
        let in_format = code[..i].rfind('{').is_some_and(|o| code[o..i].find('}').is_none());
        if starts && !in_word && !in_format {
            let j = i + b[i..].iter().take_while(|c| c.is_ascii_digit() || **c == b'.').count();
            let lit = &code[i..j];
            let decimals = lit.split_once('.').map_or(0, |(_, f)| f.len());
            if decimals > 4 && seen.insert(lit.to_string()) {
                out.push(format!("literal {lit} has {decimals} decimals; the controller reads 4"));
            }
            if lit.parse::<f64>().is_ok_and(|v| v >= 2_147_483_648.0) {
                out.push(format!("literal {lit} beyond +-2^31"));
            }
            i = j;
        } else {
            i += 1;
        }
    }
    out
}

/// The automatic subroutines a moving program handles.
const HANDLERS: [&str; 4] = ["POSERR", "LIMSWI", "MCTIME", "CMDERR"];

/// One statement: its line, the label it is under, its text (strings kept).
struct Stmt<'a> {
    line: usize,
    label: Option<&'a str>,
    code: &'a str,
}

impl Stmt<'_> {
    fn in_handler(&self) -> bool {
        self.label.is_some_and(|l| HANDLERS.contains(&l))
    }
}

/// The statements of the program (no comments, no labels), each with its routine.
fn statements<'a>(lines: &[&'a str], label_of: &'a [Option<String>]) -> Vec<Stmt<'a>> {
    lines
        .iter()
        .zip(label_of)
        .enumerate()
        .filter_map(|(i, (l, lab))| {
            let code = l.trim_end_matches('\r').trim();
            let skip = code.is_empty() || code.starts_with("REM") || code.starts_with('\'') || code.starts_with('#');
            (!skip).then_some(Stmt { line: i + 1, label: lab.as_deref(), code })
        })
        .collect()
}

/// The command of a statement (`PA` of `PA 1,2`, `PAA=1` or `PA`), or "" for an assignment
/// to a variable (`PAX1=2`, `MCOUNT=3`).
fn command(code: &str) -> &str {
    let b = code.as_bytes();
    let two = b.len() >= 2 && b[0].is_ascii_uppercase() && b[1].is_ascii_uppercase();
    let ok = two
        && match b.get(2) {
            None | Some(b' ') | Some(b'-') => true,
            Some(c) if c.is_ascii_digit() => true,
            Some(c) => (b'A'..=b'H').contains(c) && b.get(3) == Some(&b'='),
        };
    if ok { &code[..2] } else { "" }
}

fn axis_list_problems(stmts: &[Stmt]) -> Vec<String> {
    stmts
        .iter()
        .filter(|s| {
            ["PA", "SP", "AC", "DC", "TW", "ER"].contains(&command(s.code))
                && s.code.len() > 2
                && s.code[2..].starts_with(' ')
                && s.code.contains(',')
        })
        .map(|s| {
            format!(
                "line {}: `{}`: a comma list sets axes A, B, C, D in turn; write {}m= for each axis",
                s.line,
                s.code,
                command(s.code)
            )
        })
        .collect()
}

fn dm_without_da(stmts: &[Stmt]) -> Vec<String> {
    let mut freed: HashSet<Option<&str>> = HashSet::new();
    let mut out = Vec::new();
    for s in stmts {
        if s.code.starts_with("DA ") {
            freed.insert(s.label);
        }
        if s.code.starts_with("DM ") && !freed.contains(&s.label) {
            out.push(format!(
                "line {}: DM without a DA before it in #{}: a second plan would find the first one's arrays",
                s.line,
                s.label.unwrap_or("(top)")
            ));
        }
    }
    out
}

fn edge_problems(stmts: &[Stmt]) -> Vec<String> {
    let mut out = Vec::new();
    for (k, s) in stmts.iter().enumerate() {
        let Some(n) = s.code.strip_prefix("AI ").map(str::trim).filter(|n| !n.starts_with('-')) else { continue };
        let low = format!("AI -{n}");
        let seen = stmts[k.saturating_sub(3)..k].iter().any(|p| p.code == low && p.label == s.label);
        if !seen {
            out.push(format!(
                "line {}: `AI {n}` waits for a level: a signal still high passes at once; wait for `{low}` first",
                s.line
            ));
        }
    }
    out
}

fn handler_problems(stmts: &[Stmt]) -> Vec<String> {
    let mut out = Vec::new();
    for (name, end) in ENDINGS {
        let body: Vec<&Stmt> = stmts.iter().filter(|s| s.label == Some(name)).collect();
        if body.is_empty() {
            out.push(format!("no #{name} handler"));
            continue;
        }
        let has = |c: &str| body.iter().any(|s| command(s.code) == c);
        if !(has("ST") && has("MO") && has("MG")) {
            out.push(format!("#{name} does not stop the axes (ST), turn the motors off (MO) and report (MG)"));
        }
        if let Some(s) = body.iter().find(|s| command(s.code) == "AB") {
            out.push(format!(
                "line {}: AB in #{name} aborts without a controlled deceleration and leaves the motors servoed",
                s.line
            ));
        }
        let last = body.last().map(|s| s.code).unwrap_or("");
        if command(last) != end || !(last.len() == 2 || last[2..].trim().parse::<u8>().is_ok()) {
            let other = if end == "RE" { "EN" } else { "RE" };
            out.push(format!("#{name} ends with `{last}`; the command reference says {end} (not {other})"));
        }
    }
    out
}

fn trippoint_problems(stmts: &[Stmt]) -> Vec<String> {
    let mut out = Vec::new();
    let tw = stmts.iter().any(|s| s.code.starts_with("TW"));
    let check = stop_check();
    for (k, s) in stmts.iter().enumerate() {
        if command(s.code) != "MC" {
            continue;
        }
        if !tw {
            out.push(format!(
                "line {}: MC without a TW timeout: an axis that never settles blocks the program",
                s.line
            ));
        }
        if stmts.get(k + 1).is_none_or(|n| n.code != check) {
            out.push(format!("line {}: MC not followed by `{check}`: a handler's stop would go unheeded", s.line));
        }
    }
    out
}

/// Variables (not operands) a handler reads, each assigned at the start of every routine a
/// host starts: a label no `JP`/`JS` names and no handler.
fn entry_problems(stmts: &[Stmt], labels: &HashMap<String, usize>, jumped: &HashSet<String>) -> Vec<String> {
    // The handlers' reports: the names in their MG arguments, strings and formats left out.
    let mut read: Vec<String> = Vec::new();
    for s in stmts.iter().filter(|s| s.in_handler() && command(s.code) == "MG") {
        let Some(code) = without_strings(&s.code[2..]) else { continue };
        let mut depth = 0;
        let mut word = String::new();
        for c in code.chars().chain(std::iter::once(' ')) {
            match c {
                '{' => depth += 1,
                '}' => depth -= 1,
                _ => {}
            }
            if depth == 0 && (c.is_ascii_alphanumeric() || c == '_' || c == '@') {
                word.push(c);
                continue;
            }
            let is_var = word.chars().next().is_some_and(|f| f.is_ascii_uppercase()) && c != '[';
            if is_var && !read.contains(&word) {
                read.push(word.clone());
            }
            word.clear();
        }
    }
    let mut entries: Vec<(&String, &usize)> =
        labels.iter().filter(|(l, _)| !jumped.contains(*l) && !HANDLERS.contains(&l.as_str())).collect();
    entries.sort_by_key(|(_, n)| **n);
    let mut out = Vec::new();
    for (label, _) in entries {
        let head: Vec<&str> =
            stmts.iter().filter(|s| s.label == Some(label.as_str())).take(3).map(|s| s.code).collect();
        for v in &read {
            if !head.iter().any(|c| c.strip_prefix(v.as_str()).is_some_and(|r| r.starts_with('='))) {
                out.push(format!(
                    "#{label} does not assign {v} first, and a handler reads it: a fault before it would report garbage"
                ));
            }
        }
    }
    out
}
