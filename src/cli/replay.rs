//! `prrcal replay SESSION.ron [--method NAME] [--check] [--update] [--export PARAMS.csv|.ron]`:
//! every derived result recomputed from the session's raw captures. `--check` compares them
//! with the stored results at the tolerances of `session::replay::abs_tolerance` and exits
//! 1 listing each difference; `--update` stores the recomputed results in the session.

use super::args::MethodArg;
use super::error::BadInput;
use anyhow::{Context, Result};
use clap::Args;
use prrcal::analysis::provenance::params_about;
use prrcal::export::params_file::save_params_about;
use prrcal::files::exact;
use prrcal::identify::Method;
use prrcal::iso9283::Iso9283Summary;
use prrcal::session::derive::{Recomputed, recompute};
use prrcal::session::replay::{REL_TOL, compare};
use prrcal::session::schema::{ErrorSummary, IdentificationSummary, ParamTable, Results, ValidationSummary};
use prrcal::session::{Session, Store, read_session};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// Session file
    pub session: PathBuf,
    /// Identification method instead of the session's choice
    #[arg(long, value_parser = MethodArg::parser())]
    pub method: Option<Method>,
    /// Compare with the stored results; exit 1 listing each difference
    #[arg(long)]
    pub check: bool,
    /// Store the recomputed results in the session file (atomically; previous version kept as .bak)
    #[arg(long, conflicts_with = "check")]
    pub update: bool,
    /// Write the chosen parameters (.csv or .ron)
    #[arg(long)]
    pub export: Option<PathBuf>,
}

/// Recompute a session's results, for `replay`, `import` and `simulate --session`.
pub fn recompute_session(s: &Session, method: Option<Method>, path: &Path) -> Result<Recomputed> {
    recompute(s, method)
        .with_context(|| format!("replaying {}", path.display()))
        .map_err(|e| BadInput(prrcal::files::chain_text(&e)).into())
}

pub fn run(a: &ReplayArgs) -> Result<()> {
    // A check file is judged again from its own captures.
    // (Only a regular file is read here: a FIFO or a folder is refused below, never waited on.)
    if a.session.is_file()
        && let Ok(text) = std::fs::read_to_string(&a.session)
        && prrcal::check::schema::is_check_text(&text)
    {
        return super::check_replay::replay(&a.session, &text, a.check);
    }
    // The error names the file (and line, field or byte) itself.
    let session = read_session(&a.session)?;
    let r = recompute_session(&session, a.method, &a.session)?;
    print!("{}", report(&a.session, &session, &r));
    if let Some(path) = &a.export {
        export(a, &session, &r, path)?;
    }
    if a.update {
        // Not behind the back of a workbench that has the session open.
        let _lock = prrcal::session::SessionLock::acquire(&a.session)?;
        let (mut store, mut s) = Store::open(&a.session)?;
        s.results = r.results.clone();
        store.save(&s)?;
        println!("stored the recomputed results in {}", a.session.display());
    }
    if a.check {
        check(a, &session, &r)?;
    }
    Ok(())
}

/// The chosen parameters to a parameter file that says what it is, from the session with
/// the results just recomputed.
fn export(a: &ReplayArgs, session: &Session, r: &Recomputed, path: &Path) -> Result<()> {
    let p = r
        .chosen
        .ok_or_else(|| BadInput(format!("--export: no identification to export ({})", r.results.notes.join("; "))))?;
    let name = format!("{} ({})", a.session.display(), r.method);
    // The file says what it is, from the session with the results just recomputed.
    let recomputed = Session { results: r.results.clone(), ..session.clone() };
    let date = prrcal::session::Timestamp::now().to_string();
    let about = params_about(&recomputed, &a.session.display().to_string(), &date);
    save_params_about(path, &name, &p, about.as_ref()).with_context(|| format!("exporting to {}", path.display()))?;
    println!("exported the chosen parameters to {}", path.display());
    Ok(())
}

