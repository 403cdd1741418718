//! The tracker's export file as it grows: the tracker software appends a row per reading
//! (any dialect `measure::tracker_csv` reads), and the bench takes the rows that came after
//! a given moment (the workbench, every row once it changed). A moment is the number of
//! complete lines the file had then; a line the tracker is still writing (no newline yet)
//! waits for the next look. The one follower of a tracker file: the Galil bench's and the
//! workbench's watched file.

use crate::files::FileError;
use crate::measure::tracker_csv::{Detected, TrackerReading, parse_tracker_rows};
use std::path::{Path, PathBuf};

/// A tracker file followed from outside.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackerFile {
    path: PathBuf,
    /// Bytes of complete lines at the last look (a file that shrinks was rewritten).
    seen_bytes: u64,
    /// The file's whole length at the last look that read it (`None`: not read yet).
    seen_len: Option<u64>,
}

/// Every data row of a file, each parsed on its own (a bad row does not hide the rows
/// after it), with what was detected.
pub type Rows = (Detected, Vec<Result<TrackerReading, FileError>>);

/// The complete lines of the file now, or an empty text when it does not exist yet (the
/// tracker has not written).
fn complete_text(path: &Path) -> Result<String, FileError> {
    if !path.exists() {
        return Ok(String::new());
    }
    let text = crate::files::read_text_as(path, "the tracker's export file")?;
    Ok(match text.rfind('\n') {
        Some(i) => text[..=i].to_string(),
        None => String::new(),
    })
}

impl TrackerFile {
    pub fn new(path: &Path) -> TrackerFile {
        TrackerFile { path: path.to_path_buf(), seen_bytes: 0, seen_len: None }
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    fn text(&mut self) -> Result<String, FileError> {
        let text = complete_text(&self.path)?;
        if (text.len() as u64) < self.seen_bytes {
            return Err(FileError::bad(
                &self.path,
                None,
                None,
                format!(
                    "the file is shorter than before ({} bytes, {} seen): it was rewritten; keep appending to it",
                    text.len(),
                    self.seen_bytes
                ),
            ));
        }
        self.seen_bytes = text.len() as u64;
        Ok(text)
    }

    /// Every row of the file's complete lines when it changed since the last look (its
    /// length differs), else `None` (nor when it does not exist yet: the tracker has not
    /// written). A file that is not a regular file, or shorter than before, is an error.
    pub fn rows_if_changed(&mut self) -> Result<Option<Rows>, FileError> {
        let len = match std::fs::metadata(&self.path) {
            Ok(m) if !m.is_file() => {
                return Err(crate::files::require_regular_file(&self.path, "the tracker's export file")
                    .err()
                    .unwrap_or_else(|| FileError::bad(&self.path, None, None, "not a regular file")));
            }
            Ok(m) => m.len(),
            Err(_) => return Ok(None),
        };
        if self.seen_len == Some(len) {
            return Ok(None);
        }
        let text = self.text()?;
        self.seen_len = Some(len);
        if text.is_empty() {
            return Ok(None);
        }
        parse_tracker_rows(&self.path, &text).map(Some)
    }

    /// The number of complete lines now: the moment to take rows after.
    pub fn mark(&mut self) -> Result<usize, FileError> {
        Ok(self.text()?.lines().count())
    }

    /// Every row on a line after `after` (1-based lines), parsed; a bad row is an error
    /// naming its line.
    pub fn rows_after(&mut self, after: usize) -> Result<Vec<TrackerReading>, FileError> {
        let text = self.text()?;
        if text.is_empty() {
            return Ok(Vec::new());
        }
        let (_, rows) = parse_tracker_rows(&self.path, &text)?;
        let mut out = Vec::new();
        for r in rows {
            let r = r?;
            if r.line > after {
                out.push(r);
            }
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    #[test]
    fn rows_after_a_mark_and_only_complete_lines() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.csv");
        let mut t = TrackerFile::new(&path);
        assert_eq!(t.mark().unwrap(), 0, "no file yet");
        let mut f = std::fs::File::create(&path).unwrap();
        write!(f, "label,x_mm,y_mm,z_mm\nP,1,2,3\n").unwrap();
        f.flush().unwrap();
        let m = t.mark().unwrap();
        assert_eq!(m, 2);
        write!(f, "C1,4,5,6\nC2,7,8").unwrap();
        f.flush().unwrap();
        let rows = t.rows_after(m).unwrap();
        assert_eq!(rows.iter().map(|r| r.point.label.as_str()).collect::<Vec<_>>(), ["C1"]);
        writeln!(f, ",9").unwrap();
        f.flush().unwrap();
        assert_eq!(t.rows_after(m).unwrap().len(), 2);
        std::fs::write(&path, "label,x_mm,y_mm,z_mm\n").unwrap();
        assert!(t.rows_after(m).unwrap_err().to_string().contains("rewritten"));
    }
}
