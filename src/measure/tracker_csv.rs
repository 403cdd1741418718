//! Tracker exports: `label,x_mm,y_mm,z_mm` CSV (header required; z optional = planar;
//! extra columns ignored), and the joint readings `q1_mm,q2_mm,q3_mm` at the assistant pose.

use super::TrackerPoint;
use crate::files::{CsvTable, FileError};
use crate::model::Joints;
use std::path::Path;

/// Is this one of model.md's labels (`W_cso`, `W_csx`, `W_csy`, `X_*`, `Y_*`, `Z_*`,
/// `B1..B3`, `C1..C3`, `P`)?
pub fn is_known_label(label: &str) -> bool {
    matches!(label, "W_cso" | "W_csx" | "W_csy" | "B1" | "B2" | "B3" | "C1" | "C2" | "C3" | "P")
        || ["X_", "Y_", "Z_"].iter().any(|p| label.strip_prefix(p).is_some_and(|s| !s.is_empty()))
}

/// A reading with the line it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackerReading {
    pub point: TrackerPoint,
    pub line: usize,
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
    /// No `z_mm` column: a planar export (z = 0).
    pub planar: bool,
}

impl TrackerFile {
    /// The known readings as plain points.
    pub fn points(&self) -> Vec<TrackerPoint> {
        self.readings.iter().map(|r| r.point.clone()).collect()
    }
}

/// Parse a tracker CSV. Every bad row is reported (all at once), naming file, line, field.
pub fn parse_tracker_csv(path: &Path, text: &str) -> Result<TrackerFile, FileError> {
    let t = CsvTable::parse(path, text, &["label", "x_mm", "y_mm"])?;
    let planar = !t.has_column("z_mm");
    let mut out = TrackerFile { planar, ..Default::default() };
    let mut errors = Vec::new();
    for row in t.rows() {
        let res = (|| {
            let label = row.required_text("label")?.to_string();
            let x = row.number("x_mm")?;
            let y = row.number("y_mm")?;
            let z = if planar { 0.0 } else { row.number("z_mm")? };
            Ok::<_, FileError>(TrackerReading {
                point: TrackerPoint { label, x_mm: x, y_mm: y, z_mm: z },
                line: row.line,
            })
        })();
        match res {
            Ok(r) if is_known_label(&r.point.label) => out.readings.push(r),
            Ok(r) => out.set_aside.push(r),
            Err(e) => errors.push(e),
        }
    }
    match errors.len() {
        0 => {}
        1 => return Err(errors.remove(0)),
        _ => return Err(FileError::Many(errors)),
    }
    let mut unknown: Vec<(String, Vec<usize>)> = Vec::new();
    for r in &out.set_aside {
        match unknown.iter_mut().find(|(l, _)| *l == r.point.label) {
            Some((_, lines)) => lines.push(r.line),
            None => unknown.push((r.point.label.clone(), vec![r.line])),
        }
    }
    for (label, lines) in unknown {
        let lines: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
        out.warnings.push(format!(
            "{}: unknown label `{label}` (line {}); kept aside, not used. Known: W_cso, W_csx, W_csy, X_*, Y_*, Z_*, B1..B3, C1..C3, P",
            path.display(),
            lines.join(", ")
        ));
    }
    if out.readings.is_empty() {
        return Err(FileError::bad(path, None, Some("label"), "no point with a known label; nothing to derive from"));
    }
    Ok(out)
}

/// Read a tracker CSV file.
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
    match errors.len() {
        0 if out.is_empty() => {
            // The line where the first reading was expected: after the header and anything else.
            let line = text.lines().count() + 1;
            Err(FileError::bad(
                path,
                Some(line),
                None,
                "no joint readings; expected a q1_mm,q2_mm,q3_mm row after the header",
            ))
        }
        0 => Ok(out),
        1 => Err(errors.remove(0)),
        _ => Err(FileError::Many(errors)),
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
        assert!(e.contains("missing column(s) y_mm"), "{e}");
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
}
