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
//! - `DM` arrays: at most 30, at most 24,000 elements in all (DMC-40x0);
//! - a program that moves (`BG`) has `#POSERR` and `#LIMSWI` handlers that stop the axes
//!   (`ST`) and report (`MG`), and logs the encoders of the three axes (`MG` of `_TP`)
//!   outside those handlers.

use super::{DMC_LINE_CHARS, DMC40X0_ARRAY_ELEMENTS, DMC40X0_ARRAYS, DMC40X0_PROGRAM_LINES};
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
    let mut bad = Vec::new();
    let lines: Vec<&str> = text.lines().collect();
    if lines.len() > DMC40X0_PROGRAM_LINES {
        bad.push(format!("{} lines: the program memory holds {DMC40X0_PROGRAM_LINES}", lines.len()));
    }
    let mut labels: HashMap<String, usize> = HashMap::new();
    let mut jumps: Vec<(usize, String)> = Vec::new();
    let mut depth_if = 0i64;
    let (mut arrays, mut elements) = (0usize, 0usize);
    let mut handler_of_line: Vec<Option<String>> = Vec::new();
    let mut current: Option<String> = None;
    for (i, raw) in lines.iter().enumerate() {
        let n = i + 1;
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
            handler_of_line.push(current.clone());
            continue;
        }
        if let Some(name) = t.strip_prefix('#') {
            if !is_name(name, MAX_LABEL) {
                bad.push(format!(
                    "line {n}: label `#{name}`: expected 1-{MAX_LABEL} letters or digits, a letter first"
                ));
            }
            if let Some(first) = labels.insert(name.to_string(), n) {
                bad.push(format!("line {n}: label #{name} defined again (first on line {first})"));
            }
            current = Some(name.to_string());
            handler_of_line.push(current.clone());
            continue;
        }
        handler_of_line.push(current.clone());
        let Some(code) = without_strings(t) else {
            bad.push(format!("line {n}: a string is not closed"));
            continue;
        };
        if code.chars().any(|c| c.is_ascii_lowercase()) {
            bad.push(format!("line {n}: lower case outside a string"));
        }
        for op in ["JP", "JS"] {
            if let Some(rest) = code.strip_prefix(op) {
                let target = rest.trim_start().strip_prefix('#').unwrap_or("");
                let name: String = target.chars().take_while(|c| c.is_ascii_alphanumeric()).collect();
                jumps.push((n, name));
            }
        }
        if code == "IF" || code.starts_with("IF ") || code.starts_with("IF(") {
            depth_if += 1;
        }
        if code == "ENDIF" {
            depth_if -= 1;
            if depth_if < 0 {
                bad.push(format!("line {n}: ENDIF without IF"));
            }
        }
        if let Some(rest) = code.strip_prefix("DM ") {
            for a in rest.split(',') {
                let a = a.trim();
                let (name, size) = match a.split_once('[') {
                    Some((nm, s)) => (nm, s.trim_end_matches(']').trim().parse::<usize>().ok()),
                    None => (a, None),
                };
                if !is_name(name, MAX_NAME) {
                    bad.push(format!("line {n}: array name `{name}`: at most {MAX_NAME} characters, a letter first"));
                }
                match size {
                    Some(s) => {
                        arrays += 1;
                        elements += s;
                    }
                    None => bad.push(format!("line {n}: array `{a}` without a size")),
                }
            }
        }
        // Assignments `NAME=` and `NAME[..]=` at the start of the statement.
        let head: String = code.chars().take_while(|c| c.is_ascii_alphanumeric()).collect();
        let after = &code[head.len()..];
        if !head.is_empty() && (after.starts_with('=') || after.starts_with('[')) && !is_name(&head, MAX_NAME) {
            bad.push(format!("line {n}: name `{head}`: at most {MAX_NAME} characters, a letter first"));
        }
        bad.extend(literal_problems(&code).into_iter().map(|m| format!("line {n}: {m}")));
    }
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
    if moves {
        for h in ["POSERR", "LIMSWI"] {
            let body: Vec<&str> = lines
                .iter()
                .zip(&handler_of_line)
                .filter(|(_, c)| c.as_deref() == Some(h))
                .map(|(l, _)| l.trim())
                .collect();
            if body.is_empty() {
                bad.push(format!("no #{h} handler"));
            } else if !body.iter().any(|l| l.starts_with("ST ")) || !body.iter().any(|l| l.starts_with("MG ")) {
                bad.push(format!("#{h} does not stop the axes (ST) and report (MG)"));
            }
        }
        // The log of the moves, not the report of an error handler.
        let logs = lines.iter().zip(&handler_of_line).any(|(l, h)| {
            let l = l.trim();
            let in_handler = h.as_deref().is_some_and(|h| ["POSERR", "LIMSWI", "CMDERR"].contains(&h));
            !in_handler && l.starts_with("MG ") && l.matches("_TP").count() >= 3
        });
        if !logs {
            bad.push("no MG of the three encoders (_TP) after the moves".into());
        }
    }
    bad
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
