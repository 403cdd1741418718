//! Step 5 (and the capture half of step 7): move to each target, measure, record.

use super::theme::Theme;
use super::widgets::{Cursor, boxed, form_lines, heatmap, rows, scroll_first, scroll_title, table_lines, text_panel};
use crate::tui::action::Action;
use crate::tui::keys::key_name;
use crate::tui::state::MoveStep;
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::text::Line;
use ratatui::widgets::Gauge;

/// The current target, its joints and (once measured) the measured pose and its error, as a
/// small table: five rows at 36 columns.
fn current_lines<'a>(s: &MoveStep, theme: &Theme) -> Vec<Line<'a>> {
    let t = &s.targets[s.cursor.min(s.targets.len() - 1)];
    let [q1, q2, q3] = t.q.0;
    let mut table = vec![
        (
            vec![format!("#{} of {}", s.cursor + 1, s.targets.len()), "x mm".into(), "y mm".into(), "th deg".into()],
            theme.title,
        ),
        (
            vec![
                "target".into(),
                format!("{:.3}", t.target.x),
                format!("{:.3}", t.target.y),
                format!("{:.3}", t.target.theta_deg()),
            ],
            theme.text,
        ),
    ];
    if let (Some(o), Some(_)) = (&t.obs, &t.err) {
        let m = &o.measured;
        table.push((
            vec!["measured".into(), format!("{:.3}", m.x), format!("{:.3}", m.y), format!("{:.3}", m.theta_deg())],
            theme.text,
        ));
    }
    let mut lines = table_lines(table, &[9, 8, 8]);
    let with = if s.commanded_with.is_empty() { String::new() } else { format!(" ({})", s.commanded_with) };
    lines.push(Line::styled(format!("q {q1:.3} {q2:.3} {q3:.3} mm{with}"), theme.dim));
    match (&t.obs, &t.err) {
        (Some(_), Some(e)) => lines.push(Line::styled(
            format!("error dx {:.1} dy {:.1} um, dth {:.1} arcsec", e.dx_um, e.dy_um, e.dtheta_arcsec),
            theme.title,
        )),
        _ if t.skipped => lines.push(Line::styled(format!("skipped ({}: redo)", key_name(&Action::Redo)), theme.warn)),
        _ => lines.push(Line::styled("not measured yet", theme.dim)),
    }
    if let Some(f) = &t.failed {
        lines.push(Line::styled(format!("! {f}"), theme.bad));
    }
    lines
}

/// `map_word` names the map's figure ("|dp|" of the grid, "|dp| after" of the validation).
pub fn render(frame: &mut Frame, area: Rect, s: &MoveStep, map_word: &str, theme: &Theme) {
    if s.targets.is_empty() {
        let msg = "No targets yet: the grid plan (step 4) gives them; validation needs an identification (step 6).";
        return text_panel(frame, area, "Moves", &[Line::styled(msg, theme.dim)], theme);
    }
    // The map takes what the targets' panels leave: their tables and the progress label
    // ("240 measured, 0 skipped of 240") need 38 columns.
    let map_w = (s.map.as_ref().map_or(0, |m| m.cols as u16 * 2) + 2)
        .max(20)
        .min(area.width / 2)
        .min(area.width.saturating_sub(38));
    let [left, right] = Layout::horizontal([Constraint::Fill(1), Constraint::Length(map_w)]).areas(area);
    let current = current_lines(s, theme);
    let inner_w = left.width.saturating_sub(2);
    let cur_h = super::widgets::wrapped_height(&current, inner_w) + 2;
    let manual_h = if s.manual.is_some() { 7 } else { 0 };
    let [cur, gauge, entry, list] = Layout::vertical([
        Constraint::Length(cur_h),
        Constraint::Length(3),
        Constraint::Length(manual_h),
        Constraint::Fill(1),
    ])
    .areas(left);
    super::widgets::text_panel(frame, cur, "Current target", &current, theme);
    let ratio = s.progress();
    let label = format!("{} measured, {} skipped of {}", s.measured(), s.skipped(), s.targets.len());
    let g = boxed(frame, gauge, "Progress", theme);
    frame.render_widget(Gauge::default().gauge_style(theme.good).ratio(ratio).label(label.clone()), g);
    if g.height > 0 {
        super::audit::push(super::audit::Expect::Contains { x: g.x, y: g.y, width: g.width, text: label });
    }
    if let Some(f) = &s.manual {
        let mut l = vec![Line::styled("measured pose of the current target", theme.title)];
        l.extend(form_lines(f, theme, Cursor::Shown));
        let inner = boxed(frame, entry, "Manual entry", theme);
        rows(frame, inner, l, 0, "Manual entry", false);
    }
    let h = list.height.saturating_sub(3) as usize;
    if h == 0 {
        return map(frame, right, s, map_word, theme);
    }
    let first = scroll_first(s.cursor, h, s.targets.len(), h / 2);
    let title = scroll_title("Targets", first, h, s.targets.len());
    let inner = boxed(frame, list, &title, theme);
    let mut table = vec![(vec!["#".into(), "x mm".into(), "y mm".into(), "th deg".into(), "|dp|".into()], theme.title)];
    table.extend(s.targets.iter().enumerate().skip(first).take(h).map(|(i, t)| {
        let state = match (&t.err, t.skipped, &t.failed) {
            (Some(e), _, _) => format!("{:.1} um", e.dp_um),
            (None, true, _) => "skipped".into(),
            (None, false, Some(_)) => "failed".into(),
            _ => "-".into(),
        };
        let style = if i == s.cursor { theme.selected } else { theme.text };
        let cells = vec![
            format!("{}", i + 1),
            format!("{:.2}", t.target.x),
            format!("{:.2}", t.target.y),
            format!("{:.1}", t.target.theta_deg()),
            state,
        ];
        (cells, style)
    }));
    rows(frame, inner, table_lines(table, &[3, 6, 6, 6]), 0, &title, false);
    map(frame, right, s, map_word, theme);
}

fn map(frame: &mut Frame, area: Rect, s: &MoveStep, map_word: &str, theme: &Theme) {
    if let Some(m) = &s.map {
        let mut m = m.clone();
        m.title = map_word.to_string();
        heatmap(frame, area, &m, theme);
    }
}
