//! Program memory: what `DL` stores, split into lines, statements and labels.
//!
//! Command reference (`read_file` id 53751207785), DL, labels and `;`: "Instructions in the
//! file will be accepted as a data stream without linenumbers. The file is terminated using
//! <control> Z, <control> Q, <control> D, or \"; labels are 1-7 characters, "Numbers can not
//! be the first character", "A label can only be defined at the beginning of a new line",
//! "There is a maximum of 510 labels available"; "The semicolon operator allows multiple
//! Galil commands to exist on a single line". TC 60 is "Download error - line too long or too
//! many lines", TC 61 "Duplicate or bad label", TC 62 "Too many labels".
//!
//! Where the documents are silent (stated, conservative): CR, LF and CR LF all end a line; a
//! line longer than the line width or a program longer than the memory is refused whole
//! (code 60, nothing loaded); a duplicate or malformed label is refused at download (code
//! 61) rather than when jumped to, so two programs pasted together that both define
//! `#POSERR` never load; a statement starting `'`, `NO` or `REM` runs to the end of its line
//! (a comment may hold `;`).

use crate::bench::galil::codes::{self, DmcError};
use std::collections::HashMap;

/// Program memory limits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ProgramLimits {
    pub lines: usize,
    pub line_chars: usize,
    pub labels: usize,
}

impl ProgramLimits {
    /// A DMC-40x0: 4,000 lines of 80 characters (DL/XQ line numbers 0-3,999 on firmware 1.2a
    /// and later; the DMC-40x0 user manual's memory specification), 510 labels.
    pub const DMC40X0: ProgramLimits = ProgramLimits { lines: 4000, line_chars: 80, labels: 510 };
}

/// One program line and its statements.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Line {
    pub text: String,
    pub stmts: Vec<String>,
}

/// The program in memory.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Program {
    lines: Vec<Line>,
    labels: HashMap<String, usize>,
}

/// A label name as the reference allows it: 1-7 letters and digits, a letter first.
pub fn valid_label(name: &str) -> bool {
    (1..=7).contains(&name.len())
        && name.chars().all(|c| c.is_ascii_alphanumeric())
        && name.chars().next().is_some_and(|c| c.is_ascii_alphabetic())
}

/// Split a line into statements at `;` outside strings; a comment runs to the line's end.
pub fn statements(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut quoted = false;
    let chars: Vec<char> = line.chars().collect();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        if !quoted && cur.trim().is_empty() {
            let rest: String = chars[i..].iter().collect();
            let rest_t = rest.trim_start();
            if rest_t.starts_with('\'') || is_word(rest_t, "NO") || is_word(rest_t, "REM") {
                out.push(rest_t.trim_end().to_string());
                return out;
            }
        }
        match c {
            '"' => {
                quoted = !quoted;
                cur.push(c);
            }
            ';' if !quoted => {
                out.push(cur.trim().to_string());
                cur.clear();
            }
            _ => cur.push(c),
        }
        i += 1;
    }
    if !cur.trim().is_empty() || out.is_empty() {
        out.push(cur.trim().to_string());
    }
    out
}

/// `s` starts with the command `word` (not a longer name such as `NODE=1`).
pub fn is_word(s: &str, word: &str) -> bool {
    s.strip_prefix(word).is_some_and(|r| !r.starts_with(|c: char| c.is_ascii_alphanumeric() || "_=[".contains(c)))
}

/// The text's lines (CR, LF or CR LF each end one; a final line end adds no line).
pub fn split_lines(text: &str) -> Vec<&str> {
    let mut out = Vec::new();
    let b = text.as_bytes();
    let (mut start, mut i) = (0, 0);
    while i < b.len() {
        if b[i] == b'\r' || b[i] == b'\n' {
            out.push(&text[start..i]);
            if b[i] == b'\r' && b.get(i + 1) == Some(&b'\n') {
                i += 1;
            }
            start = i + 1;
        }
        i += 1;
    }
    if start < b.len() {
        out.push(&text[start..]);
    }
    out
}

impl Program {
    /// What a download of `text` stores, checked against the limits.
    pub fn load(text: &str, limits: ProgramLimits) -> Result<Program, DmcError> {
        let mut p = Program::default();
        p.append(text, limits)?;
        Ok(p)
    }

