//! The panels: point clouds with their legend, heat maps with a colour bar, GESI bars, curves.

use super::super::colormap;
use super::super::colormap::{legend_ticks, tick_labels};
use super::super::gesi::{Gesi, Output};
use super::super::iso9283::Cloud;
use super::super::maps::{ErrorCurves, MapQuantity, ScalarField};
use super::canvas::{FONT, draw_err, edges, padded, rgb};
use super::figure::{FigureError, Overlay, axis_decimals, tick_text};
use crate::measure::approach::Approach;
use crate::model::{N_PARAMS, PER_CHAIN, ParamKind};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// The height of the clouds' legend band (two rows of marks and words).
pub(super) const CLOUD_LEGEND_PX: u32 = 44;

/// What each mark of the clouds is, in the legend's words.
pub const CLOUD_MARKS: [&str; 4] = [
    "reading approached from below",
    "reading approached from above",
    "the command (the origin)",
    "barycentre of the pose, from both sides (AP: its distance from the command)",
];

/// The colours of the readings from below and from above.
pub(super) fn cloud_colours() -> (RGBColor, RGBColor) {
    (rgb(colormap::colour_at(0.15)), rgb(colormap::colour_at(0.85)))
}

/// The clouds' legend: each mark as the panels draw it, then its words; the items laid out
/// left to right, on a second row where the first is full.
pub(super) fn cloud_legend<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>) -> Result<(), FigureError> {
    let (below, above) = cloud_colours();
    let (w, h) = area.dim_in_pixel();
    let style = TextStyle::from((FONT, 13).into_font()).color(&BLACK).pos(Pos::new(HPos::Left, VPos::Center));
    let row_h = (h / 2) as i32;
    let (mut x, mut y) = (12i32, row_h / 2);
    for (k, words) in CLOUD_MARKS.iter().enumerate() {
        let (tw, _) = area.estimate_text_size(words, &style).map_err(draw_err)?;
        let item = 20 + tw as i32;
        if x > 12 && x + item > w as i32 - 12 {
            (x, y) = (12, y + row_h);
        }
        let c = (x + 6, y);
        match k {
            0 => area.draw(&Circle::new(c, 3, below.filled())),
            1 => area.draw(&Circle::new(c, 3, above.filled())),
            2 => area
                .draw(&PathElement::new([(c.0 - 6, c.1), (c.0 + 6, c.1)], BLACK.stroke_width(2)))
                .and_then(|_| area.draw(&PathElement::new([(c.0, c.1 - 6), (c.0, c.1 + 6)], BLACK.stroke_width(2)))),
            _ => area.draw(&Circle::new(c, 5, BLACK.stroke_width(2))),
        }
        .map_err(draw_err)?;
        area.draw(&Text::new(*words, (x + 16, y), style.clone())).map_err(draw_err)?;
        x += item + 24;
    }
    Ok(())
}

/// One pose's readings (um about the command) on a square +-`half` um: from below blue, from
/// above orange, the command a black cross at the origin and their barycentre an open circle,
/// as the workbench's picture marks them (the figure's legend, [`CLOUD_MARKS`], says so once
/// above the panels).
pub(super) fn cloud_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    c: &Cloud,
    half: f64,
) -> Result<(), FigureError> {
    let ap = c.barycentre_um.0.hypot(c.barycentre_um.1);
    let mut chart = ChartBuilder::on(area)
        .margin(8)
        .caption(format!("{}: {} readings, AP {:.1} um", c.label, c.points_um.len(), ap), (FONT, 15))
        .x_label_area_size(36)
        .y_label_area_size(50)
        .build_cartesian_2d(-half..half, -half..half)
        .map_err(draw_err)?;
    let d = axis_decimals(-half, half);
    let f = move |v: &f64| tick_text(*v, d);
    chart
        .configure_mesh()
        .x_label_formatter(&f)
        .y_label_formatter(&f)
        .x_desc("dx (um)")
        .y_desc("dy (um)")
        .label_style((FONT, 12))
        .axis_desc_style((FONT, 13))
        .draw()
        .map_err(draw_err)?;
    let (below, above) = cloud_colours();
    for (side, colour) in [(Approach::FromBelow, below), (Approach::FromAbove, above)] {
        let pts: Vec<(f64, f64)> = c.points_um.iter().filter(|p| p.2 == side).map(|p| (p.0, p.1)).collect();
        chart.draw_series(pts.iter().map(|&p| Circle::new(p, 3, colour.filled()))).map_err(draw_err)?;
    }
    // The marks of the workbench's picture: `+` the command, `o` the barycentre.
    let s = half * 0.06;
    chart
        .draw_series([
            PathElement::new(vec![(-s, 0.0), (s, 0.0)], BLACK.stroke_width(2)),
            PathElement::new(vec![(0.0, -s), (0.0, s)], BLACK.stroke_width(2)),
        ])
        .map_err(draw_err)?;
    chart.draw_series(std::iter::once(Circle::new(c.barycentre_um, 5, BLACK.stroke_width(2)))).map_err(draw_err)?;
    Ok(())
}

