//! Drawing helpers every panel uses: the font, errors, titled areas, padded ranges, cell edges, colours.

use super::figure::FigureError;
use plotters::coord::Shift;
use plotters::prelude::*;

pub(super) const FONT: &str = "sans-serif";

pub(super) fn draw_err<E: std::fmt::Debug>(e: E) -> FigureError {
    FigureError::Draw(format!("{e:?}"))
}

/// Draw the title at the top and return the area below it.
pub(super) fn titled<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
) -> Result<DrawingArea<DB, Shift>, FigureError> {
    // DejaVu Sans averages about 0.55 em a character: shrink long titles to fit the width.
    let (w, _) = root.dim_in_pixel();
    let fit = 0.95 * w as f64 / (0.55 * title.chars().count().max(1) as f64);
    root.titled(title, (FONT, fit.clamp(10.0, 22.0)).into_font()).map_err(draw_err)
}

/// A range that plotters can draw: widened when empty or degenerate.
pub(super) fn padded(lo: f64, hi: f64) -> (f64, f64) {
    if hi > lo {
        (lo, hi)
    } else {
        let e = (lo.abs() * 0.05).max(1e-6);
        (lo - e, hi + e)
    }
}

/// Cell edges of a rectilinear lattice: midpoints between nodes, half a step beyond the ends.
pub(super) fn edges(v: &[f64]) -> Vec<f64> {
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

pub(super) fn rgb(c: (u8, u8, u8)) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}
