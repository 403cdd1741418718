//! Reading files a person or a tracker wrote: one error type that names the file,
//! the line and the field, and CSV helpers every reader shares.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Where in a file something went wrong.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Location {
    pub path: PathBuf,
    /// 1-based line, when known.
    pub line: Option<usize>,
    /// Column or field name, when known.
    pub field: Option<String>,
}

impl std::fmt::Display for Location {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.path.display())?;
        if let Some(l) = self.line {
            write!(f, ", line {l}")?;
        }
        if let Some(field) = &self.field {
            write!(f, ", field `{field}`")?;
        }
        Ok(())
    }
}

/// A bad input file. Every variant says where and what was expected.
#[derive(Debug, Error)]
pub enum FileError {
    /// The OS error is said in the message and is not also the error's `source()`, so that a
    /// chain printed with `{:#}` says it once.
    #[error("{}: cannot read: {error}", path.display())]
    Io { path: PathBuf, error: std::io::Error },
    /// Writing an output failed (disk full, folder gone or read-only, file size limit): not
    /// the input's fault.
    #[error("{}: cannot write: {error}", path.display())]
    Write { path: PathBuf, error: std::io::Error },
    /// Not a regular file (a FIFO, a folder, a device): refused before it is opened, so that
    /// nothing waits on a pipe.
    #[error("{}: {what}, not a regular file; expected {expected}", path.display())]
    NotAFile { path: PathBuf, what: &'static str, expected: &'static str },
    /// Bytes that are not UTF-8 text, where the first one is.
    #[error(
        "{}, line {line}, byte {byte} (column {col}): not UTF-8 text (byte 0x{found:02x}); save the file as UTF-8",
        path.display()
    )]
    NotUtf8 { path: PathBuf, line: usize, col: usize, byte: usize, found: u8 },
    #[error("{at}: {msg}")]
    Bad { at: Location, msg: String },
    #[error("{}", .0.iter().map(|e| e.to_string()).collect::<Vec<_>>().join("\n"))]
    Many(Vec<FileError>),
}

impl FileError {
    pub fn bad(path: &Path, line: Option<usize>, field: Option<&str>, msg: impl Into<String>) -> FileError {
        FileError::Bad {
            at: Location { path: path.to_path_buf(), line, field: field.map(str::to_string) },
            msg: msg.into(),
        }
    }

    pub fn io(path: &Path, error: std::io::Error) -> FileError {
        FileError::Io { path: path.to_path_buf(), error }
    }

    /// Every error of a file at once, `Ok` when there is none. Errors that differ only in
    /// their line and the cell they quote (one bad cell in every row: thousands separators,
    /// a unit written into each number) are said once, with the count and the lines, so
    /// that a file of a thousand such rows gives a few lines, not a thousand.
    pub fn all(errors: Vec<FileError>) -> Result<(), FileError> {
        let flat: Vec<FileError> = errors
            .into_iter()
            .flat_map(|e| match e {
                FileError::Many(v) => v,
                e => vec![e],
            })
            .collect();
        let mut groups: Vec<(String, Vec<FileError>)> = Vec::new();
        for e in flat {
            let key = e.shape();
            match groups.iter_mut().find(|(k, _)| *k == key) {
                Some((_, v)) => v.push(e),
                None => groups.push((key, vec![e])),
            }
        }
        let mut out: Vec<FileError> = groups
            .into_iter()
            .flat_map(|(_, mut v)| {
                if v.len() < 3 {
                    return v;
                }
                let lines: Vec<usize> = v.iter().filter_map(FileError::line).collect();
                let n = v.len();
                let mut first = v.remove(0);
                if let FileError::Bad { msg, .. } = &mut first {
                    let shown: Vec<String> = lines.iter().take(6).map(|l| l.to_string()).collect();
                    let more =
                        if lines.len() > 6 { format!(", ... {}", lines[lines.len() - 1]) } else { String::new() };
                    *msg = format!("{msg} [the same fault in {n} rows: lines {}{more}]", shown.join(", "));
                }
                vec![first]
            })
            .collect();
        match out.len() {
            0 => Ok(()),
            1 => Err(out.remove(0)),
            _ => Err(FileError::Many(out)),
        }
    }

    /// The line an error names, if any.
    pub fn line(&self) -> Option<usize> {
        match self {
            FileError::Bad { at, .. } => at.line,
            FileError::NotUtf8 { line, .. } => Some(*line),
            _ => None,
        }
    }

