//! What every text widget was asked to show, so that a test can compare each rendered row
//! with it and find a cut line: a row whose text does not fit its width, a title cut at the
//! border, rows that do not fit their panel and are not scrolled visibly.
//!
//! Recording is off (one thread-local check per widget) unless a test turns it on, or the
//! binary runs with `PRRCAL_SCREEN_AUDIT=FILE` (the tmux test reads the file beside the real
//! terminal's rows). This file uses only std: `tests/tui_e2e.rs` includes it for `check`.
//! What only tests use is built only for them (feature `test-support`): the release binary
//! keeps the one check per widget, never on.

use std::cell::RefCell;

/// What one piece of a screen must show.
#[derive(Debug, Clone, PartialEq)]
pub enum Expect {
    /// The row at (x, y), `width` wide, holds exactly `text` (trailing blanks aside).
    Row { x: u16, y: u16, width: u16, text: String },
    /// The row at (x, y), `width` wide, contains `text` (a title on a border, a gauge's label).
    Contains { x: u16, y: u16, width: u16, text: String },
    /// A widget (`what`) with more rows than room: `hidden` rows not shown; `visible`: its title
    /// says which rows it shows and keys scroll it.
    Hidden { what: String, hidden: usize, visible: bool },
}

thread_local! {
    static RECORD: RefCell<Option<Vec<Expect>>> = const { RefCell::new(None) };
}

/// Start recording on this thread (what was recorded before is dropped).
#[cfg(any(test, feature = "test-support"))]
pub fn start() {
    RECORD.with(|r| *r.borrow_mut() = Some(Vec::new()));
}

/// Is recording on?
pub fn on() -> bool {
    RECORD.with(|r| r.borrow().is_some())
}

/// Record one expectation (nothing while recording is off).
pub fn push(e: Expect) {
    RECORD.with(|r| {
        if let Some(v) = r.borrow_mut().as_mut() {
            v.push(e);
        }
    });
}

/// An overlay drawn over (x, y, width, height): what lay under it is no longer on screen.
pub fn cover(x: u16, y: u16, width: u16, height: u16) {
    RECORD.with(|r| {
        if let Some(v) = r.borrow_mut().as_mut() {
            v.retain(|e| match e {
                Expect::Row { x: ex, y: ey, width: ew, .. } | Expect::Contains { x: ex, y: ey, width: ew, .. } => {
                    let rows = *ey >= y && *ey < y + height;
                    let cols = *ex < x + width && ex + ew > x;
                    !(rows && cols)
                }
                Expect::Hidden { .. } => true,
            })
        }
    });
}

/// What was recorded since `start` (recording goes on, empty).
#[cfg(any(test, feature = "test-support"))]
pub fn take() -> Vec<Expect> {
    RECORD.with(|r| r.borrow_mut().as_mut().map(std::mem::take).unwrap_or_default())
}

#[cfg_attr(not(test), allow(dead_code))]
#[cfg(any(test, feature = "test-support"))]
fn cells(row: &str, x: u16, width: u16) -> String {
    row.chars().skip(x as usize).take(width as usize).collect()
}

/// Every cut on a screen whose rows are `rows` (one string per terminal row): an empty list
/// when every recorded text is shown whole. (The tests use it, and `tests/tui_e2e.rs` on the
/// real terminal's rows.)
#[cfg_attr(not(test), allow(dead_code))]
#[cfg(any(test, feature = "test-support"))]
pub fn check(rows: &[String], expects: &[Expect]) -> Vec<String> {
    let row = |y: u16| rows.get(y as usize).map_or("", String::as_str);
    let mut out = Vec::new();
    for e in expects {
        match e {
            Expect::Row { x, y, width, text } => {
                let shown = cells(row(*y), *x, *width);
                if shown.trim_end() != text.trim_end() {
                    out.push(format!("row {y} at column {x} ({width} wide) shows `{}` of `{text}`", shown.trim_end()));
                }
            }
            Expect::Contains { x, y, width, text } => {
                let shown = cells(row(*y), *x, *width);
                if !shown.contains(text.as_str()) {
                    out.push(format!(
                        "row {y} at column {x} ({width} wide) shows `{}`, not `{text}`",
                        shown.trim_end()
                    ));
                }
            }
            Expect::Hidden { what, hidden, visible: false } => {
                out.push(format!("{what}: {hidden} row(s) do not fit and nothing says so"));
            }
            Expect::Hidden { .. } => {}
        }
    }
    out
}

