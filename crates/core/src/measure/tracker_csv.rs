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
pub mod names;
pub mod scale;
mod table;
pub mod units;

pub use detected::{Detected, HeaderAt};
pub use dialect::Delimiter;
pub use table::{RawRow, Table, parse_table};
pub use units::{Unit, UnitSource};

use super::TrackerPoint;
use crate::files::{CsvTable, FileError};
use crate::measure::labels::{PLATFORM_LABELS, SLIDER_LABELS, WORLD_LABELS};
use crate::model::Joints;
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

/// A parsed tracker file.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TrackerFile {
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

impl TrackerFile {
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
pub fn parse_tracker_csv(path: &Path, text: &str) -> Result<TrackerFile, FileError> {
    let (mut rows, mut detected) = parse_rows(path, text)?;
    refuse_twice_in_a_group(path, &rows)?;
    map_repeated(path, &mut rows, &mut detected)?;
    let mut out = TrackerFile { planar: detected.planar, ..Default::default() };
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
pub fn read_tracker_csv(path: &Path) -> Result<TrackerFile, FileError> {
    parse_tracker_csv(path, &crate::files::read_text(path)?)
}

/// Parse joint readings `q1_mm,q2_mm,q3_mm`, one row per round.
pub fn parse_joints_csv(path: &Path, text: &str) -> Result<Vec<Joints>, FileError> {
    let t = CsvTable::parse(path, text, &["q1_mm", "q2_mm", "q3_mm"])?;
    let mut out = Vec::new();
    let mut errors = Vec::new();
    for row in t.rows() {
        match (row.number("q1_mm"), row.number("q2_mm"), row.number("q3_mm")) {
            (Ok(a), Ok(b), Ok(c)) => out.push(Joints([a, b, c])),
            (a, b, c) => errors.extend([a.err(), b.err(), c.err()].into_iter().flatten()),
        }
    }
    FileError::all(errors)?;
    match out.len() {
        0 => {
            // The line where the first reading was expected: after the header and anything else.
            let line = text.lines().count() + 1;
            Err(FileError::bad(
                path,
                Some(line),
                None,
                "no joint readings; expected a q1_mm,q2_mm,q3_mm row after the header",
            ))
        }
        _ => Ok(out),
    }
}

/// Read joint readings from a file.
pub fn read_joints_csv(path: &Path) -> Result<Vec<Joints>, FileError> {
    parse_joints_csv(path, &crate::files::read_text(path)?)
}

/// CSV text of tracker points (`label,x_mm,y_mm,z_mm`, full precision).
pub fn tracker_csv(points: &[TrackerPoint]) -> String {
    use crate::files::exact;
    let mut s = String::from("label,x_mm,y_mm,z_mm\n");
    for p in points {
        s += &format!("{},{},{},{}\n", p.label, exact(p.x_mm), exact(p.y_mm), exact(p.z_mm));
    }
    s
}

/// CSV text of joint readings (`q1_mm,q2_mm,q3_mm`, full precision).
pub fn joints_csv(rows: &[Joints]) -> String {
    use crate::files::exact;
    let mut s = String::from("q1_mm,q2_mm,q3_mm\n");
    for q in rows {
        s += &format!("{},{},{}\n", exact(q.0[0]), exact(q.0[1]), exact(q.0[2]));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn planar_file_with_extra_columns_and_unknown_label() {
        let text = "label,x_mm,y_mm,quality\nP,1.5,2,good\nQ9,0,0,x\nX_L,-181.86,-105,\nQ9,1,1,\n";
        let f = parse_tracker_csv(Path::new("t.csv"), text).unwrap();
        assert!(f.planar);
        assert_eq!(f.readings.len(), 2);
        assert_eq!(f.readings[1].line, 4);
        assert_eq!(f.set_aside.len(), 2);
        assert_eq!(f.warnings.len(), 1);
        assert!(f.warnings[0].contains("unknown label `Q9` (line 3, 5)"), "{}", f.warnings[0]);
    }

    #[test]
    fn bad_rows_are_all_reported_with_line_and_field() {
        let text = "label,x_mm,y_mm,z_mm\nP,1,2,3\nC1,abc,2,3\nC2,1,NaN,3\nC3,1,2,inf\n";
        let e = parse_tracker_csv(Path::new("t.csv"), text).unwrap_err().to_string();
        assert!(e.contains("t.csv, line 3, field `x_mm`") && e.contains("not a number"), "{e}");
        assert!(e.contains("line 4, field `y_mm`") && e.contains("line 5, field `z_mm`"), "{e}");
        let e = parse_tracker_csv(Path::new("t.csv"), "label,x_mm\nP,1\n").unwrap_err().to_string();
        assert!(e.contains("t.csv, line 1, field `y`: no y column"), "{e}");
    }

    #[test]
    fn round_trip_and_joints() {
        let pts = vec![TrackerPoint { label: "W_cso".into(), x_mm: 0.1, y_mm: -1.0 / 3.0, z_mm: 2.0 }];
        let f = parse_tracker_csv(Path::new("t.csv"), &tracker_csv(&pts)).unwrap();
        assert_eq!(f.points(), pts);
        let q = vec![Joints([126.2, 126.3, 1.0 / 7.0])];
        assert_eq!(parse_joints_csv(Path::new("q.csv"), &joints_csv(&q)).unwrap(), q);
        let e = parse_joints_csv(Path::new("q.csv"), "q1_mm,q2_mm,q3_mm\n1,x,2\n").unwrap_err().to_string();
        assert!(e.contains("q.csv, line 2, field `q2_mm`"), "{e}");
        assert!(is_known_label("Z_7") && !is_known_label("Z_") && !is_known_label("B4"));
    }

    fn fixture(name: &str) -> (std::path::PathBuf, String) {
        let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/tracker").join(name);
        let text = std::fs::read_to_string(&p).unwrap();
        (p, text)
    }

    fn read(name: &str) -> TrackerFile {
        let (p, text) = fixture(name);
        parse_tracker_csv(&p, &text).unwrap_or_else(|e| panic!("{name}: {e}"))
    }

    /// The readings of `name` are those of the plain reference file, label by label and in
    /// order, within `tol_mm`.
    fn same_as_reference(name: &str, tol_mm: f64) -> TrackerFile {
        let want = read("reference.csv").points();
        let f = read(name);
        let got = f.points();
        assert_eq!(got.len(), want.len(), "{name}");
        for (g, w) in got.iter().zip(&want) {
            assert_eq!(g.label, w.label, "{name}");
            let d = [(g.x_mm - w.x_mm).abs(), (g.y_mm - w.y_mm).abs(), (g.z_mm - w.z_mm).abs()];
            assert!(d.iter().all(|d| *d <= tol_mm), "{name}: {g:?} vs {w:?}");
        }
        f
    }

    #[test]
    fn spatialanalyzer_ascii_export() {
        let f = same_as_reference("sa_ascii.txt", 0.0);
        let d = &f.detected;
        assert_eq!((d.delimiter, d.decimal_comma, d.comment_lines), (Delimiter::Whitespace, false, 3));
        assert_eq!(d.header, HeaderAt::Comment(3));
        assert!(d.sa_layout && !d.planar);
        assert_eq!(d.groups, ["A::Round1", "A::Round2"]);
        assert_eq!(d.units, UnitSource::Comment { unit: Unit::Mm, line: 2, text: "Units: Millimeters".into() });
        let line = d.to_string();
        assert!(line.starts_with("whitespace-separated, decimal point, 3 comment line(s); columns Collection Group Target X Y Z (named by comment line 3), SpatialAnalyzer layout"), "{line}");
        assert!(line.contains("2 group(s) (A::Round1, A::Round2)") && line.contains("millimetres (line 2"), "{line}");
        assert!(f.warnings.is_empty(), "{:?}", f.warnings);
    }

    #[test]
    fn spatialanalyzer_csv_and_headerless() {
        let f = same_as_reference("sa_export.csv", 0.0);
        assert_eq!((f.detected.delimiter, f.detected.header.clone()), (Delimiter::Comma, HeaderAt::Line(1)));
        assert!(f.detected.sa_layout && f.detected.groups.len() == 2);
        let f = same_as_reference("sa_headerless.txt", 0.0);
        assert_eq!(f.detected.header, HeaderAt::Position);
        assert_eq!(f.detected.columns, ["Collection", "Group", "Target", "X", "Y", "Z"]);
        assert!(f.detected.to_string().contains("no header, columns by position"), "{}", f.detected);
    }

    #[test]
    fn semicolons_with_decimal_commas_and_tabs() {
        let f = same_as_reference("semicolon_decimal_comma.csv", 0.0);
        assert_eq!((f.detected.delimiter, f.detected.decimal_comma), (Delimiter::Semicolon, true));
        assert!(
            f.detected.to_string().starts_with("semicolon-separated, decimal comma; columns Name X Y Z"),
            "{}",
            f.detected
        );
        let f = same_as_reference("tab_separated.txt", 0.0);
        assert_eq!((f.detected.delimiter, f.detected.decimal_comma), (Delimiter::Tab, false));
        // Blank-separated decimal commas, no header.
        let f = parse_tracker_csv(Path::new("w.txt"), "P 1,5 -2,25 0,5\nC1 4 5 6\n").unwrap();
        assert_eq!((f.detected.delimiter, f.detected.decimal_comma), (Delimiter::Whitespace, true));
        assert_eq!((f.readings[0].point.x_mm, f.readings[0].point.y_mm), (1.5, -2.25));
    }

    #[test]
    fn qualified_names_keep_the_point_name() {
        let f = same_as_reference("sa_qualified_names.csv", 0.0);
        let d = &f.detected;
        assert_eq!(d.qualified, Some(("A::Assist1::W_cso".into(), "W_cso".into())));
        assert_eq!(d.groups, ["A::Assist1", "A::Assist2"]);
        assert_eq!(d.units, UnitSource::Header(Unit::Mm));
        assert!(d.to_string().contains("`A::Assist1::W_cso` read as W_cso"), "{d}");
    }

    #[test]
    fn inches_are_converted_from_the_header_or_a_comment() {
        // Seven decimals of an inch: 1.3e-5 mm at most.
        let f = same_as_reference("inches_header.csv", 2e-5);
        assert_eq!(f.detected.units, UnitSource::Header(Unit::Inch));
        assert!(f.detected.to_string().contains("inches (column headers), converted to mm"), "{}", f.detected);
        let f = same_as_reference("inches_comment.txt", 2e-5);
        assert!(matches!(f.detected.units, UnitSource::Comment { unit: Unit::Inch, line: 1, .. }));
        let m = parse_tracker_csv(Path::new("m.csv"), "label,X [m],Y [m]\nP,0.0125,-0.5\n").unwrap();
        assert_eq!((m.readings[0].point.x_mm, m.readings[0].point.y_mm), (12.5, -500.0));
        assert!(m.planar);
    }

    #[test]
    fn disagreeing_units_are_refused_naming_the_lines() {
        let e = parse_tracker_csv(Path::new("u.csv"), "// Units: Inches\nlabel,x_mm,y_mm\nP,1,2\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("u.csv, line 1") && e.contains("says inches, but the column headers say millimetres"),
            "{e}"
        );
        let e = parse_tracker_csv(Path::new("u.csv"), "label,x_mm,y_in\nP,1,2\n").unwrap_err().to_string();
        assert!(e.contains("u.csv, line 1, field `y_in`") && e.contains("expected one unit"), "{e}");
        let e = parse_tracker_csv(Path::new("u.csv"), "# units: mm\n# Units: Inches\nlabel,x,y\nP,1,2\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("u.csv, line 2") && e.contains("line 1 `units: mm`"), "{e}");
    }

    #[test]
    fn numbered_names_are_rounds_not_guide_points() {
        let f = same_as_reference("numbered_rounds.csv", 0.0);
        assert!(f.readings.iter().all(|r| !r.point.label.ends_with("_1") && !r.point.label.ends_with("_2")));
        let n = &f.detected.numbered;
        assert_eq!(n.len(), 16);
        assert_eq!(n.iter().find(|(b, _)| b == "X_L").unwrap().1, [1, 2]);
        assert!(f.detected.to_string().contains("W_cso_1..W_cso_2 as 2 round(s) of W_cso"), "{}", f.detected);
        // Numbers out of file order: the rounds follow the numbers.
        let f = parse_tracker_csv(Path::new("n.csv"), "name,x,y\nP_2,2,0\nC1_1,5,5\nP_1,1,0\nC1_2,6,6\n").unwrap();
        let p: Vec<f64> = f.readings.iter().filter(|r| r.point.label == "P").map(|r| r.point.x_mm).collect();
        assert_eq!(p, [1.0, 2.0]);
        // A guide point's own number is not a round: X_2 is guide point 2 of X.
        let f = parse_tracker_csv(Path::new("n.csv"), "name,x,y\nX_2,1,0\nX_3,2,0\n").unwrap();
        assert!(f.detected.numbered.is_empty() && f.readings[0].point.label == "X_2");
    }

    #[test]
    fn plain_and_numbered_together_are_refused() {
        let (p, text) = fixture("numbered_mixed.csv");
        let e = parse_tracker_csv(&p, &text).unwrap_err().to_string();
        assert!(e.contains("numbered_mixed.csv, line 2, field `label`: `W_cso` is read plain here and numbered as `W_cso_1` on line 18"), "{e}");
    }

    #[test]
    fn errors_name_line_field_and_column() {
        let e =
            parse_tracker_csv(Path::new("t.txt"), "Name X Y Z\nP 1 2 3\nC1 1 zz 3\nC2 1 2\n").unwrap_err().to_string();
        assert!(
            e.contains("t.txt, line 3, field `Y`: column 6: `zz` is not a number; expected the y coordinate"),
            "{e}"
        );
        assert!(e.contains("t.txt, line 4, field `Z`: column 7: empty; expected the z coordinate"), "{e}");
        let e = parse_tracker_csv(Path::new("t.csv"), "Name;X;Y\nP;1,5;2.5\n").unwrap_err().to_string();
        assert!(e.contains("line 2, field `Y`: column 7: `2.5` has a decimal point"), "{e}");
        let e = parse_tracker_csv(Path::new("t.csv"), "label,x,y\nP,1,5,2\n").unwrap_err().to_string();
        assert!(e.contains("t.csv, line 2: column 7: 4 cells where the columns are label x y (a decimal comma"), "{e}");
        let e = parse_tracker_csv(Path::new("t.csv"), "P 1 2 3 4\n").unwrap_err().to_string();
        assert!(e.contains("t.csv, line 1: no header, and 1 name cell(s) then 4 number(s)"), "{e}");
        let e = parse_tracker_csv(Path::new("t.csv"), "// only a comment\n").unwrap_err().to_string();
        assert!(e.contains("t.csv: no data lines"), "{e}");
        let e = parse_tracker_csv(Path::new("t.csv"), "a,b\n1,2\n").unwrap_err().to_string();
        assert!(e.contains("t.csv, line 1") && e.contains("no header"), "{e}");
    }

    #[test]
    fn inch_numbers_under_a_plain_header_are_refused_naming_inches() {
        // The reported bug: `label,x,y,z` over inch values was taken as mm.
        let nominal = crate::model::Params::nominal();
        let (p, text) = fixture("inches_unnamed.csv");
        let f = parse_tracker_csv(&p, &text).unwrap();
        assert_eq!(f.detected.units, UnitSource::Unstated);
        let e = scale::check_scale(&f, &p, 20.0, &nominal).unwrap_err().to_string();
        assert!(e.contains("inches_unnamed.csv, field `units`: the numbers look like inches, not millimetres"), "{e}");
        assert!(e.contains("no unit is named") && e.contains("`x_in`") && e.contains("// Units: inches"), "{e}");
        // W_cso-W_csx reads 20 / 25.4 = 0.787 where the design has 20 mm.
        assert!(e.contains("W_cso-W_csx is 0.78") && e.contains("where the design has 20.000 mm"), "{e}");
        // Named: converted and then agreeing.
        for name in ["inches_header.csv", "inches_comment.txt", "reference.csv", "sa_ascii.txt"] {
            let (p, text) = fixture(name);
            let note = scale::check_scale(&parse_tracker_csv(&p, &text).unwrap(), &p, 20.0, &nominal).unwrap().unwrap();
            let unit = if name.starts_with("inches") { "inches" } else { "millimetres" };
            assert!(note.starts_with(&format!("the geometry agrees with {unit}: W_cso-W_csx 20.00")), "{name}: {note}");
        }
        // Metres with no unit named; mm under an inch header.
        let (_, mm) = fixture("reference.csv");
        let m: String = mm
            .lines()
            .skip(3)
            .map(|l| {
                let c: Vec<&str> = l.split(',').collect();
                let v = |k: usize| c[k].parse::<f64>().unwrap() / 1000.0;
                format!("{},{},{},{}\n", c[0], v(1), v(2), v(3))
            })
            .collect();
        let f = parse_tracker_csv(Path::new("m.csv"), &format!("label,x,y,z\n{m}")).unwrap();
        let e = scale::check_scale(&f, Path::new("m.csv"), 20.0, &nominal).unwrap_err().to_string();
        assert!(e.contains("look like metres"), "{e}");
        let f = parse_tracker_csv(Path::new("i.csv"), &mm.replace("x_mm,y_mm,z_mm", "x_in,y_in,z_in")).unwrap();
        let e = scale::check_scale(&f, Path::new("i.csv"), 20.0, &nominal).unwrap_err().to_string();
        assert!(
            e.contains("look like millimetres, not inches") && e.contains("the file says inches (column headers)"),
            "{e}"
        );
        // Nothing to compare: no verdict.
        let f = parse_tracker_csv(Path::new("g.csv"), "label,x,y\nX_L,1,2\nX_R,3,4\n").unwrap();
        assert_eq!(scale::check_scale(&f, Path::new("g.csv"), 20.0, &nominal).unwrap(), None);
    }

    #[test]
    fn spatialanalyzer_unique_names_are_rounds_of_their_label() {
        // SpatialAnalyzer's user manual, ASCII import, "Ensure unique names": "If there is a
        // naming conflict, the offending point will have an asterisk appended." A second round
        // imported into the same group is W_cso*, X_L*, ...: readings of W_cso, X_L.
        let f = same_as_reference("sa_unique_names.txt", 0.0);
        assert_eq!(f.detected.starred.len(), 16);
        assert!(f.set_aside.is_empty() && f.warnings.is_empty(), "{:?}", f.warnings);
        assert!(
            f.detected.to_string().contains("SpatialAnalyzer unique names read as rounds of their label: W_cso* (1)"),
            "{}",
            f.detected
        );
        // Three readings: W_cso, W_cso*, W_cso** are rounds 1, 2, 3 in the order of their stars.
        let f = parse_tracker_csv(Path::new("s.txt"), "Name X Y Z\nP** 3 0 0\nP 1 0 0\nP* 2 0 0\nC1 5 5 0\n").unwrap();
        let xs: Vec<f64> = f.readings.iter().filter(|r| r.point.label == "P").map(|r| r.point.x_mm).collect();
        assert_eq!(xs, [1.0, 2.0, 3.0]);
    }

    #[test]
    fn a_guide_point_is_l_r_or_a_number_and_any_other_name_is_named_and_never_used() {
        // X_L_old (0.2 mm off) and X_Lb are no guide points: set aside, named in the detection
        // line; the derivation reads exactly the reference readings.
        let f = same_as_reference("sa_unique_stray.txt", 0.0);
        let unknown: Vec<&str> = f.set_aside.iter().map(|r| r.point.label.as_str()).collect();
        assert_eq!(unknown, ["X_L_old", "X_Lb"]);
        let line = f.detected.to_string();
        assert!(line.contains("NOT USED, names prrcal does not know: `X_L_old` (line 37), `X_Lb` (line 38)"), "{line}");
        for (label, known) in [
            ("X_L", true),
            ("X_R", true),
            ("X_17", true),
            ("Z_3", true),
            ("X_L_old", false),
            ("X_Lb", false),
            ("Y_", false),
            ("Y_2a", false),
            ("X_L*", false),
        ] {
            assert_eq!(is_known_label(label), known, "{label}");
        }
        // Through the derivation: the stray reading moves nothing.
        let a = crate::measure::assist::assist(
            &crate::measure::assist::AssistInput::from_file(&f, vec![]),
            &Default::default(),
        )
        .unwrap();
        let r = crate::measure::assist::assist(
            &crate::measure::assist::AssistInput::from_file(&read("reference.csv"), vec![]),
            &Default::default(),
        )
        .unwrap();
        assert_eq!(a.assist.params, r.assist.params);
    }

    #[test]
    fn labels_in_another_case_are_read_as_model_md_writes_them() {
        let f = same_as_reference("case_labels.csv", 0.0);
        assert!(f.set_aside.is_empty());
        let line = f.detected.to_string();
        assert!(line.contains("labels in another case: `W_CSO` as W_cso"), "{line}");
        assert_eq!(recased_label("x_l"), Some("X_L".into()));
        assert_eq!(recased_label("z_12"), Some("Z_12".into()));
        assert_eq!(recased_label("W_cso"), None);
        assert_eq!(recased_label("Q9"), None);
        assert_eq!(normalized_label("x_l_2*"), ("X_L_2".into(), 1));
    }

    #[test]
    fn leica_powerinspect_units_lines_and_blank_names_are_read() {
        // Leica's job export (LS10 manual: `PtID East North Height Code`).
        let f = same_as_reference("leica_ptid.txt", 0.0);
        assert_eq!(f.detected.header, HeaderAt::Line(1));
        assert!(
            f.detected.to_string().contains("columns PtID East North Height (header line 1)")
                && f.detected.ignored == ["Code"],
            "{}",
            f.detected
        );
        // PowerInspect's point export: name, X Y Z, I J K, offset, tolerances, SP.
        let f = same_as_reference("powerinspect.txt", 0.0);
        assert!(
            f.detected.to_string().contains("ignored after the coordinates: PowerInspect's normal I J K"),
            "{}",
            f.detected
        );
        // `Units: Inches` without `//`: a unit line, converted.
        let f = same_as_reference("units_line_inches.txt", 2e-5);
        assert!(
            matches!(f.detected.units, UnitSource::Comment { unit: Unit::Inch, line: 1, .. }),
            "{:?}",
            f.detected.units
        );
        // `, ` separators with names holding blanks: comma-separated; the unknown names named.
        let f = same_as_reference("comma_blank_names.csv", 0.0);
        assert_eq!(f.detected.delimiter, Delimiter::Comma);
        assert_eq!(f.set_aside.iter().map(|r| r.point.label.as_str()).collect::<Vec<_>>(), ["Point 1", "Nest 4"]);
        // A group name with a blank in a blank-separated SpatialAnalyzer export.
        let f = same_as_reference("sa_group_blanks.txt", 0.0);
        assert_eq!(f.detected.groups, ["A::Round 1", "A::Round 2"]);
        // A line that fits no layout says what it looks like.
        let e = parse_tracker_csv(Path::new("t.txt"), "W_cso 1 2 3 4 5 SP 6\n").unwrap_err().to_string();
        assert!(e.contains("1 name cell(s) then 5 number(s), then 2 more cell(s)"), "{e}");
    }

    #[test]
    fn a_label_twice_in_one_group_is_refused_and_a_missing_round_named() {
        let (p, text) = fixture("twice_in_a_group.txt");
        let e = parse_tracker_csv(&p, &text).unwrap_err().to_string();
        assert!(e.contains("line 13, field `label`: `B1` is read twice in group `A::Round1` (lines 12 and 13)"), "{e}");
        let f = read("missing_reading.txt");
        assert!(f.warnings.iter().any(|w| w.contains("`B2` has no reading in group `A::Round2`")), "{:?}", f.warnings);
        let r = crate::measure::assist::assist(
            &crate::measure::assist::AssistInput::from_file(&f, vec![]),
            &Default::default(),
        )
        .unwrap();
        assert!(
            r.notes.iter().any(|n| n.contains("B2 has no reading in round 2 (group `A::Round2`)")),
            "{:?}",
            r.notes
        );
        // Without groups: the label, its count and its lines.
        let f = parse_tracker_csv(Path::new("t.csv"), "label,x,y\nP,0,0\nC1,1,1\nP,0,0.001\n").unwrap();
        let r = crate::measure::assist::assist(
            &crate::measure::assist::AssistInput::from_file(&f, vec![]),
            &Default::default(),
        )
        .unwrap();
        assert!(
            r.notes.iter().any(|n| n
                .contains("C1 is read 1 time(s) (line 3) where other labels are read 2 times: round 2 of C1 missing")),
            "{:?}",
            r.notes
        );
    }

    #[test]
    fn a_3d_export_without_w_points_is_refused() {
        let f = read("no_w_points_3d.csv");
        let e = crate::measure::assist::assist(
            &crate::measure::assist::AssistInput::from_file(&f, vec![]),
            &Default::default(),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("not in the world frame") && e.contains("no W points"), "{e}");
        // A planar export (the paper's Table 5) is in the world frame already: read.
        let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/paper/table5.csv");
        let t5 = read_tracker_csv(&p).unwrap();
        assert!(
            crate::measure::assist::assist(
                &crate::measure::assist::AssistInput::from_file(&t5, vec![]),
                &Default::default()
            )
            .is_ok()
        );
    }

    #[test]
    fn a_fault_in_every_row_is_said_once_with_its_count() {
        let (p, text) = fixture("thousands_separators.csv");
        let e = parse_tracker_csv(&p, &text).unwrap_err().to_string();
        assert_eq!(e.lines().count(), 1, "{e}");
        assert!(e.contains("line 3, field `x_mm`: column 7: `20,000.0` is not a number"), "{e}");
        assert!(e.contains("[the same fault in 22 rows: lines 3, 6, 7, 8, 11, 12, ... 33]"), "{e}");
    }
}
