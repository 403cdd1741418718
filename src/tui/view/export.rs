//! Step 8: the encoder scale, then save the session and export the controller's files.

use super::theme::Theme;
use super::widgets::{Cursor, boxed, details, form_lines, rows, text, wrapped_height};
use crate::tui::state::App;
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::text::Line;

pub fn render(frame: &mut Frame, area: Rect, app: &App, theme: &Theme) {
    let verdict = super::verdict::lines(app, app.stale.export.as_deref(), theme);
    let vh = wrapped_height(&verdict, area.width);
    let n = app.export.form.fields.len() as u16 + 3;
    let [vline, form, rest] =
        Layout::vertical([Constraint::Length(vh), Constraint::Length(n), Constraint::Fill(1)]).areas(area);
    text(frame, vline, &verdict, "verdict");
    let inner = boxed(frame, form, "Motion program", theme);
    rows(frame, inner, form_lines(&app.export.form, theme, Cursor::Shown), 0, "Motion program", false);
    let mut lines = Vec::new();
    match &app.identify.view {
        Some(v) => lines.push(Line::raw(format!("parameters: the chosen set, {} ({} grid poses)", v.method, v.poses))),
        None => lines.push(Line::styled("nothing identified yet (step 6)", theme.warn)),
    }
    if let Some(w) = &app.stale.unvalidated {
        lines.push(Line::styled(format!("! {w}"), theme.warn));
    }
    let session = &app.config.session_path;
    let stem = session.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let folder = |dir: &std::path::Path| {
        if dir.as_os_str().is_empty() || dir == std::path::Path::new(".") {
            "the current folder".to_string()
        } else {
            dir.display().to_string()
        }
    };
    if app.export.written.is_empty() {
        lines.push(Line::styled(
            format!(
                "Enter saves the session and writes beside it {stem}.params.csv and .params.ron (the chosen parameters, \
                 saying what they are), {stem}.joints-calibrated.csv (the plan by IK with them; step 4's nominal \
                 table is {stem}.joints-nominal.csv), {stem}.dmc and {stem}.arrays.qd (the Galil program and its \
                 target arrays)."
            ),
            theme.dim,
        ));
    }
    // Every file is beside the session: the folder and the name once, then each file's
    // ending, so the whole list fits at 80x24.
    let dir = session.parent().map(std::path::Path::to_path_buf).unwrap_or_default();
    let name = session.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let files: Vec<String> = app
        .export
        .written
        .iter()
        .filter(|(_, p)| p != session)
        .map(|(what, path)| {
            let file = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            match file.strip_prefix(&stem) {
                Some(end) if path.parent() == Some(dir.as_path()) => format!("{end} ({what})"),
                _ => format!("{} ({what})", path.display()),
            }
        })
        .collect();
    if !app.export.written.is_empty() {
        lines.push(Line::styled(
            format!("saved {name} and wrote beside it, in {}: {}", folder(&dir), files.join(", ")),
            theme.good,
        ));
    }
    if let Some(e) = &app.export.error {
        lines.push(Line::styled(format!("! {e}"), theme.bad));
    }
    details(frame, rest, "Save & export", &lines, app.details_scroll, theme);
}