    /// What an error says apart from where: the file, the field and the message with its
    /// quoted cells and numbers dropped (`column 7: `1,234.5` is ...` and
    /// `column 8: `2,345.0` is ...` are one fault).
    fn shape(&self) -> String {
        match self {
            FileError::Bad { at, msg } => {
                let mut quoted = false;
                let text: String = msg
                    .chars()
                    .filter(|&c| {
                        if c == '`' {
                            quoted = !quoted;
                            return false;
                        }
                        !quoted && !c.is_ascii_digit()
                    })
                    .collect();
                format!("{}|{:?}|{text}", at.path.display(), at.field)
            }
            other => other.to_string(),
        }
    }

    /// Where a non-UTF-8 byte is in `bytes`, as the error naming it.
    pub fn not_utf8(path: &Path, bytes: &[u8], e: std::str::Utf8Error) -> FileError {
        let at = e.valid_up_to();
        let before = &bytes[..at];
        let line_start = before.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
        FileError::NotUtf8 {
            path: path.to_path_buf(),
            line: 1 + before.iter().filter(|&&b| b == b'\n').count(),
            // Characters before it on its line (valid text, so they count as characters).
            col: 1 + String::from_utf8_lossy(&before[line_start..]).chars().count(),
            byte: at + 1,
            found: bytes.get(at).copied().unwrap_or(0),
        }
    }
}

/// What kind of thing a non-regular file is, in words.
fn kind_of(ft: std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if ft.is_fifo() {
            return "a FIFO (named pipe)";
        }
        if ft.is_socket() {
            return "a socket";
        }
        if ft.is_block_device() || ft.is_char_device() {
            return "a device";
        }
    }
    if ft.is_dir() { "a folder" } else { "not a file" }
}

/// Refuse anything but a regular file (following symbolic links) before it is opened: a
/// FIFO would block the reader forever, a folder gives an OS error that names no input.
/// `expected` says what the file should be ("a session file", "a CSV file").
pub fn require_regular_file(path: &Path, expected: &'static str) -> Result<(), FileError> {
    let meta = std::fs::metadata(path).map_err(|e| FileError::io(path, e))?;
    if meta.is_file() {
        Ok(())
    } else {
        Err(FileError::NotAFile { path: path.to_path_buf(), what: kind_of(meta.file_type()), expected })
    }
}

/// Read a whole file as bytes, refusing what is not a regular file.
pub fn read_bytes(path: &Path, expected: &'static str) -> Result<Vec<u8>, FileError> {
    require_regular_file(path, expected)?;
    std::fs::read(path).map_err(|e| FileError::io(path, e))
}

/// Read a whole text file (a regular file of UTF-8 text; the error names the first bad byte).
pub fn read_text(path: &Path) -> Result<String, FileError> {
    read_text_as(path, "a text file")
}

/// [`read_text`], saying what the file should be when it is not a file at all.
pub fn read_text_as(path: &Path, expected: &'static str) -> Result<String, FileError> {
    let bytes = read_bytes(path, expected)?;
    String::from_utf8(bytes).map_err(|e| {
        let err = e.utf8_error();
        FileError::not_utf8(path, e.as_bytes(), err)
    })
}

/// An error and its causes in one line, each said once: a cause whose text the message
/// before it already holds (a variant that displays its source) is not repeated, and a
/// cause that starts with the path the context ended with (`reading P` then `P, line 3: ..`)
/// does not name the path again.
pub fn error_chain_text(e: &(dyn std::error::Error + 'static)) -> String {
    let mut text = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        let t = c.to_string();
        if !t.is_empty() && !text.contains(&t) {
            let head_end = [t.find(": "), t.find(", ")].into_iter().flatten().min();
            match head_end {
                Some(i) if i > 0 && text.ends_with(&t[..i]) => text.push_str(&t[i..]),
                _ => {
                    text.push_str(": ");
                    text.push_str(&t);
                }
            }
        }
        cause = c.source();
    }
    text
}

/// One CSV data record with its 1-based line number and header lookup.
pub struct CsvRow<'a> {
    pub path: &'a Path,
    pub line: usize,
    record: csv::StringRecord,
    header: &'a HashMap<String, usize>,
}

impl CsvRow<'_> {
    /// Raw text of a column, `None` if the column is absent or the cell empty.
    pub fn text(&self, name: &str) -> Option<&str> {
        let i = *self.header.get(name)?;
        self.record.get(i).map(str::trim).filter(|s| !s.is_empty())
    }

    /// A required text cell.
    pub fn required_text(&self, name: &str) -> Result<&str, FileError> {
        self.text(name).ok_or_else(|| FileError::bad(self.path, Some(self.line), Some(name), "empty; expected a value"))
    }

    /// A required finite number.
    pub fn number(&self, name: &str) -> Result<f64, FileError> {
        let t = self.required_text(name)?;
        parse_finite(t).map_err(|msg| FileError::bad(self.path, Some(self.line), Some(name), msg))
    }

    /// An optional finite number (absent column or empty cell: `None`).
    pub fn optional_number(&self, name: &str) -> Result<Option<f64>, FileError> {
        match self.text(name) {
            None => Ok(None),
            Some(t) => {
                parse_finite(t).map(Some).map_err(|msg| FileError::bad(self.path, Some(self.line), Some(name), msg))
            }
        }
    }

    pub fn error(&self, field: Option<&str>, msg: impl Into<String>) -> FileError {
        FileError::bad(self.path, Some(self.line), field, msg)
    }
}

