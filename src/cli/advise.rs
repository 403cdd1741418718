//! `prrcal advise`: before measuring, what a plan can give. Predicted post-calibration
//! accuracy (first-order covariance propagation of the exact model with the manufacturing
//! tolerance as prior) inside the plan and over the whole reachable workspace, the
//! parameters it leaves unobservable, better plans within reach, D-optimal additions with
//! the gain of each pose, and a Monte Carlo that confirms the prediction.

use super::args::{ImageFormat, params_arg};
use super::error::BadInput;
use super::output::write_figure;
use anyhow::{Context, Result};
use clap::Args;
use prrcal::analysis::advisor::{MethodMonteCarlo, MethodPrediction, Scoring, monte_carlo_methods, predict_methods};
use prrcal::analysis::design::{
    Design, PoseNoise, d_optimal, information, jacobian, monte_carlo, pose_noise, posterior, predicted_dp_um,
    predicted_dtheta_arcsec, tolerance_prior, unobservable, weak_directions,
};
use prrcal::analysis::figures::{DEFAULT_SIZE, Figure, Overlay};
use prrcal::analysis::region::MapArea;
use prrcal::analysis::uncertainty::UncertaintyMap;
use prrcal::identify::Method;
use prrcal::measure::grid_plan::GridPlan;
use prrcal::model::ParamMatrix;
use prrcal::model::workspace::reach_margin_mm;
use prrcal::model::{ErrorJacobian, PER_CHAIN, ParamKind, ParamVector, Params, Pose, THETA0_DEG, param_label};
use prrcal::sim::Scenario;
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct AdviseArgs {
    /// The plan to judge (overridden by --radius/--step/--orientations)
    #[arg(long, value_enum, default_value_t)]
    pub plan: super::args::PlanArg,
    #[command(flatten)]
    pub grid: super::args::OwnGrid,
    /// Tracker precision per coordinate (um)
    #[arg(long, default_value_t = 10.0)]
    pub tracker_um: f64,
    /// Manufacturing tolerance (1 sigma) of alpha and beta (deg): the prior
    #[arg(long, default_value_t = 0.1)]
    pub tolerance_deg: f64,
    /// Manufacturing tolerance (1 sigma) of d0, l3, xa, ya, l2 (mm): the prior
    #[arg(long, default_value_t = 0.1)]
    pub tolerance_mm: f64,
    /// Poses to add by D-optimal selection from the candidates (0: none)
    #[arg(long, default_value_t = 12)]
    pub add: usize,
    /// Simulated calibrations with the plan to confirm the predictions, per method (0: none)
    #[arg(long, default_value_t = 0)]
    pub monte_carlo: usize,
    /// Identification methods to predict for (comma-separated; `none` to skip)
    #[arg(long, value_delimiter = ',', default_value = "decoupled,nonlinear,combined,fused", value_parser = method_or_none)]
    pub methods: Vec<Option<Method>>,
    /// Manufacturing errors of the simulated stage the per-method figures use (fig3, fig4, fig5)
    #[arg(long, default_value = "fig4")]
    pub scenario: String,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Stage parameters (.ron or .csv); default: the paper's stage
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// Also write the map of the predicted uncertainty over the reachable workspace here
    #[arg(long)]
    pub out: Option<PathBuf>,
    #[arg(long, value_enum, default_value_t)]
    pub image: ImageFormat,
    #[command(flatten)]
    pub shortest: super::shortest::ShortestArgs,
}

/// Candidate poses keep this distance from the reach limit (mm).
const CANDIDATE_MARGIN_MM: f64 = 1.0;

/// A method name, or `none` (no per-method figures).
fn method_or_none(s: &str) -> Result<Option<Method>, String> {
    if s == "none" { Ok(None) } else { s.parse().map(Some) }
}

