//! From text to rows of (group, name, x, y, z in mm): the header (a line, a `//` comment, or
//! none: the columns told by position), the delimiter, the decimal separator and the units.

use super::detected::{Detected, HeaderAt};
use super::dialect::{
    Cell, Comment, Delimiter, Line, detect_delimiter, is_decimal_comma_number, lines, parse_number, split,
};
use super::names::{Role, role, split_qualified};
use super::units::{Unit, UnitSource};
use crate::files::FileError;
use std::path::Path;

/// The largest coordinate a tracker reading may have (mm).
const MAX_READING_MM: f64 = 1e6;

/// Which cell holds what.
#[derive(Debug, Clone)]
struct Columns {
    label: usize,
    collection: Option<usize>,
    group: Option<usize>,
    coord: [Option<usize>; 3],
    unit: [Option<Unit>; 3],
    mov: Option<usize>,
    /// Header text by cell (or the positional names).
    names: Vec<String>,
    /// Rows may hold cells after the coordinates that are no column (codes, comments,
    /// PowerInspect's normal, tolerances and point type): ignored, not refused.
    trailing_free: bool,
    /// What those trailing cells are, for the detection line.
    trailing: Option<String>,
    /// Blank-separated Collection Group Target: a row with more name cells has a group name
    /// with blanks (SpatialAnalyzer allows them), its cells joined again.
    merge_group: bool,
}

/// One data row.
#[derive(Debug, Clone, PartialEq)]
pub struct RawRow {
    pub line: usize,
    /// SpatialAnalyzer's `Collection::Group` (the Group column, or the qualifier of a
    /// `::`-qualified name).
    pub group: Option<String>,
    /// The point's own name (qualifier removed).
    pub label: String,
    /// The name as written.
    pub written: String,
    /// x, y, z in mm (z = 0 in a planar file).
    pub xyz: [f64; 3],
    /// The grid move number of a `move` column.
    pub move_no: Option<u32>,
}

/// The rows of a file, each parsed on its own (a bad row does not hide the others), and what
/// was detected.
#[derive(Debug)]
pub struct Table {
    pub detected: Detected,
    pub rows: Vec<Result<RawRow, FileError>>,
}

fn expected_layouts() -> &'static str {
    "expected a header naming a label column (label, name, target or point) and x, y[, z] (with or without a \
     unit: x_mm, X [mm], x_in), or rows `Name X Y Z` or `Collection Group Target X Y Z`"
}

fn is_number(t: &str) -> bool {
    parse_number(t, is_decimal_comma_number(t)).is_ok()
}

/// Columns from header cells, or `None` when the cells name no label and x and y columns.
fn from_header(cells: &[Cell], path: &Path, line: usize) -> Result<Option<Columns>, FileError> {
    let roles: Vec<Role> = cells.iter().map(|c| role(&c.text)).collect();
    let labels: Vec<usize> = (0..roles.len()).filter(|&k| roles[k] == Role::Label).collect();
    let xs: Vec<usize> = (0..roles.len()).filter(|&k| matches!(roles[k], Role::Coord(0, _))).collect();
    if labels.is_empty() && xs.is_empty() {
        return Ok(None);
    }
    let bad = |field: &str, msg: String| FileError::bad(path, Some(line), Some(field), msg);
    // A `target` column beside a label column is not the name.
    let label = labels
        .iter()
        .copied()
        .find(|&k| !cells[k].text.to_ascii_lowercase().starts_with("target"))
        .or(labels.first().copied())
        .ok_or_else(|| bad("label", format!("no label column in the header; {}", expected_layouts())))?;
    let mut coord: [Option<usize>; 3] = [None; 3];
    let mut unit = [None; 3];
    for (k, r) in roles.iter().enumerate() {
        if let Role::Coord(a, u) = *r {
            if let Some(first) = coord[a] {
                let first: usize = first;
                return Err(bad(
                    &cells[k].text,
                    format!(
                        "column {}: a second {} column (the first is `{}`)",
                        cells[k].col,
                        ["x", "y", "z"][a],
                        cells[first].text
                    ),
                ));
            }
            coord[a] = Some(k);
            unit[a] = u;
        }
    }
    for (a, name) in ["x", "y"].iter().enumerate() {
        if coord[a].is_none() {
            return Err(bad(name, format!("no {name} column in the header; {}", expected_layouts())));
        }
    }
    let find = |r: Role| (0..roles.len()).find(|&k| roles[k] == r);
    Ok(Some(Columns {
        label,
        collection: find(Role::Collection),
        group: find(Role::Group),
        coord,
        unit,
        mov: find(Role::Move),
        names: cells.iter().map(|c| c.text.clone()).collect(),
        trailing_free: false,
        trailing: None,
        merge_group: false,
    }))
}

