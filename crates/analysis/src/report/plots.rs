//! The report's figure sections: the error maps and the ISO 9283 figure.

use super::super::figures::{Figure, FigureError, display_label, display_value, shared_scale, tick_text};
use super::super::maps::{ErrorCurves, ErrorMap, MapQuantity, orientations};
use super::super::region::MapArea;
use super::doc::{Doc, ReportFigure, fig};
use super::sections::iso_section;
use crate::measure::GridObservation;
use crate::model::Params;
use crate::session::Session;
use crate::session::replay::observations;

/// Maps and curves of a set of observations in um and arcsec: one four-panel map per
/// orientation on the colour scale `scale` (shared with the other set, so that before and
/// after compare at a glance), one curve figure. Returns the figures and a line per
/// orientation with the ranges.
pub(super) fn maps_of(
    obs: &[GridObservation],
    stem: &str,
    what: &str,
    scale: Option<[(f64, f64); 4]>,
) -> Result<(Vec<ReportFigure>, Vec<String>), FigureError> {
    let mut figs = Vec::new();
    let mut lines = Vec::new();
    for (k, theta) in orientations(obs).into_iter().enumerate() {
        let Ok(m) = ErrorMap::measured(obs, theta) else { continue };
        let title = format!("{what}, theta {:.2} deg", theta.to_degrees());
        let s = if k == 0 { stem.to_string() } else { format!("{stem}_{k}") };
        figs.push(fig(&s, &title, &Figure::PanelsUm { map: &m, title: title.clone(), scale })?);
        let r: Vec<String> = MapQuantity::ALL
            .iter()
            .map(|&q| {
                let v: Vec<f64> = m.cells.iter().flatten().map(|e| display_value(q, e)).collect();
                let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                format!("{} {} to {}", display_label(q), tick_text(lo, 1), tick_text(hi, 1))
            })
            .collect();
        lines.push(format!("{title} ({} poses): {}", m.len(), r.join("; ")));
    }
    if let Ok(c) = ErrorCurves::from_observations(obs) {
        let title = format!("{what}: error per pose in the measuring order");
        figs.push(fig(&format!("{stem}_curves"), &title, &Figure::CurvesUm { curves: &c, title: title.clone() })?);
    }
    Ok((figs, lines))
}

/// Every map of the observations (all orientations), for a shared colour scale.
pub(super) fn all_maps(obs: &[GridObservation]) -> Vec<ErrorMap> {
    orientations(obs).into_iter().filter_map(|t| ErrorMap::measured(obs, t).ok()).collect()
}

pub(super) fn iso_figure_section(
    d: &mut Doc,
    figures: &mut Vec<ReportFigure>,
    s: &Session,
    iso: &super::super::iso9283::Iso9283Summary,
) -> Result<(), FigureError> {
    d.h(2, "ISO 9283");
    iso_section(d, iso);
    let readings = observations(s).map(|o| o.iso).unwrap_or_default();
    let clouds = super::super::iso9283::clouds(&readings);
    if !clouds.is_empty() {
        let title = format!("ISO 9283 {}: each pose's readings around its command (um)", iso.plan);
        let f = fig("iso9283_clouds", &title, &Figure::Clouds { clouds: &clouds, title: title.clone() })?;
        d.figure(&f);
        figures.push(f);
    }
    Ok(())
}

pub(super) fn maps_section(
    d: &mut Doc,
    figures: &mut Vec<ReportFigure>,
    s: &Session,
    nominal: &Params,
    grid: &[GridObservation],
    val: &[GridObservation],
) -> Result<(), FigureError> {
    d.h(2, "Maps");
    // Before (grid, nominal parameters) and the validation moves on one colour scale.
    let (grid_maps, val_maps) = (all_maps(grid), all_maps(val));
    let scale = shared_scale(&grid_maps.iter().chain(&val_maps).collect::<Vec<_>>());
    let commanded = s.results.validation.as_ref().map_or("other", |v| v.commanded_with.as_str());
    if !(grid.is_empty() && val.is_empty()) {
        d.p(&format!(
            "Errors are measured - target per pose (the platform's pose fitted to its points), dx, dy and |dp| \
             in um, dθ in arcsec. The before maps (grid moves, nominal parameters) and the validation maps \
             share one colour scale per quantity{}.",
            if commanded == "calibrated" { " (the validation moves are the calibrated stage's)" } else { "" }
        ));
    }
    if !grid.is_empty() {
        let (f, lines) =
            maps_of(grid, "grid", "Before: the uncalibrated stage at the grid moves (nominal parameters)", scale)?;
        d.list(&lines);
        for x in &f {
            d.figure(x);
        }
        figures.extend(f);
    }
    if !val.is_empty() {
        let what = if commanded == "calibrated" {
            "After: the calibrated stage at the validation moves (measured after)".to_string()
        } else {
            format!("Validation moves commanded with the {commanded} parameters (not the calibrated stage)")
        };
        let (f, lines) = maps_of(val, "validation", &what, scale)?;
        d.list(&lines);
        for x in &f {
            d.figure(x);
        }
        figures.extend(f);
    }
    if let Some(id) = &s.results.identification {
        // What the identified stage does when driven with the nominal parameters, over the
        // whole reachable workspace: what the calibration corrects (its own colour scale).
        let region = MapArea::workspace_with_step(s.stage.theta0_deg.to_radians(), 2.0)
            .unwrap_or_else(|_| MapArea::paper_grid());
        if let Ok(m) = ErrorMap::exact(nominal, &id.params.params(), &region) {
            let title = "Identified model: errors with nominal parameters over the reachable workspace".to_string();
            let f =
                fig("identified_workspace", &title, &Figure::PanelsUm { map: &m, title: title.clone(), scale: None })?;
            d.figure(&f);
            figures.push(f);
        }
    }
    if figures.is_empty() {
        d.p("No maps: nothing measured yet.");
    }
    Ok(())
}