/// What a plan predicts.
struct Prediction {
    targets: usize,
    rejected: usize,
    cov: ParamMatrix,
    inside: (f64, f64),
    workspace: (f64, f64),
    /// RMS dtheta (arcsec) at the targets and over the workspace.
    inside_arcsec: f64,
    workspace_arcsec: f64,
}

fn check_positive(vals: &[(&str, f64)]) -> Result<()> {
    vals.iter().try_for_each(|&(flag, v)| super::args::positive(flag, v).map(drop))
}

fn predict(
    p: &Params,
    plan: &GridPlan,
    noise: &PoseNoise,
    tol: &ParamVector,
    ws: &[ErrorJacobian],
) -> Result<(Prediction, Vec<Pose>)> {
    let report = plan.commands(p);
    let targets: Vec<Pose> = report.accepted.iter().map(|m| m.target).collect();
    if targets.is_empty() {
        return Err(BadInput(format!("none of the plan's {} targets can be commanded", report.rejected.len())).into());
    }
    let f = information(p, &targets, noise)?;
    let cov = posterior(&f, &tolerance_prior(tol)).context("the plan's information matrix")?;
    let inside_js: Vec<ErrorJacobian> = targets.iter().filter_map(|t| jacobian(p, t)).collect();
    Ok((
        Prediction {
            targets: targets.len(),
            rejected: report.rejected.len(),
            inside: predicted_dp_um(&inside_js, &cov),
            workspace: predicted_dp_um(ws, &cov),
            inside_arcsec: predicted_dtheta_arcsec(&inside_js, &cov),
            workspace_arcsec: predicted_dtheta_arcsec(ws, &cov),
            cov,
        },
        targets,
    ))
}

fn describe(plan: &GridPlan) -> String {
    let l = &plan.layers;
    let thetas: Vec<String> = l.iter().map(|x| format!("{}", x.theta_deg)).collect();
    match l.first() {
        Some(f) => format!("radius {} mm, step {} mm, orientations {} deg", f.radius_mm, f.step_mm, thetas.join(", ")),
        None => "empty plan".into(),
    }
}

/// The stage, the measurement and the workspace every prediction of `advise` is judged on.
struct Setting {
    p: Params,
    noise: PoseNoise,
    tol: ParamVector,
    theta0: f64,
    /// The reachable workspace at theta0 (2 mm lattice) and its error Jacobians.
    ws_poses: Vec<Pose>,
    ws: Vec<ErrorJacobian>,
}

pub fn run(a: &AdviseArgs) -> Result<()> {
    check_positive(&[
        ("--tracker-um", a.tracker_um),
        ("--tolerance-deg", a.tolerance_deg),
        ("--tolerance-mm", a.tolerance_mm),
    ])?;
    let p = params_arg(&a.params)?;
    if a.shortest.shortest {
        return run_shortest(a, p);
    }
    let plan = chosen_plan(a)?;
    let s = setting(a, p)?;
    let (base, targets) = predict(&s.p, &plan, &s.noise, &s.tol, &s.ws)?;
    print_prediction(a, &s, &plan, &base);
    print_constraints(&s, &targets, &base)?;
    print_alternatives(&s, &alternatives(&plan));
    if a.add > 0 {
        print_additions(&additions(a, &s, &plan, &targets)?);
    }
    let method_covs = per_method(a, &s, &plan, &targets)?;
    if a.monte_carlo > 0 {
        let mc = monte_carlo(&s.p, &targets, &s.noise, &s.tol, &s.ws, a.monte_carlo.max(100), a.seed)?;
        println!(
            "linearised check, {} trials (seed {}): RMS |dp| {:.2} um over the workspace, first-order prediction \
             {:.2} um ({:+.1} %)",
            mc.trials,
            a.seed,
            mc.rms_dp_um,
            mc.predicted_rms_dp_um,
            100.0 * (mc.rms_dp_um / mc.predicted_rms_dp_um - 1.0)
        );
    }
    if let Some(dir) = &a.out {
        write_maps(a, &s, &plan, &base, &method_covs, dir)?;
    }
    Ok(())
}

