//! The repository stands alone: nothing under src/, crates/, tests/, benches/, docs/ or the README points
//! outside it, comments give reasons rather than issue numbers, and every pointer into
//! docs/model.md names a section that exists there. The corrections docs/model.md lists each
//! name a test that exists.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// The model document's file name, spelled so that this file does not point at it unprefixed.
const MODEL_MD: &str = concat!("model", ".md");

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Every text file under the scanned folders and the README, with its path for messages.
fn files() -> Vec<(PathBuf, String)> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        let Ok(entries) = std::fs::read_dir(dir) else { return };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() { walk(&p, out) } else { out.push(p) }
        }
    }
    let mut paths = vec![root().join("README.md")];
    for d in ["src", "crates", "tests", "benches", "docs"] {
        walk(&root().join(d), &mut paths);
    }
    paths.sort();
    // Binary fixtures are not text; skipping them cannot hide a pointer.
    paths.into_iter().filter_map(|p| std::fs::read_to_string(&p).ok().map(|s| (p, s))).collect()
}

fn rel(p: &Path) -> String {
    p.strip_prefix(root()).unwrap_or(p).display().to_string()
}

/// GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens.
fn slug(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter(|c| c.is_alphanumeric() || *c == ' ' || *c == '-' || *c == '_')
        .map(|c| if c == ' ' { '-' } else { c })
        .collect()
}

fn model_doc() -> String {
    std::fs::read_to_string(root().join("docs/model.md")).expect("docs/model.md exists")
}

/// The headings of docs/model.md: (text, anchor).
fn sections() -> Vec<(String, String)> {
    model_doc()
        .lines()
        .filter(|l| l.starts_with('#'))
        .map(|l| l.trim_start_matches('#').trim().to_string())
        .map(|h| (h.clone(), slug(&h)))
        .collect()
}

/// The comment part of a line of Rust (`//`, `///`, `//!` to the end), if any. A `//` inside
/// a string literal is skipped by counting the quotes before it.
fn comment(line: &str) -> Option<&str> {
    let mut from = 0;
    while let Some(k) = line[from..].find("//") {
        let at = from + k;
        let quotes = line[..at].matches('"').count() - line[..at].matches("\\\"").count();
        if quotes.is_multiple_of(2) {
            return Some(&line[at..]);
        }
        from = at + 2;
    }
    None
}

/// Where `text` cites an issue by number: the word, an optional plural, a space or hyphen and
/// a digit; or `#` and a digit after a space or bracket.
fn cites_issue(text: &str) -> Option<String> {
    let lower = text.to_lowercase();
    let b = lower.as_bytes();
    for (i, _) in lower.match_indices("issue") {
        let mut j = i + 5;
        if b.get(j) == Some(&b's') {
            j += 1;
        }
        if matches!(b.get(j), Some(b' ' | b'-' | b'_')) {
            j += 1;
        }
        if b.get(j).is_some_and(u8::is_ascii_digit) {
            return Some(lower[i..(j + 1).min(lower.len())].to_string());
        }
    }
    for (i, _) in lower.match_indices('#') {
        let before = if i == 0 { b' ' } else { b[i - 1] };
        if matches!(before, b' ' | b'(' | b'[') && b.get(i + 1).is_some_and(u8::is_ascii_digit) {
            return Some(lower[i..(i + 2).min(lower.len())].to_string());
        }
    }
    None
}

#[test]
fn nothing_points_outside_the_repository() {
    let needles = [["shared", "docs"].join("/"), ["..", "shared"].join("/"), ["/work", "shared"].join("/")];
    let mut found = vec![];
    for (p, text) in files() {
        for (n, line) in text.lines().enumerate() {
            for needle in &needles {
                if line.contains(needle.as_str()) {
                    found.push(format!("{}:{}: {needle}: {}", rel(&p), n + 1, line.trim()));
                }
            }
        }
    }
    assert!(found.is_empty(), "pointers outside the repository:\n{}", found.join("\n"));
}

#[test]
fn comments_give_the_reason_not_an_issue_number() {
    let mut found = vec![];
    for (p, text) in files().into_iter().filter(|(p, _)| p.extension().is_some_and(|e| e == "rs")) {
        for (n, line) in text.lines().enumerate() {
            let cited = comment(line).and_then(cites_issue);
            // test names say what they check, not where it was asked for
            let named = line.trim_start().strip_prefix("fn ").and_then(|l| cites_issue(&l.replace('_', " ")));
            if let Some(c) = cited.or(named) {
                found.push(format!("{}:{}: `{c}`: {}", rel(&p), n + 1, line.trim()));
            }
        }
    }
    assert!(found.is_empty(), "issue numbers instead of reasons:\n{}", found.join("\n"));
}

