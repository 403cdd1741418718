//! The joint readings at the assistant pose (`q1_mm,q2_mm,q3_mm`) read, and the CSV text
//! of points and joints written (full precision, for the simulated campaign's files).

use crate::files::{CsvTable, FileError};
use crate::measure::TrackerPoint;
use crate::model::Joints;
use std::path::Path;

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
