//! Pictures as files: heatmaps with a colour bar, GESI bar charts and error curves, drawn
//! by plotters into PNG (RGB, encoded by `png`) or SVG (text as `<text>` elements).
//!
//! Bitmap text needs a font and we want none from the system (no fontconfig): the DejaVu
//! Sans face embedded by the `dejavu` crate is registered with plotters' ab_glyph renderer
//! the first time a figure is drawn.

use super::colormap::{self, legend_ticks, tick_labels};
use super::gesi::{Gesi, Output};
use super::maps::{ErrorCurves, ErrorMap, MapQuantity, PoseDeviation, ScalarField};
use crate::iso9283::Cloud;
use crate::measure::approach::Approach;
use crate::model::{N_PARAMS, PER_CHAIN, ParamKind};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::sync::OnceLock;
use thiserror::Error;

/// A figure could not be drawn or encoded.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum FigureError {
    #[error("nothing to draw: {0}")]
    Empty(String),
    #[error("drawing failed: {0}")]
    Draw(String),
    #[error("PNG encoding failed: {0}")]
    Encode(String),
    #[error("the embedded font could not be loaded")]
    Font,
}

/// A polyline drawn over a heatmap (a reach limit, a conditioning contour), with its legend.
#[derive(Debug, Clone, PartialEq)]
pub struct Overlay {
    pub label: String,
    /// (r, g, b)
    pub colour: (u8, u8, u8),
    /// Polylines in mm.
    pub lines: Vec<Vec<(f64, f64)>>,
}