/// Parse a finite decimal number; the message says what was found.
pub fn parse_finite(t: &str) -> Result<f64, String> {
    match t.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(v) => Err(format!("`{t}` is {v}; expected a finite number")),
        Err(_) => Err(format!("`{t}` is not a number")),
    }
}

/// A parsed CSV table: header index and records, with line numbers.
pub struct CsvTable {
    pub path: PathBuf,
    header: HashMap<String, usize>,
    records: Vec<(usize, csv::StringRecord)>,
}

impl CsvTable {
    /// Parse CSV text (header required). `required` columns must be present.
    pub fn parse(path: &Path, text: &str, required: &[&str]) -> Result<CsvTable, FileError> {
        let mut rdr = csv::ReaderBuilder::new()
            .has_headers(true)
            .flexible(true)
            .trim(csv::Trim::All)
            .comment(Some(b'#'))
            .from_reader(text.as_bytes());
        let head =
            rdr.headers().map_err(|e| FileError::bad(path, Some(1), None, format!("unreadable header: {e}")))?.clone();
        let header: HashMap<String, usize> = head.iter().enumerate().map(|(i, h)| (h.trim().to_string(), i)).collect();
        if header.is_empty() || head.iter().all(|h| h.trim().is_empty()) {
            return Err(FileError::bad(
                path,
                Some(1),
                None,
                format!("no header; expected columns {}", required.join(",")),
            ));
        }
        let missing: Vec<&str> = required.iter().copied().filter(|c| !header.contains_key(*c)).collect();
        if !missing.is_empty() {
            return Err(FileError::bad(
                path,
                Some(1),
                Some(missing[0]),
                format!("missing column(s) {}; the header must name {}", missing.join(", "), required.join(",")),
            ));
        }
        let mut records = Vec::new();
        for rec in rdr.records() {
            let rec = rec.map_err(|e| {
                let line = e.position().map(|p| p.line() as usize);
                FileError::bad(path, line, None, format!("malformed CSV: {e}"))
            })?;
            let line = rec.position().map(|p| p.line() as usize).unwrap_or(0);
            if rec.iter().all(|c| c.trim().is_empty()) {
                continue;
            }
            records.push((line, rec));
        }
        Ok(CsvTable { path: path.to_path_buf(), header, records })
    }

    /// Read and parse a CSV file.
    pub fn read(path: &Path, required: &[&str]) -> Result<CsvTable, FileError> {
        CsvTable::parse(path, &read_text(path)?, required)
    }

    pub fn has_column(&self, name: &str) -> bool {
        self.header.contains_key(name)
    }

    pub fn rows(&self) -> impl Iterator<Item = CsvRow<'_>> {
        self.records.iter().map(|(line, rec)| CsvRow {
            path: &self.path,
            line: *line,
            record: rec.clone(),
            header: &self.header,
        })
    }

    pub fn len(&self) -> usize {
        self.records.len()
    }

    pub fn is_empty(&self) -> bool {
        self.records.is_empty()
    }
}

/// [`error_chain_text`] of any error that shows itself as one, as an `anyhow::Error` of the
/// binary does with its contexts and causes (taken by `AsRef`, so the core needs no `anyhow`).
pub fn chain_text(e: &impl AsRef<dyn std::error::Error + 'static>) -> String {
    error_chain_text(e.as_ref())
}

/// Write `bytes` to `path` atomically: a temporary file in the same folder, synced, then
/// renamed over `path`, then the folder synced. A crash leaves the old file or the new one,
/// never half of one. The file is created like any other (mode 0666 less the umask: 0644
/// under the usual umask, readable by others), not with a temporary file's 0600.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), FileError> {
    use std::io::Write;
    use std::sync::atomic::{AtomicU64, Ordering};
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = dir.join(format!(".{name}.tmp-{}-{}", std::process::id(), COUNTER.fetch_add(1, Ordering::Relaxed)));
    let result = (|| {
        let mut f = std::fs::OpenOptions::new().write(true).create_new(true).open(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)?;
        #[cfg(unix)]
        std::fs::File::open(dir).and_then(|d| d.sync_all())?;
        Ok(())
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        FileError::Write { path: path.to_path_buf(), error: e }
    })
}