#[test]
fn the_issue_check_finds_what_it_must() {
    for hit in ["// name it (issue 18).", "//! as issue-7 asks", "/// issues 14 and 15", "// see #12", "// (#3)"] {
        assert!(comment(hit).and_then(cites_issue).is_some(), "{hit}");
    }
    for miss in ["// cannot be issued as discrete commands", "let s = \"// issue 4\";", "// grid#3", "x // ok"] {
        assert!(comment(miss).and_then(cites_issue).is_none(), "{miss}");
    }
    assert_eq!(slug("Reach and singularity"), "reach-and-singularity");
    assert_eq!(slug("Eq. 11, matrix B"), "eq-11-matrix-b");
}

#[test]
fn every_pointer_into_model_md_names_a_section_that_exists() {
    let sections = sections();
    let anchors: BTreeSet<&str> = sections.iter().map(|(_, a)| a.as_str()).collect();
    let names: BTreeSet<&str> = sections.iter().map(|(h, _)| h.as_str()).collect();
    assert!(anchors.len() >= 15, "docs/model.md has its sections: {anchors:?}");
    let mut bad = vec![];
    let mut pointers = 0;
    for (p, text) in files() {
        let is_code = p.extension().is_some_and(|e| e == "rs");
        for (n, line) in text.lines().enumerate() {
            let at = format!("{}:{}", rel(&p), n + 1);
            for (k, _) in line.match_indices(MODEL_MD) {
                let rest = &line[k + MODEL_MD.len()..];
                // In code the pointer is to the repository's file: `docs/model.md`.
                if is_code && !line[..k].ends_with("docs/") {
                    bad.push(format!("{at}: the document named without its folder `docs/`: {}", line.trim()));
                }
                if let Some(a) = rest.strip_prefix('#') {
                    pointers += 1;
                    let anchor: String =
                        a.chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '-' || *c == '_').collect();
                    if !anchors.contains(anchor.as_str()) {
                        bad.push(format!("{at}: no section `#{anchor}` in docs/model.md"));
                    }
                } else if let Some(s) = rest.strip_prefix(", section ") {
                    pointers += 1;
                    let name = s.trim_start_matches('"');
                    let name = name.split(['"', ')']).next().unwrap_or("").trim_end_matches('.');
                    if !names.contains(name) {
                        bad.push(format!("{at}: no section \"{name}\" in docs/model.md"));
                    }
                }
            }
        }
    }
    // and the document's own links to its sections
    for (n, line) in model_doc().lines().enumerate() {
        for (k, _) in line.match_indices("](#") {
            let anchor: String = line[k + 3..].chars().take_while(|c| *c != ')').collect();
            if !anchors.contains(anchor.as_str()) {
                bad.push(format!("docs/model.md:{}: no section `#{anchor}`", n + 1));
            }
        }
    }
    assert!(bad.is_empty(), "pointers into docs/model.md:\n{}", bad.join("\n"));
    assert!(pointers >= 60, "the code points into docs/model.md by section ({pointers} pointers)");
}

#[test]
fn every_paper_correction_names_tests_that_exist() {
    let doc = model_doc();
    let table = doc.split("## Paper corrections").nth(1).expect("docs/model.md lists the paper's corrections");
    let rows: Vec<&str> = table.lines().filter(|l| l.starts_with('|') && !l.starts_with("|---")).skip(1).collect();
    assert!(rows.len() >= 10, "{rows:?}");
    let sources: String = files()
        .into_iter()
        .filter(|(p, _)| p.extension().is_some_and(|e| e == "rs"))
        .map(|(_, t)| t)
        .collect::<Vec<_>>()
        .join("\n");
    for row in rows {
        let cells: Vec<&str> = row.trim_matches('|').split(" | ").collect();
        let tests = cells.last().unwrap();
        let named: Vec<&str> = tests
            .split('`')
            .skip(1)
            .step_by(2)
            .map(|t| t.rsplit("::").next().unwrap())
            .filter(|t| t.chars().all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_'))
            .collect();
        if tests.contains("nothing to compute") {
            continue;
        }
        assert!(!named.is_empty(), "the correction `{}` names no test", cells[0]);
        for t in named {
            assert!(sources.contains(&format!("fn {t}(")), "`{}`: no test `{t}` in src/ or tests/", cells[0]);
        }
    }
}
