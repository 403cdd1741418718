//! Grid measurement files: `target_x_mm,target_y_mm,target_theta_deg,q1_mm,q2_mm,q3_mm,
//! meas_x_mm,meas_y_mm,meas_theta_deg` (q = joints actually commanded; measured pose in
//! the world frame). Bad rows are reported all at once with their lines. Grid captures as
//! the bench records them (the platform points of each move) are read by [`points`].

pub mod points;

use super::GridObservation;
use crate::files::{CsvTable, FileError, exact};
use crate::model::{Joints, Pose};
use std::path::Path;

/// Columns of a grid measurement file.
pub const GRID_COLUMNS: [&str; 9] = [
    "target_x_mm",
    "target_y_mm",
    "target_theta_deg",
    "q1_mm",
    "q2_mm",
    "q3_mm",
    "meas_x_mm",
    "meas_y_mm",
    "meas_theta_deg",
];

/// A read grid file.
#[derive(Debug)]
pub struct GridFile {
    pub observations: Vec<GridObservation>,
    /// Lines of the observations, in order.
    pub lines: Vec<usize>,
    /// Bad rows skipped (only with `skip_bad_rows`), each naming its line and field.
    pub skipped: Vec<FileError>,
}

/// Parse a grid file. Without `skip_bad_rows`, any bad row is an error listing every bad
/// row; with it, bad rows are skipped and listed in [`GridFile::skipped`].
pub fn parse_grid_csv(path: &Path, text: &str, skip_bad_rows: bool) -> Result<GridFile, FileError> {
    let t = CsvTable::parse(path, text, &GRID_COLUMNS)?;
    let mut out = GridFile { observations: Vec::new(), lines: Vec::new(), skipped: Vec::new() };
    for row in t.rows() {
        let mut v = [0.0; 9];
        let mut errs = Vec::new();
        for (k, c) in GRID_COLUMNS.iter().enumerate() {
            match row.number(c) {
                Ok(x) => v[k] = x,
                Err(e) => errs.push(e),
            }
        }
        if errs.is_empty() {
            out.observations.push(GridObservation {
                target: Pose::from_deg(v[0], v[1], v[2]),
                q: Joints([v[3], v[4], v[5]]),
                measured: Pose::from_deg(v[6], v[7], v[8]),
            });
            out.lines.push(row.line);
        } else {
            out.skipped.extend(errs);
        }
    }
    if !skip_bad_rows && !out.skipped.is_empty() {
        let n = out.skipped.len();
        let mut all = std::mem::take(&mut out.skipped);
        all.push(FileError::bad(
            path,
            None,
            None,
            format!("{n} bad cell(s); fix them or pass --skip-bad-rows to proceed without those rows"),
        ));
        return Err(FileError::Many(all));
    }
    Ok(out)
}

/// Read a grid file.
pub fn read_grid_csv(path: &Path, skip_bad_rows: bool) -> Result<GridFile, FileError> {
    parse_grid_csv(path, &crate::files::read_text(path)?, skip_bad_rows)
}

/// An angle (rad) in degrees with the fewest decimals that read back (via `to_radians`)
/// to the same bits: 60 deg prints `60`, not `59.99999999999999`.
pub fn deg_exact(rad: f64) -> String {
    let d = rad.to_degrees();
    for decimals in 0..=15 {
        let s = format!("{d:.decimals$}");
        if s.parse::<f64>().is_ok_and(|v| v.to_radians() == rad) {
            return s;
        }
    }
    exact(d)
}

/// CSV text of grid observations at full precision.
pub fn grid_csv(obs: &[GridObservation]) -> String {
    let mut s = GRID_COLUMNS.join(",") + "\n";
    for o in obs {
        let v = [
            o.target.x,
            o.target.y,
            o.target.theta_deg(),
            o.q.0[0],
            o.q.0[1],
            o.q.0[2],
            o.measured.x,
            o.measured.y,
            o.measured.theta_deg(),
        ];
        let mut cells: Vec<String> = v.iter().map(|x| exact(*x)).collect();
        cells[2] = deg_exact(o.target.theta);
        cells[8] = deg_exact(o.measured.theta);
        s += &cells.join(",");
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn degrees_print_short_and_read_back_exactly() {
        assert_eq!(deg_exact(60f64.to_radians()), "60");
        assert_eq!(deg_exact(57.5f64.to_radians()), "57.5");
        let odd = 1.234_567_890_123f64;
        assert_eq!(deg_exact(odd).parse::<f64>().unwrap().to_radians(), odd);
    }

    #[test]
    fn all_bad_rows_are_reported_then_skippable() {
        let head = GRID_COLUMNS.join(",");
        let good = "0,0,60,126.2,126.2,126.2,0.01,0.0,60.001";
        let text = format!("{head}\n{good}\n1,x,60,1,2,3,4,5,6\n{good}\n1,2,60,1,2,3,4,5,NaN\n");
        let e = parse_grid_csv(Path::new("g.csv"), &text, false).unwrap_err().to_string();
        assert!(e.contains("g.csv, line 3, field `target_y_mm`"), "{e}");
        assert!(e.contains("g.csv, line 5, field `meas_theta_deg`"), "{e}");
        assert!(e.contains("--skip-bad-rows"), "{e}");
        let f = parse_grid_csv(Path::new("g.csv"), &text, true).unwrap();
        assert_eq!(f.observations.len(), 2);
        assert_eq!(f.lines, vec![2, 4]);
        assert_eq!(f.skipped.len(), 2);
    }
}