/// Format a float so that reading it back gives the same bits (Rust's shortest repr).
pub fn exact(v: f64) -> String {
    format!("{v:?}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_line_and_field() {
        let p = Path::new("t.csv");
        let t = CsvTable::parse(p, "a,b\n1,2\n3,x\n", &["a", "b"]).unwrap();
        let rows: Vec<_> = t.rows().collect();
        assert_eq!(rows[0].number("b").unwrap(), 2.0);
        let e = rows[1].number("b").unwrap_err().to_string();
        assert!(e.contains("t.csv, line 3, field `b`") && e.contains("not a number"), "{e}");
    }

    #[test]
    fn rejects_nan_and_missing_columns() {
        let p = Path::new("t.csv");
        let t = CsvTable::parse(p, "a,b\nNaN,inf\n", &["a"]).unwrap();
        let r = t.rows().next().unwrap();
        assert!(r.number("a").unwrap_err().to_string().contains("finite"));
        assert!(r.number("b").unwrap_err().to_string().contains("finite"));
        let e = CsvTable::parse(p, "a\n1\n", &["a", "b"]).err().unwrap().to_string();
        assert!(e.contains("missing column(s) b"), "{e}");
    }

    #[test]
    fn an_error_chain_says_each_cause_and_path_once() {
        let io = FileError::io(Path::new("d"), std::io::Error::from_raw_os_error(21));
        let e = anyhow::Error::new(io).context("writing the table");
        let text = chain_text(&e);
        assert_eq!(text.matches("os error 21").count(), 1, "{text}");
        let bad = FileError::bad(Path::new("p.csv"), Some(3), Some("x_mm"), "not a number");
        let e = anyhow::Error::new(bad).context("reading p.csv");
        assert_eq!(chain_text(&e), "reading p.csv, line 3, field `x_mm`: not a number");
    }

    #[test]
    fn not_utf8_names_line_byte_and_column() {
        let bytes: Vec<u8> = [&b"ab\ncd"[..], &[0xff], b"e"].concat();
        let e = std::str::from_utf8(&bytes).unwrap_err();
        let text = FileError::not_utf8(Path::new("f"), &bytes, e).to_string();
        assert_eq!(text, "f, line 2, byte 6 (column 3): not UTF-8 text (byte 0xff); save the file as UTF-8");
    }

    #[test]
    fn write_atomic_replaces_whole_and_is_readable_by_others() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("out.csv");
        std::fs::write(&p, "old").unwrap();
        write_atomic(&p, b"new text").unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "new text");
        // No temporary left beside it.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let umask_free = std::fs::metadata(&p).unwrap().permissions().mode() & 0o777;
            // Whatever the umask, the group/other read bits follow it, not a 0600 temp file.
            let probe = dir.path().join("probe");
            std::fs::write(&probe, "").unwrap();
            let plain = std::fs::metadata(&probe).unwrap().permissions().mode() & 0o777;
            assert_eq!(umask_free, plain, "{umask_free:o} vs a plain file's {plain:o}");
        }
        let e = write_atomic(&dir.path().join("no/such/dir/x"), b"x").unwrap_err();
        assert!(matches!(e, FileError::Write { .. }), "{e:?}");
        let e = e.to_string();
        assert!(e.contains("no/such/dir/x") && e.contains("cannot write"), "{e}");
    }

    #[test]
    fn one_fault_in_every_row_is_said_once_with_its_count() {
        let p = Path::new("t.csv");
        let mut errors: Vec<FileError> = (2..1002)
            .map(|l| FileError::bad(p, Some(l), Some("x_mm"), format!("column 3: `1,{l:03}.5` is not a number")))
            .collect();
        errors.insert(5, FileError::bad(p, Some(7), Some("label"), "column 1: empty; expected a point name"));
        let text = FileError::all(errors).unwrap_err().to_string();
        assert_eq!(text.lines().count(), 2, "{text}");
        assert!(text.starts_with("t.csv, line 2, field `x_mm`: column 3: `1,002.5` is not a number"), "{text}");
        assert!(text.contains("[the same fault in 1000 rows: lines 2, 3, 4, 5, 6, 7, ... 1001]"), "{text}");
        assert!(text.contains("line 7, field `label`"), "{text}");
        // Two faults alike are both said.
        let two = vec![
            FileError::bad(p, Some(2), Some("x"), "`a` is not a number"),
            FileError::bad(p, Some(3), Some("x"), "`b` is not a number"),
        ];
        assert_eq!(FileError::all(two).unwrap_err().to_string().lines().count(), 2);
        assert!(FileError::all(Vec::new()).is_ok());
    }

    #[test]
    fn exact_round_trips() {
        for v in [0.1, 1.0 / 3.0, -181.86533479473212, 1e-300] {
            assert_eq!(exact(v).parse::<f64>().unwrap(), v);
        }
    }
}
