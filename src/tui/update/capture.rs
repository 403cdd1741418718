//! What the capture steps (2, 3, 5 and 7) share: starting a run, pausing and stopping it,
//! and withdrawing a capture.

use super::effects::save;
use super::session::ensure_session_started;
use crate::tui::state::{App, BenchKind, Stamp, Step, Tone};
use std::sync::atomic::Ordering;

/// Enter on a capture step: a bench that moves starts its run (the simulated stage on every
/// capture step; a Galil controller on the moves, and to the assistant pose in step 3); a
/// bench that does not move by itself is told what to do instead.
pub fn start_capture(app: &mut App, start: impl FnOnce(&mut App), instruction: impl FnOnce(&App) -> String) {
    if !ensure_session_started(app) || app.running.is_some() {
        return;
    }
    let moves = match app.step {
        Step::Moves | Step::Validate => true,
        Step::Assist => super::assist::park_pose(app).is_some(),
        _ => false,
    };
    match app.bench_kind() {
        BenchKind::Simulated => start(app),
        BenchKind::Galil if moves => start(app),
        _ => {
            let text = instruction(app);
            app.say(Tone::Info, text);
        }
    }
}

/// `p`: pause the run after its current measurement, or resume a paused one.
pub fn pause(app: &mut App, resume: impl FnOnce(&mut App)) {
    if app.running.is_some() {
        cancel_running(app, "pausing");
    } else if app.paused {
        app.paused = false;
        resume(app);
    }
}

/// Esc: stop the run after its current measurement.
pub fn stop(app: &mut App) {
    if app.running.is_some() {
        cancel_running(app, "stopping");
    }
}

fn cancel_running(app: &mut App, verb: &str) {
    if let Some(r) = &app.running {
        r.cancel.store(true, Ordering::Relaxed);
        app.paused = true;
        app.say(Tone::Info, format!("{verb} after the current measurement"));
    }
}

/// Captures change only while no run is going: false, with a warning, while one is.
pub fn no_run_going(app: &mut App, doing: &str) -> bool {
    if app.running.is_some() {
        app.say(Tone::Warn, format!("pause (p) before {doing}"));
        return false;
    }
    true
}

/// Keep an undone or redone capture (`stamp`) in the session's record as withdrawn, refresh
/// what it fed, save.
pub fn withdraw(app: &mut App, stamp: Stamp, refresh: impl FnOnce(&mut App)) {
    app.withdraw(stamp);
    refresh(app);
    save(app);
}
