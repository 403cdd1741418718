//! Plain-text reports of an identification, its identifiability and a validation (what
//! `prrcal calibrate` prints; the TUI and the session report can show the same text).

use super::identifiability::{DirectionKind, Identifiability};
use super::identification::Identification;
use super::method::Method;
use super::validation::{ErrorStats, Validation};
use crate::model::{N_PARAMS, PER_CHAIN, ParamKind, Params, param_label};
use std::fmt::Write;

fn stats_line(name: &str, s: &ErrorStats) -> String {
    format!(
        "{name:<22} n {:>4} | dx mean {:>8.2} rms {:>8.2} max {:>8.2} | dy mean {:>8.2} rms {:>8.2} max {:>8.2} | |dp| mean {:>8.2} rms {:>8.2} max {:>8.2} um | dtheta rms {:>8.1} max {:>8.1} arcsec",
        s.n,
        s.dx.mean,
        s.dx.rms,
        s.dx.max,
        s.dy.mean,
        s.dy.rms,
        s.dy.max,
        s.dp.mean,
        s.dp.rms,
        s.dp.max,
        s.dtheta.rms,
        s.dtheta.max
    )
}

/// The 21 parameters: nominal, identified, change and sigma in display units, and where
/// each came from (fitted, or held and why).
fn params_table(s: &mut String, id: &Identification, nominal: &Params) {
    let _ = writeln!(s, "parameters in the guide gauge (A_i on guide intersections; beta as fitted):");
    let _ = writeln!(
        s,
        "  {:<8} {:>16} {:>16} {:>12} {:>12} {:>5}  source",
        "param", "nominal", "identified", "change", "sigma", "unit"
    );
    let (v, v0) = (id.params.to_vector(), nominal.to_vector());
    for j in 0..N_PARAMS {
        let kind = ParamKind::ALL[j % PER_CHAIN];
        let sd = id.covariance.as_ref().map(|c| c[(j, j)].max(0.0).sqrt());
        let sd = sd.map(|x| format!("{:.6}", kind.to_display(x))).unwrap_or_else(|| "-".into());
        let source = id
            .held
            .iter()
            .find(|h| h.index == j)
            .map(|h| h.why.split(':').next().unwrap_or("held").to_string())
            .unwrap_or_else(|| "fitted".into());
        let _ = writeln!(
            s,
            "  {:<8} {:>16.6} {:>16.6} {:>12.6} {:>12} {:>5}  {}",
            param_label(j),
            kind.to_display(v0[j]),
            kind.to_display(v[j]),
            kind.to_display(v[j] - v0[j]),
            sd,
            kind.display_unit(),
            source
        );
    }
}

/// The identification: method, parameters (nominal, identified, change, sigma), what was
/// held and why, solver, residuals before/after, predicted error, notes.
pub fn identification_text(id: &Identification, nominal: &Params) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "identification: {} ({})", id.method, id.method.description());
    if id.method == Method::PaperReplace {
        let _ = writeln!(s, "*** labelled reproduction of the paper's procedure: not a recommended calibration ***");
    }
    let _ = writeln!(
        s,
        "solver: {} iteration(s), {}{}",
        id.solver.iterations,
        if id.solver.converged { "converged" } else { "NOT converged" },
        format_args!(" ({})", id.solver.stop)
    );
    params_table(&mut s, id, nominal);
    if !id.held.is_empty() {
        let _ = writeln!(s, "held parameters:");
        for h in &id.held {
            let _ = writeln!(s, "  {}: {}", h.label(), h.why);
        }
    }
    if let Some(d) = &id.decoupled {
        let _ = writeln!(s, "Eq. 14 per chain (relative rank tolerance {:.0e}):", d.rank_tol);
        for c in &d.chains {
            let sv: Vec<String> = c.singular_values.iter().map(|x| format!("{x:.3e}")).collect();
            let _ = writeln!(s, "  chain {}: rank {} of 7, singular values {}", c.chain, c.rank, sv.join(" "));
        }
    }
    let _ = writeln!(s, "{}", id.platform_axis.describe());
    let r = &id.residuals;
    let _ = writeln!(
        s,
        "grid model residuals (measured - FK(params, q); not an accuracy figure), chi^2 per dof {:.3} ({} dof):",
        r.chi2_per_dof, r.dof
    );
    let _ = writeln!(s, "  {}", stats_line("nominal model", &r.before_stats));
    let _ = writeln!(s, "  {}", stats_line("identified model", &r.after_stats));
    if !id.predicted.is_empty() {
        let _ = writeln!(
            s,
            "predicted after: the calibrated stage's true error from the fit's covariance propagated through J (no \
             tracker noise; position and orientation):"
        );
        for p in &id.predicted {
            let _ = writeln!(
                s,
                "  {:<24} |dp| rms {:>8.2} um, max {:>8.2} um, dtheta rms {:>7.1} arcsec ({} poses)",
                p.region, p.figure.rms_um, p.figure.max_um, p.figure.rms_arcsec, p.poses
            );
        }
    }
    for k in &id.skipped {
        let _ = writeln!(s, "left out: {k}");
    }
    for n in &id.notes {
        let _ = writeln!(s, "note: {n}");
    }
    s
}