/// `--shortest`: the search for the shortest plan, on the stage and tracker of the other figures.
fn run_shortest(a: &AdviseArgs, p: Params) -> Result<()> {
    let scenario = Scenario::from_name(&a.scenario)
        .ok_or_else(|| BadInput(format!("--scenario `{}`; expected fig3, fig4 or fig5", a.scenario)))?;
    let s = setting(a, p)?;
    let ctx = super::shortest::Context { scenario, seed: a.seed, tracker_um: a.tracker_um, tolerance: s.tol };
    super::shortest::run(&a.shortest, &ctx)
}

/// The plan named by --plan, or one of the operator's own from --radius/--step/--orientations.
fn chosen_plan(a: &AdviseArgs) -> Result<GridPlan> {
    a.grid.or(a.plan.grid_plan())
}

fn setting(a: &AdviseArgs, p: Params) -> Result<Setting> {
    let l3 = p.chains.iter().map(|c| c.l3).sum::<f64>() / 3.0;
    let noise = pose_noise(a.tracker_um, l3)?;
    let tol = ParamVector::from_fn(|j, _| {
        if ParamKind::ALL[j % PER_CHAIN].is_angle() { a.tolerance_deg.to_radians() } else { a.tolerance_mm }
    });
    let theta0 = THETA0_DEG.to_radians();
    let ws_region = MapArea::workspace_with_step(theta0, 2.0)?;
    let ws_poses: Vec<Pose> = ws_region.nodes(&p).into_iter().map(|(_, _, q)| q).collect();
    let ws: Vec<ErrorJacobian> = ws_poses.iter().filter_map(|q| jacobian(&p, q)).collect();
    Ok(Setting { p, noise, tol, theta0, ws_poses, ws })
}

fn print_prediction(a: &AdviseArgs, s: &Setting, plan: &GridPlan, base: &Prediction) {
    println!("plan: {} ({} targets commandable, {} rejected)", describe(plan), base.targets, base.rejected);
    println!(
        "tracker {} um per coordinate -> measured pose {:.1} um in x and y, {:.1} arcsec in theta",
        a.tracker_um,
        s.noise.xy_mm * 1000.0,
        s.noise.theta_rad.to_degrees() * 3600.0
    );
    println!(
        "prediction: exact model, first order at the nominal stage, prior = tolerance {} deg / {} mm (1 sigma)",
        a.tolerance_deg, a.tolerance_mm
    );
    println!(
        "{:<44} {:>13} {:>13} {:>17}",
        "predicted error after calibration", "RMS |dp| um", "max |dp| um", "RMS dtheta arcsec"
    );
    println!(
        "{:<44} {:>13.2} {:>13.2} {:>17.1}",
        "  at the plan's targets", base.inside.0, base.inside.1, base.inside_arcsec
    );
    println!(
        "{:<44} {:>13.2} {:>13.2} {:>17.1}",
        format!("  reachable workspace at theta0 ({} nodes)", s.ws.len()),
        base.workspace.0,
        base.workspace.1,
        base.workspace_arcsec
    );
}

/// The parameter directions the plan leaves to the tolerance, and the parameters near it.
fn print_constraints(s: &Setting, targets: &[Pose], base: &Prediction) -> Result<()> {
    let weak = weak_directions(&information(&s.p, targets, &s.noise)?, &s.tol);
    println!(
        "{weak} of 21 parameter directions are constrained less by the plan than by the tolerance (incl. the 3 \
         gauge directions, which no plan sees)"
    );
    let un = unobservable(&base.cov, &s.tol, 0.5);
    if un.is_empty() {
        println!("every parameter is constrained below half its tolerance");
    } else {
        let names: Vec<String> = un.iter().map(|(j, r)| format!("{} ({:.0} %)", param_label(*j), 100.0 * r)).collect();
        println!("left near their tolerance (posterior sd / tolerance > 50 %): {}", names.join(", "));
    }
    println!(
        "structural: d0_i and A_i along guide i are one direction (the gauge fixes it); with one orientation \
         beta_i and l3_i cannot be told from a shift of A_i (docs/model.md#structural-facts)"
    );
    Ok(())
}

