//! Step 4: the grid plan: settings, checks, and a canvas of the targets in the workspace.

use super::theme::Theme;
use super::widgets::{Cursor, boxed, details, form_lines, text, wrapped_height};
use crate::tui::state::{App, JobKind, PlanFlag, PlanView};
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::Color;
use ratatui::symbols::Marker;
use ratatui::text::Line;
use ratatui::widgets::Paragraph;
use ratatui::widgets::canvas::{Canvas, Circle, Points};

pub fn render(frame: &mut Frame, area: Rect, app: &App, theme: &Theme) {
    // The canvas wants about twice as many columns as rows for a round circle; on a narrow
    // screen the checks' words come first.
    let room = if area.width >= 90 { 30 } else { 38 };
    let canvas_w = (area.height.saturating_sub(2) * 2 + 2).min(area.width.saturating_sub(room));
    let [left, right] = Layout::horizontal([Constraint::Fill(1), Constraint::Length(canvas_w)]).areas(area);
    // Room for every field and the range or error line under the selected one, wrapped
    // where it is longer than the panel is wide.
    let form = form_lines(&app.plan.form, theme, Cursor::Shown);
    let n = wrapped_height(&form, left.width.saturating_sub(2)).max(app.plan.form.fields.len() as u16 + 1) + 2;
    let [settings, summary] = Layout::vertical([Constraint::Length(n), Constraint::Fill(1)]).areas(left);
    let inner = boxed(frame, settings, "Plan", theme);
    text(frame, inner, &form, "Plan");
    let mut lines = Vec::new();
    if let Some(v) = &app.plan.view {
        lines.push(Line::raw(format!("{} targets, {} commandable", v.targets.len(), v.accepted.len())));
        if let Some(b) = &app.plan.bench {
            lines.push(Line::raw(b.clone()));
        }
        let (unreachable, poor) = (v.n_unreachable, v.n_poorly_conditioned);
        if unreachable + poor > 0 {
            lines.push(Line::styled(
                format!("! {unreachable} out of reach (x), {poor} with J1 condition number > {:.0} (!)", v.max_cond),
                theme.warn,
            ));
            if let Some(first) = v.rejected.first().and_then(|&i| v.targets[i].reason.as_ref()) {
                lines.push(Line::styled(format!("  first: {first}"), theme.dim));
            }
        }
        for (t, r) in &v.reach_radius_mm {
            lines.push(Line::styled(format!("reach at {t} deg: circle of {r:.1} mm"), theme.dim));
        }
        lines.push(Line::styled(format!("longest joint move {:.2} mm", v.longest_move_mm), theme.dim));
        lines.push(Line::styled(
            format!(
                "worst J1 condition number {:.1} (how much J1 amplifies joint errors; limit {:.0})",
                v.worst_cond, v.max_cond
            ),
            theme.dim,
        ));
    }
    match &app.plan.advice {
        Some(adv) => {
            lines.push(Line::styled("predicted after, RMS at the targets / over the workspace:", theme.title));
            for a in adv {
                let t = match (&a.failure, a.inside_rms_um, a.workspace_rms_um) {
                    (Some(e), _, _) => format!("{}: failed: {e}", a.method),
                    (None, Some(i), Some(w)) => {
                        let arcsec = match (a.inside_rms_arcsec, a.workspace_rms_arcsec) {
                            (Some(i), Some(w)) => format!(", {i:.1} / {w:.1} arcsec"),
                            _ => String::new(),
                        };
                        format!("{}: {i:.2} / {w:.2} um{arcsec}", a.method)
                    }
                    _ => format!("{}: no covariance", a.method),
                };
                lines.push(Line::raw(t));
                for w in &a.weak {
                    lines.push(Line::styled(format!("  {w}"), theme.warn));
                }
            }
        }
        None if app.is_running(JobKind::Advise) => {
            lines.push(Line::styled("predicting each method's accuracy...", theme.dim))
        }
        None => lines.push(Line::styled("v: what each method will reach with this plan", theme.dim)),
    }
    match &app.plan.exported {
        Some(p) => lines.push(Line::styled(format!("joint table: {}", p.display()), theme.good)),
        None => lines.push(Line::styled("e: write the nominal joint-command table", theme.dim)),
    }
    details(frame, summary, "Checks", &lines, app.details_scroll, theme);
    if let Some(v) = &app.plan.view
        && right.width > 2
    {
        canvas(frame, right, v, theme);
    }
}

fn canvas(frame: &mut Frame, area: Rect, v: &PlanView, theme: &Theme) {
    let e = v.extent_mm;
    let colour = |c: Color| if theme.colour { c } else { Color::Reset };
    let ok: Vec<(f64, f64)> =
        v.targets.iter().filter(|t| t.flag == PlanFlag::Ok).map(|t| (t.pose.x, t.pose.y)).collect();
    let bad: Vec<(f64, f64, PlanFlag)> =
        v.targets.iter().filter(|t| t.flag != PlanFlag::Ok).map(|t| (t.pose.x, t.pose.y, t.flag)).collect();
    let title = if area.width >= 21 { "Targets and reach" } else { "Targets" };
    let boxed_area = boxed(frame, area, title, theme);
    // The legend under the canvas, in the room there is (the marks as the canvas draws them).
    let legends = [
        "⠂ target  x out of reach  ! badly conditioned  ○ reach",
        "⠂ target  x unreachable  ! ill-conditioned",
        "⠂ ok  x reach  ! cond",
        "x reach ! cond",
    ];
    let legend = legends.into_iter().find(|l| l.chars().count() <= boxed_area.width as usize);
    let inner = match legend {
        Some(text) if boxed_area.height > 4 => {
            let [canvas_area, legend_area] =
                Layout::vertical([Constraint::Fill(1), Constraint::Length(1)]).areas(boxed_area);
            frame.render_widget(Paragraph::new(Line::styled(text, theme.dim)), legend_area);
            canvas_area
        }
        _ => boxed_area,
    };
    let c = Canvas::default().marker(Marker::Braille).x_bounds([-e, e]).y_bounds([-e, e]).paint(move |ctx| {
        for (_, r) in &v.reach_radius_mm {
            ctx.draw(&Circle { x: 0.0, y: 0.0, radius: *r, color: colour(Color::DarkGray) });
        }
        ctx.draw(&Points { coords: &ok, color: colour(Color::Green) });
        ctx.layer();
        for (x, y, f) in &bad {
            let mark = if *f == PlanFlag::Unreachable { "x" } else { "!" };
            ctx.print(*x, *y, mark);
        }
    });
    frame.render_widget(c, inner);
}
