//! The TUI's tests: the state machine (actions in, state out) and its screens on ratatui's
//! TestBackend. They live in the binary, beside the TUI they drive.

mod agree;
mod first_use;
mod iso;
mod newcomer;
mod offered;
mod reopen;
mod resume;
mod saving;
mod snapshots;
mod state;

/// Rows of the session form from "start" (where the cursor begins) up to "bench", with the
/// simulated stage's fields shown (each bench shows its own fields: see `down_to`).
pub const BENCH_UP: usize = 10;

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

/// Step 1 on the watched tracker file `tracker` as the bench, the session started (step 2).
pub fn start_watched(app: &mut crate::tui::state::App, tracker: &std::path::Path) {
    use crate::tui::action::Action;
    use crate::tui::state::{BenchKind, Step, session_fields};
    let act = |app: &mut crate::tui::state::App, actions: &[Action]| {
        for a in actions {
            crate::tui::update::update(app, a.clone());
            crate::tui::run_jobs_inline(app);
        }
    };
    act(app, &vec![Action::Up; BENCH_UP]);
    act(app, &[Action::Right, Action::Right]);
    assert_eq!(app.bench_kind(), BenchKind::Watched);
    down_to(app, session_fields::WATCH);
    act(app, &[Action::Confirm]);
    act(app, &vec![Action::DeleteChar; "tracker.csv".len()]);
    act(app, &tracker.display().to_string().chars().map(Action::Input).collect::<Vec<_>>());
    act(app, &[Action::Confirm]);
    act(app, &vec![Action::Down; BENCH_UP]);
    act(app, &[Action::Confirm]);
    assert_eq!(app.step, Step::WorldFrame, "{:?}", app.status);
}

/// An insta snapshot of a screen, the temporary folder and a loopback port written the same
/// way every run.
pub fn snap(name: &str, text: String, dir: &std::path::Path) {
    let mut settings = insta::Settings::clone_current();
    settings.add_filter(&regex_escape(&dir.display().to_string()), "[TMP]");
    settings.add_filter(r"127\.0\.0\.1:\d+", "127.0.0.1:[PORT]");
    settings.set_snapshot_path("snapshots");
    settings.set_prepend_module_to_snapshot(false);
    settings.bind(|| insta::assert_snapshot!(name, text));
}

fn regex_escape(s: &str) -> String {
    s.chars()
        .map(|c| if c.is_ascii_alphanumeric() || c == '/' || c == '_' { c.to_string() } else { format!("\\{c}") })
        .collect()
}
