//! Step 7: the validation set, before/after statistics and error plots (Figs. 15-18).

use super::theme::Theme;
use super::widgets::{boxed, heatmap, panel, table_lines, text, text_panel, wrapped_height};
use crate::tui::action::Action;
use crate::tui::keys::key_name;
use crate::tui::state::{App, IsoPicture, JobKind, ValidateView};
use prrcal::identify::ErrorStats;
use prrcal::iso9283::{Iso9283Summary, IsoRow};
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Style};
use ratatui::symbols::Marker;
use ratatui::text::Line;
use ratatui::widgets::canvas::{Canvas, Points};
use ratatui::widgets::{Row, Sparkline, Table};

pub fn render(frame: &mut Frame, area: Rect, app: &App, theme: &Theme) {
    let verdict = super::verdict::lines(app, app.stale.validate.as_deref(), theme);
    let iso_line = iso_line(app, theme);
    let vh = wrapped_height(&verdict, area.width);
    let ih = iso_line.as_ref().map_or(0, |l| wrapped_height(std::slice::from_ref(l), area.width));
    let [vline, iline, body] =
        Layout::vertical([Constraint::Length(vh), Constraint::Length(ih), Constraint::Fill(1)]).areas(area);
    text(frame, vline, &verdict, "verdict");
    if let Some(l) = iso_line {
        text(frame, iline, &[l], "ISO 9283 cost");
    }
    let iso_running = app.is_running(JobKind::IsoMoves);
    let capturing = app.is_running(JobKind::ValidationMoves) || iso_running;
    let mut body = body;
    let mut iso_shown = false;
    if let (Some(iso), false) = (&app.results.iso9283, iso_running) {
        // The ISO table first; the before / measured after table keeps what room is left
        // under it (paged), when there are 5 rows for it.
        let iso_h = iso.poses.len() as u16 + 4;
        let rest = body.height.saturating_sub(iso_h).min(12);
        let rest = if rest >= 5 && app.validate_results.view.is_some() { rest } else { 0 };
        let [top, under] = Layout::vertical([Constraint::Fill(1), Constraint::Length(rest)]).areas(body);
        iso_results(frame, top, iso, app.validate_results.iso_picture.as_ref(), theme);
        if rest == 0 {
            return;
        }
        body = under;
        iso_shown = true;
    }
    let (capture, results) = if iso_shown {
        (None, Some(body))
    } else if body.height >= 26 {
        let [c, r] = Layout::vertical([Constraint::Length(16), Constraint::Fill(1)]).areas(body);
        (Some(c), Some(r))
    } else if capturing || app.validate_results.view.is_none() {
        (Some(body), None)
    } else {
        (None, Some(body))
    };
    if let Some(c) = capture {
        let step = if iso_running { &app.iso } else { &app.validate };
        super::moves::render(frame, c, step, "|dp| after", theme);
    }
    let Some(results) = results else { return };
    let Some(v) = &app.validate_results.view else {
        let msg = format!(
            "{} measures the validation set (half a step off the grid) with the calibrated parameters.",
            key_name(&Action::Confirm)
        );
        return text_panel(frame, results, "Before / measured after", &[Line::styled(msg, theme.dim)], theme);
    };
    let wide = results.width >= 110;
    // The maps share one colour scale (derive): side by side beside the table when there is
    // room, else the table alone.
    let [stats, plots] = if results.width >= 80 {
        Layout::horizontal([Constraint::Length(54), Constraint::Fill(1)]).areas(results)
    } else {
        Layout::horizontal([Constraint::Fill(1), Constraint::Length(0)]).areas(results)
    };
    // The moves measured with an earlier parameter set are not the current set's measured after.
    let after_name = if app.stale.validate.is_some() { "measured, old set" } else { "measured after" };
    let lines = table_lines(before_after_rows(v, after_name, theme), &[15, 14]);
    super::widgets::details(frame, stats, "Before (grid) / measured after", &lines, app.details_scroll, theme);
    if plots.width > 0 {
        before_after_plots(frame, plots, v, wide, theme);
    }
}

