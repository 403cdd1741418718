//! The TUI's bridge to the core: from the raw captures to what the screens show. Every
//! number on screen is computed here (or in the core it calls), never in a view.

use super::state::{Advice, AdviseInput, MoveStep, PointStep, ReplayRequest, Tone};
use super::state::{AnglePreview, IdRow, IdentifyView, InUseLine};
use super::state::{App, IsoPicture, Staleness};
use super::state::{AssistView, HeatCell, HeatMap, ParamRow, PlanFlag, PlanTarget, PlanView, WorldView};
use prrcal::analysis::colormap;
use prrcal::analysis::verdict::{NoVerdict, NumberedPose, Verdict, VerdictInput, judge};
use prrcal::identify::{ErrorStats, marginal_sigma};
use prrcal::identify::{Identification, Method};
use prrcal::measure::assist::AssistReport;
use prrcal::measure::grid_plan::GridPlan;
use prrcal::measure::labels::WORLD_LABELS;
use prrcal::measure::labels::{mean_point, platform_xy};
use prrcal::measure::platform_fit::PlatformTemplate;
use prrcal::measure::world_frame::WorldFrame;
use prrcal::measure::{GridObservation, TrackerPoint};
use prrcal::model::params::wrap_pi;
use prrcal::model::workspace::reachable_radius;
use prrcal::model::{N_PARAMS, PER_CHAIN, ParamKind, param_index, param_label};
use prrcal::model::{Params, Pose};
use prrcal::session::Results;
use prrcal::session::derive::{Recomputed, recompute};
use prrcal::session::schema::IdentifiabilitySummary;

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

/// RMS distance of a label's readings from their mean (um).
fn spread_um(points: &[TrackerPoint], label: &str, mean: [f64; 3]) -> f64 {
    let d: Vec<f64> =
        points.iter().filter(|p| p.label == label).map(|p| norm(sub([p.x_mm, p.y_mm, p.z_mm], mean)).powi(2)).collect();
    if d.is_empty() { 0.0 } else { (d.iter().sum::<f64>() / d.len() as f64).sqrt() * 1e3 }
}

/// Step 2: the W points, their distances and orthogonality, and the frame they build.
pub fn world_view(step: &PointStep) -> (WorldView, Option<WorldFrame>) {
    let pts = step.points();
    let mut points = Vec::new();
    for l in WORLD_LABELS {
        if let Some(m) = mean_point(&pts, l) {
            points.push((l.to_string(), m, spread_um(&pts, l, m), pts.iter().filter(|p| p.label == l).count()));
        }
    }
    let get = |l: &str| mean_point(&pts, l);
    let (o, x, y) = (get("W_cso"), get("W_csx"), get("W_csy"));
    let dist = |a: Option<[f64; 3]>| Some(norm(sub(a?, o?)));
    let (dist_x_mm, dist_y_mm) = (dist(x), dist(y));
    let angle_deg = match (o, x, y) {
        (Some(o), Some(x), Some(y)) => {
            let (a, b) = (sub(x, o), sub(y, o));
            let c = (a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) / (norm(a) * norm(b));
            c.is_finite().then(|| c.clamp(-1.0, 1.0).acos().to_degrees())
        }
        _ => None,
    };
    // The same tolerances as the assistant derivation's consistency checks.
    let opt = prrcal::measure::assist::AssistOptions::default();
    let (w_axis, w_tol, w_orth) = (opt.w_axis_mm, opt.w_tol_mm, opt.w_orth_tol_deg);
    let mut warnings = Vec::new();
    for (name, d) in [("W_csx", dist_x_mm), ("W_csy", dist_y_mm)] {
        if let Some(d) = d
            && (d - w_axis).abs() > w_tol
        {
            warnings.push(format!("{name} is {d:.3} mm from W_cso; expected {w_axis} +- {w_tol} mm"));
        }
    }
    if let Some(a) = angle_deg
        && (a - 90.0).abs() > w_orth
    {
        warnings.push(format!("W_csx and W_csy are {a:.3} deg apart seen from W_cso; expected 90 +- {w_orth}"));
    }
    let (frame, frame_error) = match (o, x, y) {
        (Some(o), Some(x), Some(y)) => match WorldFrame::from_points(o, x, y) {
            Ok(f) => (Some(f), None),
            Err(e) => (None, Some(e.to_string())),
        },
        _ => (None, None),
    };
    (WorldView { points, dist_x_mm, dist_y_mm, angle_deg, frame_error, warnings }, frame)
}