/// Plans within reach of `plan`: more orientations, a larger radius, wider orientations.
fn alternatives(plan: &GridPlan) -> Vec<(String, GridPlan)> {
    let f = &plan.layers[0];
    let mut alts: Vec<(String, GridPlan)> = Vec::new();
    if plan.layers.len() == 1 {
        alts.push((
            "+ theta -/+ 3 deg".into(),
            GridPlan::new(f.radius_mm, f.step_mm, &[f.theta_deg, f.theta_deg - 3.0, f.theta_deg + 3.0]),
        ));
    }
    let thetas: Vec<f64> = plan.layers.iter().map(|l| l.theta_deg).collect();
    if f.radius_mm < 15.0 {
        alts.push(("radius 15 mm".into(), GridPlan::new(15.0, f.step_mm, &thetas)));
        if thetas.len() == 1 {
            let t3 = [thetas[0], thetas[0] - 3.0, thetas[0] + 3.0];
            alts.push(("radius 15 mm, theta -/+ 3 deg".into(), GridPlan::new(15.0, f.step_mm, &t3)));
        }
    }
    alts.push(("theta -/+ 6 deg".into(), {
        let mut t = thetas.clone();
        t.extend([thetas[0] - 6.0, thetas[0] + 6.0]);
        GridPlan::new(f.radius_mm, f.step_mm, &t)
    }));
    alts
}

fn print_alternatives(s: &Setting, alts: &[(String, GridPlan)]) {
    println!("better plans within reach:");
    for (name, alt) in alts {
        match predict(&s.p, alt, &s.noise, &s.tol, &s.ws) {
            Ok((pr, _)) => println!(
                "  {:<34} {:>4} targets: RMS {:>6.2} um / {:>5.1} arcsec at targets, {:>6.2} um / {:>5.1} arcsec over the workspace (max {:.2} um)",
                name, pr.targets, pr.inside.0, pr.inside_arcsec, pr.workspace.0, pr.workspace_arcsec, pr.workspace.1
            ),
            Err(e) => println!("  {name:<34} not possible: {e:#}"),
        }
    }
}

/// D-optimal additions to the plan and the candidates they were chosen from.
struct Additions {
    candidates: usize,
    thetas_deg: Vec<f64>,
    design: Design,
}

fn additions(a: &AdviseArgs, s: &Setting, plan: &GridPlan, targets: &[Pose]) -> Result<Additions> {
    // Candidates: a 2.5 mm lattice over the reachable workspace at the plan's orientations
    // and theta0 -/+ 3, -/+ 6 deg, at least CANDIDATE_MARGIN_MM inside the reach limit so
    // that the true stage (parameters off by their tolerance) still reaches them.
    let mut ts: Vec<f64> = plan.layers.iter().map(|l| l.theta_deg).collect();
    ts.extend([-6.0, -3.0, 3.0, 6.0].map(|d| THETA0_DEG + d));
    ts.sort_by(f64::total_cmp);
    ts.dedup_by(|x, y| (*x - *y).abs() < 1e-9);
    let mut cands = Vec::new();
    for t in &ts {
        let r = MapArea::workspace_with_step(t.to_radians(), 2.5)?;
        cands.extend(
            r.nodes(&s.p).into_iter().map(|(_, _, q)| q).filter(|q| reach_margin_mm(&s.p, q) >= CANDIDATE_MARGIN_MM),
        );
    }
    cands.retain(|c| !targets.iter().any(|t| t.minus(c).iter().all(|d| d.abs() < 1e-9)));
    let design = d_optimal(&s.p, targets, &cands, &s.noise, &s.tol, &s.ws, a.add, 0.01)?;
    Ok(Additions { candidates: cands.len(), thetas_deg: ts, design })
}

