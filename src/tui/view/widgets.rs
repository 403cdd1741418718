//! Pieces the step views share: panels, forms, heat maps, number formatting.

use super::theme::Theme;
use crate::tui::state::{FieldKind, Form, HeatMap};
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Paragraph};

/// How much room a view has: the wide layout shows more columns and decimals.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Width {
    Wide,
    Narrow,
}

/// Whether a form shows its cursor (a form that takes no keys does not).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cursor {
    Shown,
    Hidden,
}

/// A bordered panel with a title.
pub fn panel<'a>(title: &'a str, theme: &Theme) -> Block<'a> {
    Block::bordered().border_style(theme.border).title(Span::styled(format!(" {title} "), theme.title))
}

/// A number with `dec` decimals, or a dash.
pub fn num(v: Option<f64>, dec: usize) -> String {
    match v {
        Some(v) if v.is_finite() => format!("{v:.dec$}"),
        _ => "-".into(),
    }
}

/// `value +- sigma`, or the value alone when sigma is unknown or infinite.
pub fn pm(v: f64, sigma: Option<f64>, dec: usize, sdec: usize) -> String {
    match sigma {
        Some(s) if s.is_finite() => format!("{v:.dec$} ±{s:.sdec$}"),
        _ => format!("{v:.dec$}"),
    }
}

/// The lines of a form: `label  value unit`, the cursor row selected, the edited value
/// with a caret, and the validation message in place under its field.
pub fn form_lines<'a>(form: &'a Form, theme: &Theme, cursor: Cursor) -> Vec<Line<'a>> {
    let active = cursor == Cursor::Shown;
    let mut out = Vec::new();
    let w = form.fields.iter().map(|f| f.label.len()).max().unwrap_or(0);
    for (i, f) in form.fields.iter().enumerate() {
        let here = active && i == form.cursor;
        let value = match (&form.editing, here) {
            (Some(buf), true) => Span::styled(format!("{buf}_"), theme.editing),
            _ => match &f.kind {
                FieldKind::Choice { options, .. } if options.len() > 1 => Span::raw(format!("< {} >", f.text)),
                FieldKind::Choice { .. } => Span::styled(format!("[ {} ]", f.text), theme.title),
                _ if f.text.is_empty() => Span::styled("(empty)", theme.dim),
                _ => Span::raw(f.text.clone()),
            },
        };
        let label = Span::styled(format!("{:>w$} ", f.label), if here { theme.selected } else { theme.dim });
        out.push(Line::from(vec![label, value, Span::styled(format!(" {}", f.unit()), theme.dim)]));
        if let Some((k, msg)) = &form.error
            && *k == i
        {
            out.push(Line::styled(format!("{:>w$} {msg}", "!"), theme.bad));
        }
    }
    // The selected number's accepted range on the row its error would take (never both).
    if active
        && form.error.is_none()
        && let Some(r) = form.range_hint(form.cursor)
    {
        out.push(Line::styled(format!("{:>w$} {r}", "range"), theme.dim));
    }
    out
}

/// Glyphs by level, so that a map reads without colour too.
const RAMP: [&str; 5] = ["░", "▒", "▓", "█", "█"];

fn glyph(fraction: f64) -> &'static str {
    RAMP[((fraction * 4.0).floor() as usize).min(4)]
}

/// A heat map: two characters per cell, with a legend of numbered ticks under it.
pub fn heatmap(frame: &mut Frame, area: Rect, map: &HeatMap, theme: &Theme) {
    let title = format!("{} ≤{:.0} {}", map.title, map.max.ceil(), map.unit);
    let block = panel(&title, theme);
    let inner = block.inner(area);
    frame.render_widget(block, area);
    let [grid, legend] = Layout::vertical([Constraint::Fill(1), Constraint::Length(1)]).areas(inner);
    let mut lines = Vec::new();
    for r in 0..map.rows.min(grid.height as usize) {
        let mut spans = Vec::new();
        for c in 0..map.cols.min(grid.width as usize / 2) {
            match map.cells[r * map.cols + c] {
                Some(cell) => {
                    let g = glyph(cell.fraction);
                    spans.push(Span::styled(format!("{g}{g}"), theme.heat(cell.rgb)));
                }
                None => spans.push(Span::styled(" ·", theme.dim)),
            }
        }
        lines.push(Line::from(spans));
    }
    frame.render_widget(Paragraph::new(lines), grid);
    // Legend: each tick value after the swatch of its level.
    let mut spans = Vec::new();
    for (cell, (_, label)) in map.ramp.iter().zip(&map.ticks) {
        let g = glyph(cell.fraction);
        spans.push(Span::styled(format!("{g}{g}"), theme.heat(cell.rgb)));
        spans.push(Span::styled(format!("{label} "), theme.dim));
    }
    // The unit is in the title: a legend cut at the edge must not cut it mid-word.
    frame.render_widget(Paragraph::new(Line::from(spans)), legend);
}
