//! Output helpers shared by several subcommands: numbers for people, files written
//! atomically, figures as PNG and SVG.

use super::args::ImageFormat;
use anyhow::{Context, Result};
use prrcal::analysis::figures::{Figure, render_png, render_svg};
use std::path::Path;

/// Fixed decimals without a "-0.000" for values that round to zero.
pub fn fixed(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') { s[1..].to_string() } else { s }
}

/// Write bytes to `path` by a temporary file in the same folder, synced, then renamed:
/// a crash never leaves half a file where a good one was (0644 under the usual umask).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    prrcal::files::write_atomic(path, bytes).with_context(|| format!("writing {}", path.display()))
}

fn ensure_dir(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating the output folder {}", dir.display()))
}

/// Render a figure into `dir/stem.png` and/or `dir/stem.svg`.
pub fn write_figure(dir: &Path, stem: &str, fig: &Figure, image: ImageFormat, size: (u32, u32)) -> Result<()> {
    ensure_dir(dir)?;
    if matches!(image, ImageFormat::Both | ImageFormat::Png) {
        let png = render_png(fig, size).with_context(|| format!("drawing {stem}.png"))?;
        write_atomic(&dir.join(format!("{stem}.png")), &png)?;
    }
    if matches!(image, ImageFormat::Both | ImageFormat::Svg) {
        let svg = render_svg(fig, size).with_context(|| format!("drawing {stem}.svg"))?;
        write_atomic(&dir.join(format!("{stem}.svg")), svg.as_bytes())?;
    }
    Ok(())
}
