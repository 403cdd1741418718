//! Tracker exports as they come, one reading per line, in any of these dialects:
//! - delimiters: comma (with or without a blank after it), semicolon, tab, or runs of blanks
//!   (SpatialAnalyzer's ASCII export); decimal commas where the delimiter is not a comma;
//! - comment lines starting `//` or `#` (a comment may name the columns or the unit), and a
//!   line `Units: Inches` without a marker;
//! - a header naming the point (label, name, target, point, PtID) and x, y[, z] with or
//!   without a unit (`x_mm`, `X [mm]`, `x_in`), or Leica's East, North, Height;
//!   SpatialAnalyzer's Collection Group Target X Y Z; or no header, the columns told by
//!   position (`Name X Y Z`, `Collection Group Target X Y Z`, group names with blanks,
//!   trailing codes or comments, PowerInspect's `Name X Y Z I J K [offset tol tol] [SP]`);
//! - units from the headers or a comment (`// Units: Inches`), converted to mm;
//! - `::`-qualified names (`A::Assist::W_cso` is W_cso of group `A::Assist`);
//! - names a tracker made unique: numbered (`X_L_1`, `X_L_2`) or, SpatialAnalyzer's
//!   "Ensure unique names", with asterisks appended (`W_cso*`, `W_cso**`): rounds of W_cso;
//! - the labels of docs/model.md#assistant-measurements in another case (`W_CSO`, `x_l`), read
//!   as that section writes them.
//!
//! A label read in several groups (or several times) is a repeated round; read twice in one
//! group under one name it is refused (which reading is the round's cannot be told). Names
//! prrcal does not know are named in what was detected and never used. Also here: the joint
//! readings `q1_mm,q2_mm,q3_mm` at the assistant pose.

mod detected;
mod dialect;
mod joints;
pub mod names;
pub mod scale;
mod table;
pub mod units;

pub use detected::{Detected, HeaderAt};
pub use dialect::Delimiter;
pub use joints::{joints_csv, parse_joints_csv, read_joints_csv, tracker_csv};
pub use table::{RawRow, Table, parse_table};
pub use units::{Unit, UnitSource};

use super::TrackerPoint;
use crate::files::FileError;
use crate::measure::labels::{PLATFORM_LABELS, SLIDER_LABELS, WORLD_LABELS};
use std::path::Path;

/// The labels of docs/model.md#assistant-measurements other than the guide points.
fn fixed_labels() -> impl Iterator<Item = &'static str> {
    WORLD_LABELS.into_iter().chain(SLIDER_LABELS).chain(PLATFORM_LABELS)
}

/// Is this one of the labels of docs/model.md#assistant-measurements (`W_cso`, `W_csx`,
/// `W_csy`, `B1..B3`, `C1..C3`, `P`, and
/// the guide points `X_L`, `X_R` and `X_n` with `n` digits, likewise `Y_`, `Z_`)? A guide
/// point's suffix is L, R or a number, nothing else: `X_L_old` or `X_Lb` is not a guide point.
pub fn is_known_label(label: &str) -> bool {
    fixed_labels().any(|l| l == label)
        || ["X_", "Y_", "Z_"].iter().any(|p| {
            label
                .strip_prefix(p)
                .is_some_and(|s| s == "L" || s == "R" || (!s.is_empty() && s.chars().all(|c| c.is_ascii_digit())))
        })
}

/// The label as docs/model.md#assistant-measurements writes it when `label` is one of them in another case (`W_CSO`,
/// `x_l`, `p`, `c2`); `None` when it is written right already or is none of them.
pub fn recased_label(label: &str) -> Option<String> {
    if is_known_label(label) {
        return None;
    }
    let upper = label.to_ascii_uppercase();
    if let Some(l) = fixed_labels().find(|l| l.to_ascii_uppercase() == upper) {
        return Some(l.to_string());
    }
    let canon = format!("{}_{}", upper.get(..1)?, upper.get(2..)?);
    (upper.as_bytes().get(1) == Some(&b'_') && is_known_label(&canon)).then_some(canon)
}

/// A reading with the line it came from (and its group, when the file has them).
#[derive(Debug, Clone, PartialEq)]
pub struct TrackerReading {
    pub point: TrackerPoint,
    pub line: usize,
    /// SpatialAnalyzer's `Collection::Group` (or a name's `::` qualifier).
    pub group: Option<String>,
}

