//! The simulated tracker's export: `label,x_mm,y_mm,z_mm` rows appended to a file as a
//! tracker's software appends to its export (the header when the file is created or empty,
//! then whole lines, flushed at once, never rewritten).

use crate::files::exact;
use crate::measure::TrackerPoint;
use std::fs::{File, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};

pub const HEADER: &str = "label,x_mm,y_mm,z_mm\n";

/// An open export file.
#[derive(Debug)]
pub struct TrackerOut {
    path: PathBuf,
    file: File,
    rows: usize,
    /// Lines in the file (the header and every row, from before too).
    lines: usize,
}

impl TrackerOut {
    /// Open `path` for appending; write the header if the file is new or empty.
    pub fn open(path: &Path) -> io::Result<TrackerOut> {
        let mut file = OpenOptions::new().create(true).append(true).open(path)?;
        let mut lines = std::fs::read_to_string(path).map(|t| t.lines().count()).unwrap_or(0);
        if file.metadata()?.len() == 0 {
            file.write_all(HEADER.as_bytes())?;
            file.flush()?;
            lines = 1;
        }
        Ok(TrackerOut { path: path.to_path_buf(), file, rows: 0, lines })
    }

    /// Append readings as whole lines in one write.
    pub fn append(&mut self, points: &[TrackerPoint]) -> io::Result<()> {
        let mut s = String::new();
        for p in points {
            s += &format!("{},{},{},{}\n", p.label, exact(p.x_mm), exact(p.y_mm), exact(p.z_mm));
        }
        self.file.write_all(s.as_bytes())?;
        self.file.flush()?;
        self.rows += points.len();
        self.lines += points.len();
        Ok(())
    }

    /// The file's lines, the header included: the line of the last row written.
    pub fn lines(&self) -> usize {
        self.lines
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Rows appended since opening.
    pub fn rows(&self) -> usize {
        self.rows
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::measure::tracker_csv::parse_tracker_csv;

    #[test]
    fn header_once_then_rows_the_reader_takes() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.csv");
        let pt = |l: &str, x: f64| TrackerPoint { label: l.into(), x_mm: x, y_mm: -2.5, z_mm: 1e-3 };
        let mut out = TrackerOut::open(&path).unwrap();
        out.append(&[pt("P", 1.0), pt("C1", 0.1 + 0.2)]).unwrap();
        drop(out);
        let mut out = TrackerOut::open(&path).unwrap();
        out.append(&[pt("P", 3.0)]).unwrap();
        assert_eq!(out.rows(), 1);
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text.matches("label,").count(), 1, "{text}");
        assert!(text.ends_with('\n'));
        let f = parse_tracker_csv(&path, &text).unwrap();
        assert_eq!(f.readings.len(), 3);
        assert_eq!(f.readings[1].point.x_mm, 0.1 + 0.2, "full precision");
    }
}
