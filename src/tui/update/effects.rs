//! The side effects of `update`: the session saved through the App's store, and jobs queued
//! for the run loop (or a test) to start.
//!
//! A save that fails stops the captures (`App::save_failure`): a capture that cannot be
//! saved must not look captured. The running job is cancelled, the screen says why (the
//! error once, the path) and how many captures are in memory only, and offers a retry (`r`,
//! Ctrl-S) and a save to another file (`w`). Every later save (a capture still in flight, a
//! retry) that succeeds makes everything durable again and lifts the stop.

use crate::tui::action::Action;
use crate::tui::session_file::{SessionFile, sync_settings, to_session};
use crate::tui::state::{App, Job, JobKind, Running, SaveFailure, Tone, Work};
use prrcal::session::Session;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// The status line while a save has failed.
const STOPPED: &str = "NOT SAVED: captures are stopped until a save succeeds (r: retry, w: save elsewhere)";

/// Save quietly (after every capture, choice and result); a failure stops the captures and
/// says why. Nothing is written when nothing changed since the file was loaded or last
/// written, nor for a new session not started yet (its file is made when it starts).
pub fn save(app: &mut App) {
    try_save(app, false);
}

/// Ctrl-S: save (whatever changed, results too) and say where to.
pub fn save_and_announce(app: &mut App) {
    if try_save(app, true) {
        let to = app.store.path().map(|p| format!(" to {}", p.display())).unwrap_or_default();
        app.say(Tone::Good, format!("saved{to}"));
    }
}

/// Save; a failure leaves the App dirty (quitting then asks first) and stops the captures
/// until a save succeeds. `explicit`: asked for (Ctrl-S, a retry), written even when only
/// what is derived differs from the file.
fn try_save(app: &mut App, explicit: bool) -> bool {
    if !app.session.confirmed && app.written.is_none() {
        return true;
    }
    sync_settings(app);
    let session = to_session(app);
    if !explicit && app.save_failure.is_none() && app.written.as_deref() == Some(&session) {
        app.dirty = false;
        return true;
    }
    let result = app.store.save(&session);
    after_save(app, result.map_err(|e| prrcal::files::chain_text(&e)), session)
}

/// Live captures of the App not in the file (the last session written or loaded).
pub fn unsaved_captures(app: &App, session: &Session) -> u64 {
    let on_disk: std::collections::HashSet<u64> =
        app.written.as_ref().map(|w| w.all_captures().iter().map(|c| c.seq()).collect()).unwrap_or_default();
    session.all_captures().iter().filter(|c| !on_disk.contains(&c.seq())).count() as u64
}

fn after_save(app: &mut App, result: Result<(), String>, session: Session) -> bool {
    match result {
        Ok(()) => {
            app.dirty = false;
            app.quit_armed = false;
            app.on_disk = app.store.path().is_some_and(|p| p.exists());
            app.saved_seq = session.captures.next_seq;
            app.written = Some(Box::new(session));
            if app.save_failure.take().is_some() {
                let to = app.store.path().map(|p| format!(" to {}", p.display())).unwrap_or_default();
                app.say(Tone::Good, format!("saved{to}: every capture is in the file; captures resume"));
            }
            true
        }
        Err(error) => {
            app.dirty = true;
            if let Some(r) = &app.running {
                r.cancel.store(true, Ordering::Relaxed);
                app.paused = true;
            }
            let unsaved = unsaved_captures(app, &session);
            let (prompt, prompt_error) = match app.save_failure.take() {
                Some(f) => (f.prompt, f.prompt_error),
                None => (None, None),
            };
            let path = app.store.path();
            app.save_failure = Some(SaveFailure { error, path, unsaved, prompt, prompt_error });
            // The notice over the step says why (once); the status line says what to do.
            app.say(Tone::Bad, STOPPED);
            false
        }
    }
}

/// Keys while a save has failed: retry, save elsewhere (a path prompt), quit (only once
/// saved), help and moving between steps; every capture key does nothing but say why.
pub fn while_save_failed(app: &mut App, action: Action) {
    let prompting = app.save_failure.as_ref().is_some_and(|f| f.prompt.is_some());
    if prompting {
        return prompt_key(app, action);
    }
    match action {
        // A success says so (and lifts the stop); a failure keeps the notice, updated.
        Action::RetrySave | Action::Save => {
            try_save(app, true);
        }
        Action::SaveElsewhere => {
            let suggestion = suggest_elsewhere(app);
            if let Some(f) = &mut app.save_failure {
                f.prompt = Some(suggestion);
                f.prompt_error = None;
            }
        }
        _ => app.say(Tone::Bad, STOPPED),
    }
}

/// A path beside the session that does not exist yet: `NAME-2.ron`, `NAME-3.ron`, ...
fn suggest_elsewhere(app: &App) -> String {
    let p = &app.config.session_path;
    let stem = p.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "session".into());
    (2..)
        .map(|n| p.with_file_name(format!("{stem}-{n}.ron")))
        .find(|c| !c.exists())
        .unwrap_or_else(|| p.with_file_name(format!("{stem}-saved.ron")))
        .display()
        .to_string()
}

fn prompt_key(app: &mut App, action: Action) {
    let Some(f) = &mut app.save_failure else { return };
    let Some(text) = &mut f.prompt else { return };
    match action {
        Action::Input(c) => text.push(c),
        Action::DeleteChar => {
            text.pop();
        }
        Action::Cancel => {
            f.prompt = None;
            f.prompt_error = None;
        }
        Action::Confirm => {
            let path = PathBuf::from(text.trim());
            save_elsewhere(app, path);
        }
        _ => {}
    }
}

/// Save the whole session to a new file at `path` (never over an existing one); from then on
/// the session lives there (and its exports go beside it).
fn save_elsewhere(app: &mut App, path: PathBuf) {
    let refuse = |app: &mut App, why: String| {
        if let Some(f) = &mut app.save_failure {
            f.prompt_error = Some(why);
        }
    };
    if path.as_os_str().is_empty() {
        return refuse(app, "type a path for the session file".into());
    }
    let mut file = match SessionFile::create(&path) {
        Ok(f) => f,
        Err(e) => return refuse(app, prrcal::files::chain_text(&e)),
    };
    let session = to_session(app);
    match crate::tui::state::Store::save(&mut file, &session) {
        Ok(()) => {
            app.store = Box::new(file);
            app.config.session_path = path;
            after_save(app, Ok(()), session);
        }
        Err(e) => refuse(app, prrcal::files::chain_text(&e)),
    }
}

/// Queue a job and show it as running.
pub fn push_job(app: &mut App, kind: JobKind, total: usize, work: Work) {
    let cancel = Arc::new(AtomicBool::new(false));
    app.running = Some(Running { kind, done: 0, total, cancel: cancel.clone(), ticks: 0, quiet: false });
    app.paused = false;
    app.pending.push(Job { kind, cancel, work, total });
}
