//! Pieces the step views share: panels, text that wraps or scrolls visibly (never cut),
//! tables, forms, heat maps, number formatting. Every text goes through [`rows`], which
//! records what it was asked to show for the screen audit (`audit`).

use super::audit::{self, Expect};
use super::theme::Theme;
use crate::tui::state::{FieldKind, Form, HeatMap};
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::Style;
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

/// Draw a bordered panel titled `title` over `area`; the inner area. The title must fit on
/// the border (audited).
pub fn boxed(frame: &mut Frame, area: Rect, title: &str, theme: &Theme) -> Rect {
    let block = panel(title, theme);
    let inner = block.inner(area);
    frame.render_widget(block, area);
    if area.height > 0 && area.width > 0 {
        audit::push(Expect::Contains { x: area.x, y: area.y, width: area.width, text: format!(" {title} ") });
    }
    inner
}

/// How many columns `s` takes.
pub fn width_of(s: &str) -> usize {
    Span::raw(s).width()
}

/// `lines` wrapped to `width` columns at blanks, styles kept; a word longer than the width
/// is broken. Blanks inside a row are kept as they are (aligned columns stay aligned); the
/// blanks where a row breaks are dropped.
pub fn wrap(lines: &[Line], width: u16) -> Vec<Line<'static>> {
    let w = width.max(1) as usize;
    let mut out = Vec::new();
    for line in lines {
        // Runs of blanks and of other characters, with their styles.
        let mut tokens: Vec<(String, Style, bool)> = Vec::new();
        for span in &line.spans {
            let style = line.style.patch(span.style);
            for c in span.content.chars() {
                let blank = c == ' ';
                match tokens.last_mut() {
                    Some((t, st, b)) if *b == blank && *st == style => t.push(c),
                    _ => tokens.push((c.to_string(), style, blank)),
                }
            }
        }
        // Merge neighbouring word pieces of different styles into one word (no break inside).
        let mut words: Vec<(Vec<(String, Style)>, bool)> = Vec::new();
        for (t, st, blank) in tokens {
            match words.last_mut() {
                Some((pieces, b)) if *b == blank => pieces.push((t, st)),
                _ => words.push((vec![(t, st)], blank)),
            }
        }
        let mut row: Vec<Span<'static>> = Vec::new();
        let mut used = 0usize;
        let mut pending: Vec<(String, Style)> = Vec::new();
        for (pieces, blank) in words {
            if blank {
                pending = pieces;
                continue;
            }
            let gap: usize = pending.iter().map(|(t, _)| width_of(t)).sum();
            let n: usize = pieces.iter().map(|(t, _)| width_of(t)).sum();
            if used > 0 && used + gap + n > w {
                out.push(Line::from(std::mem::take(&mut row)).style(line.style));
                used = 0;
            } else {
                // Leading blanks (indentation) and blanks between words are kept.
                for (t, st) in pending.drain(..) {
                    used += width_of(&t);
                    row.push(Span::styled(t, st));
                }
            }
            pending.clear();
            for (text, style) in pieces {
                // A piece longer than the room left is broken where the row ends.
                let mut rest: &str = &text;
                loop {
                    let room = w.saturating_sub(used);
                    let mut fit: String = rest
                        .chars()
                        .scan(0, |acc, c| {
                            *acc += width_of(&c.to_string());
                            (*acc <= room).then_some(c)
                        })
                        .collect();
                    if fit.is_empty() && used == 0 {
                        // A character wider than the whole row: alone on its row.
                        fit = rest.chars().take(1).collect();
                    }
                    if fit.len() == rest.len() {
                        used += width_of(rest);
                        row.push(Span::styled(rest.to_string(), style));
                        break;
                    }
                    if !fit.is_empty() {
                        row.push(Span::styled(fit.clone(), style));
                    }
                    out.push(Line::from(std::mem::take(&mut row)).style(line.style));
                    used = 0;
                    rest = &rest[fit.len()..];
                }
            }
        }
        out.push(Line::from(row).style(line.style));
    }
    out
}

/// Rows `lines` take wrapped at `width`.
pub fn wrapped_height(lines: &[Line], width: u16) -> u16 {
    wrap(lines, width).len() as u16
}

