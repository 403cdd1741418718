//! `update(&mut App, Action)`: the only place the App changes. Each step's handlers have
//! their own file; side effects are a save through the App's store (after every capture)
//! and jobs pushed to `app.pending` for the run loop (or a test) to start.

mod assist;
mod capture;
mod effects;
pub mod export;
mod identify;
mod input;
mod messages;
mod moves;
mod offered;
mod plan;
mod points;
pub mod resume;
mod session;
mod validate;
mod world;

#[cfg(test)]
pub use resume::from_session;
pub use resume::resume;
pub use session::choose_galil;

use super::action::Action;
use super::state::{App, Step};
use std::sync::atomic::Ordering;

/// Apply one action; then the verdict and the stale marks follow what changed.
pub fn update(app: &mut App, action: Action) {
    let tick = action == Action::Tick;
    apply(app, action);
    if !tick {
        refresh_judgement(app);
    }
}

/// The verdict and the stale marks, from the App as it now is.
pub fn refresh_judgement(app: &mut App) {
    app.verdict = super::compute::verdict(app);
    app.stale = super::compute::staleness(app);
}

fn apply(app: &mut App, action: Action) {
    match action {
        Action::Tick => {
            if let Some(r) = &mut app.running {
                r.ticks += 1;
            }
            return;
        }
        Action::Worker(msg) => return messages::on_worker(app, msg),
        Action::Watched(points) => return messages::on_watched(app, points),
        Action::WatchError(e) => return app.say(super::state::Tone::Bad, e),
        _ => {}
    }
    if app.help {
        // Up/Down and PgUp/PgDn scroll the overlay; any other key closes it; Quit still quits.
        match action {
            Action::Down | Action::PageDown => app.help_scroll += if action == Action::Down { 1 } else { 10 },
            Action::Up | Action::PageUp => app.help_scroll -= if action == Action::Up { 1 } else { 10 },
            _ => app.help = false,
        }
        // The view shows at most the last page; the count stays near it.
        app.help_scroll = app.help_scroll.clamp(0, 60);
        if action != Action::Quit {
            return;
        }
    }
    if app.save_failure.is_some() {
        match action {
            Action::Help => app.help = true,
            Action::Quit => quit(app),
            Action::NextStep if !app.editing() => go_to(app, app.step.next()),
            Action::PrevStep if !app.editing() => go_to(app, app.step.prev()),
            Action::GoTo(s) if !app.editing() => go_to(app, s),
            other => effects::while_save_failed(app, other),
        }
        return;
    }
    match action {
        Action::Help => {
            app.help = true;
            app.help_scroll = 0;
        }
        Action::PageDown => app.details_scroll += 1,
        Action::PageUp => app.details_scroll -= 1,
        Action::Save | Action::RetrySave => effects::save_and_announce(app),
        Action::Quit => quit(app),
        Action::NextStep => go_to(app, app.step.next()),
        Action::PrevStep => go_to(app, app.step.prev()),
        Action::GoTo(s) => go_to(app, s),
        Action::Confirm if !app.editing() && app.enter_moves_on() => advance(app),
        Action::TakeOffered if !app.editing() => messages::take_offered(app),
        other => match app.step {
            Step::Session => session::session_step(app, other),
            Step::WorldFrame | Step::Assist => points::point_step(app, other),
            Step::Plan => {
                if plan::plan_step(app, other) == plan::After::NextStep {
                    advance(app);
                }
            }
            Step::Validate if other == Action::Iso9283 => moves::start_iso(app),
            Step::Validate if other == Action::IsoCycles => validate::toggle_iso_cycles(app),
            Step::Moves | Step::Validate => moves::move_step(app, other),
            Step::Identify => identify::identify_step(app, other),
            Step::Export => export::export_step(app, other),
        },
    }
}

/// Enter on a step that is done: on to the next one (one key accepts a whole step; the
/// step's own Enter did its work already).
fn advance(app: &mut App) {
    let next = app.step.next();
    if next != app.step {
        go_to(app, next);
    }
}

/// `q`, Ctrl-C, SIGTERM, SIGHUP: save and quit. A save that fails keeps the TUI open once,
/// saying what would be lost and offering `w` (save elsewhere); the next `q` quits anyway,
/// and what stays unsaved is said after the terminal is restored. Quitting always works.
pub fn quit(app: &mut App) {
    if let Some(r) = &app.running {
        r.cancel.store(true, Ordering::Relaxed);
    }
    if !app.quit_armed {
        effects::save(app);
    }
    if !app.dirty {
        app.quit = true;
        return;
    }
    let session = crate::tui::session_file::to_session(app);
    let n = effects::unsaved_captures(app, &session);
    let why = app.save_failure.as_ref().map(|f| f.error.clone()).unwrap_or_else(|| "the save failed".into());
    if app.quit_armed {
        let file = app.store.path().map(|p| p.display().to_string()).unwrap_or_else(|| "no file".into());
        app.unsaved_at_exit =
            Some(format!("quit with {n} capture(s) not saved ({why}); {file} holds the session as of its last save"));
        app.quit = true;
    } else {
        app.quit_armed = true;
        app.say(
            super::state::Tone::Bad,
            format!("NOT SAVED: {n} capture(s) are in no file. w: save to another file; q again: quit without them"),
        );
    }
}

fn go_to(app: &mut App, step: Step) {
    if app.editing() {
        app.forms_mut().for_each(|f| f.cancel());
    }
    if step != app.step {
        // A status line belongs to the step it was said on (a job's news still arrives on any).
        app.status = None;
        app.details_scroll = 0;
    }
    app.step = step;
    match step {
        Step::Moves => moves::prepare_grid_moves(app),
        Step::Validate => validate::prepare_validation(app),
        Step::Plan => {
            app.plan.visited = true;
            if app.plan.view.is_none() {
                plan::refresh_plan(app);
            }
        }
        _ => {}
    }
}