/// What to draw.
#[derive(Debug, Clone)]
pub enum Figure<'a> {
    /// One quantity of a map as a heatmap with its colour bar.
    Heatmap { field: ScalarField, title: String, overlays: Vec<Overlay> },
    /// The paper's four panels (a dx, b dy, c |dp|, d dtheta), each with its colour bar.
    MapPanels { map: &'a ErrorMap, title: String },
    /// GESI of the 21 sources on dx, dy, dtheta (robust share, or the paper's signed ratio).
    GesiBars { gesi: &'a Gesi, signed: bool, title: String },
    /// Errors along the grid order (Figs. 16, 18): four panels.
    Curves { curves: &'a ErrorCurves, title: String },
    /// The four panels in um and arcsec (the report's units), each on the colour scale
    /// given (display units), or its own range when `None`.
    PanelsUm { map: &'a ErrorMap, title: String, scale: Option<[(f64, f64); 4]> },
    /// The error curves in um and arcsec.
    CurvesUm { curves: &'a ErrorCurves, title: String },
    /// Each ISO 9283 pose's cloud of readings around its command (dx, dy in um), by side of
    /// approach, with the barycentre: one panel per pose on one scale.
    Clouds { clouds: &'a [Cloud], title: String },
}

/// An error in the report's units: um for dx, dy, |dp|; arcsec for dtheta.
pub fn display_value(q: MapQuantity, e: &PoseDeviation) -> f64 {
    match q {
        MapQuantity::Dtheta => e.dtheta.to_degrees() * 3600.0,
        _ => q.value(e) * 1e3,
    }
}

/// Label of a quantity in the report's units.
pub fn display_label(q: MapQuantity) -> &'static str {
    match q {
        MapQuantity::Dx => "dx (um)",
        MapQuantity::Dy => "dy (um)",
        MapQuantity::Dp => "|dp| = sqrt(dx² + dy²) (um)",
        MapQuantity::Dtheta => "dθ (arcsec)",
    }
}

/// One quantity of a map in the report's units.
pub fn display_field(map: &ErrorMap, q: MapQuantity) -> ScalarField {
    let mut f = map.field(q);
    f.values = map.cells.iter().map(|c| c.map(|e| display_value(q, &e))).collect();
    f.label = display_label(q).to_string();
    f
}

/// The colour scale of each quantity (report units) that covers every map given: signed
/// quantities symmetric about zero, |dp| from zero. `None` when no map has a value.
pub fn shared_scale(maps: &[&ErrorMap]) -> Option<[(f64, f64); 4]> {
    let mut out = [(0.0, 0.0); 4];
    for (k, q) in MapQuantity::ALL.into_iter().enumerate() {
        let (lo, hi) = maps
            .iter()
            .flat_map(|m| m.cells.iter().flatten().map(move |e| display_value(q, e)))
            .fold(None, |acc: Option<(f64, f64)>, v| Some(acc.map_or((v, v), |(a, b)| (a.min(v), b.max(v)))))?;
        out[k] = if q == MapQuantity::Dp { (0.0, hi) } else { colormap::symmetric(lo, hi) };
    }
    Some(out)
}

/// An axis tick: `decimals` decimals and never `-0` (a value that rounds to zero prints
/// as zero).
pub fn tick_text(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') { s[1..].to_string() } else { s }
}

/// Decimals for the ticks of an axis spanning `lo..hi` (about 10 ticks).
fn axis_decimals(lo: f64, hi: f64) -> usize {
    colormap::decimals_for(colormap::nice_step(hi - lo, 10))
}

/// Default size of a figure (pixels).
pub const DEFAULT_SIZE: (u32, u32) = (1000, 800);

const FONT: &str = "sans-serif";

fn ensure_font() -> Result<(), FigureError> {
    static OK: OnceLock<bool> = OnceLock::new();
    let ok =
        *OK.get_or_init(|| plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular()).is_ok());
    if ok { Ok(()) } else { Err(FigureError::Font) }
}

fn draw_err<E: std::fmt::Debug>(e: E) -> FigureError {
    FigureError::Draw(format!("{e:?}"))
}

/// The figure as an SVG document.
pub fn render_svg(fig: &Figure, size: (u32, u32)) -> Result<String, FigureError> {
    ensure_font()?;
    let mut s = String::new();
    {
        let root = SVGBackend::with_string(&mut s, size).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        draw(&root, fig)?;
        root.present().map_err(draw_err)?;
    }
    Ok(s)
}

/// The figure as PNG bytes.
pub fn render_png(fig: &Figure, size: (u32, u32)) -> Result<Vec<u8>, FigureError> {
    encode_png(&render_rgb(fig, size)?, size)
}

/// The figure as a raw RGB buffer (3 bytes a pixel, row-major).
pub fn render_rgb(fig: &Figure, size: (u32, u32)) -> Result<Vec<u8>, FigureError> {
    ensure_font()?;
    let mut buf = vec![0u8; size.0 as usize * size.1 as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        draw(&root, fig)?;
        root.present().map_err(draw_err)?;
    }
    Ok(buf)
}

fn encode_png(rgb: &[u8], size: (u32, u32)) -> Result<Vec<u8>, FigureError> {
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, size.0, size.1);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut w = enc.write_header().map_err(|e| FigureError::Encode(e.to_string()))?;
    w.write_image_data(rgb).map_err(|e| FigureError::Encode(e.to_string()))?;
    w.finish().map_err(|e| FigureError::Encode(e.to_string()))?;
    Ok(out)
}

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, fig: &Figure) -> Result<(), FigureError> {
    match fig {
        Figure::Heatmap { field, title, overlays } => {
            let area = titled(root, title)?;
            heatmap(&area, field, None, overlays, None)
        }
        Figure::PanelsUm { map, title, scale } => {
            let area = titled(root, title)?;
            let panels = area.split_evenly((2, 2));
            for (k, (panel, q)) in panels.iter().zip(MapQuantity::ALL).enumerate() {
                let letter = ["a", "b", "c", "d"][k];
                let range = scale.map(|s| s[k]);
                heatmap(panel, &display_field(map, q), Some(&format!("{letter}  {}", display_label(q))), &[], range)?;
            }
            Ok(())
        }
        Figure::CurvesUm { curves, title } => {
            let area = titled(root, title)?;
            let panels = area.split_evenly((2, 2));
            for (k, (panel, q)) in panels.iter().zip(MapQuantity::ALL).enumerate() {
                let letter = ["a", "b", "c", "d"][k];
                let v: Vec<f64> = curves.errors.iter().map(|e| display_value(q, e)).collect();
                curve_values(panel, &v, display_label(q), &format!("{letter}  {}", display_label(q)))?;
            }
            Ok(())
        }
        Figure::MapPanels { map, title } => {
            let area = titled(root, title)?;
            let panels = area.split_evenly((2, 2));
            for (k, (panel, q)) in panels.iter().zip(MapQuantity::ALL).enumerate() {
                let letter = ["a", "b", "c", "d"][k];
                heatmap(panel, &map.field(q), Some(&format!("{letter}  {}", q.label())), &[], None)?;
            }
            Ok(())
        }
        Figure::GesiBars { gesi, signed, title } => {
            let area = titled(root, title)?;
            let panels = area.split_evenly((3, 1));
            for (panel, out) in panels.iter().zip(Output::ALL) {
                gesi_panel(panel, gesi, out, *signed)?;
            }
            Ok(())
        }
        Figure::Curves { curves, title } => {
            let area = titled(root, title)?;
            let panels = area.split_evenly((2, 2));
            for (k, (panel, q)) in panels.iter().zip(MapQuantity::ALL).enumerate() {
                let letter = ["a", "b", "c", "d"][k];
                curve_panel(panel, curves, q, &format!("{letter}  {}", q.label()))?;
            }
            Ok(())
        }
        Figure::Clouds { clouds, title } => {
            if clouds.is_empty() {
                return Err(FigureError::Empty("no ISO 9283 readings".into()));
            }
            let area = titled(root, title)?;
            // One scale for every pose: the largest |dx|, |dy| of any reading or barycentre.
            let reach = clouds
                .iter()
                .flat_map(|c| c.points_um.iter().map(|p| p.0.abs().max(p.1.abs())))
                .chain(clouds.iter().map(|c| c.barycentre_um.0.abs().max(c.barycentre_um.1.abs())))
                .fold(0.0f64, f64::max);
            let half = (reach * 1.1).max(1.0);
            // One legend for every panel, in a band of its own above them: no reading under it.
            let (band, area) = area.split_vertically(CLOUD_LEGEND_PX);
            cloud_legend(&band)?;
            let cols = clouds.len().min(3);
            let rows = clouds.len().div_ceil(cols);
            let panels = area.split_evenly((rows, cols));
            for (panel, c) in panels.iter().zip(clouds.iter()) {
                cloud_panel(panel, c, half)?;
            }
            Ok(())
        }
    }
}

/// The height of the clouds' legend band (two rows of marks and words).
const CLOUD_LEGEND_PX: u32 = 44;

/// What each mark of the clouds is, in the legend's words.
pub const CLOUD_MARKS: [&str; 4] = [
    "reading approached from below",
    "reading approached from above",
    "the command (the origin)",
    "barycentre of the pose, from both sides (AP: its distance from the command)",
];

/// The colours of the readings from below and from above.
fn cloud_colours() -> (RGBColor, RGBColor) {
    (rgb(colormap::colour_at(0.15)), rgb(colormap::colour_at(0.85)))
}

/// The clouds' legend: each mark as the panels draw it, then its words; the items laid out
/// left to right, on a second row where the first is full.
fn cloud_legend<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>) -> Result<(), FigureError> {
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
fn cloud_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, c: &Cloud, half: f64) -> Result<(), FigureError> {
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

/// Draw the title at the top and return the area below it.
fn titled<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
) -> Result<DrawingArea<DB, Shift>, FigureError> {
    // DejaVu Sans averages about 0.55 em a character: shrink long titles to fit the width.
    let (w, _) = root.dim_in_pixel();
    let fit = 0.95 * w as f64 / (0.55 * title.chars().count().max(1) as f64);
    root.titled(title, (FONT, fit.clamp(10.0, 22.0)).into_font()).map_err(draw_err)
}

