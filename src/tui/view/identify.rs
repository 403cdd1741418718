//! Step 6: method, parameter table, identifiability, and the angle preview.

use super::theme::Theme;
use super::widgets::{Width, num, panel, pm};
use crate::tui::state::{App, IdentifyView, JobKind};
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Paragraph, Row, Table, Wrap};

pub fn render(frame: &mut Frame, area: Rect, app: &App, theme: &Theme) {
    let [top, rest] = Layout::vertical([Constraint::Length(4), Constraint::Fill(1)]).areas(area);
    let m = app.identify.method();
    let (name, what) = (m.name(), m.description());
    let mut head = vec![
        Line::from(vec![
            Span::styled("method ", theme.dim),
            Span::styled(format!("< {name} >"), theme.title),
            Span::styled(format!("  {} grid poses", app.moves.measured()), theme.dim),
        ]),
        Line::styled(what, theme.dim),
    ];
    if let Some(e) = &app.identify.error {
        head[1] = Line::styled(format!("! {e}"), theme.bad);
    }
    frame.render_widget(Paragraph::new(head).wrap(Wrap { trim: true }).block(panel("Identify", theme)), top);
    let Some(v) = &app.identify.view else {
        let msg = if app.is_running(JobKind::Identify) {
            "identifying (off the UI thread)..."
        } else {
            "Left/Right choose the method, Enter runs it on the grid moves of step 5."
        };
        frame.render_widget(Paragraph::new(Line::styled(msg, theme.dim)).block(panel("Parameters", theme)), rest);
        return;
    };
    let width = if rest.width >= 120 { Width::Wide } else { Width::Narrow };
    let wide = width == Width::Wide;
    let (table_area, side) = if wide {
        let [a, b] = Layout::horizontal([Constraint::Fill(1), Constraint::Length(60)]).areas(rest);
        (a, b)
    } else {
        let [a, b] = Layout::vertical([Constraint::Fill(1), Constraint::Length(8)]).areas(rest);
        (a, b)
    };
    params_table(frame, table_area, app, v, theme, width);
    if wide {
        let [ident, preview] = Layout::vertical([Constraint::Fill(1), Constraint::Length(9)]).areas(side);
        identifiability(frame, ident, v, theme);
        angle_preview(frame, preview, v, theme, width);
    } else {
        let [ident, preview] = Layout::horizontal([Constraint::Percentage(40), Constraint::Percentage(60)]).areas(side);
        identifiability(frame, ident, v, theme);
        angle_preview(frame, preview, v, theme, width);
    }
}

fn params_table(frame: &mut Frame, area: Rect, app: &App, v: &IdentifyView, theme: &Theme, width: Width) {
    let wide = width == Width::Wide;
    let h = area.height.saturating_sub(3) as usize;
    let cur = app.identify.cursor.min(v.rows.len().saturating_sub(1));
    // Keep the selected row in view.
    let first = cur.saturating_sub(h.saturating_sub(1)).min(v.rows.len().saturating_sub(h));
    let title = if h < v.rows.len() {
        format!("Parameters {}-{} of {} (Up/Down)", first + 1, (first + h).min(v.rows.len()), v.rows.len())
    } else {
        "Parameters: nominal / identified / assistant / chosen".to_string()
    };
    let block = panel(&title, theme);
    let rows: Vec<Row> = v
        .rows
        .iter()
        .enumerate()
        .skip(first)
        .take(h)
        .map(|(i, r)| {
            let nd = if wide { 4 } else { 3 };
            let mut cells = vec![
                format!("{} {}", r.label, r.unit),
                format!("{:.nd$}", r.nominal),
                pm(r.identified, r.sigma, 4, 4),
                r.assist.map_or("-".into(), |a| if wide { pm(a, r.assist_sigma, 4, 4) } else { format!("{a:.3}") }),
                format!("{:.nd$}", r.chosen),
            ];
            if wide {
                cells.push(r.chosen_from.to_string());
            }
            let style = if i == cur {
                theme.selected
            } else if r.chosen_from == "assistant" {
                theme.title
            } else {
                theme.text
            };
            Row::new(cells).style(style)
        })
        .collect();
    let mut widths = vec![
        Constraint::Length(11),
        Constraint::Length(8),
        Constraint::Length(17),
        Constraint::Length(8),
        Constraint::Length(8),
    ];
    let mut header = vec!["param", "nominal", "identified", "assist", "chosen"];
    if wide {
        header[3] = "assistant";
        widths[1] = Constraint::Length(10);
        widths[3] = Constraint::Length(18);
        widths[4] = Constraint::Length(10);
        widths.push(Constraint::Fill(1));
        header.push("from");
    }
    frame.render_widget(Table::new(rows, widths).header(Row::new(header).style(theme.title)).block(block), area);
}

