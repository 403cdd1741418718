//! The TUI's tests: the state machine (actions in, state out) and its screens on ratatui's
//! TestBackend. They live in the binary, beside the TUI they drive.

mod newcomer;
mod offered;
mod reopen;
mod resume;
mod snapshots;
mod state;

/// Rows of the session form from "start" (where the cursor begins) up to "bench", with the
/// simulated stage's fields shown (each bench shows its own fields: see `down_to`).
pub const BENCH_UP: usize = 11;

/// Down the session form until the field labelled `label` (the fields shown depend on the
/// bench chosen, so tests name the field rather than count rows).
pub fn down_to(app: &mut crate::tui::state::App, label: &str) {
    for _ in 0..app.session.form.fields.len() {
        if app.session.form.fields[app.session.form.cursor].label == label {
            return;
        }
        crate::tui::update::update(app, crate::tui::action::Action::Down);
    }
    assert_eq!(app.session.form.fields[app.session.form.cursor].label, label, "no field {label} below");
}
