//! What a file is, told from its first lines, so that a file given where another kind is
//! expected is refused in the operator's words ("this is a session file; use replay --export
//! to get its parameters") instead of a parser's ("Expected an `#![enable(...)]` attribute").

use std::path::Path;

/// The kinds of file an operator hands prrcal.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileKind {
    /// A calibration session (RON with `version`, `captures`, ...).
    Session,
    /// A stage or parameter file (RON with `chains` or `design`).
    StageFile,
    /// A `chain,parameter,value,unit` parameter table.
    ParamsCsv,
    /// A joint-command table (`target_x_mm,...,q1_mm,...`).
    JointsTable,
    /// Another table of comma, semicolon or tab separated values (a tracker export, a grid file).
    Table,
    /// A markdown document (a README).
    Markdown,
    /// Nothing in it but blanks and comments.
    Empty,
    /// Text of no kind above.
    Other,
}

impl FileKind {
    /// What the file is, in words, after "this is".
    pub fn describe(self) -> &'static str {
        match self {
            FileKind::Session => "a calibration session file",
            FileKind::StageFile => "a stage (parameter) file",
            FileKind::ParamsCsv => "a parameter table (chain,parameter,value,unit)",
            FileKind::JointsTable => "a joint-command table",
            FileKind::Table => "a table of values (CSV)",
            FileKind::Markdown => "a markdown document",
            FileKind::Empty => "an empty file",
            FileKind::Other => "text prrcal does not read",
        }
    }

    /// What to do instead, when the file is of this kind but a parameter file was expected.
    pub fn instead_of_params(self, path: &Path) -> Option<String> {
        match self {
            FileKind::Session => Some(format!(
                "`prrcal replay {} --export PARAMS.csv` writes its chosen parameters to a file --params takes",
                path.display()
            )),
            _ => None,
        }
    }

    /// What to do instead, when the file is of this kind but a session was expected.
    pub fn instead_of_session(self, path: &Path) -> Option<String> {
        match self {
            FileKind::StageFile | FileKind::ParamsCsv => Some(format!(
                "a stage file is what a session starts from: `prrcal import --nominal {} ...` or the workbench's \
                 stage field take it",
                path.display()
            )),
            _ => None,
        }
    }
}

/// The first lines with their numbers (1-based), without blank lines and `//` and `#`
/// comment lines (a RON `#![...]` attribute is kept).
fn meaningful_lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with("//") && (!l.starts_with('#') || l.starts_with("#![")))
        .take(40)
}

/// RON keys at the start of a line (`version:`, `chains:`), after an optional `(`.
fn has_key(text: &str, key: &str) -> bool {
    text.lines()
        .map(|l| l.trim().trim_start_matches('(').trim_start())
        .any(|l| l.strip_prefix(key).is_some_and(|rest| rest.trim_start().starts_with(':')))
}

/// What `text` (the file at `path`) is.
pub fn sniff(path: &Path, text: &str) -> FileKind {
    sniff_at(path, text).0
}

/// What `text` is, with the line that shows it (the first line that is not a comment, or
/// the first markdown heading).
pub fn sniff_at(path: &Path, text: &str) -> (FileKind, Option<usize>) {
    let heading = text.lines().position(|l| l.starts_with("# ") || l.starts_with("## ")).map(|i| i + 1);
    if text
        .lines()
        .map(str::trim)
        .find(|l| !l.is_empty())
        .is_some_and(|l| l.starts_with("// prrcal calibration session"))
    {
        return (FileKind::Session, Some(1));
    }
    let Some((line, first)) = meaningful_lines(text).next() else {
        // Only comments (markdown headings start with `#` too).
        return if is_markdown_path(path) { (FileKind::Markdown, heading) } else { (FileKind::Empty, None) };
    };
    let ron_like = first.starts_with('(') || first.starts_with("#![");
    if ron_like {
        // RON of a kind not told here is left to the parser, which names line and column.
        let kind = if text.contains("captures") && has_key(text, "version") {
            FileKind::Session
        } else if (has_key(text, "chains") || has_key(text, "design")) && !text.contains("captures") {
            FileKind::StageFile
        } else {
            FileKind::Other
        };
        return (kind, Some(line));
    }
    let header = first.to_ascii_lowercase().replace([' ', '"'], "");
    if header.starts_with("chain,parameter,value") {
        return (FileKind::ParamsCsv, Some(line));
    }
    if header.starts_with("target_x_mm,target_y_mm,target_theta_deg,q1_mm") {
        return (FileKind::JointsTable, Some(line));
    }
    if is_markdown_path(path) {
        return (FileKind::Markdown, heading.or(Some(line)));
    }
    // `#` comment lines of a table read like headings: the first line that is not one decides.
    if [',', ';', '\t'].iter().any(|d| first.contains(*d)) {
        return (FileKind::Table, Some(line));
    }
    if heading.is_some() {
        return (FileKind::Markdown, heading);
    }
    (FileKind::Other, Some(line))
}

fn is_markdown_path(path: &Path) -> bool {
    path.extension().is_some_and(|e| e.eq_ignore_ascii_case("md") || e.eq_ignore_ascii_case("markdown"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn repo(p: &str) -> std::path::PathBuf {
        Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../..")).join(p)
    }

    #[test]
    fn the_repository_files_are_told_apart() {
        for (file, kind) in [
            ("README.md", FileKind::Markdown),
            ("docs/session.md", FileKind::Markdown),
            ("sessions/fig4-seed1.ron", FileKind::Session),
            ("sessions/paper-tables-5-7.ron", FileKind::Session),
            ("fixtures/nominal.ron", FileKind::StageFile),
            ("fixtures/paper/table5.csv", FileKind::Table),
        ] {
            let text = std::fs::read_to_string(repo(file)).unwrap();
            assert_eq!(sniff(&repo(file), &text), kind, "{file}");
        }
    }

    #[test]
    fn written_files_are_told_apart() {
        use crate::export::params_file::{StageFile, params_csv, stage_ron};
        let p = crate::model::Params::nominal();
        let x = Path::new("x");
        assert_eq!(sniff(x, &params_csv(&p)), FileKind::ParamsCsv);
        assert_eq!(
            sniff(x, &format!("# prrcal calibrated parameters\n# method: fused\n{}", params_csv(&p))),
            FileKind::ParamsCsv
        );
        assert_eq!(sniff(x, &stage_ron(&StageFile::from_params("t", &p))), FileKind::StageFile);
        assert_eq!(
            sniff(x, "# a comment\ntarget_x_mm,target_y_mm,target_theta_deg,q1_mm,q2_mm,q3_mm\n"),
            FileKind::JointsTable
        );
        assert_eq!(sniff(x, "\n  \n// nothing\n"), FileKind::Empty);
        assert_eq!(sniff(x, "hello world"), FileKind::Other);
    }
}
