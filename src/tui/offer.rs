//! The resume offer: plain `prrcal` in a folder with unfinished sessions lists them, newest
//! first, with their step and counts, and resumes the one chosen (or starts a new one)
//! instead of silently starting another file.

use super::action::Action;
use prrcal::session::Session;
use std::path::{Path, PathBuf};
use std::time::SystemTime;

/// A session file found in the folder.
#[derive(Debug, Clone, PartialEq)]
pub struct SessionEntry {
    pub path: PathBuf,
    pub modified: Option<SystemTime>,
    /// The step it would resume at, in words ("5 Grid moves").
    pub step: String,
    /// Captures by kind, in words ("12 W + assistant points, 48 grid, 0 validation").
    pub counts: String,
}

impl SessionEntry {
    /// What a session holds, from its file (no identification is run).
    pub fn of(path: &Path, s: &Session, modified: Option<SystemTime>) -> SessionEntry {
        let c = &s.captures;
        let world = c.assist_points.iter().filter(|p| p.point.label.starts_with("W_")).count();
        let others = c.assist_points.len() - world;
        let rounds = s.choices.rounds.unwrap_or(super::state::DEFAULT_ROUNDS as u32) as usize;
        let step = if !c.validation.is_empty() || s.results.identification.is_some() {
            "7 Validate"
        } else if !c.grid.is_empty() {
            "5 Grid moves"
        } else if others > 0 || world >= 3 * rounds {
            "3 Assistant points"
        } else {
            "2 World frame"
        };
        SessionEntry {
            path: path.to_path_buf(),
            modified,
            step: step.into(),
            counts: format!(
                "{world} W, {others} assistant points, {} grid, {} validation",
                c.grid.len(),
                c.validation.len()
            ),
        }
    }
}

/// Unfinished sessions in `dir`, newest first: session files (not parameter files) without
/// their exported parameters beside them. Files that do not load as sessions are skipped.
pub fn unfinished_sessions(dir: &Path) -> Vec<SessionEntry> {
    let Ok(rd) = std::fs::read_dir(dir) else { return Vec::new() };
    let mut out: Vec<SessionEntry> = rd
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "ron") && !p.to_string_lossy().ends_with(".params.ron"))
        .filter(|p| {
            let stem = p.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
            !p.with_file_name(format!("{stem}.params.csv")).exists()
        })
        .filter_map(|p| {
            let s = prrcal::session::read_session(&p).ok()?;
            let modified = std::fs::metadata(&p).and_then(|m| m.modified()).ok();
            Some(SessionEntry::of(&p, &s, modified))
        })
        .collect();
    out.sort_by(|a, b| b.modified.cmp(&a.modified).then(a.path.cmp(&b.path)));
    out
}

/// What the operator chose.
#[derive(Debug, Clone, PartialEq)]
pub enum Choice {
    Resume(PathBuf),
    New,
    Quit,
}

/// The offer: the sessions, then "start a new session"; the cursor starts on the newest.
#[derive(Debug, Clone, PartialEq)]
pub struct ResumeOffer {
    pub sessions: Vec<SessionEntry>,
    pub cursor: usize,
}

impl ResumeOffer {
    pub fn new(sessions: Vec<SessionEntry>) -> ResumeOffer {
        ResumeOffer { sessions, cursor: 0 }
    }

    /// Rows: each session, then "new".
    pub fn rows(&self) -> usize {
        self.sessions.len() + 1
    }

    /// A key: Up/Down move, Enter chooses, `q` / Esc quit.
    pub fn key(&mut self, a: &Action) -> Option<Choice> {
        match a {
            Action::Up => self.cursor = self.cursor.saturating_sub(1),
            Action::Down => self.cursor = (self.cursor + 1).min(self.rows() - 1),
            Action::Confirm => {
                return Some(match self.sessions.get(self.cursor) {
                    Some(s) => Choice::Resume(s.path.clone()),
                    None => Choice::New,
                });
            }
            Action::Quit | Action::Cancel => return Some(Choice::Quit),
            _ => {}
        }
        None
    }
}
