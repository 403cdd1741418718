//! The calibration report (`prrcal report`): one self-contained HTML page (figures inlined
//! as SVG) and a markdown twin (figures as PNG files beside it), built from a session:
//! stage, bench and tracker, assistant points and their consistency, the plan, the
//! identification with its identifiability, before/after tables, maps, and a verdict.

use super::figures::{DEFAULT_SIZE, Figure, FigureError, render_png, render_svg};
use super::maps::{ErrorCurves, ErrorMap, MapQuantity, orientations};
use super::region::Region;
use crate::measure::GridObservation;
use crate::model::{N_PARAMS, PER_CHAIN, ParamKind, Params, param_label};
use crate::session::replay::observations;
use crate::session::schema::{ErrorStats, ParamTable};
use crate::session::{Bench, Session};
use std::collections::BTreeMap;
use std::fmt::Write;

/// A figure of the report: its file stem, caption and both renderings.
#[derive(Debug, Clone)]
pub struct ReportFigure {
    pub stem: String,
    pub caption: String,
    pub svg: String,
    pub png: Vec<u8>,
}

/// The finished report.
#[derive(Debug, Clone)]
pub struct Report {
    pub markdown: String,
    pub html: String,
    pub figures: Vec<ReportFigure>,
    /// The verdict in one line (also in both documents).
    pub verdict: String,
}

/// What tracker noise alone puts on one measured pose (P and C1..C3 fitted to the
/// template, paper set-up): RMS |dp| sqrt(2) sigma_xy (um) and RMS dtheta (arcsec).
pub fn noise_floor(tracker_sigma_um: f64, l3_mm: f64) -> (f64, f64) {
    let f = super::verdict::noise_floor(tracker_sigma_um, l3_mm);
    (f.rms_um, f.rms_arcsec)
}

