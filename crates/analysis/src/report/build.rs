//! The report assembled from a session, section after section.

use super::super::figures::FigureError;
use super::doc::{Doc, ReportFigure, html_page};
use super::plots::{iso_figure_section, maps_section};
use super::sections::{
    assist_section, before_after_section, bench_section, identification_section, plan_section, stage_section,
};
use super::summary::{summary_card, verdict};
use crate::model::Params;
use crate::session::Session;
use crate::session::replay::observations;

/// The finished report.
#[derive(Debug, Clone)]
pub struct Report {
    pub markdown: String,
    pub html: String,
    pub figures: Vec<ReportFigure>,
    /// The verdict in one line (also in both documents).
    pub verdict: String,
}

pub fn build(s: &Session, name: &str) -> Result<Report, FigureError> {
    let mut d = Doc::default();
    let mut figures = Vec::new();
    let nominal = s.stage.params(std::path::Path::new(name)).unwrap_or_else(|_| Params::nominal());
    let (kind, verdict_line) = verdict(s);
    d.h(1, &format!("Calibration report: {name}"));
    summary_card(&mut d, s, &kind, &verdict_line);
    stage_section(&mut d, s);
    bench_section(&mut d, s);
    assist_section(&mut d, s, &nominal);
    // The captures as poses (platform points fitted to the as-built template), as replay does.
    let (grid, val, obs_problem) = match observations(s) {
        Ok(o) => (o.grid, o.validation, None),
        Err(e) => (Vec::new(), Vec::new(), Some(format!("The captures cannot be turned into poses: {e}."))),
    };
    plan_section(&mut d, s, &grid, obs_problem.as_deref());
    identification_section(&mut d, s, &nominal);
    before_after_section(&mut d, s);
    if let Some(iso) = &s.results.iso9283 {
        iso_figure_section(&mut d, &mut figures, s, iso)?;
    }
    maps_section(&mut d, &mut figures, s, &nominal, &grid, &val)?;
    d.h(2, "Verdict");
    d.p(&verdict_line);
    let html = html_page(name, &d.html);
    Ok(Report { markdown: d.md.trim_start().to_string(), html, figures, verdict: verdict_line })
}