    /// `DL #`: the text appended after the last line, checked as a whole.
    pub fn append(&mut self, text: &str, limits: ProgramLimits) -> Result<(), DmcError> {
        let mut next = self.clone();
        for (k, raw) in split_lines(text).into_iter().enumerate() {
            let n = next.lines.len();
            if raw.chars().count() > limits.line_chars {
                return Err(DmcError::new(
                    codes::DOWNLOAD,
                    format!("line {k} has {} characters; at most {}", raw.chars().count(), limits.line_chars),
                ));
            }
            if n + 1 > limits.lines {
                return Err(DmcError::new(codes::DOWNLOAD, format!("more than {} lines", limits.lines)));
            }
            let stmts = statements(raw);
            if let Some(label) = raw.strip_prefix('#') {
                let name: String = label.chars().take_while(|c| *c != ';' && !c.is_whitespace()).collect();
                if !valid_label(&name) {
                    return Err(DmcError::new(codes::BAD_LABEL, format!("line {k}: bad label `#{name}`")));
                }
                if next.labels.contains_key(&name) {
                    return Err(DmcError::new(codes::BAD_LABEL, format!("line {k}: label #{name} defined twice")));
                }
                if next.labels.len() >= limits.labels {
                    return Err(DmcError::new(codes::TOO_MANY_LABELS, format!("more than {} labels", limits.labels)));
                }
                next.labels.insert(name, n);
            }
            next.lines.push(Line { text: raw.to_string(), stmts });
        }
        *self = next;
        Ok(())
    }

    pub fn label(&self, name: &str) -> Option<usize> {
        self.labels.get(name).copied()
    }

    pub fn line(&self, n: usize) -> Option<&Line> {
        self.lines.get(n)
    }

    pub fn len(&self) -> usize {
        self.lines.len()
    }

    pub fn is_empty(&self) -> bool {
        self.lines.is_empty()
    }

    /// The number of labels defined.
    pub fn label_count(&self) -> usize {
        self.labels.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_dl_example_loads_with_its_labels() {
        // DL entry's example: `#A;PR 4000;BGA`, `AMA;MG DONE`, `EN`.
        let p = Program::load("#A;PR 4000;BGA\rAMA;MG DONE\r\nEN\n", ProgramLimits::DMC40X0).unwrap();
        assert_eq!(p.len(), 3);
        assert_eq!(p.label("A"), Some(0));
        assert_eq!(p.line(0).unwrap().stmts, ["#A", "PR 4000", "BGA"]);
        assert_eq!(p.line(1).unwrap().stmts, ["AMA", "MG DONE"]);
        assert_eq!(statements("SH AB;'Comments; with a semicolon"), ["SH AB", "'Comments; with a semicolon"]);
        assert_eq!(statements("MG \"a;b\";TP"), ["MG \"a;b\"", "TP"]);
        assert_eq!(statements("#LIMSWI ;'runs when"), ["#LIMSWI", "'runs when"]);
    }

    #[test]
    fn limits_and_labels_are_refused_whole() {
        let lim = ProgramLimits::DMC40X0;
        let long = format!("#A\nMG \"{}\"\nEN\n", "x".repeat(80));
        assert_eq!(Program::load(&long, lim).unwrap_err().code, codes::DOWNLOAD);
        let exactly = format!("#A\nMG \"{}\"\nEN\n", "x".repeat(75));
        assert!(Program::load(&exactly, lim).is_ok(), "80 characters fit");
        let many = "WT 1\n".repeat(4001);
        assert_eq!(Program::load(&many, lim).unwrap_err().code, codes::DOWNLOAD);
        assert!(Program::load(&"WT 1\n".repeat(4000), lim).is_ok());
        assert_eq!(Program::load("#A\nEN\n#A\nEN\n", lim).unwrap_err().code, codes::BAD_LABEL);
        assert_eq!(Program::load("#LOOPMOVE\nEN\n", lim).unwrap_err().code, codes::BAD_LABEL);
        assert_eq!(Program::load("#1A\nEN\n", lim).unwrap_err().code, codes::BAD_LABEL);
        let few = ProgramLimits { labels: 2, ..lim };
        assert_eq!(Program::load("#A\n#B\n#C\n", few).unwrap_err().code, codes::TOO_MANY_LABELS);
        // An indented label is no label.
        assert_eq!(Program::load("  #A\nEN\n", lim).unwrap().label("A"), None);
        // Appending keeps the old lines and checks the whole.
        let mut p = Program::load("#A\nEN\n", lim).unwrap();
        assert!(p.append("#A\n", lim).is_err());
        assert_eq!(p.len(), 2, "a refused append leaves the program as it was");
        p.append("#B\nEN\n", lim).unwrap();
        assert_eq!((p.len(), p.label("B")), (4, Some(2)));
    }
}
