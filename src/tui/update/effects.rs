//! The side effects of `update`: the session saved through the App's store, and jobs queued
//! for the run loop (or a test) to start.

use crate::tui::session_file::to_session;
use crate::tui::state::{App, Job, JobKind, Running, Tone, Work};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

/// Save quietly (after every capture); a failure is said on the status line.
pub fn save(app: &mut App) {
    try_save(app);
}

/// Ctrl-S: save and say where to.
pub fn save_and_announce(app: &mut App) {
    if try_save(app) {
        let to = app.store.path().map(|p| format!(" to {}", p.display())).unwrap_or_default();
        app.say(Tone::Good, format!("saved{to}"));
    }
}

/// Save; a failure leaves the App dirty (quitting then keeps the TUI open).
fn try_save(app: &mut App) -> bool {
    let session = to_session(app);
    match app.store.save(&session) {
        Ok(()) => {
            app.dirty = false;
            true
        }
        Err(e) => {
            app.dirty = true;
            app.say(Tone::Bad, format!("save failed: {e:#}"));
            false
        }
    }
}

/// Queue a job and show it as running.
pub fn push_job(app: &mut App, kind: JobKind, total: usize, work: Work) {
    let cancel = Arc::new(AtomicBool::new(false));
    app.running = Some(Running { kind, done: 0, total, cancel: cancel.clone(), ticks: 0 });
    app.paused = false;
    app.pending.push(Job { kind, cancel, work, total });
}