/// Step 3: what the assistant derivation gives, in display units, by parameter and chain.
pub fn assist_view(r: &AssistReport) -> AssistView {
    let kinds =
        [ParamKind::Alpha, ParamKind::Xa, ParamKind::Ya, ParamKind::L2, ParamKind::L3, ParamKind::Beta, ParamKind::D0];
    let rows = kinds
        .iter()
        .map(|&k| {
            let cells = std::array::from_fn(|i| {
                let c = &r.derived.chains[i];
                let v = match k {
                    ParamKind::Alpha => c.alpha,
                    ParamKind::Xa => c.xa,
                    ParamKind::Ya => c.ya,
                    ParamKind::L2 => c.l2,
                    ParamKind::L3 => c.l3,
                    ParamKind::Beta => c.beta,
                    ParamKind::D0 => c.d0,
                }?;
                let sigma = r.assist.sigma[prrcal::model::param_index(i, k)];
                Some((k.to_display(v), sigma.is_finite().then(|| k.to_display(sigma))))
            });
            ParamRow { label: k.name(), unit: k.display_unit(), cells }
        })
        .collect();
    AssistView {
        rows,
        internal_beta_deg: std::array::from_fn(|i| r.derived.chains[i].internal_beta.map(f64::to_degrees)),
        warnings: r.warnings.iter().filter(|w| !r.failures.contains(w)).cloned().collect(),
        failures: r.failures.clone(),
        notes: r.notes.clone(),
    }
}

/// The as-built platform template from the assistant points (P, C1..C3), in the world frame.
pub fn platform_template(points: &[TrackerPoint], world: &WorldFrame) -> Option<PlatformTemplate> {
    PlatformTemplate::from_world(platform_xy(points, world)).ok()
}

/// The measured pose at a target: platform points into the world frame, rigid fit to the
/// template (docs/model.md#measured-poses).
pub fn measured_pose(
    points: &[TrackerPoint],
    world: &WorldFrame,
    template: &PlatformTemplate,
    near: &Pose,
) -> anyhow::Result<Pose> {
    Ok(template.fit_near(platform_xy(points, world), near.theta)?)
}

/// Step 4: every target checked for reach and conditioning, with its joint command.
pub fn plan_view(plan: &GridPlan, params: &Params) -> PlanView {
    let report = plan.commands(params);
    let mut targets: Vec<(usize, PlanTarget)> = report
        .accepted
        .iter()
        .map(|m| {
            (
                m.index,
                PlanTarget { pose: m.target, q: Some(m.q), cond: Some(m.check.cond), flag: PlanFlag::Ok, reason: None },
            )
        })
        .chain(report.rejected.iter().map(|r| {
            let flag = if r.reason.contains("condition") { PlanFlag::PoorlyConditioned } else { PlanFlag::Unreachable };
            (r.index, PlanTarget { pose: r.target, q: None, cond: None, flag, reason: Some(r.reason.clone()) })
        }))
        .collect();
    targets.sort_by_key(|(i, _)| *i);
    let targets: Vec<PlanTarget> = targets.into_iter().map(|(_, t)| t).collect();
    let accepted: Vec<usize> = (0..targets.len()).filter(|&i| targets[i].flag == PlanFlag::Ok).collect();
    let rejected: Vec<usize> = (0..targets.len()).filter(|&i| targets[i].flag != PlanFlag::Ok).collect();
    let mut thetas: Vec<f64> = plan.layers.iter().map(|l| l.theta_deg).collect();
    thetas.dedup();
    let reach_radius_mm: Vec<(f64, f64)> =
        thetas.iter().map(|&t| (t, reachable_radius(params, t.to_radians(), 0.05))).collect();
    let extent = targets.iter().map(|t| t.pose.x.abs().max(t.pose.y.abs())).fold(0.0, f64::max);
    let reach_max = reach_radius_mm.iter().map(|r| r.1).fold(0.0, f64::max);
    let count = |f: PlanFlag| targets.iter().filter(|t| t.flag == f).count();
    let (n_unreachable, n_poorly_conditioned) = (count(PlanFlag::Unreachable), count(PlanFlag::PoorlyConditioned));
    let worst_cond = targets.iter().filter_map(|t| t.cond).fold(0.0, f64::max);
    PlanView {
        n_unreachable,
        n_poorly_conditioned,
        worst_cond,
        targets,
        accepted,
        rejected,
        reach_radius_mm,
        max_cond: report.max_cond,
        longest_move_mm: report.longest_move_mm(),
        extent_mm: (extent.max(reach_max) * 1.1).max(1.0),
        moves: report.accepted.clone(),
    }
}