/// The identifiability report.
pub fn identifiability_text(r: &Identifiability) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "identifiability ({}):", r.what);
    let _ = writeln!(
        s,
        "  numerical rank {} of {} (relative tolerance {:.0e}), condition number {:.3e}",
        r.rank, r.n_params, r.rank_tol, r.condition
    );
    let sv: Vec<String> = r.singular_values.iter().map(|x| format!("{x:.2e}")).collect();
    let _ = writeln!(s, "  relative singular values: {}", sv.join(" "));
    let unobs: Vec<_> = r.directions.iter().filter(|d| d.kind == DirectionKind::Unobservable).collect();
    let weak: Vec<_> = r.directions.iter().filter(|d| d.kind == DirectionKind::Weak).collect();
    if unobs.is_empty() {
        let _ = writeln!(s, "  no unobservable direction");
    } else {
        let _ = writeln!(s, "  unobservable ({}):", unobs.len());
        for d in unobs {
            let _ = writeln!(s, "    - {}", d.text);
        }
    }
    if !weak.is_empty() {
        let _ = writeln!(s, "  weak ({}):", weak.len());
        for d in weak {
            let _ = writeln!(s, "    - {}", d.text);
        }
    }
    if r.implausible.is_empty() {
        let _ = writeln!(s, "  no physically implausible value");
    } else {
        let _ = writeln!(s, "  PHYSICALLY IMPLAUSIBLE VALUES:");
        for f in &r.implausible {
            let _ = writeln!(s, "    - {}", f.text);
        }
    }
    s
}

/// The validation report: measured after (calibrated moves only) and model residual,
/// named as such.
pub fn validation_text(v: &Validation) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "validation ({} poses; {}):", v.model_residual.n, v.commanded_with.describe());
    let _ = writeln!(s, "  {}", stats_line("before (uncalibrated)", &v.before));
    match v.measured_after() {
        Some(after) => {
            let _ = writeln!(s, "  {}", stats_line("measured after", after));
        }
        None => {
            let _ = writeln!(s, "  measured after: none (the moves were not commanded with the calibrated parameters)");
        }
    }
    let _ = writeln!(s, "  {}", stats_line("model residual", &v.model_residual));
    let shown = v.measured_after().map(|a| ("measured after", a)).unwrap_or(("model residual", &v.model_residual));
    match (v.predicted_dp_rms_um, v.predicted_dtheta_rms_arcsec) {
        (Some(p), Some(pt)) => {
            let _ = writeln!(
                s,
                "  {}: |dp| rms {:.2} um, plan floor {:.2} um (tracker floor {:.2} um); dtheta rms {:.1} arcsec, plan floor {:.1} arcsec",
                shown.0, shown.1.dp.rms, p, v.noise_dp_rms_um, shown.1.dtheta.rms, pt
            );
        }
        _ => {
            let _ = writeln!(s, "  no prediction: the method gives no covariance");
        }
    }
    for k in &v.skipped {
        let _ = writeln!(s, "  left out: {k}");
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::testdata::Campaign;
    use crate::identify::{IdentifyInput, identify, validate};

    #[test]
    fn reports_name_what_matters() {
        let mut c = Campaign::new(31, 0.01, 0.01);
        let obs = c.grid_obs();
        let assist = c.assist();
        let p = Params::nominal();
        let input = IdentifyInput::new(p, &obs, Some(&assist), c.sigma);
        let id = identify(&input, Method::PaperReplace).unwrap();
        let t = identification_text(&id, &p);
        assert!(t.contains("labelled reproduction") && t.contains("REPRODUCTION") && t.contains("alpha_1"), "{t}");
        assert!(t.contains("chain 1: rank 4 of 7"), "{t}");
        let id = identify(&input, Method::Nonlinear).unwrap();
        let t = identifiability_text(&id.identifiability);
        assert!(t.contains("numerical rank 12 of 21") && t.contains("d0_1 and A_1 along guide X"), "{t}");
        let val = c.observe_commanded(&id.params, &crate::identify::testdata::grid_plan(&[61.0]));
        let v = validate(&id.params, id.covariance.as_ref(), &p, &val, &c.sigma).unwrap();
        let t = validation_text(&v);
        assert!(
            t.contains("validation (49 poses; moves commanded with the calibrated")
                && t.contains("plan floor")
                && t.contains("tracker floor"),
            "{t}"
        );
        assert!(t.contains("measured after") && t.contains("model residual") && t.contains("arcsec"), "{t}");
        let t = validation_text(
            &validate(&id.params, None, &p, &c.observe(&val.iter().map(|o| o.target).collect::<Vec<_>>()), &c.sigma)
                .unwrap(),
        );
        assert!(t.contains("NOMINAL") && t.contains("measured after: none"), "{t}");
        let t = identification_text(&id, &p);
        assert!(t.contains("platform axis angle phi") && t.contains("model residuals"), "{t}");
    }
}