/// What a tracker export holds, parsed: its readings and what was detected (the file
/// itself, followed as it grows, is `bench::TrackerFile`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TrackerReadings {
    /// Readings with known labels, in file order.
    pub readings: Vec<TrackerReading>,
    /// Readings with labels prrcal does not know: kept aside, not used.
    pub set_aside: Vec<TrackerReading>,
    /// One warning per unknown label, naming it and its lines.
    pub warnings: Vec<String>,
    /// No z column: a planar export (z = 0).
    pub planar: bool,
    /// What the reader found.
    pub detected: Detected,
    /// Every reading, known labels or not, in file order (a numbered or starred name's
    /// readings in the order of their numbers, in the places they hold in the file).
    pub all: Vec<TrackerReading>,
}

impl TrackerReadings {
    /// The known readings as plain points.
    pub fn points(&self) -> Vec<TrackerPoint> {
        self.readings.iter().map(|r| r.point.clone()).collect()
    }

    /// Every reading (known labels or not) in file order.
    pub fn all_readings(&self) -> Vec<&TrackerReading> {
        self.all.iter().collect()
    }
}

/// The label a reading counts as: a known name with a number appended (`X_L_2`, `P_3`) is
/// that name (the number is its round); `None` when the name is not numbered so.
pub fn unnumbered(label: &str) -> Option<(&str, u32)> {
    names::numbered(label).filter(|(base, _)| is_known_label(base))
}

/// What a name as written counts as: SpatialAnalyzer's unique-name asterisks removed (their
/// count), a known label in another case written as docs/model.md#assistant-measurements
/// writes it (`x_l_2` is `X_L_2`).
/// Returns the label and the number of asterisks.
pub fn normalized_label(written: &str) -> (String, usize) {
    let (base, stars) = names::strip_unique_suffix(written);
    let recase = |l: &str| recased_label(l).unwrap_or_else(|| l.to_string());
    let label = match names::numbered(base) {
        Some((b, n)) if !is_known_label(b) && recased_label(b).is_some() => format!("{}_{n}", recase(b)),
        _ => recase(base),
    };
    (label, stars)
}

/// Every data row of a tracker export, each parsed on its own (`::` qualifiers removed,
/// unique-name suffixes, numbers and case mapped to the label), with what was detected. For a
/// file that grows (the TUI's watched file), where a bad row must not hide the rows after it.
pub fn parse_tracker_rows(
    path: &Path,
    text: &str,
) -> Result<(Detected, Vec<Result<TrackerReading, FileError>>), FileError> {
    let t = parse_table(path, text)?;
    let rows = t
        .rows
        .into_iter()
        .map(|r| {
            r.map(|r| {
                let (label, _) = normalized_label(&r.label);
                let label = unnumbered(&label).map_or(label.as_str(), |(b, _)| b).to_string();
                TrackerReading {
                    point: TrackerPoint { label, x_mm: r.xyz[0], y_mm: r.xyz[1], z_mm: r.xyz[2] },
                    line: r.line,
                    group: r.group,
                }
            })
        })
        .collect();
    Ok((t.detected, rows))
}