fn print_additions(add: &Additions) {
    let d = &add.design;
    println!(
        "D-optimal additions from {} candidates (2.5 mm lattice, {} mm inside reach, theta {} deg), scored over \
         the workspace:",
        add.candidates,
        CANDIDATE_MARGIN_MM,
        add.thetas_deg.iter().map(|t| format!("{t}")).collect::<Vec<_>>().join(", ")
    );
    println!(
        "  {:>3} {:>8} {:>8} {:>9} {:>12} {:>10} {:>10}",
        "#", "x_mm", "y_mm", "theta_deg", "logdet gain", "RMS um", "max um"
    );
    println!(
        "  {:>3} {:>8} {:>8} {:>9} {:>12} {:>10.2} {:>10.2}",
        0, "", "", "", "", d.start_rms_dp_um, d.start_max_dp_um
    );
    for (k, s) in d.steps.iter().enumerate() {
        println!(
            "  {:>3} {:>8.2} {:>8.2} {:>9.2} {:>12.3} {:>10.2} {:>10.2}",
            k + 1,
            s.pose.x,
            s.pose.y,
            s.pose.theta_deg(),
            s.log_det_gain,
            s.rms_dp_um,
            s.max_dp_um
        );
    }
    if d.enough_after < d.steps.len() {
        println!(
            "enough after {} added poses: each further one improves the workspace RMS by less than 1 %",
            d.enough_after
        );
    } else {
        println!("every added pose still improved the workspace RMS by 1 % or more: more may pay");
    }
}

/// The per-method predictions (and their Monte Carlo), printed; returns each method's
/// covariance for the maps.
fn per_method(a: &AdviseArgs, s: &Setting, plan: &GridPlan, targets: &[Pose]) -> Result<Vec<(Method, ParamMatrix)>> {
    let methods: Vec<Method> =
        if a.methods.contains(&None) { Vec::new() } else { a.methods.iter().flatten().copied().collect() };
    let scenario = Scenario::from_name(&a.scenario)
        .ok_or_else(|| BadInput(format!("--scenario `{}`; expected fig3, fig4 or fig5", a.scenario)))?;
    let scoring = Scoring {
        inside: targets.to_vec(),
        workspace: s.ws_poses.clone(),
        inside_js: targets.iter().filter_map(|t| jacobian(&s.p, t)).collect(),
        workspace_js: s.ws.clone(),
    };
    if methods.is_empty() {
        return Ok(Vec::new());
    }
    let preds = predict_methods(plan, scenario, a.tracker_um, &s.tol, a.seed, &methods, &scoring)
        .map_err(|e| anyhow::anyhow!("simulating a campaign with the plan: {e}"))?;
    print_method_predictions(a, scenario, &preds);
    if a.monte_carlo > 0 {
        let mc = monte_carlo_methods(plan, scenario, a.tracker_um, &s.tol, a.seed, a.monte_carlo, &methods, &scoring);
        print_method_monte_carlo(a, &mc);
    }
    Ok(preds.iter().filter_map(|m| m.covariance.map(|c| (m.method, c))).collect())
}