/// The before / measured after table's rows: the grid's uncalibrated figures beside the
/// validation set's measured ones, and the plan's floor and prediction, dimmed.
fn before_after_rows(v: &ValidateView, after_name: &str, theme: &Theme) -> Vec<(Vec<String>, Style)> {
    let cell = |s: Option<&ErrorStats>, f: &dyn Fn(&ErrorStats) -> f64, dec: usize| {
        s.map_or("-".to_string(), |s| format!("{:.dec$}", f(s)))
    };
    let row = |name: &str, f: &dyn Fn(&ErrorStats) -> f64, dec: usize| {
        (vec![name.to_string(), cell(v.before.as_ref(), f, dec), cell(Some(&v.after), f, dec)], theme.text)
    };
    let pair = |a: &dyn Fn(&ErrorStats) -> f64, b: &dyn Fn(&ErrorStats) -> f64, s: Option<&ErrorStats>| {
        s.map_or("-".to_string(), |s| format!("{:.2} / {:.2}", a(s), b(s)))
    };
    let mut table = vec![
        (vec!["".into(), "before".into(), after_name.into()], theme.title),
        (vec!["poses".into(), v.before.map_or("-".into(), |b| b.n.to_string()), v.after.n.to_string()], theme.text),
        row("mean |dp| um", &|s| s.dp.mean, 2),
        row("RMS |dp| um", &|s| s.dp.rms, 2),
        row("max |dp| um", &|s| s.dp.max, 2),
        (
            vec![
                "RMS dx / dy um".into(),
                pair(&|s| s.dx.rms, &|s| s.dy.rms, v.before.as_ref()),
                pair(&|s| s.dx.rms, &|s| s.dy.rms, Some(&v.after)),
            ],
            theme.text,
        ),
        row("RMS dth arcsec", &|s| s.dtheta.rms, 1),
    ];
    if let (Some(u), Some(a)) = (v.predicted_measured_rms_um, v.predicted_measured_rms_arcsec) {
        table.push((vec!["plan floor".into(), "".into(), format!("{u:.2} um, {a:.1} arcsec")], theme.dim));
    }
    if let (Some(u), Some(a)) = (v.predicted_rms_um, v.predicted_rms_arcsec) {
        table.push((vec!["predicted after".into(), "".into(), format!("{u:.2} um, {a:.1} arcsec")], theme.dim));
    }
    table
}

/// The error maps before and after (one colour scale), and on a wide screen |dp| along the
/// grid before and after.
fn before_after_plots(frame: &mut Frame, plots: Rect, v: &ValidateView, wide: bool, theme: &Theme) {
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
    for (area, title, bars, style) in [
        (c1, "|dp| along the grid, before", &v.curve_before_bars, theme.warn),
        (c2, "|dp| along the grid, after", &v.curve_after_bars, theme.good),
    ] {
        let inner = boxed(frame, area, title, theme);
        frame.render_widget(Sparkline::default().data(bars).max(v.curve_max).style(style), inner);
    }
}

/// The ISO 9283 test's one line: before it runs, what it costs at the bench (poses x cycles x
/// seconds per move) and its keys; once it has run, its plan.
fn iso_line<'a>(app: &App, theme: &Theme) -> Option<Line<'a>> {
    app.identify.view.as_ref()?;
    let plan = app.validate_results.iso_plan;
    let mut cost = plan.cost_words(app.session.imperfections().seconds_per_move);
    if let Some(w) = app.tracker_cost(plan.poses * plan.cycles) {
        cost = format!("{cost}, and {w}");
    }
    // `i` works where the keys table offers it: on a bench that moves the stage.
    let text = if app.iso.complete() {
        format!("ISO 9283 {} done: the verdict judges on it.", plan.label())
    } else if !app.bench_runs_iso() {
        format!(
            "{cost} at the bench; the workbench runs it on a bench that moves the stage (the simulated stage or a \
             Galil controller, step 1): with this one, measure its stops at the bench (prrcal simulate --iso9283 {} \
             shows them).",
            plan.label()
        )
    } else if app.iso.measured() > 0 {
        format!("{cost}: {} of {} stops measured; i resumes it.", app.iso.measured(), plan.poses * plan.cycles)
    } else {
        format!("{cost} at the bench; i runs it, c switches 10/30 cycles.")
    };
    Some(Line::styled(text, theme.dim))
}