/// Repeated readings a tracker named apart, to rounds: numbered names (`X_L_1`, `X_L_2`) and
/// SpatialAnalyzer's unique-name asterisks (`W_cso`, `W_cso*`, `W_cso**`). Each base's
/// readings take, in the places they hold in the file, the order of their numbers (or of their
/// asterisks): round k is the k-th. A base read both plain and numbered is refused: which
/// reading is which round cannot be told.
fn map_repeated(path: &Path, rows: &mut [RawRow], detected: &mut Detected) -> Result<(), FileError> {
    // Names in another case, each said once (`W_CSO` read as W_cso).
    for r in rows.iter() {
        let written = names::strip_unique_suffix(&r.label).0;
        let written = names::numbered(written)
            .filter(|(b, _)| is_known_label(b) || recased_label(b).is_some())
            .map_or(written, |(b, _)| b);
        if let Some(c) = recased_label(written)
            && !detected.recased.iter().any(|(w, _)| w == written)
        {
            detected.recased.push((written.to_string(), c));
        }
    }
    // (base, rank in the round order, numbered?) of each row that is a reading of a known label.
    let mut keyed: Vec<Option<(String, u32, bool)>> = Vec::with_capacity(rows.len());
    for r in rows.iter() {
        let (label, stars) = normalized_label(&r.label);
        if let Some((base, n)) = unnumbered(&label) {
            keyed.push(Some((base.to_string(), n, true)));
        } else if is_known_label(&label) {
            keyed.push(Some((label, stars as u32, false)));
        } else {
            keyed.push(None);
        }
    }
    let mut bases: Vec<(String, Vec<usize>)> = Vec::new();
    for (k, key) in keyed.iter().enumerate() {
        if let Some((base, _, _)) = key {
            match bases.iter_mut().find(|(b, _)| b == base) {
                Some((_, v)) => v.push(k),
                None => bases.push((base.clone(), vec![k])),
            }
        }
    }
    for (base, idx) in &bases {
        let numbered: Vec<usize> = idx.iter().copied().filter(|&k| keyed[k].as_ref().is_some_and(|x| x.2)).collect();
        let plain = idx.iter().copied().find(|&k| keyed[k].as_ref().is_some_and(|x| !x.2));
        if let (Some(p), Some(&n)) = (plain, numbered.first()) {
            return Err(FileError::bad(
                path,
                Some(rows[p].line),
                Some("label"),
                format!(
                    "`{}` is read plain here and numbered as `{}` on line {}: which reading is which round cannot \
                     be told; name them all `{base}` (a repeated name is a repeated round) or all `{base}_1`, `{base}_2`, ...",
                    rows[p].label, rows[n].label, rows[n].line
                ),
            ));
        }
        let starred = idx.iter().filter(|&&k| keyed[k].as_ref().is_some_and(|x| !x.2 && x.1 > 0)).count();
        let mut ordered: Vec<(u32, RawRow)> =
            idx.iter().map(|&k| (keyed[k].as_ref().map_or(0, |x| x.1), rows[k].clone())).collect();
        ordered.sort_by_key(|(n, r)| (*n, r.line));
        if !numbered.is_empty() {
            detected.numbered.push((base.clone(), ordered.iter().map(|(n, _)| *n).collect()));
        }
        if starred > 0 {
            detected.starred.push((base.clone(), starred));
        }
        for (&k, (_, mut r)) in idx.iter().zip(ordered) {
            r.label = base.clone();
            rows[k] = r;
        }
    }
    Ok(())
}

/// The rows of a tracker export and what was detected in it (readings, `::` names, groups
/// counted); every bad row at once (a fault repeated in every row said once, with its count).
pub fn parse_rows(path: &Path, text: &str) -> Result<(Vec<RawRow>, Detected), FileError> {
    let t = parse_table(path, text)?;
    let mut detected = t.detected;
    let mut rows = Vec::with_capacity(t.rows.len());
    let mut errors = Vec::new();
    for r in t.rows {
        match r {
            Ok(r) => rows.push(r),
            Err(e) => errors.push(e),
        }
    }
    FileError::all(errors)?;
    detected.readings = rows.len();
    detected.qualified = rows.iter().find(|r| r.written != r.label).map(|r| (r.written.clone(), r.label.clone()));
    for r in &rows {
        if let Some(g) = &r.group
            && !detected.groups.contains(g)
        {
            detected.groups.push(g.clone());
        }
    }
    Ok((rows, detected))
}

/// A label read twice under one name in one group: refused, naming both lines (the round it
/// belongs to cannot be told; SpatialAnalyzer itself appends `*` to a second reading).
fn refuse_twice_in_a_group(path: &Path, rows: &[RawRow]) -> Result<(), FileError> {
    let mut seen: Vec<(&Option<String>, String, usize)> = Vec::new();
    let mut errors = Vec::new();
    for r in rows.iter().filter(|r| r.group.is_some()) {
        // The name as it counts (case), its asterisks kept: `W_cso` and `W_cso*` are two readings.
        let (label, stars) = normalized_label(&r.label);
        let key = format!("{label}{}", "*".repeat(stars));
        match seen.iter().find(|(g, l, _)| *g == &r.group && *l == key) {
            Some((g, _, first)) => errors.push(FileError::bad(
                path,
                Some(r.line),
                Some("label"),
                format!(
                    "`{}` is read twice in group `{}` (lines {first} and {}): which reading is the group's cannot be \
                     told; remove one, or give each its own group (or SpatialAnalyzer's unique name `{}*`)",
                    r.label,
                    g.as_deref().unwrap_or(""),
                    r.line,
                    r.label
                ),
            )),
            None => seen.push((&r.group, key, r.line)),
        }
    }
    FileError::all(errors)
}

