//! Step 8: save the session and export the controller's files.

use super::theme::Theme;
use super::widgets::panel;
use crate::tui::state::App;
use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::text::Line;
use ratatui::widgets::{Paragraph, Wrap};

pub fn render(frame: &mut Frame, area: Rect, app: &App, theme: &Theme) {
    let mut lines = vec![
        Line::raw("Enter (or e) saves the session and writes, beside it:"),
        Line::styled("  NAME.params.csv   the controller's parameter file (chain,parameter,value,unit)", theme.dim),
        Line::styled("  NAME.params.ron   the same as a stage file", theme.dim),
        Line::styled(
            "  NAME.joints.csv   the joint-command table of the plan, by IK with the calibrated parameters",
            theme.dim,
        ),
        Line::styled("  NAME.dmc          the same moves as a Galil motion program (20,000 counts/mm)", theme.dim),
        Line::raw(""),
    ];
    match &app.identify.view {
        Some(v) => lines.push(Line::raw(format!("parameters: {} ({} poses)", v.method, v.poses))),
        None => lines.push(Line::styled("nothing identified yet (step 6)", theme.warn)),
    }
    for (what, path) in &app.export.written {
        lines.push(Line::styled(format!("wrote {what}: {}", path.display()), theme.good));
    }
    if let Some(e) = &app.export.error {
        lines.push(Line::styled(format!("! {e}"), theme.bad));
    }
    frame.render_widget(Paragraph::new(lines).wrap(Wrap { trim: false }).block(panel("Save & export", theme)), area);
}
