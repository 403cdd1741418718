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
    // The stage's history page, when the session's folder holds more of its story (checks,
    // other calibrations), linked from the report.
    let folder = a.session.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(std::path::Path::new("."));
    let id = prrcal::check::prepare::stage_id(&s);
    let history = prrcal::check::history::read_folder(folder)
        .ok()
        .and_then(|f| f.histories.into_iter().find(|h| h.stage_id == id))
        .filter(|h| !h.checks.is_empty() || h.calibrations.len() > 1);
    let mut html = r.html.clone();
    if let Some(h) = &history {
        write_atomic(&a.out.join("history.html"), prrcal::check::history_page::history_html(h).as_bytes())?;
        html = html.replacen(
            "</body>",
            &format!(
                "<p><a href=\"history.html\">The stage's history</a>: {} calibrations and {} checks of {}.</p></body>",
                h.calibrations.len(),
                h.checks.len(),
                id
            ),
            1,
        );
    }
    write_atomic(&a.out.join("report.html"), html.as_bytes())?;
    println!("{}", r.verdict);
    println!("report written to {} ({} figures)", a.out.join("report.html").display(), r.figures.len());
    if let Some(h) = &history {
        println!(
            "the stage's history page: {} ({} calibrations, {} checks)",
            a.out.join("history.html").display(),
            h.calibrations.len(),
            h.checks.len()
        );
    }
    Ok(())
}
