//! Step 3: the assistant points (labels x rounds) and what they give, live.

use super::theme::Theme;
use super::widgets::{boxed, details, pm, rows, scroll_first};
use crate::tui::action::Action;
use crate::tui::keys::key_name;
use crate::tui::state::{App, AssistView, BenchKind};
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::text::Line;

pub fn render(frame: &mut Frame, area: Rect, app: &App, theme: &Theme) {
    let s = &app.assist;
    let rounds = s.items.iter().map(|i| i.round).max().unwrap_or(1);
    let manual = app.bench_kind() == BenchKind::Manual;
    // Room for the rounds and the title with its rows; the manual-entry box over the
    // derived values, where its range fits.
    let matrix_w = (8 + 3 * rounds as u16).max(20);
    let [list, right] = Layout::horizontal([Constraint::Length(matrix_w), Constraint::Fill(1)]).areas(area);
    let [entry, right] =
        Layout::vertical([Constraint::Length(if manual { 7 } else { 0 }), Constraint::Fill(1)]).areas(right);
    checklist(frame, list, app, theme);
    if manual {
        super::world::manual_box(frame, entry, s, theme);
    }
    let wide = right.width >= 70;
    let mut lines: Vec<Line> = super::world::offered_line(app, theme).into_iter().collect();
    match &app.assist_view {
        // The assistant points are located in the world frame: without it they say nothing.
        None if app.world_frame.is_none() => lines.push(Line::styled(
            "No world frame yet: measure the world frame first (step 2). The assistant points are located in it.",
            theme.warn,
        )),
        None => lines.push(Line::styled(
            format!(
                "Nothing derived yet. {} measures the points (the stage parks at home first).",
                key_name(&Action::Confirm)
            ),
            theme.dim,
        )),
        Some(v) => derived_lines(&mut lines, v, wide, theme),
    }
    if let Some(q) = &app.assist_joints {
        let [a, b, c] = q.0;
        lines.push(Line::styled(
            format!("joints at the assistant pose (home): q1 {a:.3} mm, q2 {b:.3} mm, q3 {c:.3} mm"),
            theme.dim,
        ));
    }
    details(frame, right, "Derived (live)", &lines, app.details_scroll, theme);
}

/// The checklist: one row per label, one column per round, the rows around the cursor when
/// there are more labels than rows (said in the title).
fn checklist(frame: &mut Frame, list: Rect, app: &App, theme: &Theme) {
    let s = &app.assist;
    let rounds = s.items.iter().map(|i| i.round).max().unwrap_or(1);
    let labels: Vec<&str> = s.items.iter().filter(|i| i.round == 1).map(|i| i.label.as_str()).collect();
    let mut matrix = vec![Line::styled(
        format!("{:<5}{}", "", (1..=rounds).map(|r| format!("r{r:<2}")).collect::<String>()),
        theme.title,
    )];
    for l in &labels {
        let mut t = format!("{l:<5}");
        for r in 1..=rounds {
            let (i, it) = s.items.iter().enumerate().find(|(_, it)| it.label == *l && it.round == r).unzip();
            let mark = if it.and_then(|it| it.point.as_ref()).is_some() { "+" } else { "·" };
            t += &if i == Some(s.cursor) { format!("[{mark}]") } else { format!(" {mark} ") };
        }
        matrix.push(Line::styled(t, theme.text));
    }
    // More labels than rows (extra guide points): the rows around the cursor, said in the title.
    let h = list.height.saturating_sub(3) as usize;
    let at = s.items.get(s.cursor).and_then(|it| labels.iter().position(|l| *l == it.label)).unwrap_or(0);
    let first = scroll_first(at, h, labels.len(), 1);
    let mut title = format!("{}/{}", s.captured(), s.items.len());
    if labels.len() > h {
        title = format!("{title} {}-{}/{}", first + 1, (first + h).min(labels.len()), labels.len());
    }
    let inner = boxed(frame, list, &title, theme);
    let shown: Vec<Line> = matrix.iter().take(1).chain(matrix.iter().skip(1 + first).take(h)).cloned().collect();
    rows(frame, inner, shown, 0, "assistant checklist", false);
}

/// The assistant parameters derived from the points, each chain a column (wide: with their
/// uncertainties; narrow: those in a table of their own under the values), and what the
/// derivation warns of.
fn derived_lines(lines: &mut Vec<Line<'static>>, v: &AssistView, wide: bool, theme: &Theme) {
    let cw = if wide { 20 } else { 9 };
    let head: String =
        ["chain 1", "chain 2", "chain 3"].iter().map(|c| format!("{:>cw$}", if wide { c } else { &c[6..] })).collect();
    lines.push(Line::styled(format!("{:<9}{head}", ""), theme.title));
    for r in &v.rows {
        let mut t = format!("{:<9}", format!("{} {}", r.label, r.unit));
        for c in &r.cells {
            let cell = match c {
                Some((v, s)) if wide => pm(*v, *s, 4, 4),
                Some((v, _)) => format!("{v:.3}"),
                None => "-".into(),
            };
            t += &format!("{cell:>cw$}");
        }
        lines.push(Line::raw(t));
    }
    // Narrow: the values' uncertainties in a table of their own under the values (the
    // panel pages to it, PgDn), in the values' units.
    if !wide && v.rows.iter().any(|r| r.cells.iter().flatten().any(|(_, s)| s.is_some_and(f64::is_finite))) {
        lines.push(Line::styled(format!("{:<9}{head}", "± 1 sigma"), theme.title));
        for r in &v.rows {
            let mut t = format!("{:<9}", format!("{} {}", r.label, r.unit));
            for c in &r.cells {
                let cell = match c {
                    Some((_, Some(s))) if s.is_finite() => format!("±{s:.4}"),
                    _ => "-".into(),
                };
                t += &format!("{cell:>cw$}");
            }
            lines.push(Line::raw(t));
        }
    }
    if v.internal_beta_deg.iter().any(Option::is_some) {
        let t: Vec<String> = v.internal_beta_deg.iter().map(|b| b.map_or("-".into(), |b| format!("{b:.3}"))).collect();
        lines.push(Line::styled(format!("internal angle at C_i (Table 7): {} deg", t.join(" / ")), theme.dim));
    }
    for f in &v.failures {
        lines.push(Line::styled(format!("!! beyond noise, re-measure: {f}"), theme.bad));
    }
    for w in &v.warnings {
        lines.push(Line::styled(format!("! {w}"), theme.warn));
    }
    for n in &v.notes {
        lines.push(Line::styled(n.clone(), theme.dim));
    }
}