/// The text of a line.
pub fn line_text(l: &Line) -> String {
    l.spans.iter().map(|s| s.content.as_ref()).collect()
}

/// Draw `lines` one per row in `area` (no wrapping), from `first`; every row drawn is
/// recorded for the audit, and rows that do not fit are recorded as hidden: `scrolled` says
/// the widget shows which rows it holds (a title "rows a-b of n") and keys move it.
pub fn rows(frame: &mut Frame, area: Rect, lines: Vec<Line>, first: usize, what: &str, scrolled: bool) {
    let h = area.height as usize;
    let shown: Vec<Line> = lines.iter().skip(first).take(h).cloned().collect();
    if audit::on() && area.width > 0 {
        for (i, l) in shown.iter().enumerate() {
            audit::push(Expect::Row { x: area.x, y: area.y + i as u16, width: area.width, text: line_text(l) });
        }
        let hidden = lines.len().saturating_sub(shown.len());
        if hidden > 0 {
            audit::push(Expect::Hidden { what: what.to_string(), hidden, visible: scrolled });
        }
    }
    frame.render_widget(Paragraph::new(shown), area);
}

/// Draw `lines` wrapped to the width of `area`: all of it must fit (audited).
pub fn text(frame: &mut Frame, area: Rect, lines: &[Line], what: &str) {
    rows(frame, area, wrap(lines, area.width), 0, what, false);
}

/// A boxed panel of wrapped text.
pub fn text_panel(frame: &mut Frame, area: Rect, title: &str, lines: &[Line], theme: &Theme) {
    let inner = boxed(frame, area, title, theme);
    text(frame, inner, lines, title);
}

/// A boxed panel of wrapped text that pages when it does not fit: `scroll` (PgDn/PgUp,
/// counted without bound) picks the page, cycling; the title then says which rows show.
pub fn details(frame: &mut Frame, area: Rect, title: &str, lines: &[Line], scroll: i64, theme: &Theme) {
    let wrapped = wrap(lines, area.width.saturating_sub(2));
    let h = area.height.saturating_sub(2) as usize;
    let (first, title) = if wrapped.len() <= h || h == 0 {
        (0, title.to_string())
    } else {
        let step = h.saturating_sub(1).max(1);
        let pages = (wrapped.len() - h).div_ceil(step) + 1;
        let page = scroll.rem_euclid(pages as i64) as usize;
        let first = (page * step).min(wrapped.len() - h);
        (first, format!("{title} {}-{} of {} (PgDn)", first + 1, first + h, wrapped.len()))
    };
    let inner = boxed(frame, area, &title, theme);
    rows(frame, inner, wrapped, first, &title, true);
}

/// The first row to show so that `cursor` stays in view in `h` rows of `n`, keeping it
/// `margin` rows from the edge where it can.
pub fn scroll_first(cursor: usize, h: usize, n: usize, margin: usize) -> usize {
    if n <= h || h == 0 {
        return 0;
    }
    let m = margin.min(h.saturating_sub(1) / 2);
    cursor.saturating_sub(h - 1 - m).min(n - h)
}

/// A title that says which rows a scrolled list shows.
pub fn scroll_title(title: &str, first: usize, h: usize, n: usize) -> String {
    if n <= h { title.to_string() } else { format!("{title} {}-{} of {n}", first + 1, (first + h).min(n)) }
}

