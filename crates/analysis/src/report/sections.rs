//! The report's text sections: stage, bench, assistant, plan, identification, before/after, ISO 9283.

use super::super::maps::orientations;
use super::doc::Doc;
use super::summary::{stage_words, with_u};
use crate::measure::GridObservation;
use crate::model::{N_PARAMS, PER_CHAIN, ParamKind, Params, param_label};
use crate::session::schema::{ErrorSummary, ParamTable};
use crate::session::{Bench, Session};
use std::collections::BTreeMap;

pub(super) fn param_rows(t: &ParamTable, nominal: &Params) -> Vec<Vec<String>> {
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

pub(super) fn stats_rows(before: &ErrorSummary, after: &ErrorSummary) -> Vec<Vec<String>> {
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

/// The ISO 9283 table (per pose and overall) and what its columns are.
pub(super) fn iso_section(d: &mut Doc, iso: &super::super::iso9283::Iso9283Summary) {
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
    let row = |r: &super::super::iso9283::IsoRow| {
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
pub(super) fn world_frame_text(s: &Session) -> String {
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
        super::super::figures::tick_text(lo, 1),
        super::super::figures::tick_text(hi, 1)
    )
}

pub(super) fn stage_section(d: &mut Doc, s: &Session) {
    d.h(2, "Stage");
    d.p(&format!(
        "{} (operating orientation theta0 {} deg). Nominal parameters are the stage as designed.",
        if s.stage.name.is_empty() { "unnamed stage" } else { &s.stage.name },
        s.stage.theta0_deg
    ));
}

pub(super) fn bench_section(d: &mut Doc, s: &Session) {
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

pub(super) fn assist_section(d: &mut Doc, s: &Session, nominal: &Params) {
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
pub(super) fn assist_point_rows(s: &Session) -> Vec<Vec<String>> {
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

pub(super) fn plan_section(d: &mut Doc, s: &Session, grid: &[GridObservation], obs_problem: Option<&str>) {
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

pub(super) fn identification_section(d: &mut Doc, s: &Session, nominal: &Params) {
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

pub(super) fn before_after_section(d: &mut Doc, s: &Session) {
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