/// `1.5±1.3`: a figure and its tracker share (the RMS of a mean's tracker noise).
fn pm(v: f64, u: f64, dec: usize) -> String {
    format!("{v:.dec$}±{u:.dec$}")
}

fn stage_rp(r: &IsoRow) -> String {
    r.stage_rp_text().replace("< ", "<")
}

/// The ISO 9283 table (per pose and overall: AP and RP, the stage's RP, the reversal) and the
/// picture of each pose's cloud of readings.
fn iso_results(frame: &mut Frame, area: Rect, iso: &Iso9283Summary, pic: Option<&IsoPicture>, theme: &Theme) {
    let [table_area, pic_area] = if area.width >= 100 {
        Layout::horizontal([Constraint::Length(60), Constraint::Fill(1)]).areas(area)
    } else {
        Layout::vertical([Constraint::Length(iso.poses.len() as u16 + 4), Constraint::Fill(1)]).areas(area)
    };
    let row = |r: &IsoRow| {
        Row::new(vec![
            r.label.clone(),
            pm(r.ap_um, r.ap_tracker_um, 1),
            pm(r.ap_arcsec, r.ap_tracker_arcsec, 0),
            format!("{:.1}", r.rp_um),
            stage_rp(r),
            format!("{:.0}", r.rp_arcsec),
            match (r.reversal_um, r.reversal_se_um.or(r.reversal_tracker_um)) {
                (Some(v), Some(u)) => pm(v, u, 1),
                _ => "-".into(),
            },
            r.reversal_arcsec.map_or("-".into(), |v| format!("{v:.0}")),
        ])
    };
    let mut rows: Vec<Row> = iso.poses.iter().map(row).collect();
    rows.push(row(&iso.overall).style(theme.title));
    let widths = [
        Constraint::Length(4),
        Constraint::Length(9),
        Constraint::Length(7),
        Constraint::Length(5),
        Constraint::Length(6),
        Constraint::Length(4),
        Constraint::Length(8),
        Constraint::Length(5),
    ];
    let title = format!("ISO 9283 {} ({} parameters)", iso.plan, iso.commanded_with);
    let table = Table::new(rows, widths)
        .header(Row::new(vec!["", "AP um", "AP \"", "RP um", "RP stg", "RP \"", "rev um", "rev \""]).style(theme.title))
        .block(panel(&title, theme));
    frame.render_widget(table, table_area);
    let Some(p) = pic else { return };
    if pic_area.height < 5 || pic_area.width < 20 {
        return;
    }
    let colour = |c: Color| if theme.colour { c } else { Color::Reset };
    let e = p.extent_mm;
    let title = format!("readings around each command ({})", p.scale_words);
    // The marks explained on the panel's last line, in the room there is; the points stay above it.
    let legends = [
        "+ command  o barycentre  dots: readings (cyan from below, yellow from above)",
        "+ command  o barycentre  dots: readings from below / above",
        "+ command  o barycentre",
    ];
    let block = panel(&title, theme);
    let inner = block.inner(pic_area);
    frame.render_widget(block, pic_area);
    let legend = legends.into_iter().find(|l| l.chars().count() <= inner.width as usize);
    let pic_area = match legend {
        Some(text) if inner.height >= 4 => {
            let [c, l] = Layout::vertical([Constraint::Fill(1), Constraint::Length(1)]).areas(inner);
            frame.render_widget(ratatui::widgets::Paragraph::new(Line::styled(text, theme.dim)), l);
            c
        }
        _ => inner,
    };
    let c = Canvas::default().marker(Marker::Braille).x_bounds([-e, e]).y_bounds([-e, e]).paint(move |ctx| {
        ctx.draw(&Points { coords: &p.below, color: colour(Color::Cyan) });
        ctx.draw(&Points { coords: &p.above, color: colour(Color::Yellow) });
        ctx.layer();
        for (x, y, _) in &p.commands {
            ctx.print(*x, *y, "+");
        }
        for (x, y, label) in &p.labels {
            ctx.print(*x, *y, label.clone());
        }
        for (x, y) in &p.barycentres {
            ctx.print(*x, *y, "o");
        }
    });
    frame.render_widget(c, pic_area);
}