/// `--check`: the stored results are the recomputed ones, and every paired reading is its
/// own stop's.
fn check(a: &ReplayArgs, session: &Session, r: &Recomputed) -> Result<()> {
    if session.results.pending {
        // Saved by the workbench between a capture and its recomputation: nothing stored
        // to compare, and nothing else may be stored beside the mark.
        let diffs = compare(&session.results, &Results::pending());
        if diffs.is_empty() {
            println!(
                "check: the stored results are marked pending (saved before they were recomputed): nothing to \
                 compare; `prrcal replay {} --update` stores the recomputed ones",
                a.session.display()
            );
            return Ok(());
        }
        anyhow::bail!(
            "check: {} is marked `pending: true` but stores results: {}",
            a.session.display(),
            diffs.iter().map(|d| d.field.clone()).collect::<Vec<_>>().join(", ")
        );
    }
    // Every reading paired from a tracker's file: provably its own stop's.
    if let Some(c) = prrcal::session::pairing_check::check_pairing(session, &a.session) {
        if !c.problems.is_empty() {
            anyhow::bail!(
                "check: the pairing of {} of its {} paired captures does not hold:\n  {}",
                a.session.display(),
                c.captures,
                c.problems.join("\n  ")
            );
        }
        println!(
            "check: the {} paired captures are their own stops' readings: every point within {:.1} um of where \
             its stop puts it, {:.1} um or more from every other stop's",
            c.captures, c.worst_off_um, c.least_other_um
        );
    }
    let diffs = compare(&session.results, &r.results);
    if diffs.is_empty() {
        println!(
            "check: the stored results match the recomputed ones (tolerances: 1e-9 mm and deg, 1e-6 um and \
             arcsec, relative {REL_TOL:e})"
        );
    } else {
        let list: Vec<String> = diffs.iter().map(|d| format!("  {d}")).collect();
        anyhow::bail!(
            "check: {} difference(s) between the stored and the recomputed results of {}:\n{}\n(if the \
             numerics changed on purpose, store the new results with `prrcal replay {} --update`)",
            diffs.len(),
            a.session.display(),
            list.join("\n"),
            a.session.display()
        );
    }
    Ok(())
}

fn opt(v: Option<f64>, decimals: usize) -> String {
    v.map(|x| format!("{x:.decimals$}")).unwrap_or_else(|| "-".into())
}

fn params_table(out: &mut String, t: &ParamTable) {
    let _ = writeln!(
        out,
        "  {:<6} {:>14} {:>10}  {:>14} {:>10}  {:>14} {:>10}",
        "", "chain 1", "sd", "chain 2", "sd", "chain 3", "sd"
    );
    let names = ["alpha_deg", "d0_mm", "beta_deg", "l3_mm", "xa_mm", "ya_mm", "l2_mm"];
    for (k, name) in names.iter().enumerate() {
        let _ = write!(out, "  {name:<9}");
        for c in 0..3 {
            let ch = &t.chains[c];
            let v = [ch.alpha_deg, ch.d0_mm, ch.beta_deg, ch.l3_mm, ch.xa_mm, ch.ya_mm, ch.l2_mm][k];
            let _ = write!(out, " {v:>14.6} {:>10}", opt(t.sigma[c].values()[k], 6));
        }
        out.push('\n');
    }
}

fn stats_line(label: &str, s: &ErrorSummary) -> String {
    format!(
        "  {label:<8} rms dx {:.3} dy {:.3} |dp| {:.3} um (max {:.3}), dtheta rms {:.2} arcsec (max {:.2}), {} moves\n",
        s.rms_dx_um, s.rms_dy_um, s.rms_dp_um, s.max_dp_um, s.rms_dtheta_arcsec, s.max_dtheta_arcsec, s.moves
    )
}