/// Table rows as lines: each cell padded to its column's width, columns one blank apart,
/// the row's style over all of it. A cell wider than its column is kept whole (the audit
/// then finds the row too wide), never silently cut.
pub fn table_lines(rows: Vec<(Vec<String>, Style)>, widths: &[usize]) -> Vec<Line<'static>> {
    rows.into_iter()
        .map(|(cells, style)| {
            let last = cells.len().saturating_sub(1);
            let text: String = cells
                .iter()
                .enumerate()
                .map(|(i, c)| {
                    let w = widths.get(i).copied().unwrap_or(0);
                    if i == last { c.clone() } else { format!("{c:<w$} ") }
                })
                .collect();
            Line::styled(text, style)
        })
        .collect()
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
    let w = form.visible().map(|(_, f)| f.label.len()).max().unwrap_or(0);
    for (i, f) in form.visible() {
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

/// A heat map: two characters per cell (one where two do not fit), with a legend of numbered ticks under it (the
/// ticks that fit whole; the unit is in the title).
pub fn heatmap(frame: &mut Frame, area: Rect, map: &HeatMap, theme: &Theme) {
    // The longest title that fits on the border ("|dp| before ≤238 um", "before ≤238 um").
    let top = format!("≤{:.0} {}", map.max.ceil(), map.unit);
    let short = map.title.trim_start_matches("|dp|").trim();
    let title = [format!("{} {top}", map.title), format!("{short} {top}"), top.clone()]
        .into_iter()
        .find(|t| width_of(t) + 4 <= area.width as usize)
        .unwrap_or(top);
    let inner = boxed(frame, area, &title, theme);
    let [grid, legend] = Layout::vertical([Constraint::Fill(1), Constraint::Length(1)]).areas(inner);
    // Two characters per cell where they fit (a rounder map), else one.
    let double = map.cols * 2 <= grid.width as usize;
    let mut lines = Vec::new();
    for r in 0..map.rows {
        let mut spans = Vec::new();
        for c in 0..map.cols {
            match map.cells[r * map.cols + c] {
                Some(cell) => {
                    let g = glyph(cell.fraction);
                    let text = if double { format!("{g}{g}") } else { g.to_string() };
                    spans.push(Span::styled(text, theme.heat(cell.rgb)));
                }
                None => spans.push(Span::styled(if double { " ·" } else { "·" }, theme.dim)),
            }
        }
        lines.push(Line::from(spans));
    }
    rows(frame, grid, lines, 0, &title, false);
    // Legend: each tick value after the swatch of its level, as many whole ticks as fit.
    let mut spans = Vec::new();
    let mut used = 0;
    for (cell, (_, label)) in map.ramp.iter().zip(&map.ticks) {
        let n = 2 + width_of(label) + 1;
        if used + n > legend.width as usize {
            break;
        }
        used += n;
        let g = glyph(cell.fraction);
        spans.push(Span::styled(format!("{g}{g}"), theme.heat(cell.rgb)));
        spans.push(Span::styled(format!("{label} "), theme.dim));
    }
    rows(frame, legend, vec![Line::from(spans)], 0, "legend", false);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn texts(lines: &[Line]) -> Vec<String> {
        lines.iter().map(line_text).collect()
    }

    #[test]
    fn wrapping_breaks_at_blanks_keeps_styles_and_breaks_long_words() {
        let theme = Theme::plain();
        let l = Line::from(vec![Span::styled("verdict: ", theme.title), Span::raw("accept: measured after")]);
        let w = wrap(&[l], 12);
        assert_eq!(texts(&w), ["verdict:", "accept:", "measured", "after"]);
        assert_eq!(w[0].spans[0].style, theme.title);
        assert_eq!(texts(&wrap(&[Line::raw("abcdefghijklmnop q")], 5)), ["abcde", "fghij", "klmno", "p q"]);
        assert_eq!(texts(&wrap(&[Line::raw("  - indented item")], 40)), ["  - indented item"]);
        assert_eq!(texts(&wrap(&[Line::raw("alpha deg    -0.013   120.054")], 40)), ["alpha deg    -0.013   120.054"]);
        assert_eq!(texts(&wrap(&[Line::raw("aaa    bbb")], 5)), ["aaa", "bbb"]);
        assert_eq!(texts(&wrap(&[Line::raw("")], 10)), [""]);
        assert_eq!(wrapped_height(&[Line::raw("a b c d e f g h i j k l m n o p")], 7), 4);
    }

    #[test]
    fn a_scrolled_list_keeps_its_cursor_in_view() {
        assert_eq!(scroll_first(0, 5, 21, 1), 0);
        assert_eq!(scroll_first(20, 5, 21, 1), 16);
        assert_eq!(scroll_first(10, 5, 21, 1), 7);
        assert_eq!(scroll_first(3, 10, 4, 1), 0);
        assert_eq!(scroll_title("t", 7, 5, 21), "t 8-12 of 21");
        assert_eq!(scroll_title("t", 0, 5, 4), "t");
    }
}
