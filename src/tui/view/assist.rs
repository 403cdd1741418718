//! Step 3: the assistant points (labels x rounds) and what they give, live.

use super::theme::Theme;
use super::widgets::{panel, pm};
use crate::tui::state::{App, BenchKind};
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::text::Line;
use ratatui::widgets::{Paragraph, Row, Table, Wrap};

pub fn render(frame: &mut Frame, area: Rect, app: &App, theme: &Theme) {
    let s = &app.assist;
    let rounds = s.items.iter().map(|i| i.round).max().unwrap_or(1);
    let labels: Vec<&str> = s.items.iter().filter(|i| i.round == 1).map(|i| i.label.as_str()).collect();
    let matrix_w = 8 + 3 * rounds as u16;
    let [left, right] = Layout::horizontal([Constraint::Length(matrix_w), Constraint::Fill(1)]).areas(area);
    let manual = app.bench_kind() == BenchKind::Manual;
    let [list, entry] =
        Layout::vertical([Constraint::Fill(1), Constraint::Length(if manual { 6 } else { 0 })]).areas(left);
    // The checklist: one row per label, one column per round.
    let rows: Vec<Row> = labels
        .iter()
        .map(|l| {
            let mut cells = vec![l.to_string()];
            for r in 1..=rounds {
                let (i, it) = s.items.iter().enumerate().find(|(_, it)| it.label == *l && it.round == r).unzip();
                let here = i == Some(s.cursor);
                let mark = match it.and_then(|it| it.point.as_ref()) {
                    Some(_) => "+",
                    None => "·",
                };
                cells.push(if here { format!("[{mark}]") } else { format!(" {mark} ") });
            }
            Row::new(cells)
        })
        .collect();
    let mut widths = vec![Constraint::Length(5)];
    widths.extend((0..rounds).map(|_| Constraint::Length(3)));
    let header: Vec<String> = std::iter::once("".to_string()).chain((1..=rounds).map(|r| format!("r{r}"))).collect();
    let title = format!("{}/{}", s.captured(), s.items.len());
    frame.render_widget(
        Table::new(rows, widths)
            .column_spacing(0)
            .header(Row::new(header).style(theme.title))
            .block(panel(&title, theme)),
        list,
    );
    if manual {
        super::world::manual_box(frame, entry, s, theme);
    }
    let wide = right.width >= 70;
    let mut lines: Vec<Line> = Vec::new();
    match &app.assist_view {
        None => lines.push(Line::styled(
            "Nothing derived yet. Enter measures the points (the stage parks at home first).",
            theme.dim,
        )),
        Some(v) => {
            let head = if wide {
                format!("{:<9}{:>20}{:>20}{:>20}", "", "chain 1", "chain 2", "chain 3")
            } else {
                format!("{:<9}{:>9}{:>9}{:>9}", "", "1", "2", "3")
            };
            lines.push(Line::styled(head, theme.title));
            for r in &v.rows {
                let mut t = format!("{:<9}", format!("{} {}", r.label, r.unit));
                for c in &r.cells {
                    let cell = match c {
                        Some((v, s)) if wide => pm(*v, *s, 4, 4),
                        Some((v, _)) => format!("{v:.3}"),
                        None => "-".into(),
                    };
                    t += &if wide { format!("{cell:>20}") } else { format!("{cell:>9}") };
                }
                lines.push(Line::raw(t));
            }
            if v.internal_beta_deg.iter().any(Option::is_some) {
                let t: Vec<String> =
                    v.internal_beta_deg.iter().map(|b| b.map_or("-".into(), |b| format!("{b:.3}"))).collect();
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
    }
    if let Some(q) = &app.assist_joints {
        let [a, b, c] = q.0;
        lines.push(Line::styled(format!("q at the assistant pose {a:.3} {b:.3} {c:.3}"), theme.dim));
    }
    frame.render_widget(Paragraph::new(lines).wrap(Wrap { trim: false }).block(panel("Derived (live)", theme)), right);
}
