//! Step 6: method, parameter table, identifiability, and the angle preview.

use super::theme::Theme;
use super::widgets::{
    Width, boxed, details, num, pm, rows, scroll_first, table_lines, text, text_panel, wrapped_height,
};
use crate::tui::action::Action;
use crate::tui::keys::key_name;
use crate::tui::state::{App, IdentifyView, JobKind};
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::text::{Line, Span};

/// Rows the parameter table takes at least: its border, header and five parameters.
const TABLE_MIN: u16 = 8;

pub fn render(frame: &mut Frame, area: Rect, app: &App, theme: &Theme) {
    let m = app.identify.method;
    let (name, what) = (m.name(), m.description());
    let mut head = Vec::new();
    // With a result the method is named in the table's title; before, on its own line.
    if app.identify.view.is_none() {
        head.push(Line::from(vec![
            Span::styled("method ", theme.dim),
            Span::styled(format!("< {name} >"), theme.title),
            Span::styled(format!("  {} grid poses", app.moves.measured()), theme.dim),
        ]));
    }
    match (&app.identify.error, &app.stale.identify) {
        (Some(e), _) => head.push(Line::styled(format!("! {e}"), theme.bad)),
        (None, Some(s)) => {
            head.push(Line::from(vec![Span::styled("STALE: ", theme.bad), Span::styled(s.clone(), theme.warn)]))
        }
        // The method's description only where it does not push the quality off screen.
        (None, None) if area.height >= 30 || app.identify.view.is_none() => head.push(Line::styled(what, theme.dim)),
        (None, None) => {}
    }
    let verdict = super::verdict::lines(app, None, theme);
    let (hh, vh) = (wrapped_height(&head, area.width), wrapped_height(&verdict, area.width));
    let [top, vline, rest] =
        Layout::vertical([Constraint::Length(hh), Constraint::Length(vh), Constraint::Fill(1)]).areas(area);
    text(frame, top, &head, "identify head");
    text(frame, vline, &verdict, "verdict");
    let Some(v) = &app.identify.view else {
        let msg = if app.is_running(JobKind::Identify) {
            "identifying (off the UI thread)..."
        } else {
            "Left/Right choose the method, Enter runs it on the grid moves of step 5."
        };
        return text_panel(frame, rest, "Parameters", &[Line::styled(msg, theme.dim)], theme);
    };
    let width = if rest.width >= 120 { Width::Wide } else { Width::Narrow };
    let lines = quality_lines(v, theme, width);
    if width == Width::Wide {
        let [table_area, side] = Layout::horizontal([Constraint::Fill(1), Constraint::Length(50)]).areas(rest);
        params_table(frame, table_area, app, v, theme, width);
        let [ident, preview] = Layout::vertical([Constraint::Fill(1), Constraint::Length(9)]).areas(side);
        details(frame, ident, "Identifiability", &lines, app.details_scroll, theme);
        angle_preview(frame, preview, v, theme, width);
    } else {
        // The quality first (rank, condition, chi2/dof, why "check", residual, prediction),
        // as much as the table leaves it (it pages with PgDn beyond); the table keeps at least
        // five parameters, the selected one among them.
        let need = wrapped_height(&lines, rest.width.saturating_sub(2)) + 2;
        let qh = need.min(rest.height.saturating_sub(TABLE_MIN)).max(3.min(rest.height));
        let [ident, table_area] = Layout::vertical([Constraint::Length(qh), Constraint::Fill(1)]).areas(rest);
        details(frame, ident, "Identifiability", &lines, app.details_scroll, theme);
        // The table's wide columns wherever they fit.
        let columns = if table_area.width >= 84 { Width::Wide } else { Width::Narrow };
        params_table(frame, table_area, app, v, theme, columns);
    }
}