/// A heatmap of a field with a colour bar on its right; empty cells are left blank.
pub(super) fn heatmap<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    field: &ScalarField,
    caption: Option<&str>,
    overlays: &[Overlay],
    range: Option<(f64, f64)>,
) -> Result<(), FigureError> {
    let own = field.range().ok_or_else(|| FigureError::Empty(format!("{} has no value", field.label)))?;
    let (lo, hi) = padded(range.unwrap_or(own).0, range.unwrap_or(own).1);
    let (w, _) = area.dim_in_pixel();
    let bar_w = (w as f64 * 0.16).clamp(70.0, 130.0) as u32;
    let (plot_area, bar_area) = area.split_horizontally(w.saturating_sub(bar_w));
    let (ex, ey) = (edges(&field.xs), edges(&field.ys));
    let (x0, x1) = (ex[0], ex[ex.len() - 1]);
    let (y0, y1) = (ey[0], ey[ey.len() - 1]);
    let mut b = ChartBuilder::on(&plot_area);
    b.margin(8).x_label_area_size(40).y_label_area_size(55);
    if let Some(c) = caption {
        b.caption(c, (FONT, 16));
    }
    let mut chart = b.build_cartesian_2d(x0..x1, y0..y1).map_err(draw_err)?;
    let (dx, dy) = (axis_decimals(x0, x1), axis_decimals(y0, y1));
    let fx = move |v: &f64| tick_text(*v, dx);
    let fy = move |v: &f64| tick_text(*v, dy);
    chart
        .configure_mesh()
        .disable_mesh()
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .x_desc("x (mm)")
        .y_desc("y (mm)")
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 14))
        .draw()
        .map_err(draw_err)?;
    let nx = field.xs.len();
    let cells = field.values.iter().enumerate().filter_map(|(i, v)| {
        let v = (*v)?;
        let (ix, iy) = (i % nx, i / nx);
        Some(Rectangle::new([(ex[ix], ey[iy]), (ex[ix + 1], ey[iy + 1])], rgb(colormap::colour(v, lo, hi)).filled()))
    });
    chart.draw_series(cells).map_err(draw_err)?;
    for o in overlays {
        let colour = rgb(o.colour);
        for (k, line) in o.lines.iter().enumerate() {
            let s = chart
                .draw_series(std::iter::once(PathElement::new(line.clone(), colour.stroke_width(2))))
                .map_err(draw_err)?;
            if k == 0 {
                s.label(o.label.as_str()).legend(move |(x, y)| PathElement::new([(x, y), (x + 18, y)], colour));
            }
        }
    }
    if !overlays.is_empty() {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font((FONT, 13))
            .draw()
            .map_err(draw_err)?;
    }
    colour_bar(&bar_area, lo, hi, &field.label, caption.is_some())
}

/// A vertical colour bar from `lo` (bottom) to `hi` (top) with the legend's round ticks
/// ([`legend_ticks`]), drawn in pixels so the ticks are exactly the TUI's.
pub(super) fn colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    lo: f64,
    hi: f64,
    label: &str,
    has_caption: bool,
) -> Result<(), FigureError> {
    let (w, h) = area.dim_in_pixel();
    let (w, h) = (w as i32, h as i32);
    let top = if has_caption { 40 } else { 16 };
    let bottom = h - 56;
    if bottom - top < 20 {
        return Err(FigureError::Draw(format!("{w} x {h} pixels is too small for a colour bar")));
    }
    let (x0, x1) = (8, 8 + (w / 4).clamp(12, 26));
    let steps = (bottom - top).max(1);
    for k in 0..steps {
        // Row k from the bottom.
        let v = lo + (hi - lo) * (k as f64 + 0.5) / steps as f64;
        let y = bottom - k;
        area.draw(&Rectangle::new([(x0, y - 1), (x1, y)], rgb(colormap::colour(v, lo, hi)).filled()))
            .map_err(draw_err)?;
    }
    area.draw(&Rectangle::new([(x0, top), (x1, bottom)], BLACK.stroke_width(1))).map_err(draw_err)?;
    let ticks = legend_ticks(lo, hi, 6);
    let font = (FONT, 12).into_font();
    for (t, s) in ticks.iter().zip(tick_labels(&ticks)) {
        let y = bottom - ((t - lo) / (hi - lo) * (bottom - top) as f64).round() as i32;
        area.draw(&PathElement::new([(x1, y), (x1 + 5, y)], BLACK)).map_err(draw_err)?;
        area.draw(&Text::new(s, (x1 + 8, y - 6), font.clone())).map_err(draw_err)?;
    }
    // The unit under the bar.
    let unit = label.rsplit_once('(').map(|(_, u)| format!("({u}")).unwrap_or_default();
    area.draw(&Text::new(unit, (x0, bottom + 14), (FONT, 13).into_font())).map_err(draw_err)?;
    Ok(())
}

