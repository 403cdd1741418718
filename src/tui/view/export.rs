//! Step 8: the encoder scale, then save the session and export the controller's files.

use super::theme::Theme;
use super::widgets::{Cursor, form_lines, panel};
use crate::tui::state::App;
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::text::Line;
use ratatui::widgets::{Paragraph, Wrap};

pub fn render(frame: &mut Frame, area: Rect, app: &App, theme: &Theme) {
    let verdict = super::verdict::lines(app, app.stale.export.as_deref(), theme);
    let vh = super::verdict::height(&verdict, area.width);
    let n = app.export.form.fields.len() as u16 + 3;
    let [vline, form, rest] =
        Layout::vertical([Constraint::Length(vh), Constraint::Length(n), Constraint::Fill(1)]).areas(area);
    super::verdict::render(frame, vline, verdict, theme);
    frame.render_widget(
        Paragraph::new(form_lines(&app.export.form, theme, Cursor::Shown)).block(panel("Motion program", theme)),
        form,
    );
    let mut lines = Vec::new();
    match &app.identify.view {
        Some(v) => lines.push(Line::raw(format!("parameters: {} ({} poses)", v.method, v.poses))),
        None => lines.push(Line::styled("nothing identified yet (step 6)", theme.warn)),
    }
    if app.export.written.is_empty() {
        lines.push(Line::styled(
            "Enter saves the session and writes beside it NAME.params.csv and .params.ron (the calibrated \
             parameters, saying what they are), NAME.joints-calibrated.csv (the plan by IK with them; step 4's \
             nominal table is NAME.joints-nominal.csv) and NAME.dmc (Galil).",
            theme.dim,
        ));
    }
    // Every file is beside the session: the folder once, then the files in one wrapped
    // paragraph, so the whole list fits at 80x24.
    let folder = app.export.written.first().and_then(|(_, p)| p.parent()).map(std::path::Path::to_path_buf);
    if let Some(dir) = &folder {
        let files: Vec<String> = app
            .export
            .written
            .iter()
            .map(|(what, path)| match (path.parent(), path.file_name()) {
                (Some(d), Some(name)) if d == dir.as_path() => format!("{} ({what})", name.to_string_lossy()),
                _ => format!("{} ({what})", path.display()),
            })
            .collect();
        lines.push(Line::styled(format!("wrote, in {}: {}", dir.display(), files.join(", ")), theme.good));
    }
    if let Some(e) = &app.export.error {
        lines.push(Line::styled(format!("! {e}"), theme.bad));
    }
    frame.render_widget(Paragraph::new(lines).wrap(Wrap { trim: false }).block(panel("Save & export", theme)), rest);
}
