//! What the reader found in a file: delimiter, decimal mark, header, layout, units, names.

use super::dialect::Delimiter;
use super::units::UnitSource;

/// Where the column names came from.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum HeaderAt {
    /// A header line (its number).
    Line(usize),
    /// A comment line naming the columns (SpatialAnalyzer writes `// Collection Group Target X Y Z`).
    Comment(usize),
    /// No header: the columns told by position.
    #[default]
    Position,
}

/// What the reader found in a file, said in one line by its `Display`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Detected {
    pub delimiter: Delimiter,
    pub decimal_comma: bool,
    pub comment_lines: usize,
    pub header: HeaderAt,
    /// The columns in use, as named (or by position).
    pub columns: Vec<String>,
    /// Columns not used.
    pub ignored: Vec<String>,
    /// SpatialAnalyzer's Collection/Group/Target layout.
    pub sa_layout: bool,
    pub planar: bool,
    pub units: UnitSource,
    /// Readings (rows) in the file.
    pub readings: usize,
    /// An example of a `::`-qualified name and the name kept, when the file has them.
    pub qualified: Option<(String, String)>,
    /// Groups (SpatialAnalyzer's Collection::Group, or the `::` qualifier), in first-seen order.
    pub groups: Vec<String>,
    /// Names a tracker numbered, read as rounds: (base, the numbers), in first-seen order.
    pub numbered: Vec<(String, Vec<u32>)>,
    /// SpatialAnalyzer's unique names (`W_cso*`, `W_cso**`) read as further rounds: (label,
    /// how many such readings).
    pub starred: Vec<(String, usize)>,
    /// Labels written in another case, read as docs/model.md#assistant-measurements writes them: (as written, as read).
    pub recased: Vec<(String, String)>,
    /// Names prrcal does not know, with their lines: never used.
    pub unknown: Vec<(String, Vec<usize>)>,
    /// Trailing cells of each row that are not coordinates (a code, a comment, PowerInspect's
    /// normal vector, tolerances and point type): ignored.
    pub trailing: Option<String>,
}

impl std::fmt::Display for Detected {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}, decimal {}", self.delimiter.name(), if self.decimal_comma { "comma" } else { "point" })?;
        if self.comment_lines > 0 {
            write!(f, ", {} comment line(s)", self.comment_lines)?;
        }
        let cols = self.columns.join(" ");
        match self.header {
            HeaderAt::Line(n) => write!(f, "; columns {cols} (header line {n})")?,
            HeaderAt::Comment(n) => write!(f, "; columns {cols} (named by comment line {n})")?,
            HeaderAt::Position => write!(f, "; no header, columns by position: {cols}")?,
        }
        if self.sa_layout {
            write!(f, ", SpatialAnalyzer layout")?;
        }
        if self.planar {
            write!(f, ", planar (no z: z = 0)")?;
        }
        if !self.ignored.is_empty() {
            write!(f, ", ignored {}", self.ignored.join(" "))?;
        }
        write!(f, "; units: {}; {} reading(s)", self.units, self.readings)?;
        if let Some((q, l)) = &self.qualified {
            write!(f, "; `::` names: `{q}` read as {l}")?;
        }
        if !self.groups.is_empty() {
            let shown: Vec<&str> = self.groups.iter().take(4).map(String::as_str).collect();
            let more = if self.groups.len() > 4 { ", ..." } else { "" };
            write!(f, "; {} group(s) ({}{more})", self.groups.len(), shown.join(", "))?;
        }
        if !self.numbered.is_empty() {
            let shown: Vec<String> = self
                .numbered
                .iter()
                .take(3)
                .map(|(b, n)| format!("{b}_{}..{b}_{} as {} round(s) of {b}", n[0], n[n.len() - 1], n.len()))
                .collect();
            let more = if self.numbered.len() > 3 {
                format!(" (and {} more names)", self.numbered.len() - 3)
            } else {
                String::new()
            };
            write!(f, "; numbered names: {}{more}", shown.join(", "))?;
        }
        if !self.starred.is_empty() {
            let shown: Vec<String> = self.starred.iter().take(3).map(|(b, n)| format!("{b}* ({n})")).collect();
            let more =
                if self.starred.len() > 3 { format!(" and {} more", self.starred.len() - 3) } else { String::new() };
            write!(f, "; SpatialAnalyzer unique names read as rounds of their label: {}{more}", shown.join(", "))?;
        }
        if !self.recased.is_empty() {
            let shown: Vec<String> = self.recased.iter().take(3).map(|(w, l)| format!("`{w}` as {l}")).collect();
            let more =
                if self.recased.len() > 3 { format!(" and {} more", self.recased.len() - 3) } else { String::new() };
            write!(f, "; labels in another case: {}{more}", shown.join(", "))?;
        }
        if let Some(t) = &self.trailing {
            write!(f, "; ignored after the coordinates: {t}")?;
        }
        if !self.unknown.is_empty() {
            let shown: Vec<String> = self
                .unknown
                .iter()
                .take(5)
                .map(|(l, lines)| {
                    let ls: Vec<String> = lines.iter().take(4).map(|n| n.to_string()).collect();
                    let more = if lines.len() > 4 { ", ..." } else { "" };
                    format!("`{l}` (line {}{more})", ls.join(", "))
                })
                .collect();
            let more = if self.unknown.len() > 5 {
                format!(" and {} more names", self.unknown.len() - 5)
            } else {
                String::new()
            };
            write!(f, "; NOT USED, names prrcal does not know: {}{more}", shown.join(", "))?;
        }
        Ok(())
    }
}