/// Short label of a parameter for a bar chart: `α1`, `d1`, `β1`, `L3-1`, `xA1`, `yA1`, `L2-1`.
pub fn short_label(j: usize) -> String {
    let chain = j / PER_CHAIN + 1;
    match ParamKind::ALL[j % PER_CHAIN] {
        ParamKind::Alpha => format!("α{chain}"),
        ParamKind::D0 => format!("d{chain}"),
        ParamKind::Beta => format!("β{chain}"),
        ParamKind::L3 => format!("L3-{chain}"),
        ParamKind::Xa => format!("xA{chain}"),
        ParamKind::Ya => format!("yA{chain}"),
        ParamKind::L2 => format!("L2-{chain}"),
    }
}

pub(super) fn gesi_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    g: &Gesi,
    out: Output,
    signed: bool,
) -> Result<(), FigureError> {
    let row = if signed { &g.signed[out.row()] } else { &g.share[out.row()] };
    let lo = row.iter().fold(0.0f64, |m, v| m.min(*v));
    let hi = row.iter().fold(0.0f64, |m, v| m.max(*v));
    let (lo, hi) = padded(lo, hi * 1.08);
    let caption = if signed {
        format!(
            "{}: paper's signed ratio (Eq. 8), {} of {} points ({} skipped: |{}| tiny)",
            out.name(),
            g.signed_points[out.row()],
            g.n_points,
            g.signed_skipped[out.row()],
            out.name()
        )
    } else {
        format!("{}: robust share mean |J_ij dq_j| / Σ_k |J_ik dq_k|", out.name())
    };
    let mut chart = ChartBuilder::on(area)
        .margin(8)
        .caption(caption, (FONT, 15))
        .x_label_area_size(30)
        .y_label_area_size(55)
        .build_cartesian_2d((0..N_PARAMS - 1).into_segmented(), lo..hi)
        .map_err(draw_err)?;
    let fmt = |v: &SegmentValue<usize>| match v {
        SegmentValue::CenterOf(j) if *j < N_PARAMS => short_label(*j),
        _ => String::new(),
    };
    chart
        .configure_mesh()
        .disable_x_mesh()
        .max_light_lines(1)
        .x_labels(N_PARAMS)
        .x_label_formatter(&fmt)
        .y_desc("GESI")
        .label_style((FONT, 12))
        .axis_desc_style((FONT, 13))
        .draw()
        .map_err(draw_err)?;
    let kind_colour = |j: usize| {
        let t = (j % PER_CHAIN) as f64 / (PER_CHAIN - 1) as f64;
        rgb(colormap::colour_at(0.1 + 0.8 * t))
    };
    chart
        .draw_series(row.iter().enumerate().map(|(j, v)| {
            let mut r = Rectangle::new(
                [(SegmentValue::Exact(j), 0.0), (SegmentValue::Exact(j + 1), *v)],
                kind_colour(j).filled(),
            );
            r.set_margin(0, 0, 4, 4);
            r
        }))
        .map_err(draw_err)?;
    Ok(())
}

pub(super) fn curve_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    c: &ErrorCurves,
    q: MapQuantity,
    caption: &str,
) -> Result<(), FigureError> {
    curve_values(area, &c.values(q), q.label(), caption)
}

/// One error curve: value per pose in the order measured.
pub(super) fn curve_values<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    v: &[f64],
    y_desc: &str,
    caption: &str,
) -> Result<(), FigureError> {
    if v.is_empty() {
        return Err(FigureError::Empty("no points on the curve".into()));
    }
    let lo = v.iter().fold(f64::INFINITY, |m, a| m.min(*a)).min(0.0);
    let hi = v.iter().fold(f64::NEG_INFINITY, |m, a| m.max(*a)).max(0.0);
    let pad = 0.05 * (hi - lo);
    let (lo, hi) = padded(lo - pad, hi + pad);
    let n = v.len();
    let mut chart = ChartBuilder::on(area)
        .margin(8)
        .caption(caption, (FONT, 15))
        .x_label_area_size(36)
        .y_label_area_size(60)
        .build_cartesian_2d(0.5..(n as f64 + 0.5), lo..hi)
        .map_err(draw_err)?;
    let int = |v: &f64| tick_text(*v, 0);
    let dy = axis_decimals(lo, hi);
    let fy = move |v: &f64| tick_text(*v, dy);
    chart
        .configure_mesh()
        .x_label_formatter(&int)
        .y_label_formatter(&fy)
        .x_desc("pose (measuring order)")
        .y_desc(y_desc)
        .label_style((FONT, 12))
        .axis_desc_style((FONT, 13))
        .draw()
        .map_err(draw_err)?;
    let colour = rgb(colormap::colour_at(0.3));
    let pts: Vec<(f64, f64)> = v.iter().enumerate().map(|(i, a)| ((i + 1) as f64, *a)).collect();
    chart.draw_series(LineSeries::new(pts.clone(), colour.stroke_width(2))).map_err(draw_err)?;
    chart.draw_series(pts.iter().map(|&p| Circle::new(p, 3, colour.filled()))).map_err(draw_err)?;
    Ok(())
}
