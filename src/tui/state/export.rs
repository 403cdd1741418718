//! Step 8's state: what was written, and what failed.

use std::path::PathBuf;

/// Step 8: what was written.
#[derive(Debug, Clone, Default)]
pub struct ExportStep {
    pub cursor: usize,
    /// (what, where) of each file written.
    pub written: Vec<(String, PathBuf)>,
    pub error: Option<String>,
}