/// Parse a tracker export (any dialect above). Every bad row is reported (all at once),
/// naming file, line, field and column.
pub fn parse_tracker_csv(path: &Path, text: &str) -> Result<TrackerReadings, FileError> {
    let (mut rows, mut detected) = parse_rows(path, text)?;
    refuse_twice_in_a_group(path, &rows)?;
    map_repeated(path, &mut rows, &mut detected)?;
    let mut out = TrackerReadings { planar: detected.planar, ..Default::default() };
    for r in &rows {
        let reading = TrackerReading {
            point: TrackerPoint { label: r.label.clone(), x_mm: r.xyz[0], y_mm: r.xyz[1], z_mm: r.xyz[2] },
            line: r.line,
            group: r.group.clone(),
        };
        out.all.push(reading.clone());
        if is_known_label(&r.label) { out.readings.push(reading) } else { out.set_aside.push(reading) }
    }
    for r in &out.set_aside {
        match detected.unknown.iter_mut().find(|(l, _)| *l == r.point.label) {
            Some((_, lines)) => lines.push(r.line),
            None => detected.unknown.push((r.point.label.clone(), vec![r.line])),
        }
    }
    for (label, lines) in &detected.unknown {
        let lines: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
        out.warnings.push(format!(
            "{}: unknown label `{label}` (line {}); kept aside, not used. Known: W_cso, W_csx, W_csy, X_L, X_R, X_n \
             (and Y_, Z_), B1..B3, C1..C3, P",
            path.display(),
            lines.join(", ")
        ));
    }
    out.warnings.extend(missing_in_groups(path, &out.readings));
    out.detected = detected;
    if out.readings.is_empty() {
        return Err(FileError::bad(path, None, Some("label"), "no point with a known label; nothing to derive from"));
    }
    Ok(out)
}

/// Groups as rounds: a label the other groups read and one group lacks is named, with the
/// group (a round of it is missing).
fn missing_in_groups(path: &Path, readings: &[TrackerReading]) -> Vec<String> {
    let mut groups: Vec<&str> = Vec::new();
    for r in readings {
        if let Some(g) = r.group.as_deref()
            && !groups.contains(&g)
        {
            groups.push(g);
        }
    }
    if groups.len() < 2 || readings.iter().any(|r| r.group.is_none()) {
        return Vec::new();
    }
    let mut labels: Vec<&str> = Vec::new();
    for r in readings {
        if !labels.contains(&r.point.label.as_str()) {
            labels.push(&r.point.label);
        }
    }
    let missing_of = |l: &str| -> Vec<&str> {
        groups
            .iter()
            .copied()
            .filter(|g| !readings.iter().any(|r| r.point.label == l && r.group.as_deref() == Some(*g)))
            .collect()
    };
    // The groups are rounds when some label is read in every one of them.
    if labels.iter().all(|l| !missing_of(l).is_empty()) {
        return Vec::new();
    }
    let mut out = Vec::new();
    for l in labels {
        let missing = missing_of(l);
        if !missing.is_empty() {
            out.push(format!(
                "{}: `{l}` has no reading in group{} {} (the other {} group(s) read it): that round of {l} is missing",
                path.display(),
                if missing.len() > 1 { "s" } else { "" },
                missing.iter().map(|g| format!("`{g}`")).collect::<Vec<_>>().join(", "),
                groups.len() - missing.len()
            ));
        }
    }
    out
}

/// Read a tracker export.
pub fn read_tracker_csv(path: &Path) -> Result<TrackerReadings, FileError> {
    parse_tracker_csv(path, &crate::files::read_text(path)?)
}

#[cfg(test)]
mod tests;