fn params_table(frame: &mut Frame, area: Rect, app: &App, v: &IdentifyView, theme: &Theme, width: Width) {
    let wide = width == Width::Wide;
    let h = area.height.saturating_sub(3) as usize;
    let n = v.rows.len();
    let cur = app.identify.cursor.min(n.saturating_sub(1));
    let first = scroll_first(cur, h, n, 1);
    let name = format!("< {} >", v.method);
    let shown = if h < n { format!("{}-{} of {n}", first + 1, (first + h).min(n)) } else { format!("all {n}") };
    let star = if v.rows.iter().any(|r| r.chosen_from == "assistant") { " (* assistant value)" } else { "" };
    // The longest title that fits on the border.
    let title = [
        format!("{name} {} grid poses, parameters {shown}{star}", v.poses),
        format!("{name} {} poses, {shown}{star}", v.poses),
        format!("{name} {shown}{star}"),
        format!("{name} {shown}"),
    ]
    .into_iter()
    .find(|t| super::widgets::width_of(t) + 4 <= area.width as usize)
    .unwrap_or(name);
    let inner = boxed(frame, area, &title, theme);
    let mut table = vec![if wide {
        (["param", "nominal", "identified", "assistant", "chosen", "from"].map(String::from).to_vec(), theme.title)
    } else {
        (["param", "nominal", "identified", "assist", "chosen"].map(String::from).to_vec(), theme.title)
    }];
    table.extend(v.rows.iter().enumerate().skip(first).take(h).map(|(i, r)| {
        let nd = if wide { 4 } else { 3 };
        let mark = if r.chosen_from == "assistant" { "*" } else { "" };
        let mut cells = vec![
            format!("{} {}", r.label, r.unit),
            format!("{:.nd$}", r.nominal),
            pm(r.identified, r.sigma, 4, nd),
            r.assist.map_or("-".into(), |a| if wide { pm(a, r.assist_sigma, 4, 4) } else { format!("{a:.3}") }),
            format!("{:.nd$}{mark}", r.chosen),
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
        (cells, style)
    }));
    let widths: &[usize] = if wide { &[11, 10, 17, 18, 10] } else { &[11, 8, 16, 8] };
    rows(frame, inner, table_lines(table, widths), 0, &title, false);
}

/// Identification quality in words: rank, condition and chi2/dof first, then why the step
/// says "check" (each reason whole, with what to do), then the residual, the prediction and
/// the rest.
fn quality_lines<'a>(v: &'a IdentifyView, theme: &Theme, width: Width) -> Vec<Line<'a>> {
    let mut lines = vec![Line::raw(format!(
        "rank {} of {}, condition {:.3e}, chi2/dof {:.2}",
        v.rank, v.unknowns, v.condition, v.chi2_per_dof
    ))];
    let reasons = v.check_reasons();
    for r in &reasons {
        lines.push(Line::styled(format!("check: {r}"), theme.bad));
    }
    if !reasons.is_empty() {
        lines.push(Line::styled(
            format!(
                "what to do: check the points it names, or `{}` takes the assistant value; {} moves on",
                key_name(&Action::Assist),
                key_name(&Action::Confirm)
            ),
            theme.warn,
        ));
    }
    lines.push(Line::raw(format!(
        "grid model residual RMS {:.2} um, {:.1} arcsec",
        v.residual_rms_um, v.residual_rms_arcsec
    )));
    if let (Some(um), Some(arcsec)) = (v.predicted_rms_um, v.predicted_rms_arcsec) {
        // The calibration's own: the verdict's predicted after of one move adds the repeatability.
        lines.push(Line::raw(format!("predicted after over r10 RMS {um:.2} um, {arcsec:.1} arcsec (calibration)")));
        if let Some((u, a)) = v.predicted_upper95 {
            lines.push(Line::raw(format!("  95 % upper bound on that RMS: {u:.2} um, {a:.1} arcsec")));
        }
    }
    if let Some(u) = &v.predicted_in_use {
        lines.push(Line::raw(format!(
            "predicted in use ({}; reversal {} um, drift {} um/h, one move's scatter): RMS {:.2} um, {:.1} arcsec, \
             95 % bound {:.2} um, {:.1} arcsec",
            u.case, u.reversal_um, u.drift_um_per_h, u.rms_um, u.rms_arcsec, u.upper95_um, u.upper95_arcsec
        )));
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

fn angle_preview(frame: &mut Frame, area: Rect, v: &IdentifyView, theme: &Theme, width: Width) {
    let wide = width == Width::Wide;
    let inner = boxed(frame, area, "alpha, beta vs assistant", theme);
    let mut table = vec![if wide {
        (["deg", "identified", "assistant", "diff", ""].map(String::from).to_vec(), theme.title)
    } else {
        (["deg", "ident.", "-assist", ""].map(String::from).to_vec(), theme.title)
    }];
    table.extend(v.preview.iter().map(|p| {
        let verdict = match p.agree {
            Some(true) => "agree",
            Some(false) => "DIFFER",
            None => "-",
        };
        let cells = if wide {
            vec![
                p.label.clone(),
                format!("{:.4}", p.identified_deg),
                p.assist_deg.map_or("-".into(), |a| format!("{a:.4}")),
                num(p.diff_deg, 4),
                verdict.to_string(),
            ]
        } else {
            vec![p.label.clone(), format!("{:.3}", p.identified_deg), num(p.diff_deg, 4), verdict.to_string()]
        };
        let style = if p.agree == Some(false) { theme.bad } else { theme.text };
        (cells, style)
    }));
    let widths: &[usize] = if wide { &[7, 9, 9, 8] } else { &[7, 8, 7] };
    rows(frame, inner, table_lines(table, widths), 0, "alpha, beta vs assistant", false);
}
