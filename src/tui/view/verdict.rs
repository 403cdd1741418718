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
        Ok(v) => (wording(v), if v.action == Action::Accept { theme.good } else { theme.warn }),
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
                if used > 0 && used + 1 + n > w {
                    rows += 1 + n.saturating_sub(1) / w;
                    used = n % w.max(1);
                } else {
                    used += if used > 0 { 1 + n } else { n };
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
