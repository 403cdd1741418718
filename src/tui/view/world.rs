//! Step 2: the world frame from W_cso, W_csx, W_csy.

use super::theme::Theme;
use super::widgets::{Cursor, boxed, form_lines, num, rows, scroll_first, scroll_title, table_lines, text, wrap};
use crate::tui::action::Action;
use crate::tui::keys::key_name;
use crate::tui::state::{App, BenchKind, PointStep};
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::text::{Line, Span};

/// The checklist, one row per label and round (the cursor kept in view; the title says
/// which rows show when they do not all fit).
pub fn checklist(frame: &mut Frame, area: Rect, title: &str, s: &PointStep, theme: &Theme) {
    let h = area.height.saturating_sub(3) as usize;
    let first = scroll_first(s.cursor, h, s.items.len(), 1);
    let title = scroll_title(title, first, h, s.items.len());
    let inner = boxed(frame, area, &title, theme);
    let mut table =
        vec![(vec!["".into(), "label".into(), "rd".into(), "x y z (mm, tracker frame)".into()], theme.title)];
    table.extend(s.items.iter().enumerate().skip(first).take(h).map(|(i, it)| {
        let (mark, xyz) = match &it.point {
            Some(p) => ("+", format!("{:.3} {:.3} {:.3}", p.x_mm, p.y_mm, p.z_mm)),
            None => (" ", "-".to_string()),
        };
        let style = if i == s.cursor {
            theme.selected
        } else if it.point.is_some() {
            theme.text
        } else {
            theme.dim
        };
        (vec![mark.to_string(), it.label.clone(), format!("{}", it.round), xyz], style)
    }));
    rows(frame, inner, table_lines(table, &[1, 6, 2]), 0, &title, false);
}

/// The manual-entry box, when the bench is manual.
pub fn manual_box(frame: &mut Frame, area: Rect, s: &PointStep, theme: &Theme) {
    let label = s.items.get(s.cursor).map(|i| format!("{} round {}", i.label, i.round)).unwrap_or_default();
    let mut lines = vec![Line::styled(format!("next: {label}"), theme.title)];
    lines.extend(form_lines(&s.manual, theme, Cursor::Shown));
    let inner = boxed(frame, area, "Manual entry", theme);
    rows(frame, inner, lines, 0, "Manual entry", false);
}

/// The rows the tracker file held before the step started, when there are any: offered,
/// not taken, and the key that takes them.
pub fn offered_line<'a>(app: &App, theme: &Theme) -> Option<Line<'a>> {
    if app.watch_offered.is_empty() {
        return None;
    }
    let key = key_name(&Action::TakeOffered);
    let file = app.watch.as_ref().map(|w| w.path().display().to_string()).unwrap_or_default();
    Some(Line::styled(
        format!("{} row(s) already in {file} before this step: not taken ({key} takes them)", app.watch_offered.len()),
        theme.warn,
    ))
}

fn distance_lines<'a>(app: &App, theme: &Theme) -> Vec<Line<'a>> {
    let mut lines: Vec<Line<'a>> = offered_line(app, theme).into_iter().collect();
    match &app.world_view {
        None => {
            let enter = key_name(&Action::Confirm);
            let how = match app.bench_kind() {
                BenchKind::Simulated => format!("{enter} measures them."),
                BenchKind::Manual => format!("{enter} types the first."),
                BenchKind::Watched | BenchKind::Galil => "rows appended to the tracker file land here.".to_string(),
            };
            lines.push(Line::styled(format!("No W point captured yet: {how}"), theme.dim))
        }
        Some(v) => {
            for (label, _, spread, n) in &v.points {
                // The spread: the RMS 3-D distance of the rounds' readings from their mean.
                let text = if *n > 1 {
                    format!("{label}: {n} readings, spread {spread:.1} um RMS about their mean")
                } else {
                    format!("{label}: 1 reading (a spread needs two rounds)")
                };
                lines.push(Line::raw(text));
            }
            lines.push(Line::from(vec![
                Span::raw("|W_csx - W_cso| "),
                Span::styled(format!("{} mm", num(v.dist_x_mm, 4)), theme.title),
                Span::raw("  |W_csy - W_cso| "),
                Span::styled(format!("{} mm", num(v.dist_y_mm, 4)), theme.title),
            ]));
            lines.push(Line::from(vec![
                Span::raw("angle between the axes "),
                Span::styled(format!("{} deg", num(v.angle_deg, 4)), theme.title),
                Span::styled("  (design: 20 mm, 90 deg)", theme.dim),
            ]));
            if let Some(e) = &v.frame_error {
                lines.push(Line::styled(format!("no frame: {e}"), theme.bad));
            } else if app.world_frame.is_some() {
                lines.push(Line::styled("world frame built (origin W_cso, x to W_csx)", theme.good));
            }
            for w in &v.warnings {
                lines.push(Line::styled(format!("! {w}"), theme.warn));
            }
        }
    }
    lines
}

pub fn render(frame: &mut Frame, area: Rect, app: &App, theme: &Theme) {
    let wide = area.width >= 100;
    let lines = distance_lines(app, theme);
    // The distances take the rows they need; the checklist scrolls in the rest.
    let [left, right] = if wide {
        Layout::horizontal([Constraint::Percentage(55), Constraint::Percentage(45)]).areas(area)
    } else {
        let need = wrap(&lines, area.width.saturating_sub(2)).len() as u16 + 2;
        Layout::vertical([Constraint::Fill(1), Constraint::Length(need.min(area.height.saturating_sub(5)))]).areas(area)
    };
    let manual = app.bench_kind() == BenchKind::Manual;
    let [list, entry] =
        Layout::vertical([Constraint::Fill(1), Constraint::Length(if manual { 7 } else { 0 })]).areas(left);
    checklist(frame, list, "World-frame points", &app.world, theme);
    if manual {
        manual_box(frame, entry, &app.world, theme);
    }
    let inner = boxed(frame, right, "Distances and orthogonality", theme);
    text(frame, inner, &lines, "Distances and orthogonality");
}