fn print_method_predictions(a: &AdviseArgs, scenario: Scenario, preds: &[MethodPrediction]) {
    println!(
        "per method (each one's own covariance; a simulated {scenario} stage measured with the plan, seed {}):",
        a.seed
    );
    println!(
        "  {:<20} {:>16} {:>16} {:>16} {:>18} {:>18}",
        "method", "RMS at targets", "RMS workspace", "max workspace", "dtheta at targets", "dtheta workspace"
    );
    for m in preds {
        match (&m.failure, m.inside.zip(m.inside_arcsec), m.workspace.zip(m.workspace_arcsec)) {
            (Some(e), _, _) => println!("  {:<20} failed: {e}", m.method.name()),
            (None, Some((i, ia)), Some((w, wa))) => println!(
                "  {:<20} {:>13.2} um {:>13.2} um {:>13.2} um {:>11.1} arcsec {:>11.1} arcsec",
                m.method.name(),
                i.0,
                w.0,
                w.1,
                ia,
                wa
            ),
            _ => println!("  {:<20} no covariance", m.method.name()),
        }
        if !m.held_labels.is_empty() {
            println!("  {:<20}   held (not from the grid): {}", "", m.held_labels.join(", "));
        }
        if !m.direction_labels.is_empty() {
            println!("  {:<20}   directions: {}", "", m.direction_labels.join(", "));
        }
    }
    if let Some(m) = preds.iter().find(|m| !m.directions.is_empty()) {
        println!("  in words ({}):", m.method.name());
        for d in &m.directions {
            println!("    {d}");
        }
    }
}

fn print_method_monte_carlo(a: &AdviseArgs, mc: &[MethodMonteCarlo]) {
    println!(
        "Monte Carlo: {} simulated calibrations with the plan per method (seed {}; error against the true stage \
         in each campaign's measured frame):",
        a.monte_carlo, a.seed
    );
    println!(
        "  {:<20} {:>9} {:>22} {:>22} {:>26}",
        "method", "campaigns", "RMS um at targets (pred)", "RMS um workspace (pred)", "dtheta arcsec wksp (pred)"
    );
    let o = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.2}"));
    for r in mc {
        println!(
            "  {:<20} {:>9} {:>15.2} ({:>6}) {:>15.2} ({:>6}) {:>17.1} ({:>6}){}",
            r.method.name(),
            r.campaigns,
            r.inside_rms_um,
            o(r.predicted_inside_rms_um),
            r.workspace_rms_um,
            o(r.predicted_workspace_rms_um),
            r.workspace_theta_rms_arcsec,
            o(r.predicted_workspace_theta_rms_arcsec),
            if r.failures > 0 { format!("  {} failed", r.failures) } else { String::new() }
        );
    }
}

/// The maps of the predicted uncertainty over the reachable workspace (first order, then
/// each method's covariance), written to `dir`.
fn write_maps(
    a: &AdviseArgs,
    s: &Setting,
    plan: &GridPlan,
    base: &Prediction,
    method_covs: &[(Method, ParamMatrix)],
    dir: &std::path::Path,
) -> Result<()> {
    let region = MapArea::workspace_with_step(s.theta0, 1.0)?;
    let r = plan.layers[0].radius_mm;
    let circle = Overlay {
        label: format!("plan region (r {r} mm)"),
        colour: (0, 220, 255),
        lines: vec![(0..=72).map(|k| (k as f64 * 5f64).to_radians()).map(|a| (r * a.cos(), r * a.sin())).collect()],
    };
    let mut maps: Vec<(String, String, ParamMatrix)> =
        vec![("advise_uncertainty".into(), "first order".into(), base.cov)];
    maps.extend(
        method_covs
            .iter()
            .map(|(m, c)| (format!("advise_uncertainty_{}", m.name()), format!("{} covariance", m.name()), *c)),
    );
    for (stem, what, cov) in &maps {
        let m = UncertaintyMap::new(&s.p, &region, cov)?;
        let (rms, max) = m.dp_um_rms_max();
        let title = format!(
            "Predicted RMS |dp| after calibration ({what}): {} ({} targets), tracker {} um; workspace RMS {rms:.1}, \
             max {max:.1} um",
            describe(plan),
            base.targets,
            a.tracker_um
        );
        let mut overlays = m.overlays();
        overlays.push(circle.clone());
        let fig = Figure::Heatmap { field: m.dp_field_um(), title, overlays };
        write_figure(dir, stem, &fig, a.image, DEFAULT_SIZE)?;
    }
    eprintln!("{} figure(s) written to {}", maps.len(), dir.display());
    Ok(())
}