/// A range that plotters can draw: widened when empty or degenerate.
fn padded(lo: f64, hi: f64) -> (f64, f64) {
    if hi > lo {
        (lo, hi)
    } else {
        let e = (lo.abs() * 0.05).max(1e-6);
        (lo - e, hi + e)
    }
}

/// Cell edges of a rectilinear lattice: midpoints between nodes, half a step beyond the ends.
fn edges(v: &[f64]) -> Vec<f64> {
    match v.len() {
        0 => vec![],
        1 => vec![v[0] - 0.5, v[0] + 0.5],
        n => {
            let mut e = Vec::with_capacity(n + 1);
            e.push(v[0] - 0.5 * (v[1] - v[0]));
            for i in 0..n - 1 {
                e.push(0.5 * (v[i] + v[i + 1]));
            }
            e.push(v[n - 1] + 0.5 * (v[n - 1] - v[n - 2]));
            e
        }
    }
}

fn rgb(c: (u8, u8, u8)) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

/// A heatmap of a field with a colour bar on its right; empty cells are left blank.
fn heatmap<DB: DrawingBackend>(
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
fn colour_bar<DB: DrawingBackend>(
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

fn gesi_panel<DB: DrawingBackend>(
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

fn curve_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    c: &ErrorCurves,
    q: MapQuantity,
    caption: &str,
) -> Result<(), FigureError> {
    curve_values(area, &c.values(q), q.label(), caption)
}

/// One error curve: value per pose in the order measured.
fn curve_values<DB: DrawingBackend>(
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Params;
    use crate::region::MapArea;
    use crate::scenario::PaperScenario;

    fn map() -> ErrorMap {
        ErrorMap::predicted(&Params::nominal(), &MapArea::paper_grid(), &PaperScenario::Fig8.scenario().dq).unwrap()
    }

    #[test]
    fn png_is_a_png_of_the_asked_size() {
        let m = map();
        let fig = Figure::Heatmap { field: m.field(MapQuantity::Dp), title: "t".into(), overlays: vec![] };
        let png = render_png(&fig, (400, 300)).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
        // IHDR width and height, big-endian.
        assert_eq!(u32::from_be_bytes(png[16..20].try_into().unwrap()), 400);
        assert_eq!(u32::from_be_bytes(png[20..24].try_into().unwrap()), 300);
    }

    #[test]
    fn bitmap_text_is_rendered() {
        // The same figure with and without a long title differs in the title band: glyphs
        // were rasterized (no system fonts needed).
        let m = map();
        let f = |t: &str| Figure::Heatmap { field: m.field(MapQuantity::Dx), title: t.into(), overlays: vec![] };
        let a = render_rgb(&f(""), (400, 300)).unwrap();
        let b = render_rgb(&f("Distribution of dx over the workspace"), (400, 300)).unwrap();
        let band = 400 * 3 * 30;
        let dark = b[..band].iter().filter(|&&v| v < 128).count();
        assert!(dark > 100, "only {dark} dark bytes in the title band");
        assert!(a[..band] != b[..band]);
    }

    #[test]
    fn svg_has_title_axes_and_legend_ticks() {
        let m = map();
        let fig = Figure::Heatmap { field: m.field(MapQuantity::Dx), title: "Fig. 8 a".into(), overlays: vec![] };
        let svg = render_svg(&fig, DEFAULT_SIZE).unwrap();
        for text in ["Fig. 8 a", "x (mm)", "y (mm)", "(mm)"] {
            assert!(svg.contains(&format!(">\n{text}\n<")), "{text} missing");
        }
        let (lo, hi) = m.range(MapQuantity::Dx).unwrap();
        for t in tick_labels(&legend_ticks(lo, hi, 6)) {
            assert!(svg.contains(&format!(">\n{t}\n<")), "tick {t} missing");
        }
    }

    #[test]
    fn ticks_never_print_minus_zero() {
        assert_eq!(tick_text(-0.0001, 2), "0.00");
        assert_eq!(tick_text(-0.0, 0), "0");
        assert_eq!(tick_text(-0.5, 1), "-0.5");
        // A curve straddling zero: no `-0` label in the drawing.
        let obs: Vec<crate::measure::GridObservation> = (0..9)
            .map(|k| {
                let t = crate::model::Pose::from_deg(k as f64, 0.0, 60.0);
                let d = 1e-4 * (k as f64 - 4.0);
                let m = crate::model::Pose::new(t.x + d, t.y - d, t.theta + d * 1e-3);
                crate::measure::GridObservation { target: t, q: crate::model::Joints([0.0; 3]), measured: m }
            })
            .collect();
        let c = ErrorCurves::from_observations(&obs).unwrap();
        let svg = render_svg(&Figure::CurvesUm { curves: &c, title: "t".into() }, DEFAULT_SIZE).unwrap();
        for bad in [">\n-0\n<", ">\n-0.0\n<", ">\n-0.00\n<", ">\n-0.000\n<"] {
            assert!(!svg.contains(bad), "{bad:?} in the curves");
        }
        assert!(svg.contains(">\ndx (um)\n<") && svg.contains(">\ndθ (arcsec)\n<"));
    }

    #[test]
    fn shared_scale_covers_both_maps_and_is_used() {
        let m = map();
        let mut small = m.clone();
        small.cells.iter_mut().flatten().for_each(|e| {
            e.dx_mm *= 0.1;
            e.dy_mm *= 0.1;
            e.dtheta *= 0.1;
        });
        let s = shared_scale(&[&m, &small]).unwrap();
        let (lo, hi) = m.range(MapQuantity::Dx).unwrap();
        assert!((s[0].1 - 1e3 * lo.abs().max(hi.abs())).abs() < 1e-9);
        assert_eq!(s[2].0, 0.0);
        // The small map drawn on the shared scale has the big map's legend ticks.
        let svg =
            render_svg(&Figure::PanelsUm { map: &small, title: "t".into(), scale: Some(s) }, DEFAULT_SIZE).unwrap();
        for t in tick_labels(&legend_ticks(s[0].0, s[0].1, 6)) {
            assert!(svg.contains(&format!(">\n{t}\n<")), "tick {t} of the shared scale missing");
        }
    }

    /// The y of the SVG text element that says exactly `text`.
    fn text_y(svg: &str, text: &str) -> f64 {
        let at = svg.find(&format!(">\n{text}\n<")).unwrap_or_else(|| panic!("no text {text:?}"));
        let open = svg[..at].rfind("<text").expect("a text element");
        let y = &svg[open..at][svg[open..at].find(" y=\"").expect("its y") + 4..];
        y[..y.find('"').expect("quoted")].parse().expect("a number")
    }

    #[test]
    fn the_clouds_legend_names_every_mark_above_the_panels() {
        use crate::measure::approach::Approach::{FromAbove, FromBelow};
        // Readings far out to the panels' upper corners, where a legend inside would lie.
        let cloud = |k: usize| Cloud {
            label: format!("P{k}"),
            points_um: vec![(9.0, 9.0, FromBelow), (-9.0, 9.0, FromAbove), (8.0, -8.0, FromBelow)],
            barycentre_um: (8.0 / 3.0, 10.0 / 3.0),
        };
        let clouds: Vec<Cloud> = (1..=5).map(cloud).collect();
        let svg = render_svg(&Figure::Clouds { clouds: &clouds, title: "t".into() }, DEFAULT_SIZE).unwrap();
        let legend: Vec<f64> = CLOUD_MARKS.iter().map(|m| text_y(&svg, m)).collect();
        let top = clouds
            .iter()
            .map(|c| text_y(&svg, &format!("{}: 3 readings, AP {:.1} um", c.label, 10.0f64.hypot(8.0) / 3.0)))
            .fold(f64::INFINITY, f64::min);
        assert!(legend.iter().all(|&y| y < top), "legend rows {legend:?} not above the first panel's caption at {top}");
        // One legend for the figure, not one per panel.
        assert_eq!(svg.matches(&format!(">\n{}\n<", CLOUD_MARKS[3])).count(), 1);
    }

    #[test]
    fn empty_field_is_an_error_not_a_blank_picture() {
        let mut m = map();
        m.cells.iter_mut().for_each(|c| *c = None);
        let fig = Figure::MapPanels { map: &m, title: "t".into() };
        assert!(matches!(render_svg(&fig, (400, 300)), Err(FigureError::Empty(_))));
    }
}
