//! The frame around the steps: header, sidebar, status line, footer, help overlay and
//! the "terminal too small" notice.

use super::theme::Theme;
use super::widgets::{boxed, rows, text, wrap};
use crate::tui::action::Action;
use crate::tui::keys;
use crate::tui::state::{App, Step};
use ratatui::Frame;
use ratatui::layout::{Alignment, Constraint, Layout, Rect};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Clear, Paragraph, Wrap};

/// The smallest terminal the workbench lays out in.
pub const MIN_WIDTH: u16 = 80;
pub const MIN_HEIGHT: u16 = 24;

pub fn too_small(frame: &mut Frame, area: Rect, theme: &Theme) {
    let text = vec![
        Line::styled("terminal too small", theme.bad),
        Line::raw(format!("prrcal needs {}x{}; this one is {}x{}", MIN_WIDTH, MIN_HEIGHT, area.width, area.height)),
        Line::styled("enlarge the window (q quits)", theme.dim),
    ];
    let h = (text.len() as u16).min(area.height);
    let [_, mid, _] = Layout::vertical([Constraint::Fill(1), Constraint::Length(h), Constraint::Fill(1)]).areas(area);
    frame.render_widget(Paragraph::new(text).alignment(Alignment::Center).wrap(Wrap { trim: true }), mid);
}

/// The title: step, saved state, session file and bench. The long forms when they fit,
/// else shorter ones (the file name without its folder, no bench), never cut.
pub fn header_lines<'a>(app: &App, theme: &Theme, width: u16) -> Vec<Line<'a>> {
    let path = app.store.path().map(|p| p.display().to_string()).unwrap_or_else(|| "(memory only)".into());
    let name = app
        .store
        .path()
        .and_then(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
        .unwrap_or_else(|| "(memory only)".into());
    // "saved" only once the file exists and holds everything.
    let saved = match (app.dirty, app.on_disk) {
        (true, _) => Span::styled(" unsaved ", theme.bad),
        (false, true) => Span::styled(" saved ", theme.good),
        (false, false) => Span::styled(" not saved yet ", theme.dim),
    };
    let step = Span::styled(format!("step {}/8 {} ", app.step.index() + 1, app.step.title()), theme.text);
    // A controller's link, connected or not, beside the bench's name.
    let link = match &app.bench_link {
        Some(l) if l.connected => " connected",
        Some(_) => " disconnected",
        None => "",
    };
    let bench = format!(" {}{link} · ", app.bench_kind().name());
    let mut candidates = vec![
        vec![
            Span::styled(" prrcal ", theme.title),
            step.clone(),
            saved.clone(),
            Span::styled(bench.clone(), theme.dim),
            Span::styled(path.clone(), theme.dim),
        ],
        vec![
            Span::styled(" prrcal ", theme.title),
            step.clone(),
            saved.clone(),
            Span::styled(bench.clone(), theme.dim),
            Span::styled(name.clone(), theme.dim),
        ],
    ];
    // A controller's link stays in the title while the bench has one: the program's name and
    // then the file's go first.
    if app.bench_link.is_some() {
        candidates.push(vec![
            Span::raw(" "),
            step.clone(),
            saved.clone(),
            Span::styled(bench.clone(), theme.dim),
            Span::styled(name.clone(), theme.dim),
        ]);
        let bare = bench.trim_end_matches(" · ").to_string();
        candidates.push(vec![Span::raw(" "), step.clone(), saved.clone(), Span::styled(bare, theme.dim)]);
    }
    candidates.push(vec![Span::raw(" "), step.clone(), saved.clone(), Span::styled(format!(" {name}"), theme.dim)]);
    let fits = |l: &Line| l.width() <= width as usize;
    let lines: Vec<Line> = candidates.into_iter().map(Line::from).collect();
    let last = lines.last().cloned().unwrap_or_default();
    vec![lines.into_iter().find(fits).unwrap_or(last)]
}

pub fn sidebar(frame: &mut Frame, area: Rect, app: &App, theme: &Theme) {
    let inner = boxed(frame, area, "Steps", theme);
    let mut lines = Vec::new();
    for s in Step::ALL {
        let st = app.step_state(s);
        let name = format!("{} {} {}", st.marker(), s.index() + 1, s.title());
        let style = if s == app.step { theme.selected } else { theme.state(st) };
        lines.push(Line::styled(name, style));
        lines.push(Line::styled(format!("    {}", st.label()), theme.state(st)));
    }
    if let Some(r) = &app.running {
        lines.push(Line::raw(""));
        let progress = if r.total > 1 { format!("{}/{}", r.done, r.total) } else { spinner(r.ticks).to_string() };
        lines.push(Line::styled(format!("running: {}", r.kind.short()), theme.title));
        lines.push(Line::raw(format!("  {progress}")));
    } else if app.paused {
        lines.push(Line::raw(""));
        lines.push(Line::styled("paused (p resumes)", theme.warn));
    }
    text(frame, inner, &lines, "Steps");
}

fn spinner(ticks: u64) -> &'static str {
    ["working.  ", "working.. ", "working..."][(ticks % 3) as usize]
}

/// The status line: the last message of this step (wrapped), or what Enter does here.
pub fn status_lines<'a>(app: &App, theme: &Theme) -> Vec<Line<'a>> {
    match &app.status {
        Some(s) => vec![Line::styled(format!(" {}", s.text), theme.tone(s.tone))],
        None => vec![Line::styled(" ready", theme.dim)],
    }
}

