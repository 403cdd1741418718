//! Step 7: the validation set, before/after statistics and error plots (Figs. 15-18).

use super::theme::Theme;
use super::widgets::{heatmap, panel};
use crate::tui::state::{App, ErrStats};
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::text::Line;
use ratatui::widgets::{Paragraph, Row, Sparkline, Table, Wrap};

pub fn render(frame: &mut Frame, area: Rect, app: &App, theme: &Theme) {
    let verdict = super::verdict::lines(app, app.stale.validate.as_deref(), theme);
    let vh = super::verdict::height(&verdict, area.width);
    let [vline, body] = Layout::vertical([Constraint::Length(vh), Constraint::Fill(1)]).areas(area);
    super::verdict::render(frame, vline, verdict, theme);
    let capturing = app.is_running(crate::tui::state::JobKind::ValidationMoves);
    let (capture, results) = if body.height >= 26 {
        let [c, r] = Layout::vertical([Constraint::Length(12), Constraint::Fill(1)]).areas(body);
        (Some(c), Some(r))
    } else if capturing || app.validate_results.view.is_none() {
        (Some(body), None)
    } else {
        (None, Some(body))
    };
    if let Some(c) = capture {
        super::moves::render(frame, c, &app.validate, theme);
    }
    let Some(results) = results else { return };
    let Some(v) = &app.validate_results.view else {
        let msg = "Enter measures the validation set (half a step off the grid) with the calibrated parameters.";
        frame.render_widget(
            Paragraph::new(Line::styled(msg, theme.dim))
                .wrap(Wrap { trim: true })
                .block(panel("Before / after", theme)),
            results,
        );
        return;
    };
    let wide = results.width >= 110;
    // The maps share one colour scale (derive): side by side beside the table when there is
    // room, else the table alone.
    let [stats, plots] = if results.width >= 80 {
        Layout::horizontal([Constraint::Length(46), Constraint::Fill(1)]).areas(results)
    } else {
        Layout::horizontal([Constraint::Fill(1), Constraint::Length(0)]).areas(results)
    };
    let row = |name: &str, f: &dyn Fn(&ErrStats) -> f64, dec: usize| {
        Row::new(vec![
            name.to_string(),
            v.before.as_ref().map_or("-".into(), |b| format!("{:.dec$}", f(b))),
            format!("{:.dec$}", f(&v.after)),
        ])
    };
    let mut rows = vec![
        Row::new(vec!["poses".into(), v.before.map_or("-".into(), |b| b.n.to_string()), v.after.n.to_string()]),
        row("mean |dp| um", &|s| s.mean_dp_um, 2),
        row("RMS |dp| um", &|s| s.rms_dp_um, 2),
        row("max |dp| um", &|s| s.max_dp_um, 2),
        row("RMS dx um", &|s| s.rms_dx_um, 2),
        row("RMS dy um", &|s| s.rms_dy_um, 2),
        row("RMS dtheta arcsec", &|s| s.rms_dtheta_arcsec, 1),
    ];
    if let Some(p) = v.predicted_measured_rms_um {
        rows.push(Row::new(vec!["predicted meas. um".into(), "".into(), format!("{p:.2}")]));
    }
    if let Some(p) = v.predicted_measured_rms_arcsec {
        rows.push(Row::new(vec!["pred. meas. arcsec".into(), "".into(), format!("{p:.1}")]));
    }
    if let Some(p) = v.predicted_rms_um {
        rows.push(Row::new(vec!["predicted true um".into(), "".into(), format!("{p:.2}")]));
    }
    if let Some(p) = v.predicted_rms_arcsec {
        rows.push(Row::new(vec!["pred. true arcsec".into(), "".into(), format!("{p:.1}")]));
    }
    let after_name = if app.stale.validate.is_some() { "meas. (stale)" } else { "meas. after" };
    let table = Table::new(rows, [Constraint::Length(18), Constraint::Length(10), Constraint::Length(13)])
        .header(Row::new(vec!["", "before", after_name]).style(theme.title))
        .block(panel("Before (grid) / measured after", theme));
    frame.render_widget(table, stats);
    if plots.width > 0 {
        let [maps, curves] = if wide {
            Layout::horizontal([Constraint::Fill(1), Constraint::Fill(1)]).areas(plots)
        } else {
            Layout::horizontal([Constraint::Fill(1), Constraint::Length(0)]).areas(plots)
        };
        let [m1, m2] = Layout::horizontal([Constraint::Fill(1), Constraint::Fill(1)]).areas(maps);
        if let Some(mb) = &v.map_before {
            heatmap(frame, m1, mb, theme);
        }
        heatmap(frame, m2, &v.map_after, theme);
        if !wide {
            return;
        }
        let [c1, c2] = Layout::vertical([Constraint::Fill(1), Constraint::Fill(1)]).areas(curves);
        let curve = |title, bars, style| {
            Sparkline::default().block(panel(title, theme)).data(bars).max(v.curve_max).style(style)
        };
        frame.render_widget(curve("|dp| along the grid, before", &v.curve_before_bars, theme.warn), c1);
        frame.render_widget(curve("|dp| along the grid, after", &v.curve_after_bars, theme.good), c2);
    }
}
