//! What a figure is: its kinds, overlays, displayed quantities, shared scales and ticks.

use super::super::colormap;
use super::super::gesi::Gesi;
use super::super::iso9283::Cloud;
use super::super::maps::{ErrorCurves, ErrorMap, MapQuantity, PoseDeviation, ScalarField};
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
pub(super) fn axis_decimals(lo: f64, hi: f64) -> usize {
    colormap::decimals_for(colormap::nice_step(hi - lo, 10))
}

/// Default size of a figure (pixels).
pub const DEFAULT_SIZE: (u32, u32) = (1000, 800);