/// A cell on the shared colour scale (analysis::colormap: the figures use the same).
fn scale(value: f64, lo: f64, hi: f64) -> HeatCell {
    HeatCell { rgb: colormap::colour(value, lo, hi), fraction: colormap::fraction(value, lo, hi) }
}

/// A map of |dp| (um) over the grid of `targets` (several orientations at one (x, y):
/// the largest), on the colour scale 0..`top` (default: the largest value). `values[i]`
/// belongs to `targets[i]`.
pub fn dp_map_on(title: &str, targets: &[Pose], values: &[Option<f64>], top: Option<f64>) -> HeatMap {
    let key = |v: f64| (v * 1e6).round() as i64;
    let mut xs: Vec<i64> = targets.iter().map(|t| key(t.x)).collect();
    let mut ys: Vec<i64> = targets.iter().map(|t| key(t.y)).collect();
    xs.sort_unstable();
    xs.dedup();
    ys.sort_unstable();
    ys.dedup();
    ys.reverse();
    let (cols, rows) = (xs.len(), ys.len());
    let mut vals: Vec<Option<f64>> = vec![None; cols * rows];
    for (t, v) in targets.iter().zip(values) {
        if let (Some(v), Ok(c), Ok(r)) = (v, xs.binary_search(&key(t.x)), ys.binary_search_by(|y| key(t.y).cmp(y))) {
            let cell = &mut vals[r * cols + c];
            *cell = Some(cell.map_or(*v, |o: f64| o.max(*v)));
        }
    }
    let max = top.unwrap_or_else(|| vals.iter().flatten().fold(0.0, |a: f64, b| a.max(*b)));
    let tick_values = colormap::legend_ticks(0.0, max, 4);
    let ticks: Vec<(f64, String)> = tick_values
        .iter()
        .zip(colormap::tick_labels(&tick_values))
        .map(|(v, l)| (colormap::fraction(*v, 0.0, max), l))
        .collect();
    let top = max;
    HeatMap {
        title: title.to_string(),
        unit: "um",
        cols,
        rows,
        cells: vals.iter().map(|v| v.map(|v| scale(v, 0.0, top))).collect(),
        ticks,
        max,
        ramp: tick_values.iter().map(|v| scale(*v, 0.0, top)).collect(),
    }
}

/// |dp| in um of an observation.
pub fn dp_um(o: &GridObservation) -> f64 {
    let e = o.error();
    e[0].hypot(e[1]) * 1e3
}

/// The live |dp| map of a move step.
pub fn move_map(title: &str, step: &MoveStep) -> HeatMap {
    move_map_on(title, step, None)
}

/// [`move_map`] on the colour scale 0..`top`.
pub fn move_map_on(title: &str, step: &MoveStep, top: Option<f64>) -> HeatMap {
    let targets: Vec<Pose> = step.targets.iter().map(|t| t.target).collect();
    let values: Vec<Option<f64>> = step.targets.iter().map(|t| t.obs.as_ref().map(dp_um)).collect();
    dp_map_on(title, &targets, &values, top)
}

/// Before and after maps on one colour scale (the larger of the two maxima), so that the
/// same colour means the same |dp| in both.
pub fn before_after_maps(before: &MoveStep, after: &MoveStep) -> (HeatMap, HeatMap) {
    let largest = |s: &MoveStep| s.targets.iter().filter_map(|t| t.obs.as_ref().map(dp_um)).fold(0.0, f64::max);
    let top = largest(before).max(largest(after));
    (move_map_on("|dp| before", before, Some(top)), move_map_on("|dp| after", after, Some(top)))
}

