//! Why a session could not be loaded or saved. Every variant names the file, and where
//! the content is at fault, the line, column and field.

use std::path::PathBuf;
use thiserror::Error;

#[derive(Debug, Error)]
pub enum SessionError {
    /// The OS error is said in the message and is not also the `source()`, so that a chain
    /// printed with `{:#}` says it once.
    #[error("{}: cannot save{}: {error}", path.display(), step_suffix(step))]
    Io { path: PathBuf, step: &'static str, error: std::io::Error },
    /// Not a regular file, or not UTF-8 text (the line and byte named).
    #[error(transparent)]
    File(#[from] crate::files::FileError),
    /// RON that does not parse, or a field missing or of the wrong type.
    #[error("{}, line {line}, column {col}{}: {msg}", path.display(), field_suffix(field))]
    Malformed { path: PathBuf, line: usize, col: usize, field: Option<String>, msg: String },
    /// Parsed, but a value is not acceptable (a NaN, a repeated sequence number, ...).
    #[error("{}, field `{field}`: {msg}", path.display())]
    Invalid { path: PathBuf, field: String, msg: String },
    /// A file of another kind (a README, a stage file) given as a session: named for what it is.
    #[error(
        "{}, line {line}: this is {what}, not a session file; expected a prrcal session (RON, `(version: 2, \
         ...)`) as the workbench, `prrcal import -o` and `prrcal simulate --session` write{}",
        path.display(),
        hint.as_ref().map(|h| format!("; {h}")).unwrap_or_default()
    )]
    NotASession { path: PathBuf, line: usize, what: &'static str, hint: Option<String> },
    #[error(
        "{}: session schema version {found} is newer than this build of prrcal, which reads versions up to \
         {supported}; the file was left untouched (use a newer prrcal)",
        path.display()
    )]
    TooNew { path: PathBuf, found: u32, supported: u32 },
    #[error("{}: already exists; refusing to overwrite it (open it to resume, or choose another name)", path.display())]
    Exists { path: PathBuf },
    #[error(
        "{}: changed on disk since this session loaded or saved it; not overwriting (the other version is kept \
         as it is)",
        path.display()
    )]
    ChangedOnDisk { path: PathBuf },
    /// The file this session loaded or saved is gone (removed or renamed): not recreated
    /// behind the back of whoever moved it.
    #[error(
        "{}: no longer exists (removed or renamed since this session loaded or saved it); not recreating it",
        path.display()
    )]
    Vanished { path: PathBuf },
    /// Another prrcal has the session open (its lock file is held).
    #[error(
        "{}: open in another prrcal ({holder}); close it there first, or open a copy",
        path.display()
    )]
    Locked { path: PathBuf, holder: String },
}

impl SessionError {
    /// Is this the input's fault (a file that does not load, a name that exists), rather
    /// than a write that failed or a file held by another process?
    pub fn is_input_fault(&self) -> bool {
        !matches!(
            self,
            SessionError::Io { .. }
                | SessionError::ChangedOnDisk { .. }
                | SessionError::Vanished { .. }
                | SessionError::Locked { .. }
        )
    }
}

fn step_suffix(step: &str) -> String {
    if step.is_empty() { String::new() } else { format!(" ({step})") }
}

fn field_suffix(field: &Option<String>) -> String {
    match field {
        // serde_path_to_error writes `?` for a segment it could not name.
        Some(f) if !f.is_empty() && f != "." && f != "?" => format!(", field `{}`", f.trim_end_matches(".?")),
        _ => String::new(),
    }
}

impl SessionError {
    /// A save of the session at `path` that failed.
    pub fn io(path: &std::path::Path, error: std::io::Error) -> SessionError {
        SessionError::Io { path: path.to_path_buf(), step: "", error }
    }

    /// A save that failed at `step` (the file named is the session, not a temporary one).
    pub fn io_at(path: &std::path::Path, step: &'static str, error: std::io::Error) -> SessionError {
        SessionError::Io { path: path.to_path_buf(), step, error }
    }
}
