//! Where captures go the moment they are made. `update` saves after every capture and on
//! Ctrl-S / quit; the session file is the record (a memory store serves tests).

use prrcal::session::Session;
use std::path::PathBuf;

/// A place the session is written to.
pub trait Store: Send {
    /// Write the whole session (atomically: a crash leaves the previous version).
    fn save(&mut self, session: &Session) -> anyhow::Result<()>;
    /// Where it goes (for the screen).
    fn path(&self) -> Option<PathBuf>;
}

/// A save that failed: until one succeeds, nothing more is captured (a capture that cannot
/// be saved must not look captured), and the screen says why, where, and what to do.
#[derive(Debug, Clone, PartialEq)]
pub struct SaveFailure {
    /// The error, each cause once (the OS error, the path).
    pub error: String,
    /// The file the save was for.
    pub path: Option<PathBuf>,
    /// Captures made since the last save that reached the file: in memory only.
    pub unsaved: u64,
    /// The "save elsewhere" path being typed (`w`), and why the last one was refused.
    pub prompt: Option<String>,
    pub prompt_error: Option<String>,
}

/// Keeps nothing on disk; counts saves (tests check that every capture saved).
#[derive(Debug, Default)]
pub struct MemoryStore {
    pub saves: usize,
}

impl Store for MemoryStore {
    fn save(&mut self, _session: &Session) -> anyhow::Result<()> {
        self.saves += 1;
        Ok(())
    }

    fn path(&self) -> Option<PathBuf> {
        None
    }
}