/// |dp| along the capture order as sparkline bars of 0.1 um.
pub fn bars(obs: &[GridObservation]) -> Vec<u64> {
    obs.iter().map(|o| (dp_um(o) * 10.0).round() as u64).collect()
}

/// Error statistics of a set of observations (measured minus target), as validation has them.
pub fn err_stats(obs: &[GridObservation]) -> Option<ErrorStats> {
    if obs.is_empty() {
        return None;
    }
    Some(ErrorStats::from_errors(&obs.iter().map(|o| o.error()).collect::<Vec<_>>()))
}

/// The plan advisor (analysis::advisor): each method's covariance-propagated accuracy for
/// the plan on a simulated stage of the scenario, inside the plan and over the workspace.
pub fn advise(input: &AdviseInput) -> anyhow::Result<Vec<Advice>> {
    use prrcal::analysis::advisor::{Scoring, predict_methods};
    use prrcal::analysis::design::jacobian;
    use prrcal::analysis::region::MapArea;
    let nominal = &input.nominal;
    let theta0 = prrcal::model::THETA0_DEG.to_radians();
    let workspace: Vec<Pose> =
        MapArea::workspace_with_step(theta0, 2.0)?.nodes(nominal).into_iter().map(|(_, _, q)| q).collect();
    let inside: Vec<Pose> = input.plan.commands(nominal).accepted.iter().map(|m| m.target).collect();
    let scoring = Scoring {
        inside_js: inside.iter().filter_map(|t| jacobian(nominal, t)).collect(),
        workspace_js: workspace.iter().filter_map(|t| jacobian(nominal, t)).collect(),
        inside,
        workspace,
    };
    let tol = prrcal::identify::tolerance(input.scenario.angle_sd_deg(), input.scenario.length_sd_mm());
    let predictions =
        predict_methods(&input.plan, input.scenario, input.tracker_um, &tol, input.seed, &input.methods, &scoring)
            .map_err(|e| anyhow::anyhow!("simulating a campaign with the plan: {e}"))?;
    Ok(predictions
        .into_iter()
        .map(|m| {
            // Grouped by what they are: "weak: l3_2, ya_3", "unobservable: d0_1", "held: beta_1".
            let mut groups: Vec<(String, Vec<String>)> = Vec::new();
            let labelled = m
                .direction_labels
                .iter()
                .filter_map(|l| l.rsplit_once(' ').map(|(who, kind)| (kind.to_string(), who.to_string())));
            for (kind, who) in labelled.chain(m.held_labels.iter().map(|h| ("held".to_string(), h.clone()))) {
                match groups.iter_mut().find(|(k, _)| *k == kind) {
                    Some((_, v)) => v.push(who),
                    None => groups.push((kind, vec![who])),
                }
            }
            let weak = groups.into_iter().map(|(k, v)| format!("{k}: {}", v.join(", "))).collect();
            Advice {
                method: m.method.name(),
                inside_rms_um: m.inside.map(|v| v.0),
                workspace_rms_um: m.workspace.map(|v| v.0),
                inside_rms_arcsec: m.inside_arcsec,
                workspace_rms_arcsec: m.workspace_arcsec,
                weak,
                failure: m.failure,
            }
        })
        .collect())
}

/// Run the identification (and everything else the session derives) off the UI thread.
pub fn identify(input: &ReplayRequest) -> anyhow::Result<(IdentifyView, Results)> {
    let r = recompute(&input.session, Some(input.method))?;
    let Some(id) = &r.identification else {
        let why = r.results.notes.iter().find(|n| n.starts_with("identification")).cloned();
        anyhow::bail!("{}", why.unwrap_or_else(|| "no identification could be made".into()));
    };
    let mut view = identify_view(&r, id);
    view.predicted_in_use =
        prrcal::session::derive::predicted_in_use(&input.session, id).map(|(k, case, p)| InUseLine {
            case: case.words(),
            reversal_um: k.reversal_um,
            drift_um_per_h: k.drift_um_per_h,
            rms_um: p.figure.rms_um,
            rms_arcsec: p.figure.rms_arcsec,
            upper95_um: p.rms_upper95_um,
            upper95_arcsec: p.theta_rms_upper95_arcsec,
        });
    Ok((view, r.results.clone()))
}

