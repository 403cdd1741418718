//! Pictures as files: heatmaps with a colour bar, GESI bar charts and error curves, drawn
//! by plotters into PNG (RGB, encoded by `png`) or SVG (text as `<text>` elements).
//!
//! Bitmap text needs a font and we want none from the system (no fontconfig): the DejaVu
//! Sans face embedded by the `dejavu` crate is registered with plotters' ab_glyph renderer
//! the first time a figure is drawn.
//!
//! The files: what a figure is and its scales (`figure`), rendering to SVG, PNG and RGB
//! (`render`), the drawing helpers (`canvas`), the panels (`panels`).

mod canvas;
mod figure;
mod panels;
mod render;

pub use figure::{
    DEFAULT_SIZE, Figure, FigureError, Overlay, display_field, display_label, display_value, shared_scale, tick_text,
};
pub use panels::{CLOUD_MARKS, short_label};
pub use render::{render_png, render_rgb, render_svg};

#[cfg(test)]
mod tests;