/// Columns by position (no header): one to three names (`Name`, `Group Target`,
/// `Collection Group Target`; more, blank-separated: a group name with blanks), then x y or
/// x y z, then cells that are no coordinate (a code or comment: ignored). Or PowerInspect's
/// point export (Autodesk PowerInspect help, "To export dynamic points to an ASCII file"): a
/// name, X Y Z, the surface normal I J K, optionally offset, low and high tolerance, and the
/// point type SP or EP; only X Y Z are read.
fn from_position(cells: &[Cell], path: &Path, line: usize, delimiter: Delimiter) -> Result<Columns, FileError> {
    let n = cells.len();
    // Coordinates at the end of the line: every cell before them is a name (a group name
    // may hold a number, `Round 1`); else names, numbers, then cells that are not numbers.
    let at_end = cells.iter().rev().take_while(|c| is_number(&c.text)).count();
    let names_numeric = cells[..n - at_end].iter().filter(|c| is_number(&c.text)).count();
    let names_fit = n > at_end
        && !is_number(&cells[n - at_end - 1].text)
        && !is_number(&cells[0].text)
        && 2 * names_numeric < n - at_end;
    let (texts, numbers) = if (2..=3).contains(&at_end) && names_fit {
        (n - at_end, at_end)
    } else {
        let t = cells.iter().take_while(|c| !is_number(&c.text)).count();
        (t, cells[t..].iter().take_while(|c| is_number(&c.text)).count())
    };
    let after = n - texts - numbers;
    let trailing_numbers = cells[texts + numbers..].iter().any(|c| is_number(&c.text));
    let power_inspect = texts == 1 && (6..=9).contains(&numbers) && after <= 1;
    let blank_group = texts >= 4 && delimiter == Delimiter::Whitespace;
    let plain = (1..=3).contains(&texts) || blank_group;
    if !(power_inspect || (plain && (2..=3).contains(&numbers) && !trailing_numbers)) {
        let then = if after > 0 { format!(", then {after} more cell(s)") } else { String::new() };
        return Err(FileError::bad(
            path,
            Some(line),
            None,
            format!(
                "no header, and {texts} name cell(s) then {numbers} number(s){then} do not say which column is which; {}, \
                 or PowerInspect's `Name X Y Z I J K [offset low high] [SP]`",
                expected_layouts()
            ),
        ));
    }
    let texts = texts.min(3);
    let coords = numbers.min(3);
    let names: &[&str] = match texts {
        1 => &["Name"],
        2 => &["Group", "Target"],
        _ => &["Collection", "Group", "Target"],
    };
    let mut all: Vec<String> = names.iter().map(|s| s.to_string()).collect();
    all.extend(["X", "Y", "Z"][..coords].iter().map(|s| s.to_string()));
    let trailing = if power_inspect {
        Some("PowerInspect's normal I J K, offset, tolerances and point type".to_string())
    } else if after > 0 {
        Some(format!("{after} cell(s) of text (a code or comment)"))
    } else {
        None
    };
    Ok(Columns {
        label: texts - 1,
        collection: (texts == 3).then_some(0),
        group: (texts >= 2).then(|| texts - 2),
        coord: [Some(texts), Some(texts + 1), (coords == 3).then_some(texts + 2)],
        unit: [None; 3],
        mov: None,
        names: all,
        trailing_free: trailing.is_some(),
        trailing,
        merge_group: false,
    })
}