fn identifiability(frame: &mut Frame, area: Rect, v: &IdentifyView, theme: &Theme) {
    let mut lines = vec![
        Line::raw(format!("rank {} of {}, condition {:.3e}", v.rank, v.unknowns, v.condition)),
        Line::styled(
            format!("sv: {}", v.singular_values.iter().map(|s| format!("{s:.1e}")).collect::<Vec<_>>().join(" ")),
            theme.dim,
        ),
        Line::raw(format!("grid model residual RMS {:.2} um, {:.1} arcsec", v.residual_rms_um, v.residual_rms_arcsec)),
    ];
    if let (Some(um), Some(arcsec)) = (v.predicted_rms_um, v.predicted_rms_arcsec) {
        lines.push(Line::raw(format!("predicted after (r10) RMS {um:.2} um, {arcsec:.1} arcsec")));
    }
    lines.push(Line::styled(v.platform_axis.clone(), theme.dim));
    for w in &v.weak {
        lines.push(Line::styled(format!("- {w}"), theme.warn));
    }
    for a in &v.absurd {
        lines.push(Line::styled(format!("! {a}"), theme.bad));
    }
    for (tone, n) in &v.notes {
        lines.push(Line::styled(n.clone(), theme.tone(*tone)));
    }
    frame.render_widget(Paragraph::new(lines).wrap(Wrap { trim: true }).block(panel("Identifiability", theme)), area);
}

fn angle_preview(frame: &mut Frame, area: Rect, v: &IdentifyView, theme: &Theme, width: Width) {
    let wide = width == Width::Wide;
    let rows: Vec<Row> = v
        .preview
        .iter()
        .map(|p| {
            let verdict = match p.agree {
                Some(true) => Span::styled("agree", theme.good),
                Some(false) => Span::styled("DIFFER", theme.bad),
                None => Span::styled("-", theme.dim),
            };
            let cells = if wide {
                vec![
                    Span::raw(p.label.clone()),
                    Span::raw(pm(p.identified_deg, p.identified_sigma_deg, 4, 4)),
                    Span::raw(p.assist_deg.map_or("-".into(), |a| pm(a, p.assist_sigma_deg, 4, 4))),
                    Span::raw(num(p.diff_deg, 4)),
                    verdict,
                ]
            } else {
                vec![
                    Span::raw(p.label.clone()),
                    Span::raw(format!("{:.3}", p.identified_deg)),
                    Span::raw(num(p.diff_deg, 4)),
                    verdict,
                ]
            };
            Row::new(cells)
        })
        .collect();
    let (widths, header) = if wide {
        (
            vec![
                Constraint::Length(7),
                Constraint::Length(17),
                Constraint::Length(17),
                Constraint::Length(8),
                Constraint::Fill(1),
            ],
            vec!["deg", "identified", "assistant", "diff", ""],
        )
    } else {
        (
            vec![Constraint::Length(7), Constraint::Length(8), Constraint::Length(7), Constraint::Fill(1)],
            vec!["deg", "ident.", "-assist", ""],
        )
    };
    let table = Table::new(rows, widths)
        .header(Row::new(header).style(theme.title))
        .block(panel("alpha, beta vs assistant", theme));
    frame.render_widget(table, area);
}