/// Recompute the session's results (after validation captures): the stored summaries.
pub fn recompute_results(session: &prrcal::session::Session, method: Method) -> anyhow::Result<Results> {
    Ok(recompute(session, Some(method))?.results)
}

fn identify_view(r: &Recomputed, id: &Identification) -> IdentifyView {
    let nominal = r.observations.nominal.to_vector();
    let identified = id.params.to_vector();
    let sigma = id.covariance.as_ref().map(marginal_sigma);
    let chosen = r.chosen.unwrap_or(id.params);
    let chosen_v = chosen.to_vector();
    let assist = r.assist.as_ref().map(|a| (a.assist.params.to_vector(), a.assist.sigma));
    let held: Vec<usize> = id.held.iter().map(|h| h.index).collect();
    let disp = |j: usize, v: f64| ParamKind::ALL[j % PER_CHAIN].to_display(v);
    let finite = |v: f64| v.is_finite().then_some(v);
    let rows: Vec<IdRow> = (0..N_PARAMS)
        .map(|j| {
            let a = assist.as_ref().and_then(|(p, s)| finite(s[j]).map(|sj| (disp(j, p[j]), disp(j, sj))));
            let from = if chosen_v[j] != identified[j] {
                "assistant"
            } else if held.contains(&j) {
                "held"
            } else {
                "identified"
            };
            IdRow {
                label: param_label(j),
                unit: ParamKind::ALL[j % PER_CHAIN].display_unit(),
                nominal: disp(j, nominal[j]),
                identified: disp(j, identified[j]),
                sigma: sigma.as_ref().and_then(|s| finite(s[j])).map(|s| disp(j, s)),
                assist: a.map(|a| a.0),
                assist_sigma: a.map(|a| a.1),
                chosen: disp(j, chosen_v[j]),
                chosen_from: from,
            }
        })
        .collect();
    let preview = angle_preview(&rows);
    // The same numbers and words the session file stores.
    let ident = IdentifiabilitySummary::from(&id.identifiability);
    let mut notes: Vec<(Tone, String)> =
        id.held.iter().map(|h| (Tone::Info, format!("{}: {}", h.label(), h.why))).collect();
    notes.extend(id.skipped.iter().map(|s| (Tone::Warn, s.clone())));
    notes.extend(id.notes.iter().map(|n| (Tone::Info, n.clone())));
    IdentifyView {
        method: id.method,
        poses: id.residuals.after.len(),
        rows,
        rank: ident.rank,
        unknowns: ident.unknowns,
        condition: ident.condition,
        singular_values: ident.singular_values,
        weak: ident.weak,
        implausible: ident.implausible,
        preview,
        chi2_per_dof: id.residuals.chi2_per_dof,
        residual_rms_um: id.residuals.after_stats.dp.rms,
        residual_rms_arcsec: id.residuals.after_stats.dtheta.rms,
        predicted_rms_um: id.predicted.first().map(|p| p.figure.rms_um),
        predicted_upper95: id.predicted.first().map(|p| (p.rms_upper95_um, p.theta_rms_upper95_arcsec)),
        predicted_rms_arcsec: id.predicted.first().map(|p| p.figure.rms_arcsec),
        predicted_in_use: None,
        platform_axis: id.platform_axis.describe(),
        chosen,
        notes,
    }
}