#[cfg(any(test, feature = "test-support"))]
fn escape(s: &str) -> String {
    s.replace('\\', "\\\\").replace('\t', "\\t").replace('\n', "\\n")
}

#[cfg_attr(not(test), allow(dead_code))]
#[cfg(any(test, feature = "test-support"))]
fn unescape(s: &str) -> String {
    let mut out = String::new();
    let mut it = s.chars();
    while let Some(c) = it.next() {
        if c == '\\' {
            match it.next() {
                Some('t') => out.push('\t'),
                Some('n') => out.push('\n'),
                Some(o) => out.push(o),
                None => {}
            }
        } else {
            out.push(c);
        }
    }
    out
}

/// One line per expectation, tab separated (the file `PRRCAL_SCREEN_AUDIT` names).
#[cfg(any(test, feature = "test-support"))]
pub fn encode(expects: &[Expect]) -> String {
    let mut s = String::new();
    for e in expects {
        let line = match e {
            Expect::Row { x, y, width, text } => format!("row\t{x}\t{y}\t{width}\t{}", escape(text)),
            Expect::Contains { x, y, width, text } => format!("has\t{x}\t{y}\t{width}\t{}", escape(text)),
            Expect::Hidden { what, hidden, visible } => format!("hidden\t{hidden}\t{visible}\t{}", escape(what)),
        };
        s += &line;
        s.push('\n');
    }
    s
}

/// The expectations of [`encode`]'s text (lines that do not read are skipped); read by
/// `tests/tui_e2e.rs`.
#[cfg_attr(not(test), allow(dead_code))]
#[cfg(any(test, feature = "test-support"))]
pub fn decode(text: &str) -> Vec<Expect> {
    text.lines()
        .filter_map(|l| {
            let f: Vec<&str> = l.splitn(5, '\t').collect();
            let n = |i: usize| f.get(i).and_then(|v| v.parse::<u16>().ok());
            match f.first().copied() {
                Some("row") => Some(Expect::Row { x: n(1)?, y: n(2)?, width: n(3)?, text: unescape(f.get(4)?) }),
                Some("has") => Some(Expect::Contains { x: n(1)?, y: n(2)?, width: n(3)?, text: unescape(f.get(4)?) }),
                Some("hidden") => {
                    let f: Vec<&str> = l.splitn(4, '\t').collect();
                    Some(Expect::Hidden {
                        hidden: f.get(1)?.parse().ok()?,
                        visible: f.get(2)? == &"true",
                        what: unescape(f.get(3)?),
                    })
                }
                _ => None,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cut_row_a_cut_title_and_silent_hidden_rows_are_found() {
        let rows = vec!["┌ Steps ─┐ a long line th".to_string(), "│ ok     │".to_string()];
        let expects = vec![
            Expect::Contains { x: 0, y: 0, width: 10, text: "Steps".into() },
            Expect::Row { x: 1, y: 1, width: 8, text: " ok".into() },
            Expect::Row { x: 11, y: 0, width: 14, text: "a long line that is cut".into() },
            Expect::Contains { x: 0, y: 0, width: 10, text: "Steps and more".into() },
            Expect::Hidden { what: "list".into(), hidden: 3, visible: true },
            Expect::Hidden { what: "panel".into(), hidden: 2, visible: false },
        ];
        let found = check(&rows, &expects);
        assert_eq!(found.len(), 3, "{found:?}");
        assert!(found[0].contains("a long line that is cut"), "{found:?}");
        assert!(found[2].starts_with("panel: 2 row(s)"), "{found:?}");
        assert_eq!(decode(&encode(&expects)), expects);
    }

    #[test]
    fn recording_is_off_until_started() {
        push(Expect::Hidden { what: "x".into(), hidden: 1, visible: false });
        assert!(!on() && take().is_empty());
        start();
        push(Expect::Hidden { what: "tab\there".into(), hidden: 1, visible: false });
        let got = take();
        assert_eq!(decode(&encode(&got)), got);
        RECORD.with(|r| *r.borrow_mut() = None);
    }
}