/// The verdict (analysis::verdict, the same judgement and wording as the workbench's) and
/// its sentence. The poses are numbered in capture order.
pub fn verdict(s: &Session) -> (Result<super::verdict::Verdict, super::verdict::NoVerdict>, String) {
    use super::verdict::{NumberedPose, VerdictInput, judge, outcome_wording};
    let l3 = s.stage.params(std::path::Path::new("")).map_or(28.0, |p| p.chains[0].l3);
    let (grid, validation) = observations(s).map(|o| (o.grid, o.validation)).unwrap_or_default();
    let (grid, validation) = (NumberedPose::numbered(&grid), NumberedPose::numbered(&validation));
    let input = VerdictInput {
        results: &s.results,
        tracker_sigma_um: s.tracker_sigma_um,
        l3_mm: l3,
        grid: &grid,
        validation: &validation,
    };
    let v = judge(&input);
    let text = outcome_wording(&v);
    (v, text)
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// A document built twice: markdown and HTML side by side.
#[derive(Default)]
struct Doc {
    md: String,
    html: String,
}

impl Doc {
    fn h(&mut self, level: usize, t: &str) {
        let _ = writeln!(self.md, "\n{} {t}\n", "#".repeat(level));
        let _ = writeln!(self.html, "<h{level}>{}</h{level}>", esc(t));
    }

    fn p(&mut self, t: &str) {
        let _ = writeln!(self.md, "{t}\n");
        let _ = writeln!(self.html, "<p>{}</p>", esc(t));
    }

    fn list(&mut self, items: &[String]) {
        if items.is_empty() {
            return;
        }
        self.html.push_str("<ul>");
        for i in items {
            let _ = writeln!(self.md, "- {i}");
            let _ = write!(self.html, "<li>{}</li>", esc(i));
        }
        self.md.push('\n');
        self.html.push_str("</ul>\n");
    }

    fn table(&mut self, head: &[&str], rows: &[Vec<String>]) {
        let _ = writeln!(self.md, "| {} |", head.join(" | "));
        let _ = writeln!(self.md, "|{}|", head.iter().map(|_| "---").collect::<Vec<_>>().join("|"));
        self.html.push_str("<table><tr>");
        for h in head {
            let _ = write!(self.html, "<th>{}</th>", esc(h));
        }
        self.html.push_str("</tr>\n");
        // A pipe inside a markdown cell would split it (`|dp|`).
        let cell = |c: &String| c.replace('|', "\\|");
        for r in rows {
            let _ = writeln!(self.md, "| {} |", r.iter().map(cell).collect::<Vec<_>>().join(" | "));
            self.html.push_str("<tr>");
            for c in r {
                let _ = write!(self.html, "<td>{}</td>", esc(c));
            }
            self.html.push_str("</tr>\n");
        }
        self.md.push('\n');
        self.html.push_str("</table>\n");
    }

    fn figure(&mut self, f: &ReportFigure) {
        let _ = writeln!(self.md, "![{}]({}.png)\n\n*{}* ([SVG]({}.svg))\n", f.caption, f.stem, f.caption, f.stem);
        // Inline SVG keeps the HTML self-contained; drop any XML prolog.
        let svg = f.svg.trim_start_matches(|c| c != '<');
        let _ = writeln!(self.html, "<figure>{svg}<figcaption>{}</figcaption></figure>", esc(&f.caption));
    }
}

fn fig(stem: &str, caption: &str, f: &Figure) -> Result<ReportFigure, FigureError> {
    Ok(ReportFigure {
        stem: stem.into(),
        caption: caption.into(),
        svg: render_svg(f, DEFAULT_SIZE)?,
        png: render_png(f, DEFAULT_SIZE)?,
    })
}

fn param_rows(t: &ParamTable, nominal: &Params) -> Vec<Vec<String>> {
    let p = t.params().to_vector();
    let n = nominal.to_vector();
    (0..N_PARAMS)
        .map(|j| {
            let k = ParamKind::ALL[j % PER_CHAIN];
            let dec = if k.is_angle() { 5 } else { 4 };
            let sigma = t.sigma[j / PER_CHAIN].values()[j % PER_CHAIN];
            vec![
                param_label(j),
                format!("{:.dec$}", k.to_display(p[j])),
                format!("{:.dec$}", k.to_display(p[j] - n[j])),
                sigma.map_or("-".into(), |s| format!("{s:.dec$}")),
                k.display_unit().into(),
            ]
        })
        .collect()
}

fn stats_rows(before: &ErrorStats, after: &ErrorStats) -> Vec<Vec<String>> {
    let row =
        |name: &str, b: f64, a: f64, unit: &str| vec![name.into(), format!("{b:.1}"), format!("{a:.1}"), unit.into()];
    vec![
        vec!["moves".into(), before.moves.to_string(), after.moves.to_string(), String::new()],
        row("mean dx", before.mean_dx_um, after.mean_dx_um, "um"),
        row("mean dy", before.mean_dy_um, after.mean_dy_um, "um"),
        row("RMS dx", before.rms_dx_um, after.rms_dx_um, "um"),
        row("RMS dy", before.rms_dy_um, after.rms_dy_um, "um"),
        row("RMS |dp|", before.rms_dp_um, after.rms_dp_um, "um"),
        row("max |dp|", before.max_dp_um, after.max_dp_um, "um"),
        row("RMS dtheta", before.rms_dtheta_arcsec, after.rms_dtheta_arcsec, "arcsec"),
        row("max dtheta", before.max_dtheta_arcsec, after.max_dtheta_arcsec, "arcsec"),
    ]
}

/// Maps and curves of a set of observations: one four-panel map per orientation, one curve
/// figure. Returns the figures and a line per orientation with the ranges.
fn maps_of(obs: &[GridObservation], stem: &str, what: &str) -> Result<(Vec<ReportFigure>, Vec<String>), FigureError> {
    let mut figs = Vec::new();
    let mut lines = Vec::new();
    for (k, theta) in orientations(obs).into_iter().enumerate() {
        let Ok(m) = ErrorMap::measured(obs, theta) else { continue };
        let title = format!("{what}, theta {:.2} deg", theta.to_degrees());
        let s = if k == 0 { stem.to_string() } else { format!("{stem}_{k}") };
        figs.push(fig(&s, &title, &Figure::MapPanels { map: &m, title: title.clone() })?);
        let r: Vec<String> = MapQuantity::ALL
            .iter()
            .map(|&q| {
                let (lo, hi) = m.range(q).unwrap_or((0.0, 0.0));
                format!("{} {lo:.4} to {hi:.4} {}", q.name(), q.unit())
            })
            .collect();
        lines.push(format!("{title} ({} points): {}", m.len(), r.join("; ")));
    }
    if let Ok(c) = ErrorCurves::from_observations(obs) {
        let title = format!("{what}: error curves along the grid order");
        figs.push(fig(&format!("{stem}_curves"), &title, &Figure::Curves { curves: &c, title: title.clone() })?);
    }
    Ok((figs, lines))
}

/// Build the report of a session. `name` titles it (the session file's name, say).
pub fn build(s: &Session, name: &str) -> Result<Report, FigureError> {
    let mut d = Doc::default();
    let mut figures = Vec::new();
    let nominal = s.stage.params(std::path::Path::new(name)).unwrap_or_else(|_| Params::nominal());
    let (_, verdict_line) = verdict(s);
    d.h(1, &format!("Calibration report: {name}"));
    d.p(&format!("Verdict: {verdict_line}"));

    d.h(2, "Stage");
    d.p(&format!(
        "{} (operating orientation theta0 {} deg). Nominal parameters are the stage as designed.",
        if s.stage.name.is_empty() { "unnamed stage" } else { &s.stage.name },
        s.stage.theta0_deg
    ));

    d.h(2, "Bench and tracker");
    let bench = match &s.bench {
        Bench::Simulated { scenario, seed } => format!("simulated stage, scenario {scenario}, seed {seed}"),
        Bench::Manual => "numbers typed in by the operator".into(),
        Bench::TrackerFile { path } => format!("tracker export file {path}"),
        Bench::Imported { files } => format!("imported files {}", files.join(", ")),
    };
    d.list(&[
        format!("bench: {bench}"),
        format!("tracker precision: {} um per coordinate", s.tracker_sigma_um),
        format!("operator: {}", if s.operator.is_empty() { "-" } else { &s.operator }),
        format!("started: {}", s.created),
        format!("captures: {} live, {} withdrawn", s.capture_count(), s.captures.withdrawn.len()),
    ]);
    if !s.notes.is_empty() {
        d.p(&format!("Notes: {}", s.notes));
    }

    d.h(2, "Assistant points");
    let mut by_label: BTreeMap<&str, Vec<[f64; 3]>> = BTreeMap::new();
    for c in &s.captures.assist_points {
        by_label.entry(c.point.label.as_str()).or_default().push([c.point.x_mm, c.point.y_mm, c.point.z_mm]);
    }
    if by_label.is_empty() {
        d.p("No assistant points captured.");
    } else {
        let rows: Vec<Vec<String>> = by_label
            .iter()
            .map(|(l, v)| {
                let n = v.len() as f64;
                let mean: [f64; 3] = std::array::from_fn(|k| v.iter().map(|p| p[k]).sum::<f64>() / n);
                let spread = if v.len() > 1 {
                    let sd = (0..3)
                        .map(|k| (v.iter().map(|p| (p[k] - mean[k]).powi(2)).sum::<f64>() / (n - 1.0)).sqrt())
                        .fold(0.0f64, f64::max);
                    format!("{:.1}", sd * 1000.0)
                } else {
                    "-".into()
                };
                vec![l.to_string(), v.len().to_string(), format!("{:.3}", mean[0]), format!("{:.3}", mean[1]), spread]
            })
            .collect();
        d.p("Readings per label (tracker frame, mm) and the largest standard deviation of a coordinate over repeats (um).");
        d.table(&["label", "readings", "mean x", "mean y", "spread (um)"], &rows);
    }
    match &s.results.assist {
        Some(a) => {
            if a.warnings.is_empty() {
                d.p("Consistency checks: no warning.");
            } else {
                d.p("Consistency warnings:");
                d.list(&a.warnings);
            }
            d.p("Parameters from the assistant measurement (value, minus nominal, standard uncertainty):");
            d.table(&["param", "value", "minus nominal", "sigma", "unit"], &param_rows(&a.params, &nominal));
        }
        None => d.p("No parameters derived from the assistant points yet."),
    }

    d.h(2, "The plan");
    // The captures as poses (platform points fitted to the as-built template), as replay does.
    let (grid, val, obs_problem) = match observations(s) {
        Ok(o) => (o.grid, o.validation, None),
        Err(e) => (Vec::new(), Vec::new(), Some(format!("The captures cannot be turned into poses: {e}."))),
    };
    if s.captures.grid.is_empty() {
        d.p("No grid moves captured.");
    } else {
        let thetas: Vec<String> =
            orientations(&grid).iter().map(|t| format!("{:.2}", t.to_degrees())).collect::<Vec<_>>();
        let radius = grid.iter().map(|o| o.target.x.hypot(o.target.y)).fold(0.0f64, f64::max);
        d.list(&[
            format!("{} grid moves captured, {} usable", s.captures.grid.len(), grid.len()),
            format!("orientations (deg): {}", thetas.join(", ")),
            format!("largest target radius: {radius:.2} mm"),
        ]);
    }
    if let Some(p) = &obs_problem {
        d.p(p);
    }

    d.h(2, "Identification");
    match &s.results.identification {
        Some(id) => {
            d.p(&format!(
                "Method {} on {} poses; weighted residual sum of squares per degree of freedom {:.2} (about 1 at the \
                 noise floor).",
                id.method, id.poses, id.chi2_per_dof
            ));
            d.p("Grid residuals (measured minus FK of the commanded joints), nominal and identified parameters:");
            d.table(
                &["statistic", "nominal", "identified", "unit"],
                &stats_rows(&id.residuals_before, &id.residuals_after),
            );
            d.table(&["param", "value", "minus nominal", "sigma", "unit"], &param_rows(&id.params, &nominal));
            if !id.held.is_empty() {
                d.p("Held, not estimated from the grid:");
                d.list(&id.held);
            }
            if !id.skipped.is_empty() {
                d.p("Poses left out:");
                d.list(&id.skipped);
            }
            d.list(&id.notes);
        }
        None => d.p("Not identified yet."),
    }
    if let Some(i) = &s.results.identifiability {
        d.p(&format!(
            "Identifiability: rank {} of {} unknowns, condition number {:.3e}; singular values {}.",
            i.rank,
            i.unknowns,
            i.condition,
            i.singular_values.iter().map(|v| format!("{v:.3e}")).collect::<Vec<_>>().join(", ")
        ));
        d.list(&i.weak);
        if !i.implausible.is_empty() {
            d.p("Physically implausible values:");
            d.list(&i.implausible);
        }
    }

    d.h(2, "Before and after");
    match &s.results.validation {
        Some(v) => {
            match &v.measured_after {
                Some(after) => {
                    d.p(&format!(
                        "Validation on {} moves commanded with the calibrated parameters. Before: the uncalibrated                          stage at these moves (measured - FK(nominal, q)). Measured after: measured - target, what                          the bench sees of the calibrated stage.",
                        v.moves
                    ));
                    d.table(&["statistic", "before", "measured after", "unit"], &stats_rows(&v.before, after));
                }
                None => d.p(&format!(
                    "Validation on {} moves commanded with the {} parameters: no measured after (drive the moves with                      the calibrated parameters).",
                    v.moves, v.commanded_with
                )),
            }
            d.p("Model residual (measured - FK(calibrated, q)): a cross-check of the model, not an accuracy figure.");
            d.table(&["statistic", "before", "model residual", "unit"], &stats_rows(&v.before, &v.model_residual));
            if let (Some(pred), Some(pred_t)) = (v.predicted_dp_rms_um, v.predicted_dtheta_rms_arcsec) {
                let (what, shown) = match &v.measured_after {
                    Some(a) => ("measured after", a),
                    None => ("model residual", &v.model_residual),
                };
                d.p(&format!(
                    "The identification predicted RMS |dp| {pred:.1} um and dtheta {pred_t:.1} arcsec at these moves                      from its covariance (tracker noise included); {what} {:.1} um, {:.1} arcsec.",
                    shown.rms_dp_um, shown.rms_dtheta_arcsec
                ));
            }
            d.list(&v.skipped);
        }
        None => d.p("No validation statistics yet."),
    }

    d.h(2, "Maps");
    if !grid.is_empty() {
        let (f, lines) = maps_of(&grid, "grid", "Measured errors at the grid moves (nominal parameters)")?;
        d.list(&lines);
        for x in &f {
            d.figure(x);
        }
        figures.extend(f);
    }
    if !val.is_empty() {
        let commanded = s.results.validation.as_ref().map_or("other", |v| v.commanded_with.as_str());
        let what = format!("Measured errors at the validation moves (commanded with the {commanded} parameters)");
        let (f, lines) = maps_of(&val, "validation", &what)?;
        d.list(&lines);
        for x in &f {
            d.figure(x);
        }
        figures.extend(f);
    }
    if let Some(id) = &s.results.identification {
        // What the identified stage does when driven with the nominal parameters, over the
        // whole reachable workspace: what the calibration corrects.
        let region =
            Region::workspace_with_step(s.stage.theta0_deg.to_radians(), 2.0).unwrap_or_else(|_| Region::paper_grid());
        if let Ok(m) = ErrorMap::exact(&nominal, &id.params.params(), &region) {
            let title = "Identified model: errors with nominal parameters over the reachable workspace".to_string();
            let f = fig("identified_workspace", &title, &Figure::MapPanels { map: &m, title: title.clone() })?;
            d.figure(&f);
            figures.push(f);
        }
    }
    if figures.is_empty() {
        d.p("No maps: nothing measured yet.");
    }

    d.h(2, "Verdict");
    d.p(&verdict_line);

    let html = format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title>\n<style>\
         body{{font-family:sans-serif;max-width:1060px;margin:2em auto;padding:0 1em;color:#222}}\
         table{{border-collapse:collapse;margin:0.5em 0}}td,th{{border:1px solid #bbb;padding:2px 8px;text-align:right}}\
         th{{background:#eee}}figure{{margin:1em 0}}figure svg{{max-width:100%;height:auto}}</style></head>\n<body>\n{}</body></html>\n",
        esc(&format!("Calibration report: {name}")),
        d.html
    );
    Ok(Report { markdown: d.md.trim_start().to_string(), html, figures, verdict: verdict_line })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::session::Timestamp;
    use crate::session::record::from_campaign;
    use crate::sim::{CampaignConfig, Scenario, simulate};

    #[test]
    fn report_of_a_simulated_campaign_session_has_its_maps() {
        let c = simulate(&CampaignConfig::paper(Scenario::Fig4, 5)).unwrap();
        let s = from_campaign(&c, "t", Timestamp::from_unix_ms(0), || None);
        let r = build(&s, "sim.ron").unwrap();
        let stems: Vec<&str> = r.figures.iter().map(|f| f.stem.as_str()).collect();
        assert_eq!(stems, ["grid", "grid_curves", "validation", "validation_curves"]);
        assert!(r.verdict.starts_with("No verdict"), "{}", r.verdict);
        assert!(r.markdown.contains(&format!("{} grid moves captured, {} usable", c.grid.len(), c.grid.len())));
    }

    #[test]
    fn noise_floor_of_a_pose_from_four_points() {
        // P, C1..C3 at 10 um fitted rigidly: 5 um per coordinate, |dp| sqrt(2) x 5 um;
        // dtheta 10 um / sqrt(3 x 28^2) = 42.5 arcsec (an independent formula).
        let (um, arcsec) = noise_floor(10.0, 28.0);
        assert!((um - 50f64.sqrt()).abs() < 1e-9, "{um}");
        assert!((arcsec - (0.01 / (3.0f64 * 784.0).sqrt()).to_degrees() * 3600.0).abs() < 1e-9, "{arcsec}");
    }
}
