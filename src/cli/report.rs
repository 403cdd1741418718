//! `prrcal report SESSION.ron -o DIR`: the calibration report as HTML (self-contained) and
//! markdown, with every figure as PNG and SVG beside them.

use super::output::write_atomic;
use anyhow::{Context, Result};
use clap::Args;
use prrcal::analysis::report::build;
use prrcal::session::read_session;
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct ReportArgs {
    /// The session file
    pub session: PathBuf,
    /// Folder for report.html, report.md and the figures (created if missing)
    #[arg(short = 'o', long = "out")]
    pub out: PathBuf,
}

pub fn run(a: &ReportArgs) -> Result<()> {
    let s = read_session(&a.session).with_context(|| format!("reading {}", a.session.display()))?;
    let name = a.session.file_name().map_or_else(|| a.session.display().to_string(), |n| n.to_string_lossy().into());
    let r = build(&s, &name).context("drawing the report's figures")?;
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating the output folder {}", a.out.display()))?;
    for f in &r.figures {
        write_atomic(&a.out.join(format!("{}.png", f.stem)), &f.png)?;
        write_atomic(&a.out.join(format!("{}.svg", f.stem)), f.svg.as_bytes())?;
    }
    write_atomic(&a.out.join("report.md"), r.markdown.as_bytes())?;
    write_atomic(&a.out.join("report.html"), r.html.as_bytes())?;
    println!("{}", r.verdict);
    println!("report written to {} ({} figures)", a.out.join("report.html").display(), r.figures.len());
    Ok(())
}