/// A blank-separated row whose group name has blanks (`A Round 1 W_cso 1 2 3`): the name
/// cells between the collection and the target joined again into the group's.
fn merged_group(cells: Vec<Cell>, cols: &Columns) -> Vec<Cell> {
    let Some(g) = cols.group else { return cells };
    let coords = cols.coord.iter().flatten().count();
    let n = cells.len();
    // More cells than columns, the coordinates at the end and a name before them.
    if cols.trailing_free
        || n <= cols.names.len()
        || !cells[n - coords..].iter().all(|c| is_number(&c.text))
        || is_number(&cells[n - coords - 1].text)
    {
        return cells;
    }
    let extra = n - cols.names.len();
    let mut out: Vec<Cell> = cells[..g].to_vec();
    let joined: Vec<&str> = cells[g..=g + extra].iter().map(|c| c.text.as_str()).collect();
    out.push(Cell { text: joined.join(" "), col: cells[g].col });
    out.extend(cells[g + extra + 1..].iter().cloned());
    out
}

/// The file's unit from the headers and the comment lines; disagreement is an error.
fn units(
    cols: &Columns,
    comments: &[super::dialect::Comment<'_>],
    path: &Path,
    header_line: Option<usize>,
) -> Result<UnitSource, FileError> {
    let named: Vec<(usize, Unit)> = (0..3).filter_map(|a| Some((a, cols.unit[a]?))).collect();
    if let Some(&(a, u)) = named.iter().find(|(_, u)| *u != named[0].1) {
        let (a0, u0) = named[0];
        return Err(FileError::bad(
            path,
            header_line,
            Some(&cols.names[cols.coord[a].unwrap_or(0)]),
            format!(
                "{} is in {} but `{}` in {}; expected one unit for x, y and z",
                ["x", "y", "z"][a],
                u.name(),
                cols.names[cols.coord[a0].unwrap_or(0)],
                u0.name()
            ),
        ));
    }
    let stated: Vec<(usize, &str, Unit)> =
        comments.iter().filter_map(|c| Some((c.number, c.text, Unit::from_comment(c.text)?))).collect();
    if let Some(&(l, t, u)) = stated.iter().find(|s| s.2 != stated[0].2) {
        return Err(FileError::bad(
            path,
            Some(l),
            None,
            format!(
                "`{t}` says {}, but line {} `{}` says {}; expected one unit",
                u.name(),
                stated[0].0,
                stated[0].1,
                stated[0].2.name()
            ),
        ));
    }
    match (named.first(), stated.first()) {
        (Some(&(_, h)), Some(&(l, t, c))) if h != c => Err(FileError::bad(
            path,
            Some(l),
            None,
            format!("`{t}` says {}, but the column headers say {}; expected one unit", c.name(), h.name()),
        )),
        (Some(&(_, h)), _) => Ok(UnitSource::Header(h)),
        (None, Some(&(line, text, unit))) => Ok(UnitSource::Comment { unit, line, text: text.to_string() }),
        (None, None) => Ok(UnitSource::Unstated),
    }
}

/// Parse a tracker export in any of the dialects (see the module docs of `tracker_csv`).
pub fn parse_table(path: &Path, text: &str) -> Result<Table, FileError> {
    let (data, comments) = lines(text);
    let Some(first) = data.first() else {
        return Err(FileError::bad(
            path,
            None,
            None,
            format!("no data lines (only comments or blank); {}", expected_layouts()),
        ));
    };
    let delimiter = detect_delimiter(&data).ok_or_else(|| {
        FileError::bad(
            path,
            Some(first.number),
            None,
            format!(
                "one column only; expected columns separated by commas, semicolons, tabs or blanks; {}",
                expected_layouts()
            ),
        )
    })?;
    let (mut cols, header, body) = locate_columns(path, &data, &comments, delimiter)?;
    cols.merge_group = delimiter == Delimiter::Whitespace
        && cols.group.is_some_and(|g| cols.label == g + 1)
        && cols.coord[0] == Some(cols.label + 1);
    let header_line = match header {
        HeaderAt::Line(n) | HeaderAt::Comment(n) => Some(n),
        HeaderAt::Position => None,
    };
    let unit_source = units(&cols, &comments, path, header_line)?;
    let split_rows: Vec<(usize, Vec<Cell>)> = body
        .iter()
        .map(|l| {
            let cells = split(l.text, delimiter);
            (l.number, if cols.merge_group { merged_group(cells, &cols) } else { cells })
        })
        .collect();
    let decimal_comma = delimiter != Delimiter::Comma
        && split_rows.iter().any(|(_, cells)| {
            cols.coord.iter().flatten().any(|&k| cells.get(k).is_some_and(|c| is_decimal_comma_number(&c.text)))
        });
    let reader = RowReader {
        path,
        cols: &cols,
        delimiter,
        decimal_comma,
        factor: unit_source.unit().mm(),
        unit_name: if unit_source == UnitSource::Unstated {
            "mm (no unit named)".to_string()
        } else {
            unit_source.unit().name().to_string()
        },
    };
    let rows = split_rows.iter().map(|(line, cells)| reader.row(*line, cells)).collect();
    let detected = detected(&cols, delimiter, decimal_comma, comments.len(), header, unit_source);
    Ok(Table { detected, rows })
}

/// The columns: from a header line, else from a comment line before the data that names
/// them (SpatialAnalyzer), else by position; and the data lines after the header.
fn locate_columns<'t, 'd>(
    path: &Path,
    data: &'d [Line<'t>],
    comments: &[Comment<'t>],
    delimiter: Delimiter,
) -> Result<(Columns, HeaderAt, &'d [Line<'t>]), FileError> {
    let first = &data[0];
    let first_cells = split(first.text, delimiter);
    if let Some(c) = from_header(&first_cells, path, first.number)? {
        return Ok((c, HeaderAt::Line(first.number), &data[1..]));
    }
    let named = comments.iter().rev().filter(|c| c.number < first.number).find_map(|c| {
        let d = if c.text.contains(';') || c.text.contains('\t') || c.text.contains(',') {
            delimiter
        } else {
            Delimiter::Whitespace
        };
        from_header(&split(c.text, d), path, c.number).ok().flatten().map(|cols| (cols, c.number))
    });
    Ok(match named {
        Some((c, n)) => (c, HeaderAt::Comment(n), data),
        None => (from_position(&first_cells, path, first.number, delimiter)?, HeaderAt::Position, data),
    })
}

