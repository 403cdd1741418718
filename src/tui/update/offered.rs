//! Rows of the watched tracker file that were there before the step reading it started:
//! offered to the operator, never taken by themselves (`t` takes them).

use crate::tui::state::{App, Tone};

/// The watched file's name, for messages.
pub fn watched_name(app: &App) -> String {
    app.watch.as_ref().map(|w| w.path().display().to_string()).unwrap_or_else(|| "the tracker file".into())
}

/// The rows the watched file holds already, as a step starts reading it (the session
/// started or resumed): offered, not taken. Their count (0 for none); a file that cannot
/// be read is said.
pub fn offer_rows_in_file(app: &mut App) -> usize {
    let nominal = app.nominal;
    let Some(w) = app.watch.as_mut() else { return 0 };
    match crate::tui::watch::poll(w, &nominal) {
        Ok(rows) => {
            let n = rows.len();
            app.watch_offered.extend(rows);
            n
        }
        Err(e) => {
            app.say(Tone::Bad, e);
            0
        }
    }
}

/// What the status line says of rows offered.
pub fn offered_words(app: &App) -> String {
    let key = crate::tui::keys::key_name(&crate::tui::action::Action::TakeOffered);
    format!(
        "{} holds {} row(s) from before this step: offered, not taken ({key} takes them)",
        watched_name(app),
        app.watch_offered.len()
    )
}