/// The replay report: deterministic text (same session, same bytes).
pub fn report(path: &Path, s: &Session, r: &Recomputed) -> String {
    let c = &s.captures;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "session {}: schema {}, {} captures ({} assistant points, {} joint rounds, {} angle rounds, {} grid, {} validation, {} withdrawn)",
        path.display(),
        s.version,
        s.capture_count(),
        c.assist_points.len(),
        c.assist_joints.len(),
        c.assist_angles.len(),
        c.grid.len(),
        c.validation.len(),
        c.withdrawn.len()
    );
    let res: &Results = &r.results;
    if let Some(a) = &res.assist {
        let _ = writeln!(out, "assistant parameters (sd: None = not determined by the points):");
        params_table(&mut out, &a.params);
        for w in &a.warnings {
            let _ = writeln!(out, "  warning: {w}");
        }
    }
    if !res.angle_rounds.is_empty() {
        let _ = writeln!(out, "directly measured angles over rounds:");
        for a in &res.angle_rounds {
            let _ = writeln!(
                out,
                "  {:<16} mean {:.4} deg, sd {:.4}, sem {:.4} ({} rounds)",
                a.name, a.mean_deg, a.sd_deg, a.sem_deg, a.rounds
            );
        }
    }
    if let Some(id) = &res.identification {
        identification_text(&mut out, id);
    }
    if let Some(i) = &res.identifiability {
        let _ = writeln!(out, "identifiability: rank {} of {}, condition {:.3e}", i.rank, i.unknowns, i.condition);
        for w in i.weak.iter().chain(&i.implausible) {
            let _ = writeln!(out, "  {w}");
        }
    }
    if let Some(v) = &res.validation {
        validation_text(&mut out, v);
    }
    if let Some(iso) = &res.iso9283 {
        iso_text(&mut out, iso, c.iso9283.len());
    }
    for n in &res.notes {
        let _ = writeln!(out, "note: {n}");
    }
    // The verdict on the recomputed results, as the workbench and the report word it.
    let judged = Session { results: res.clone(), ..s.clone() };
    let _ = writeln!(out, "verdict: {}", prrcal::analysis::report::verdict(&judged).1);
    out
}

/// The identification: its parameters, the grid's figures before and as model residual, the
/// predicted error over each region, what was held and noted.
fn identification_text(out: &mut String, id: &IdentificationSummary) {
    let _ = writeln!(out, "identification `{}` on {} poses, chi2/dof {}:", id.method, id.poses, exact(id.chi2_per_dof));
    params_table(out, &id.params);
    // The grid's figures: the uncalibrated stage, and the model residual (never "after").
    *out += &stats_line("before", &id.residuals_before);
    *out += &stats_line("model residual", &id.residuals_after);
    for p in &id.predicted {
        let _ = writeln!(
            out,
            "  predicted after over {} ({} poses): |dp| rms {:.3} um, max {:.3} um, dtheta rms {:.2} arcsec",
            p.region, p.poses, p.rms_dp_um, p.max_dp_um, p.rms_dtheta_arcsec
        );
    }
    for h in &id.held {
        let _ = writeln!(out, "  held: {h}");
    }
    for n in &id.notes {
        let _ = writeln!(out, "  note: {n}");
    }
}

/// The validation set: before, measured after (when commanded with the calibration) and
/// the model residual.
fn validation_text(out: &mut String, v: &ValidationSummary) {
    let _ = writeln!(
        out,
        "validation on {} moves commanded with the {} parameters (plan floor |dp| rms {} um, dtheta rms {} arcsec):",
        v.moves,
        v.commanded_with,
        opt(v.predicted_dp_rms_um, 3),
        opt(v.predicted_dtheta_rms_arcsec, 1)
    );
    *out += &stats_line("before (uncalibrated)", &v.before);
    match &v.measured_after {
        Some(a) => *out += &stats_line("measured after", a),
        None => *out += "  measured after: none (moves not commanded with the calibrated parameters)\n",
    }
    *out += &stats_line("model residual", &v.model_residual);
}

/// The ISO 9283 test: each pose's and the overall AP, RP, reversal and drift.
fn iso_text(out: &mut String, iso: &Iso9283Summary, stops: usize) {
    let _ = writeln!(
        out,
        "ISO 9283 {} ({} ISO stops, commanded with the {} parameters; one reading {:.2} um per axis, {:.1} arcsec):",
        iso.plan, stops, iso.commanded_with, iso.reading_sigma_um, iso.reading_sigma_arcsec
    );
    for r in iso.poses.iter().chain(std::iter::once(&iso.overall)) {
        let stage = r.stage_rp_text();
        let _ = writeln!(
            out,
            "  {:<4} AP {:.2} +- {:.2} um, {:.1} +- {:.1} arcsec; RP {:.2} um (stage {stage} um, {} arcsec), {:.1} arcsec; reversal {} um, {} arcsec; drift {} um, {} arcsec",
            r.label,
            r.ap_um,
            r.ap_tracker_um,
            r.ap_arcsec,
            r.ap_tracker_arcsec,
            r.rp_um,
            r.stage_rp_arcsec_text(),
            r.rp_arcsec,
            opt(r.reversal_um, 2),
            opt(r.reversal_arcsec, 1),
            opt(r.drift_um, 2),
            opt(r.drift_arcsec, 1)
        );
    }
}
