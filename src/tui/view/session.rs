//! Step 1: the session's settings.

use super::theme::Theme;
use super::widgets::{Cursor, boxed, details, form_lines, text, wrapped_height};
use crate::tui::action::Action;
use crate::tui::keys::key_name;
use crate::tui::state::{App, BenchKind};
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::text::Line;

pub fn render(frame: &mut Frame, area: Rect, app: &App, theme: &Theme) {
    // Once started the settings are fixed: no cursor invites editing them.
    let cursor = if app.session.confirmed { Cursor::Hidden } else { Cursor::Shown };
    let form = form_lines(&app.session.form, theme, cursor);
    // Room for every field and the range or error line under the selected one, wrapped
    // where it is longer than the panel is wide.
    let n = wrapped_height(&form, area.width.saturating_sub(2)).max(app.session.form.visible().count() as u16 + 1) + 2;
    let [top, bottom] = Layout::vertical([Constraint::Length(n), Constraint::Fill(1)]).areas(area);
    let title = if app.session.confirmed { "Session (started)" } else { "Session" };
    let inner = boxed(frame, top, title, theme);
    text(frame, inner, &form, title);
    let bench = match app.bench_kind() {
        BenchKind::Simulated => format!(
            "Simulated stage (seed {}): hidden manufacturing errors of the chosen paper scenario (fig3: angles \
             0.1 deg, lengths 0.01 mm; fig4: 0.01 deg, 0.01 mm; fig5: 0.01 deg, 0.1 mm) and a tracker of the \
             stated precision in its own frame. It moves and measures by itself.",
            app.config.seed
        ),
        BenchKind::Manual => {
            "Manual entry: type each tracker reading (x, y, z in mm); every number is checked as you type it.".into()
        }
        BenchKind::Watched => "Watched tracker file: the tracker software appends `label,x_mm,y_mm,z_mm` rows; each \
                               new row is captured into the current step."
            .into(),
        BenchKind::Galil => "Galil controller at HOST:PORT (port 23 when none is given): prrcal commands each move, \
                             reads the encoders (the axes of chains 1, 2, 3; counts/mm) and pairs the move with the \
                             tracker's next reading of P, C1, C2, C3 in the tracker file. Start tests the link and \
                             shows the controller's revision."
            .into(),
    };
    let how = if app.session.confirmed {
        format!(
            "The session has started: its settings are fixed. {} or {}: next step.",
            key_name(&Action::Confirm),
            key_name(&Action::NextStep)
        )
    } else {
        format!("Up/Down: field. Left/Right: choice. {}: edit a value, or start.", key_name(&Action::Confirm))
    };
    // What the keys do first (it always shows), then the controller as it answered (its
    // revision string and the link's state), then what the bench is (it pages at 80x24).
    let mut lines = vec![Line::styled(how, theme.dim)];
    if let Some(l) = &app.bench_link {
        let style = if l.connected { theme.good } else { theme.bad };
        lines.push(Line::styled(format!("Controller: {}", l.text), style));
    }
    lines.push(Line::raw(bench));
    details(frame, bottom, "About", &lines, app.details_scroll, theme);
}
