//! Step 5 (and the capture half of step 7): move to each target, measure, record.

use super::theme::Theme;
use super::widgets::{Cursor, form_lines, heatmap, panel};
use crate::tui::state::MoveStep;
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::text::Line;
use ratatui::widgets::{Gauge, Paragraph, Row, Table};

pub fn render(frame: &mut Frame, area: Rect, s: &MoveStep, theme: &Theme) {
    if s.targets.is_empty() {
        let msg = "No targets yet: the grid plan (step 4) gives them; validation needs an identification (step 6).";
        frame.render_widget(Paragraph::new(Line::styled(msg, theme.dim)).block(panel("Moves", theme)), area);
        return;
    }
    let map_w = (s.map.as_ref().map_or(0, |m| m.cols as u16 * 2) + 2).max(24).min(area.width / 2);
    let [left, right] = Layout::horizontal([Constraint::Fill(1), Constraint::Length(map_w)]).areas(area);
    let manual_h = if s.manual.is_some() { 5 } else { 0 };
    let [current, gauge, entry, list] = Layout::vertical([
        Constraint::Length(6),
        Constraint::Length(3),
        Constraint::Length(manual_h),
        Constraint::Fill(1),
    ])
    .areas(left);
    let t = &s.targets[s.cursor.min(s.targets.len() - 1)];
    let [q1, q2, q3] = t.q.0;
    let mut lines = vec![
        Line::raw(format!(
            "#{}/{} x {:.3} y {:.3} mm th {:.2} deg",
            s.cursor + 1,
            s.targets.len(),
            t.target.x,
            t.target.y,
            t.target.theta_deg()
        )),
        Line::styled(format!("q {q1:.4} {q2:.4} {q3:.4} mm ({})", s.commanded_with), theme.dim),
    ];
    match (&t.obs, &t.err) {
        (Some(o), Some(e)) => {
            let m = &o.measured;
            lines.push(Line::raw(format!("meas x {:.4} y {:.4} mm th {:.4} deg", m.x, m.y, m.theta_deg())));
            lines.push(Line::styled(
                format!("dx {:.1} dy {:.1} um dth {:.1} arcsec", e.dx_um, e.dy_um, e.dtheta_arcsec),
                theme.title,
            ));
        }
        _ if t.skipped => lines.push(Line::styled("skipped (r: redo)", theme.warn)),
        _ => lines.push(Line::styled("not measured yet", theme.dim)),
    }
    if let Some(f) = &t.failed {
        lines.push(Line::styled(format!("! {f}"), theme.bad));
    }
    // Wrapped, never cut mid-number on a narrow screen.
    frame.render_widget(
        Paragraph::new(lines).wrap(ratatui::widgets::Wrap { trim: true }).block(panel("Current target", theme)),
        current,
    );
    let ratio = s.progress();
    let label = format!("{} measured, {} skipped of {}", s.measured(), s.skipped(), s.targets.len());
    frame.render_widget(
        Gauge::default().block(panel("Progress", theme)).gauge_style(theme.good).ratio(ratio).label(label),
        gauge,
    );
    if let Some(f) = &s.manual {
        let mut l = vec![Line::styled("measured pose of the current target", theme.title)];
        l.extend(form_lines(f, theme, Cursor::Shown));
        frame.render_widget(Paragraph::new(l).block(panel("Manual entry", theme)), entry);
    }
    let block = panel("Targets", theme);
    let h = block.inner(list).height.saturating_sub(1) as usize;
    let first = s.cursor.saturating_sub(h / 2).min(s.targets.len().saturating_sub(h));
    let rows: Vec<Row> = s
        .targets
        .iter()
        .enumerate()
        .skip(first)
        .take(h)
        .map(|(i, t)| {
            let state = match (&t.err, t.skipped, &t.failed) {
                (Some(e), _, _) => format!("{:.1} um", e.dp_um),
                (None, true, _) => "skipped".into(),
                (None, false, Some(_)) => "failed".into(),
                _ => "-".into(),
            };
            let style = if i == s.cursor { theme.selected } else { theme.text };
            Row::new(vec![
                format!("{}", i + 1),
                format!("{:.2}", t.target.x),
                format!("{:.2}", t.target.y),
                format!("{:.1}", t.target.theta_deg()),
                state,
            ])
            .style(style)
        })
        .collect();
    let table = Table::new(
        rows,
        [
            Constraint::Length(3),
            Constraint::Length(6),
            Constraint::Length(6),
            Constraint::Length(5),
            Constraint::Fill(1),
        ],
    )
    .header(Row::new(vec!["#", "x mm", "y mm", "th°", "|dp|"]).style(theme.title))
    .block(block);
    frame.render_widget(table, list);
    if let Some(m) = &s.map {
        heatmap(frame, right, m, theme);
    }
}
