//! The verdict line of steps 6-8 (analysis::verdict's wording, as in the report) and the
//! stale marks, wrapped to the width: never cut.

use super::theme::Theme;
use crate::tui::state::App;
use prrcal::analysis::verdict::{Action, NoVerdict, wording};
use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Paragraph, Wrap};

/// The verdict's lines: `verdict: ...` and, when given, a stale mark.
pub fn lines<'a>(app: &App, stale: Option<&str>, theme: &Theme) -> Vec<Line<'a>> {
    let mut out = Vec::new();
    let (text, style) = match &app.verdict {
        // A stale verdict is never shown as good: the results it judged are out of date.
        Ok(v) => (wording(v), if v.action == Action::Accept && stale.is_none() { theme.good } else { theme.warn }),
        Err(NoVerdict(why)) => (format!("none yet: {why}."), theme.dim),
    };
    out.push(Line::from(vec![Span::styled("verdict: ", theme.title), Span::styled(text, style)]));
    if let Some(s) = stale {
        out.push(Line::from(vec![Span::styled("STALE: ", theme.bad), Span::styled(s.to_string(), theme.warn)]));
    }
    out
}

/// Rows `lines` take wrapped at `width` (greedy by words, as the paragraph wraps).
pub fn height(lines: &[Line], width: u16) -> u16 {
    let w = width.max(1) as usize;
    lines
        .iter()
        .map(|l| {
            let text: String = l.spans.iter().map(|s| s.content.as_ref()).collect();
            let mut rows = 1;
            let mut used = 0usize;
            for word in text.split(' ') {
                let n = word.chars().count();
                // A word longer than the width takes rows of its own; `used` is what its last
                // row holds (1..=w).
                let (extra, last) = (n.saturating_sub(1) / w, (n.max(1) - 1) % w + 1);
                if used > 0 && used + 1 + n > w {
                    rows += 1 + extra;
                    used = last;
                } else if used == 0 {
                    rows += extra;
                    used = if n == 0 { 0 } else { last };
                } else {
                    used += 1 + n;
                }
            }
            rows
        })
        .sum::<usize>() as u16
}

/// Draw the lines in `area`, wrapped.
pub fn render(frame: &mut Frame, area: Rect, lines: Vec<Line>, _theme: &Theme) {
    frame.render_widget(Paragraph::new(lines).wrap(Wrap { trim: true }), area);
}

#[cfg(test)]
mod tests {
    use super::*;
    use ratatui::Terminal;
    use ratatui::backend::TestBackend;

    /// Rows the paragraph really takes, drawn on a tall screen.
    fn drawn_rows(text: &str, width: u16) -> u16 {
        let mut t = Terminal::new(TestBackend::new(width, 40)).unwrap();
        let lines = vec![Line::raw(text.to_string())];
        t.draw(|f| f.render_widget(Paragraph::new(lines).wrap(Wrap { trim: false }), f.area())).unwrap();
        let buf = t.backend().buffer().clone();
        (0..40u16).filter(|&y| (0..width).any(|x| buf[(x, y)].symbol() != " ")).max().map_or(0, |y| y + 1)
    }

    #[test]
    fn the_height_is_what_the_wrapped_paragraph_takes() {
        for (text, width) in [
            ("verdict: accept: measured after over the validation set (52 poses)", 20),
            ("verdict: abcdefghijklmnopqrstuvwxy", 10),
            ("abcdefghijklmnopqrst next", 10),
            ("abcdefghij klmnopqrst uvw", 10),
            ("a b c d e f g h i j k l m n o p", 7),
        ] {
            let lines = vec![Line::raw(text)];
            assert_eq!(height(&lines, width), drawn_rows(text, width), "`{text}` at width {width}");
        }
    }
}