pub fn footer(frame: &mut Frame, area: Rect, app: &App, theme: &Theme) {
    // `?` first, so that the way to every other key is always on screen; then the table's
    // order, as many as fit whole.
    let mut hints = keys::working_hints(app);
    if let Some(i) = hints.iter().position(|(k, _)| *k == "?") {
        let h = hints.remove(i);
        hints.insert(0, h);
    }
    let mut spans = Vec::new();
    let mut used = 0usize;
    for (key, what) in hints {
        let w = key.chars().count() + what.chars().count() + 3;
        if used + w > area.width as usize {
            break;
        }
        used += w;
        spans.push(Span::styled(format!(" {key}"), theme.key));
        spans.push(Span::styled(format!(" {what} "), theme.dim));
    }
    rows(frame, area, vec![Line::from(spans)], 0, "footer", false);
}

/// The help overlay: every binding of the key table, then the words the screens use for
/// their figures, each defined once. Up/Down (PgUp/PgDn) scroll it; any other key closes it.
pub fn help(frame: &mut Frame, area: Rect, app: &App, theme: &Theme) {
    let w = 78.min(area.width);
    let inner_w = w.saturating_sub(2) as usize;
    let mut lines: Vec<Line> = vec![Line::styled(format!("{:<7} {:<24} {}", "key", "does", "where"), theme.title)];
    for (scope, key, what) in keys::help_rows() {
        lines.push(Line::from(vec![
            Span::styled(format!("{key:<7} "), theme.key),
            Span::raw(format!("{what:<24} ")),
            Span::styled(scope, theme.dim),
        ]));
    }
    lines.push(Line::raw(""));
    lines.push(Line::styled("Words for the figures on the screens (and in the report and files):", theme.title));
    for (word, meaning) in prrcal::analysis::verdict::VOCABULARY {
        lines.extend(wrap(
            &[Line::from(vec![Span::styled(format!("{word}: "), theme.key), Span::raw(meaning)])],
            inner_w as u16,
        ));
    }
    let h = (lines.len() as u16 + 2).min(area.height);
    let r = Rect { x: area.x + (area.width - w) / 2, y: area.y + (area.height - h) / 2, width: w, height: h };
    frame.render_widget(Clear, r);
    super::audit::cover(r.x, r.y, r.width, r.height);
    let body = (h as usize).saturating_sub(2);
    let pages = lines.len().saturating_sub(body);
    let first = app.help_scroll.clamp(0, pages as i64) as usize;
    let title = if lines.len() > body {
        format!(
            "Keys and words {}-{} of {} (Up/Down scroll, any other key closes)",
            first + 1,
            (first + body).min(lines.len()),
            lines.len()
        )
    } else {
        "Keys and words (any key closes)".to_string()
    };
    let inner = boxed(frame, r, &title, theme);
    rows(frame, inner, lines, first, "help", true);
}

/// The failed-save notice over the step: why (the error once, the path), what is in memory
/// only, that captures are stopped, and the keys that get out of it.
pub fn save_failed(frame: &mut Frame, area: Rect, app: &App, theme: &Theme) {
    let Some(f) = &app.save_failure else { return };
    let path = f.path.as_ref().map(|p| p.display().to_string()).unwrap_or_else(|| "(no file)".into());
    let mut text_lines = vec![
        Line::styled(format!("The session could not be saved to {path}:"), theme.bad),
        Line::styled(f.error.clone(), theme.text),
        Line::raw(""),
        Line::styled(
            format!(
                "{} capture(s) are in memory only (the file holds the session as of its last save). Captures are \
                 stopped until a save succeeds: free space or fix the folder, then retry, or save the session to \
                 another file.",
                f.unsaved
            ),
            theme.warn,
        ),
        Line::raw(""),
    ];
    match &f.prompt {
        Some(p) => {
            text_lines.push(Line::from(vec![
                Span::styled("save to: ", theme.key),
                Span::styled(format!("{p}_"), theme.editing),
            ]));
            if let Some(e) = &f.prompt_error {
                text_lines.push(Line::styled(e.clone(), theme.bad));
            }
            text_lines.push(Line::styled(
                format!("{}: save there   {}: back", keys::key_name(&Action::Confirm), keys::key_name(&Action::Cancel)),
                theme.dim,
            ));
        }
        None => text_lines.push(Line::from(vec![
            Span::styled(keys::key_name(&Action::RetrySave), theme.key),
            Span::styled(" / ", theme.dim),
            Span::styled(keys::key_name(&Action::Save), theme.key),
            Span::styled(" retry the save   ", theme.dim),
            Span::styled(keys::key_name(&Action::SaveElsewhere), theme.key),
            Span::styled(" save to another file   ", theme.dim),
            Span::styled(keys::key_name(&Action::Quit), theme.key),
            Span::styled(" twice: quit without them", theme.dim),
        ])),
    }
    let w = 78.min(area.width);
    let h = (wrap(&text_lines, w.saturating_sub(2)).len() as u16 + 2).min(area.height);
    let r = Rect { x: area.x + (area.width - w) / 2, y: area.y + (area.height - h) / 2, width: w, height: h };
    frame.render_widget(Clear, r);
    super::audit::cover(r.x, r.y, r.width, r.height);
    let inner = boxed(frame, r, "NOT SAVED: captures stopped", theme);
    text(frame, inner, &text_lines, "save failed");
}
