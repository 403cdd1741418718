//! The calibration report (`prrcal report`): one self-contained HTML page (figures inlined
//! as SVG) and a markdown twin (figures as PNG files beside it), built from a session:
//! stage, bench and tracker, assistant points and their consistency, the plan, the
//! identification with its identifiability, before/after tables, maps, and a verdict.

use super::figures::{
    DEFAULT_SIZE, Figure, FigureError, display_label, display_value, render_png, render_svg, shared_scale, tick_text,
};
use super::maps::{ErrorCurves, ErrorMap, MapQuantity, orientations};
use super::region::MapArea;
use crate::measure::GridObservation;
use crate::model::{N_PARAMS, PER_CHAIN, ParamKind, Params, param_label};
use crate::session::replay::observations;
use crate::session::schema::{ErrorSummary, ParamTable};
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
        // The validation set: the plan interleaved (half a step off the grid, thinned by its
        // stride), commanded with the chosen parameters, as the workbench plans it.
        validation_planned: s
            .choices
            .plan
            .as_ref()
            .zip(s.results.chosen.as_ref())
            .map(|(c, p)| c.validation_plan().commands(&p.params()).accepted.len()),
    };
    let v = judge(&input);
    let text = outcome_wording(&v);
    (v, text)
}

/// The simulated stage's imperfections in words (the knobs of `sim::imperfection`).
pub fn stage_words(k: Option<&crate::sim::imperfection::Imperfections>) -> String {
    match k.filter(|k| !k.is_ideal()) {
        None => "ideal (no repeatability, reversal, encoder quantisation or drift)".into(),
        Some(k) => format!(
            "repeatability {} um per joint (1 sigma), reversal {} um, encoder {}, drift {} um/h, {} s per move",
            k.repeatability_um,
            k.reversal_um,
            if k.counts_per_mm > 0.0 { format!("{} counts/mm", k.counts_per_mm) } else { "exact".into() },
            k.drift_um_per_h,
            k.seconds_per_move
        ),
    }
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

    /// A boxed summary: a table with a heading, then lines of text under it.
    fn card(&mut self, title: &str, head: &[&str], rows: &[Vec<String>], lines: &[String]) {
        let _ = writeln!(self.md, "\n## {title}\n");
        let md_before = self.md.len();
        self.html.push_str("<div class=\"card\">");
        let _ = writeln!(self.html, "<h2>{}</h2>", esc(title));
        self.table(head, rows);
        for l in lines {
            let _ = writeln!(self.md, "{l}\n");
            let _ = writeln!(self.html, "<p>{}</p>", esc(l));
        }
        self.html.push_str("</div>\n");
        debug_assert!(self.md.len() > md_before);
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

fn stats_rows(before: &ErrorSummary, after: &ErrorSummary) -> Vec<Vec<String>> {
    let row =
        |name: &str, b: f64, a: f64, unit: &str| vec![name.into(), format!("{b:.1}"), format!("{a:.1}"), unit.into()];
    vec![
        vec!["poses".into(), before.moves.to_string(), after.moves.to_string(), String::new()],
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

/// Maps and curves of a set of observations in um and arcsec: one four-panel map per
/// orientation on the colour scale `scale` (shared with the other set, so that before and
/// after compare at a glance), one curve figure. Returns the figures and a line per
/// orientation with the ranges.
fn maps_of(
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
fn all_maps(obs: &[GridObservation]) -> Vec<ErrorMap> {
    orientations(obs).into_iter().filter_map(|t| ErrorMap::measured(obs, t).ok()).collect()
}

/// What to do next: the verdict's action (the workbench's words) and how to do it.
fn action(outcome: &Result<super::verdict::Verdict, super::verdict::NoVerdict>) -> String {
    use super::verdict::{Action, action_words};
    let Ok(v) = outcome else {
        return "Complete the missing step named above, then build the report again.".into();
    };
    let how = match &v.action {
        Action::Accept => {
            "use the calibrated parameters: export them (prrcal replay SESSION --export PARAMS.csv, or the TUI's \
             step 8) and command the stage with them."
        }
        Action::RemeasurePoses(_) => {
            "measure those poses again (or withdraw them if the tracker lost the target), then identify and \
             validate again."
        }
        Action::AddOrientationLayers => {
            "extend the plan (more orientations, a larger radius: prrcal advise), measure it and identify again."
        }
        Action::CheckAssistPoints(_) => {
            "measure those points again (label, unit, the point the tracker saw), then identify again."
        }
        Action::Validate => {
            "measure the validation set with the calibrated parameters (the TUI's step 7, or prrcal simulate \
             --validate-with on the simulated stage) before using them."
        }
        Action::TestBothSides => {
            "run the ISO 9283 test (the TUI's step 7, i; prrcal simulate --iso9283 5x30): its cycles approach from \
             both sides and show the reversal and the drift the one-sided validation cannot."
        }
        Action::MeasureTheRest(..) => "measure the rest of the set, then build the report again.",
        Action::ApproachFromBelow => {
            "command every target approached from below (a pre-position below it, as the grid and validation \
             were), or model the reversal; the calibration holds from that side."
        }
        Action::CalibrateWhenWarm => {
            "let the stage reach its working temperature, calibrate again and validate soon after; the parameters \
             go stale as it drifts."
        }
    };
    format!("{}: {how}", action_words(&v.action))
}

/// `RMS (max)` of a position and an orientation, as the card shows them.
fn pos_orient(rms_um: f64, max_um: Option<f64>, rms_as: f64, max_as: Option<f64>) -> [String; 2] {
    let m = |v: Option<f64>, u: &str| v.map_or(String::new(), |v| format!(" (max {v:.1} {u})"));
    [format!("{rms_um:.1} um{}", m(max_um, "um")), format!("{rms_as:.1} arcsec{}", m(max_as, "arcsec"))]
}

/// The verdict first: position (um) and orientation (arcsec) of the measured after, the
/// model residuals named as such, the uncalibrated stage, the noise floor, and the action.
fn summary_card(
    d: &mut Doc,
    s: &Session,
    outcome: &Result<super::verdict::Verdict, super::verdict::NoVerdict>,
    verdict_line: &str,
) {
    let l3 = s.stage.params(std::path::Path::new("")).map_or(28.0, |p| p.chains[0].l3);
    let super::verdict::Floor { rms_um: floor_um, rms_arcsec: floor_arcsec } =
        super::verdict::noise_floor(s.tracker_sigma_um, l3);
    let stats =
        |e: &ErrorSummary| pos_orient(e.rms_dp_um, Some(e.max_dp_um), e.rms_dtheta_arcsec, Some(e.max_dtheta_arcsec));
    let mut rows: Vec<Vec<String>> = Vec::new();
    let mut row = |what: String, v: [String; 2]| rows.push(vec![what, v[0].clone(), v[1].clone()]);
    match &s.results.validation {
        Some(v) => {
            match &v.measured_after {
                Some(a) => row(
                    format!(
                        "measured after: {} validation poses commanded with the calibrated parameters, measured - target",
                        a.moves
                    ),
                    stats(a),
                ),
                None => row(
                    format!(
                        "measured after: none (the {} validation poses were commanded with the {} parameters)",
                        v.moves, v.commanded_with
                    ),
                    ["-".into(), "-".into()],
                ),
            }
            row(
                format!("before: the uncalibrated stage at those {} poses, measured - FK(nominal, q)", v.before.moves),
                stats(&v.before),
            );
            row(
                "model residual at the validation poses, measured - FK(calibrated, q) (a cross-check, not accuracy)"
                    .into(),
                stats(&v.model_residual),
            );
        }
        None => row("measured after: no validation poses yet".into(), ["-".into(), "-".into()]),
    }
    if let Some(iso) = &s.results.iso9283 {
        let o = &iso.overall;
        row(
            format!(
                "ISO 9283 {} ({} parameters): AP, the worst pose's mean of its readings minus the command, +- its tracker share",
                iso.plan, iso.commanded_with
            ),
            [
                format!("{:.1} +- {:.1} um", o.ap_um, o.ap_tracker_um),
                format!("{:.1} +- {:.1} arcsec", o.ap_arcsec.abs(), o.ap_tracker_arcsec),
            ],
        );
        row(
            "ISO 9283 RP as read, tracker included (in brackets the stage's own, the tracker's share taken out; \
             '<' a 95 % bound where the tracker hides it)"
                .into(),
            [
                format!("{:.1} um (stage {} um)", o.rp_um, o.stage_rp_text()),
                format!("{:.1} arcsec (stage {} arcsec)", o.rp_arcsec, o.stage_rp_arcsec_text()),
            ],
        );
    }
    if let Some(id) = &s.results.identification {
        row(
            format!("model residual on the grid ({} poses), measured - FK(calibrated, q)", id.poses),
            stats(&id.residuals_after),
        );
    }
    row(
        format!("tracker noise floor of one measured pose ({} um per coordinate)", s.tracker_sigma_um),
        pos_orient(floor_um, None, floor_arcsec, None),
    );
    let lines = vec![format!("Verdict: {verdict_line}"), format!("Action: {}", action(outcome))];
    d.card("Summary", &["RMS per pose (max)", "position, dp", "orientation, dθ"], &rows, &lines);
}

/// A stage figure with its tracker share: `1.5 +- 2.6`.
fn with_u(v: f64, u: f64) -> String {
    format!("{v:.1} +- {u:.1}")
}

/// The ISO 9283 table (per pose and overall) and what its columns are.
fn iso_section(d: &mut Doc, iso: &crate::iso9283::Iso9283Summary) {
    let n = iso.poses.first().map_or(0, |r| r.readings);
    d.p(&format!(
        "ISO 9283 pose test {}: {} poses (P1 the centre, P2..P5 on the diagonals of the validated region at 80 % of \
         its radius), each read {n} times in cycles approached from alternating sides, commanded with the {} \
         parameters. AP: the mean of a pose's readings minus its command (position um, orientation arcsec), +- its \
         tracker share (one reading carries {:.1} um per axis and {:.1} arcsec; the mean of n readings \
         sigma / sqrt(n), stated as the radial RMS sqrt(2) sigma / sqrt(n); the true AP lies within 3 x it). RP: l_bar + 3 S_l of the readings about their side's barycentre (um) and 3 S_theta \
         (arcsec), as read; the stage's own RP has the tracker's share ({:.1} um, {:.1} arcsec of RP) taken out, \
         '<' its 95 % upper bound (chi-square) where the tracker hides it. Reversal: the barycentre from below minus \
         from above. The 'all' row holds the worst pose, the stage's RP too.",
        iso.plan,
        iso.poses.len(),
        iso.commanded_with,
        iso.reading_sigma_um,
        iso.reading_sigma_arcsec,
        iso.overall.rp_tracker_um,
        iso.overall.rp_tracker_arcsec
    ));
    let row = |r: &crate::iso9283::IsoRow| {
        vec![
            r.label.clone(),
            if r.label == "all" { "-".into() } else { format!("{:.2}", r.target_x_mm) },
            if r.label == "all" { "-".into() } else { format!("{:.2}", r.target_y_mm) },
            r.readings.to_string(),
            with_u(r.ap_um, r.ap_tracker_um),
            with_u(r.ap_arcsec, r.ap_tracker_arcsec),
            format!("{:.1}", r.rp_um),
            r.stage_rp_text(),
            format!("{:.1}", r.rp_arcsec),
            r.stage_rp_arcsec_text(),
            r.reversal_um.map_or("-".into(), |v| format!("{v:.1}")),
            r.reversal_arcsec.map_or("-".into(), |v| format!("{v:.1}")),
        ]
    };
    let mut rows: Vec<Vec<String>> = iso.poses.iter().map(row).collect();
    rows.push(row(&iso.overall));
    d.table(
        &[
            "ISO 9283",
            "x mm",
            "y mm",
            "readings",
            "AP um",
            "AP arcsec",
            "RP um",
            "RP stage um",
            "RP arcsec",
            "RP stage arcsec",
            "reversal um",
            "reversal arcsec",
        ],
        &rows,
    );
}

/// The world frame as built (docs/model.md#frames) and how far the assistant points lie off its plane:
/// the z spread says how flat the set-up is.
fn world_frame_text(s: &Session) -> String {
    let mean = |label: &str| {
        let v: Vec<[f64; 3]> = s
            .captures
            .assist_points
            .iter()
            .filter(|c| c.point.label == label)
            .map(|c| [c.point.x_mm, c.point.y_mm, c.point.z_mm])
            .collect();
        (!v.is_empty())
            .then(|| std::array::from_fn::<f64, 3, _>(|k| v.iter().map(|p| p[k]).sum::<f64>() / v.len() as f64))
    };
    let def = "World frame: origin at W_cso, x axis toward W_csx, y axis toward W_csy made orthogonal to x \
               (Gram-Schmidt), z = x cross y; built from the mean over rounds of each W point. Every point is \
               expressed in it and its x, y are used.";
    let (Some(o), Some(x), Some(y)) = (mean("W_cso"), mean("W_csx"), mean("W_csy")) else {
        return format!(
            "{def} This session has no W points: coordinates are taken as exported (already in the world frame)."
        );
    };
    let Ok(f) = crate::measure::world_frame::WorldFrame::from_points(o, x, y) else {
        return format!("{def} The W points of this session do not span a frame.");
    };
    let z: Vec<f64> = s
        .captures
        .assist_points
        .iter()
        .map(|c| f.to_world([c.point.x_mm, c.point.y_mm, c.point.z_mm])[2] * 1e3)
        .collect();
    let rms = (z.iter().map(|v| v * v).sum::<f64>() / z.len().max(1) as f64).sqrt();
    let (lo, hi) = z.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(*v), b.max(*v)));
    format!(
        "{def} Out-of-plane z of the {} assistant readings in this frame: RMS {rms:.1} um, from {} to {} um \
         (how flat the set-up is; the model is planar).",
        z.len(),
        super::figures::tick_text(lo, 1),
        super::figures::tick_text(hi, 1)
    )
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

fn stage_section(d: &mut Doc, s: &Session) {
    d.h(2, "Stage");
    d.p(&format!(
        "{} (operating orientation theta0 {} deg). Nominal parameters are the stage as designed.",
        if s.stage.name.is_empty() { "unnamed stage" } else { &s.stage.name },
        s.stage.theta0_deg
    ));
}

fn bench_section(d: &mut Doc, s: &Session) {
    d.h(2, "Bench and tracker");
    let bench = match &s.bench {
        Bench::Simulated { scenario, seed, stage } => {
            format!("simulated stage, scenario {scenario}, seed {seed}, {}", stage_words(stage.as_ref()))
        }
        Bench::Manual => "numbers typed in by the operator".into(),
        Bench::TrackerFile { path, .. } => format!("tracker export file {path}"),
        Bench::Imported { files } => format!("imported files {}", files.join(", ")),
        Bench::Galil { address, revision, tracker_file, emscon, .. } => format!(
            "Galil controller at {address} ({revision}){}{}",
            tracker_file.as_ref().map_or(String::new(), |t| format!(", tracker export file {t}")),
            emscon.as_ref().map_or(String::new(), |t| format!(", tracker on emScon {t}"))
        ),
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
}

fn assist_section(d: &mut Doc, s: &Session, nominal: &Params) {
    d.h(2, "Assistant points");
    d.p(&world_frame_text(s));
    let rows = assist_point_rows(s);
    if rows.is_empty() {
        d.p("No assistant points captured.");
    } else {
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
            d.table(&["param", "value", "minus nominal", "sigma", "unit"], &param_rows(&a.params, nominal));
        }
        None => d.p("No parameters derived from the assistant points yet."),
    }
}

/// One row per assistant point label: readings, mean x and y, and the largest standard
/// deviation of a coordinate over repeats (um).
fn assist_point_rows(s: &Session) -> Vec<Vec<String>> {
    let mut by_label: BTreeMap<&str, Vec<[f64; 3]>> = BTreeMap::new();
    for c in &s.captures.assist_points {
        by_label.entry(c.point.label.as_str()).or_default().push([c.point.x_mm, c.point.y_mm, c.point.z_mm]);
    }
    by_label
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
        .collect()
}

fn plan_section(d: &mut Doc, s: &Session, grid: &[GridObservation], obs_problem: Option<&str>) {
    d.h(2, "The plan");
    if s.captures.grid.is_empty() {
        d.p("No grid moves captured.");
    } else {
        let thetas: Vec<String> =
            orientations(grid).iter().map(|t| format!("{:.2}", t.to_degrees())).collect::<Vec<_>>();
        let radius = grid.iter().map(|o| o.target.x.hypot(o.target.y)).fold(0.0f64, f64::max);
        d.list(&[
            format!("{} grid moves captured, {} usable", s.captures.grid.len(), grid.len()),
            format!("orientations (deg): {}", thetas.join(", ")),
            format!("largest target radius: {radius:.2} mm"),
        ]);
    }
    if let Some(p) = obs_problem {
        d.p(p);
    }
}

fn identification_section(d: &mut Doc, s: &Session, nominal: &Params) {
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
            d.table(&["param", "value", "minus nominal", "sigma", "unit"], &param_rows(&id.params, nominal));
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
}

fn before_after_section(d: &mut Doc, s: &Session) {
    d.h(2, "Before and after");
    let Some(v) = &s.results.validation else {
        d.p("No validation statistics yet.");
        return;
    };
    match &v.measured_after {
        Some(after) => {
            d.p(&format!(
                "Validation on {} poses commanded with the calibrated parameters. Before: the uncalibrated \
                 stage at these poses (measured - FK(nominal, q)). Measured after: measured - target, what \
                 the bench sees of the calibrated stage.",
                v.moves
            ));
            d.table(&["statistic", "before", "measured after", "unit"], &stats_rows(&v.before, after));
        }
        None => d.p(&format!(
            "Validation on {} poses commanded with the {} parameters: no measured after (drive the moves \
             with the calibrated parameters).",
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
            "Plan floor (the predicted after at these poses and the tracker floor together): RMS |dp| \
             {pred:.1} um and dtheta {pred_t:.1} arcsec; {what} {:.1} um, {:.1} arcsec.",
            shown.rms_dp_um, shown.rms_dtheta_arcsec
        ));
    }
    d.list(&v.skipped);
}

fn iso_figure_section(
    d: &mut Doc,
    figures: &mut Vec<ReportFigure>,
    s: &Session,
    iso: &crate::iso9283::Iso9283Summary,
) -> Result<(), FigureError> {
    d.h(2, "ISO 9283");
    iso_section(d, iso);
    let readings = observations(s).map(|o| o.iso).unwrap_or_default();
    let clouds = crate::iso9283::clouds(&readings);
    if !clouds.is_empty() {
        let title = format!("ISO 9283 {}: each pose's readings around its command (um)", iso.plan);
        let f = fig("iso9283_clouds", &title, &Figure::Clouds { clouds: &clouds, title: title.clone() })?;
        d.figure(&f);
        figures.push(f);
    }
    Ok(())
}

fn maps_section(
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

/// The self-contained HTML page around the document's body.
fn html_page(name: &str, body: &str) -> String {
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title>\n<style>\
         body{{font-family:sans-serif;max-width:1060px;margin:2em auto;padding:0 1em;color:#222}}\
         table{{border-collapse:collapse;margin:0.5em 0}}td,th{{border:1px solid #bbb;padding:2px 8px;text-align:right}}\
         th{{background:#eee}}.card{{border:2px solid #444;border-radius:6px;padding:0 1em 0.5em;margin:1em 0;background:#f8f8f4}}figure{{margin:1em 0}}figure svg{{max-width:100%;height:auto}}</style></head>\n<body>\n{}</body></html>\n",
        esc(&format!("Calibration report: {name}")),
        body
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::campaign_session::from_campaign;
    use crate::session::Timestamp;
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

    fn shipped(name: &str) -> Session {
        crate::session::read_session(std::path::Path::new(&format!("{}/sessions/{name}", env!("CARGO_MANIFEST_DIR"))))
            .unwrap()
    }

    #[test]
    fn the_summary_card_comes_first_with_position_orientation_floor_and_action() {
        let s = shipped("fig4-seed1.ron");
        let r = build(&s, "fig4-seed1.ron").unwrap();
        let md = &r.markdown;
        let card = md.find("## Summary").expect("a summary card");
        assert!(card < md.find("## Stage").unwrap(), "the card is not first");
        let card_text = &md[card..md.find("## Stage").unwrap()];
        let v = s.results.validation.as_ref().unwrap();
        let after = v.measured_after.as_ref().unwrap();
        for needle in [
            "measured after".to_string(),
            "model residual".into(),
            "noise floor".into(),
            "Action:".into(),
            format!("{:.1} um", after.rms_dp_um),
            format!("{:.1} arcsec", after.rms_dtheta_arcsec),
            r.verdict.clone(),
        ] {
            assert!(card_text.contains(&needle), "card lacks {needle}:\n{card_text}");
        }
        assert!(r.html.find("class=\"card\"").unwrap() < r.html.find("<h2>Stage</h2>").unwrap());
    }

    #[test]
    fn figures_in_um_on_a_shared_scale_without_minus_zero_and_the_frame_stated() {
        let s = shipped("fig4-seed1.ron");
        let r = build(&s, "fig4-seed1.ron").unwrap();
        assert!(r.markdown.contains("World frame: origin at W_cso"));
        assert!(r.markdown.contains("Out-of-plane z of the"), "z spread not stated");
        let val = r.figures.iter().find(|f| f.stem == "validation").unwrap();
        assert!(val.caption.contains("calibrated stage"), "{}", val.caption);
        let grid = r.figures.iter().find(|f| f.stem == "grid").unwrap();
        // One colour scale: the legend tick labels of the two maps are the same.
        let ticks = |svg: &str| -> Vec<String> {
            svg.split(">\n").filter_map(|t| t.split_once("\n<").map(|(a, _)| a.to_string())).collect()
        };
        let (tg, tv) = (ticks(&grid.svg), ticks(&val.svg));
        let legend = |t: &[String]| -> Vec<String> {
            t.iter()
                .filter(|x| x.parse::<f64>().is_ok())
                .cloned()
                .collect::<std::collections::BTreeSet<_>>()
                .into_iter()
                .collect()
        };
        let (lg, lv) = (legend(&tg), legend(&tv));
        assert_eq!(lg, lv, "grid and validation figures are not on one scale");
        for f in &r.figures {
            for t in ticks(&f.svg) {
                assert!(
                    !(t.starts_with("-0") && t.trim_start_matches('-').chars().all(|c| c == '0' || c == '.')),
                    "{} has tick {t}",
                    f.stem
                );
            }
            assert!(!f.svg.contains("(mm)\n<") || f.svg.contains("x (mm)"), "{}: an error in mm", f.stem);
            assert!(!ticks(&f.svg).iter().any(|t| t == "dx (mm)" || t == "dθ (deg)"), "{}: not in um/arcsec", f.stem);
        }
    }
}