/// What was detected, for the detection line: the columns used and ignored, the dialect.
fn detected(
    cols: &Columns,
    delimiter: Delimiter,
    decimal_comma: bool,
    comment_lines: usize,
    header: HeaderAt,
    units: UnitSource,
) -> Detected {
    let used: Vec<usize> = [Some(cols.label), cols.collection, cols.group, cols.mov]
        .into_iter()
        .flatten()
        .chain(cols.coord.iter().flatten().copied())
        .collect();
    Detected {
        delimiter,
        decimal_comma,
        comment_lines,
        header,
        columns: {
            let mut c: Vec<usize> = used.clone();
            c.sort_unstable();
            c.iter().map(|&k| cols.names[k].clone()).collect()
        },
        ignored: (0..cols.names.len())
            .filter(|k| !used.contains(k))
            .map(|k| cols.names[k].clone())
            .filter(|n| !n.is_empty())
            .collect(),
        sa_layout: cols.group.is_some(),
        planar: cols.coord[2].is_none(),
        units,
        trailing: cols.trailing.clone(),
        ..Detected::default()
    }
}

/// Reads one data row with the file's columns, delimiter, decimal separator and unit.
struct RowReader<'a> {
    path: &'a Path,
    cols: &'a Columns,
    delimiter: Delimiter,
    decimal_comma: bool,
    /// mm per unit of the file.
    factor: f64,
    unit_name: String,
}

