//! A figure rendered: to SVG, PNG or raw RGB, through one drawing of its panels.

use super::super::gesi::Output;
use super::super::maps::MapQuantity;
use super::canvas::{FONT, draw_err, titled};
use super::figure::{Figure, FigureError, display_field, display_label, display_value};
use super::panels::{CLOUD_LEGEND_PX, cloud_legend, cloud_panel, curve_panel, curve_values, gesi_panel, heatmap};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::sync::OnceLock;

pub(super) fn ensure_font() -> Result<(), FigureError> {
    static OK: OnceLock<bool> = OnceLock::new();
    let ok =
        *OK.get_or_init(|| plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular()).is_ok());
    if ok { Ok(()) } else { Err(FigureError::Font) }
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

pub(super) fn encode_png(rgb: &[u8], size: (u32, u32)) -> Result<Vec<u8>, FigureError> {
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, size.0, size.1);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut w = enc.write_header().map_err(|e| FigureError::Encode(e.to_string()))?;
    w.write_image_data(rgb).map_err(|e| FigureError::Encode(e.to_string()))?;
    w.finish().map_err(|e| FigureError::Encode(e.to_string()))?;
    Ok(out)
}

pub(super) fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, fig: &Figure) -> Result<(), FigureError> {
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