/// The identified angles beside the assistant's (Table 7's comparison): each alpha and beta,
/// their difference, and whether they agree within two combined standard uncertainties.
fn angle_preview(rows: &[IdRow]) -> Vec<AnglePreview> {
    (0..3)
        .flat_map(|c| [ParamKind::Alpha, ParamKind::Beta].map(|k| param_index(c, k)))
        .map(|j| {
            let row = &rows[j];
            let diff = row.assist.map(|a| wrap_pi((row.identified - a).to_radians()).to_degrees());
            let combined = match (row.sigma, row.assist_sigma) {
                (Some(s1), Some(s2)) => Some(s1.hypot(s2)),
                _ => None,
            };
            AnglePreview {
                label: row.label.clone(),
                identified_deg: row.identified,
                identified_sigma_deg: row.sigma,
                assist_deg: row.assist,
                assist_sigma_deg: row.assist_sigma,
                diff_deg: diff,
                // Two combined standard uncertainties: about 95 % for normal errors.
                agree: diff.zip(combined).map(|(d, s)| d.abs() <= 2.0 * s),
            }
        })
        .collect()
}

/// The poses of a move step numbered as the screen numbers them (target index + 1).
fn numbered(step: &MoveStep) -> Vec<NumberedPose> {
    step.targets.iter().enumerate().filter_map(|(i, t)| Some(NumberedPose { number: i + 1, obs: t.obs? })).collect()
}

/// The action of the verdict on screen, in words (what the exported headers say first).
pub fn verdict_action(app: &App) -> Option<String> {
    app.verdict.as_ref().ok().map(|v| prrcal::analysis::verdict::action_words(&v.action))
}

/// The operator's verdict on the App's results (the report's judgement and wording).
pub fn verdict(app: &App) -> Result<Verdict, NoVerdict> {
    let (grid, validation) = (numbered(&app.moves), numbered(&app.validate));
    judge(&VerdictInput {
        results: &app.results,
        tracker_sigma_um: app.session.tracker_um(),
        l3_mm: app.nominal.chains[0].l3,
        grid: &grid,
        validation: &validation,
        validation_planned: (!app.validate.targets.is_empty()).then_some(app.validate.targets.len()),
    })
}

/// What an identification is computed from: the live grid and assistant captures, the
/// method and the operator's assistant choices. Equal keys: the same result.
pub fn identify_inputs(app: &App) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    let seqs = |s: &PointStep| s.order.iter().map(|&i| s.items[i].stamp.seq).collect::<Vec<_>>();
    (seqs(&app.world), seqs(&app.assist), app.assist_joints_stamp.seq).hash(&mut h);
    app.moves.targets.iter().filter(|t| t.obs.is_some()).map(|t| t.stamp.seq).collect::<Vec<_>>().hash(&mut h);
    app.identify.method.name().hash(&mut h);
    app.identify.take_assist.hash(&mut h);
    h.finish()
}

/// The live validation captures (their sequence numbers).
pub fn validation_seqs(app: &App) -> Vec<u64> {
    app.validate.targets.iter().filter(|t| t.obs.is_some()).map(|t| t.stamp.seq).collect()
}

/// Labels of the parameters that differ between two sets, in the paper's order.
pub fn changed_params(a: &Params, b: &Params) -> Vec<String> {
    let (va, vb) = (a.to_vector(), b.to_vector());
    (0..N_PARAMS).filter(|&j| (va[j] - vb[j]).abs() > 1e-12).map(param_label).collect()
}

fn list(names: &[String]) -> String {
    if names.len() <= 4 { names.join(", ") } else { format!("{} and {} more", names[..4].join(", "), names.len() - 4) }
}

