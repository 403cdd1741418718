//! Step 6: method, parameter table, identifiability, and the angle preview.

use super::theme::Theme;
use super::widgets::{Width, num, panel, pm};
use crate::tui::state::{App, IdentifyView, JobKind};
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Paragraph, Row, Table, Wrap};

pub fn render(frame: &mut Frame, area: Rect, app: &App, theme: &Theme) {
    let m = app.identify.method();
    let (name, what) = (m.name(), m.description());
    let mut head = vec![Line::from(vec![
        Span::styled("method ", theme.dim),
        Span::styled(format!("< {name} >"), theme.title),
        Span::styled(format!("  {} grid poses", app.moves.measured()), theme.dim),
    ])];
    match (&app.identify.error, &app.stale.identify) {
        (Some(e), _) => head.push(Line::styled(format!("! {e}"), theme.bad)),
        (None, Some(s)) => {
            head.push(Line::from(vec![Span::styled("STALE: ", theme.bad), Span::styled(s.clone(), theme.warn)]))
        }
        // The method's description only where it does not push the quality off screen.
        (None, None) if area.height >= 30 => head.push(Line::styled(what, theme.dim)),
        (None, None) => {}
    }
    let verdict = super::verdict::lines(app, None, theme);
    let (hh, vh) = (super::verdict::height(&head, area.width), super::verdict::height(&verdict, area.width));
    let [top, vline, rest] =
        Layout::vertical([Constraint::Length(hh), Constraint::Length(vh), Constraint::Fill(1)]).areas(area);
    frame.render_widget(Paragraph::new(head).wrap(Wrap { trim: true }), top);
    super::verdict::render(frame, vline, verdict, theme);
    let Some(v) = &app.identify.view else {
        let msg = if app.is_running(JobKind::Identify) {
            "identifying (off the UI thread)..."
        } else {
            "Left/Right choose the method, Enter runs it on the grid moves of step 5."
        };
        frame.render_widget(
            Paragraph::new(Line::styled(msg, theme.dim)).wrap(Wrap { trim: true }).block(panel("Parameters", theme)),
            rest,
        );
        return;
    };
    let width = if rest.width >= 120 { Width::Wide } else { Width::Narrow };
    if width == Width::Wide {
        let [table_area, side] = Layout::horizontal([Constraint::Fill(1), Constraint::Length(60)]).areas(rest);
        params_table(frame, table_area, app, v, theme, width);
        let [ident, preview] = Layout::vertical([Constraint::Fill(1), Constraint::Length(9)]).areas(side);
        identifiability(frame, ident, v, theme, width);
        angle_preview(frame, preview, v, theme, width);
    } else {
        // The quality first (rank, condition, chi2/dof, why "check"), wrapped; the table
        // keeps at least a few rows and scrolls.
        let lines = quality_lines(v, theme, width);
        let inner = rest.width.saturating_sub(2);
        let need = super::verdict::height(&lines, inner) + 2;
        // Rank, condition, chi2/dof, every "check" reason, residual and prediction always;
        // the weak directions below them share the room with the table.
        let first = 2 + v.check_reasons().len() + usize::from(v.predicted_rms_um.is_some());
        let must = super::verdict::height(&lines[..first.min(lines.len())], inner) + 2;
        let qh = need.min(must.max(rest.height / 2)).min(rest.height.saturating_sub(5).max(must));
        let [ident, table_area] = Layout::vertical([Constraint::Length(qh), Constraint::Fill(1)]).areas(rest);
        identifiability(frame, ident, v, theme, width);
        params_table(frame, table_area, app, v, theme, width);
    }
}

fn params_table(frame: &mut Frame, area: Rect, app: &App, v: &IdentifyView, theme: &Theme, width: Width) {
    let wide = width == Width::Wide;
    let h = area.height.saturating_sub(3) as usize;
    let cur = app.identify.cursor.min(v.rows.len().saturating_sub(1));
    // Keep the selected row in view.
    let first = cur.saturating_sub(h.saturating_sub(1)).min(v.rows.len().saturating_sub(h));
    let title = if h < v.rows.len() {
        format!("{} parameters {}-{} of {} (Up/Down)", v.method, first + 1, (first + h).min(v.rows.len()), v.rows.len())
    } else {
        format!("{} parameters: nominal / identified / assistant / chosen", v.method)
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

/// Identification quality in words: rank, condition and chi2/dof first, then why the step
/// says "check" (each reason whole), then the residual, the prediction and the rest.
fn quality_lines<'a>(v: &'a IdentifyView, theme: &Theme, width: Width) -> Vec<Line<'a>> {
    let mut lines = vec![Line::raw(format!(
        "rank {} of {}, condition {:.3e}, chi2/dof {:.2}",
        v.rank, v.unknowns, v.condition, v.chi2_per_dof
    ))];
    for r in v.check_reasons() {
        lines.push(Line::styled(format!("check: {r}"), theme.bad));
    }
    lines.push(Line::raw(format!(
        "grid model residual RMS {:.2} um, {:.1} arcsec",
        v.residual_rms_um, v.residual_rms_arcsec
    )));
    if let (Some(um), Some(arcsec)) = (v.predicted_rms_um, v.predicted_rms_arcsec) {
        lines.push(Line::raw(format!("predicted after (r10) RMS {um:.2} um, {arcsec:.1} arcsec")));
    }
    if width == Width::Wide {
        lines.push(Line::styled(
            format!("sv: {}", v.singular_values.iter().map(|s| format!("{s:.1e}")).collect::<Vec<_>>().join(" ")),
            theme.dim,
        ));
    }
    lines.push(Line::styled(v.platform_axis.clone(), theme.dim));
    for w in &v.weak {
        lines.push(Line::styled(format!("- {w}"), theme.warn));
    }
    for (tone, n) in &v.notes {
        lines.push(Line::styled(n.clone(), theme.tone(*tone)));
    }
    lines
}

fn identifiability(frame: &mut Frame, area: Rect, v: &IdentifyView, theme: &Theme, width: Width) {
    let lines = quality_lines(v, theme, width);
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