impl RowReader<'_> {
    fn name_of(&self, k: usize) -> String {
        self.cols.names.get(k).cloned().unwrap_or_else(|| format!("column {}", k + 1))
    }

    fn missing(&self, line: usize, cells: &[Cell], k: usize, what: &str) -> FileError {
        let col = cells.get(k).map_or_else(|| cells.last().map_or(1, |c| c.col + c.text.chars().count()), |c| c.col);
        FileError::bad(self.path, Some(line), Some(&self.name_of(k)), format!("column {col}: empty; expected {what}"))
    }

    fn row(&self, line: usize, cells: &[Cell]) -> Result<RawRow, FileError> {
        let (path, cols) = (self.path, self.cols);
        let cell = |k: usize| cells.get(k).filter(|c| !c.text.is_empty());
        self.no_extra_cells(line, cells)?;
        let mut errs = Vec::new();
        let xyz = self.coordinates(line, cells, &mut errs);
        let written = match cell(cols.label) {
            Some(c) => c.text.clone(),
            None => {
                errs.push(self.missing(line, cells, cols.label, "a point name"));
                String::new()
            }
        };
        let move_no = match cols.mov.map(|k| (k, cell(k))) {
            Some((k, Some(c))) => match c.text.parse::<u32>() {
                Ok(n) if n >= 1 => Some(n),
                _ => {
                    errs.push(FileError::bad(
                        path,
                        Some(line),
                        Some(&self.name_of(k)),
                        format!("column {}: `{}`; expected a move number 1, 2, ...", c.col, c.text),
                    ));
                    None
                }
            },
            _ => None,
        };
        match errs.len() {
            0 => {}
            1 => return Err(errs.remove(0)),
            _ => return Err(FileError::Many(errs)),
        }
        let (qualifier, label) = split_qualified(&written);
        if label.is_empty() {
            return Err(FileError::bad(
                path,
                Some(line),
                Some(&self.name_of(cols.label)),
                format!("`{written}` has an empty point name after `::`"),
            ));
        }
        let column_group = [cols.collection, cols.group]
            .iter()
            .flatten()
            .filter_map(|&k| cell(k).map(|c| c.text.clone()))
            .collect::<Vec<_>>();
        let group = match (column_group.is_empty(), qualifier) {
            (false, Some(q)) => Some(format!("{}::{q}", column_group.join("::"))),
            (false, None) => Some(column_group.join("::")),
            (true, q) => q.map(str::to_string),
        };
        Ok(RawRow { line, group, label: label.to_string(), written: written.clone(), xyz, move_no })
    }

    /// More cells than columns: a decimal comma in a comma-separated file, or a shifted row.
    fn no_extra_cells(&self, line: usize, cells: &[Cell]) -> Result<(), FileError> {
        let cols = self.cols;
        let Some(extra) =
            cells.iter().skip(cols.names.len()).find(|c| !c.text.is_empty()).filter(|_| !cols.trailing_free)
        else {
            return Ok(());
        };
        let decimal =
            if self.delimiter == Delimiter::Comma { " (a decimal comma in a comma-separated file?)" } else { "" };
        Err(FileError::bad(
            self.path,
            Some(line),
            None,
            format!(
                "column {}: {} cells where the columns are {}{decimal}; expected {} cells",
                extra.col,
                cells.len(),
                cols.names.join(" "),
                cols.names.len()
            ),
        ))
    }

    /// x, y and z in mm (0 where the file has no such column); each bad cell adds an error.
    fn coordinates(&self, line: usize, cells: &[Cell], errs: &mut Vec<FileError>) -> [f64; 3] {
        let (path, factor, unit_name) = (self.path, self.factor, &self.unit_name);
        let mut xyz = [0.0; 3];
        for a in 0..3 {
            let Some(k) = self.cols.coord[a] else { continue };
            match cells.get(k).filter(|c| !c.text.is_empty()) {
                None => errs.push(self.missing(
                    line,
                    cells,
                    k,
                    &format!("the {} coordinate in {unit_name}", ["x", "y", "z"][a]),
                )),
                Some(c) => match parse_number(&c.text, self.decimal_comma) {
                    // No tracker reads a point a kilometre away (a laser tracker's range is
                    // tens of metres): a number that large is a fault of the file.
                    Ok(v) if (v * factor).abs() > MAX_READING_MM => errs.push(FileError::bad(
                        path,
                        Some(line),
                        Some(&self.name_of(k)),
                        format!(
                            "column {}: `{}` is {:.3e} mm; expected a tracker reading within 1 km",
                            c.col,
                            c.text,
                            v * factor
                        ),
                    )),
                    Ok(v) => xyz[a] = v * factor,
                    Err(msg) => errs.push(FileError::bad(
                        path,
                        Some(line),
                        Some(&self.name_of(k)),
                        format!(
                            "column {}: {msg}; expected the {} coordinate in {unit_name}",
                            c.col,
                            ["x", "y", "z"][a]
                        ),
                    )),
                },
            }
        }
        xyz
    }
}