/// Which results no longer match what they were computed from, and why, in words. A change
/// of the chosen parameter set (a method, `a`, a capture) marks everything derived from it at
/// once: the identification until it runs again, the validation moves commanded with another
/// set (as the session's replay tells from their joints, so the verdict and the screen
/// agree), and the files written from another set.
pub fn staleness(app: &App) -> Staleness {
    let mut s = Staleness::default();
    let Some(v) = &app.identify.view else { return s };
    let method = app.identify.method;
    let now = identify_inputs(app);
    if v.method != method {
        s.identify = Some(format!("the table shows the {} result; Enter identifies with {method}", v.method));
    } else if app.identify.view_inputs.is_some_and(|k| k != now) {
        s.identify = Some(format!(
            "captures or choices changed since this {} identification (a capture, an undo, `a`); Enter identifies again",
            v.method
        ));
    }
    let n = app.validate.measured();
    // The set the validation moves were commanded with: the TUI's own record, or (a resumed
    // session) what the replay tells from the joints.
    let commanded_other = match &app.validate.commanded_params {
        Some(p) => Some(changed_params(p, &v.chosen)).filter(|c| !c.is_empty()),
        None => app.results.validation.as_ref().filter(|r| r.measured_after.is_none()).map(|_| Vec::new()),
    };
    if n > 0
        && let Some(changed) = &commanded_other
    {
        let what = if changed.is_empty() { String::new() } else { format!(" ({} changed since)", list(changed)) };
        s.validate = Some(format!(
            "these {n} validation moves were commanded with another parameter set than the chosen one{what}, so they \
             are not its measured after: Enter measures them again with the chosen set"
        ));
    } else if n > 0
        && let Some(why) = &s.identify
    {
        s.validate = Some(format!("the identification is stale ({why}): identify again first (step 6)"));
    }
    if let Some(b) = &app.export.based_on {
        let why = if b.chosen.as_ref().is_none_or(|c| !changed_params(c, &v.chosen).is_empty()) {
            Some("the chosen parameters changed since they were written".to_string())
        } else if b.inputs != app.identify.view_inputs || s.identify.is_some() {
            Some("captures or choices changed since they were written".to_string())
        } else if b.validation_seqs != validation_seqs(app) {
            Some("the validation changed since they were written".to_string())
        } else if let Some((was, now)) = b.verdict.as_ref().zip(verdict_action(app)).filter(|(w, n)| *w != n) {
            // An ISO 9283 test since: the headers' verdict is no longer the screen's.
            Some(format!("their verdict \"{was}\" is now \"{now}\""))
        } else {
            None
        };
        s.export = why.map(|w| format!("the files written are stale: {w}; Enter writes them again"));
    }
    // Before writing: files from a set no validation measured say so in their header.
    s.unvalidated = if s.validate.is_some() {
        Some(
            "the chosen parameters have no measured after yet (the validation is stale, step 7): the files would say \
              so"
            .into(),
        )
    } else if n == 0 {
        Some("not validated yet (step 7): the files would say there is no measured after".into())
    } else {
        None
    };
    s
}

/// The ISO 9283 picture: each pose's readings drawn at its command with the errors magnified
/// so that the largest cloud spans about a fifth of the distance between the poses. `None`
/// before a reading.
pub fn iso_picture(iso: &MoveStep, clouds: &[prrcal::iso9283::Cloud]) -> Option<IsoPicture> {
    use prrcal::measure::approach::Approach;
    if clouds.is_empty() {
        return None;
    }
    let place = |label: &str| {
        iso.targets
            .iter()
            .find(|t| t.iso.is_some_and(|(p, _)| format!("P{}", p + 1) == label))
            .map(|t| (t.target.x, t.target.y))
    };
    let reach_mm = iso.targets.iter().map(|t| t.target.x.abs().max(t.target.y.abs())).fold(0.0f64, f64::max);
    let spread_um =
        clouds.iter().flat_map(|c| c.points_um.iter().map(|p| p.0.hypot(p.1))).fold(0.0f64, f64::max).max(1.0);
    let cloud_mm = 0.2 * reach_mm.max(2.0);
    let k = cloud_mm / spread_um;
    let mut pic = IsoPicture { extent_mm: reach_mm + 1.5 * cloud_mm, mm_per_um: k, ..IsoPicture::default() };
    for c in clouds {
        let Some((x, y)) = place(&c.label) else { continue };
        for &(dx, dy, side) in &c.points_um {
            let p = (x + k * dx, y + k * dy);
            if side == Approach::FromBelow { pic.below.push(p) } else { pic.above.push(p) }
        }
        pic.barycentres.push((x + k * c.barycentre_um.0, y + k * c.barycentre_um.1));
        // The label beside the command, toward the centre (a label beyond the edge is cut).
        let ly = if y > 0.0 { y - 0.6 * cloud_mm } else { y + 0.6 * cloud_mm };
        pic.commands.push((x, y, c.label.clone()));
        pic.labels.push((x + 0.6 * cloud_mm, ly, c.label.clone()));
    }
    pic.scale_words = format!("1 mm on screen = {:.1} um", 1.0 / k);
    Some(pic)
}
