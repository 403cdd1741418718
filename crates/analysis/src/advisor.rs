//! The plan advisor's per-method figures: what each identification method (src/identify)
//! predicts for a plan from its own covariance, and a Monte Carlo of simulated calibrations
//! with that plan that confirms it (parallel, seeded, reduced in campaign order so the
//! result is bit-identical whatever the thread count).

use super::design::{predicted_dp_um, predicted_dtheta_arcsec};
use crate::identify::DirectionKind;
use crate::identify::{IdentifyInput, Method, identify};
use crate::measure::grid_plan::GridPlan;
use crate::model::ParamMatrix;
use crate::model::kinematics::Prepared;
use crate::model::{ErrorJacobian, ParamVector, Params, Pose, param_label};
use crate::montecarlo::{campaign_assist, campaign_precision};
use crate::sim::evaluate::target_error_prepared;
use crate::sim::{CampaignConfig, Scenario, simulate, stream_seed};
use rayon::prelude::*;

/// Where the advisor scores a plan: its own targets and the reachable workspace.
#[derive(Debug, Clone)]
pub struct Scoring {
    /// Poses of the plan's region (the commandable targets).
    pub inside: Vec<Pose>,
    /// Poses of the reachable workspace.
    pub workspace: Vec<Pose>,
    pub inside_js: Vec<ErrorJacobian>,
    pub workspace_js: Vec<ErrorJacobian>,
}

/// What one method predicts for a plan.
#[derive(Debug, Clone, PartialEq)]
pub struct MethodPrediction {
    pub method: Method,
    /// Predicted RMS and max position error (um) at the plan's targets and over the workspace;
    /// `None` when the method gives no covariance.
    pub inside: Option<(f64, f64)>,
    pub workspace: Option<(f64, f64)>,
    /// Predicted RMS dtheta (arcsec) at the plan's targets and over the workspace.
    pub inside_arcsec: Option<f64>,
    pub workspace_arcsec: Option<f64>,
    /// Parameters the method does not estimate, with why.
    pub held: Vec<String>,
    /// Labels of the parameters it does not estimate.
    pub held_labels: Vec<String>,
    /// Unobservable and weak directions, in words.
    pub directions: Vec<String>,
    /// The dominant parameter of each unobservable or weak direction, with the kind.
    pub direction_labels: Vec<String>,
    /// The method's parameter covariance (docs/model.md#gauges), when it gives one.
    pub covariance: Option<ParamMatrix>,
    /// Why the method failed on the campaign, if it did.
    pub failure: Option<String>,
}

fn campaign(plan: &GridPlan, scenario: Scenario, tracker_um: f64, seed: u64) -> Result<crate::sim::Campaign, String> {
    let mut cfg = CampaignConfig::paper(scenario, seed);
    cfg.plan = plan.clone();
    cfg.validation = plan.interleaved();
    cfg.tracker_sd_um = tracker_um;
    simulate(&cfg).map_err(|e| e.to_string())
}

/// Every method's covariance-propagated prediction for the plan, from one simulated campaign
/// (`seed`) of a stage with `scenario`'s manufacturing errors measured with the plan.
pub fn predict_methods(
    plan: &GridPlan,
    scenario: Scenario,
    tracker_um: f64,
    tolerance: &ParamVector,
    seed: u64,
    methods: &[Method],
    s: &Scoring,
) -> Result<Vec<MethodPrediction>, String> {
    let c = campaign(plan, scenario, tracker_um, seed)?;
    let assist = campaign_assist(&c)?;
    let precision = campaign_precision(&c);
    Ok(methods
        .iter()
        .map(|&m| {
            let mut input = IdentifyInput::new(Params::nominal(), &c.grid, Some(&assist), precision);
            input.tolerance = *tolerance;
            match identify(&input, m) {
                Ok(id) => MethodPrediction {
                    method: m,
                    inside: id.covariance.as_ref().map(|cov| predicted_dp_um(&s.inside_js, cov)),
                    workspace: id.covariance.as_ref().map(|cov| predicted_dp_um(&s.workspace_js, cov)),
                    inside_arcsec: id.covariance.as_ref().map(|cov| predicted_dtheta_arcsec(&s.inside_js, cov)),
                    workspace_arcsec: id.covariance.as_ref().map(|cov| predicted_dtheta_arcsec(&s.workspace_js, cov)),
                    held: id.held.iter().map(|h| format!("{} ({})", h.label(), h.why)).collect(),
                    held_labels: id.held.iter().map(|h| h.label()).collect(),
                    directions: id.identifiability.directions.iter().map(|d| d.text.clone()).collect(),
                    direction_labels: id
                        .identifiability
                        .directions
                        .iter()
                        .map(|d| {
                            let kind = match d.kind {
                                DirectionKind::Unobservable => "unobservable",
                                DirectionKind::Weak => "weak",
                            };
                            // The words name the parameter first ("l3_1 cannot be told from ...").
                            let who = d.text.split_whitespace().next().map(str::to_string).unwrap_or_else(|| {
                                d.dominant.first().map_or("?".to_string(), |(j, _)| param_label(*j))
                            });
                            format!("{who} {kind}")
                        })
                        .collect(),
                    covariance: id.covariance,
                    failure: None,
                },
                Err(e) => MethodPrediction {
                    method: m,
                    inside: None,
                    workspace: None,
                    inside_arcsec: None,
                    workspace_arcsec: None,
                    held: vec![],
                    held_labels: vec![],
                    directions: vec![],
                    direction_labels: vec![],
                    covariance: None,
                    failure: Some(e.to_string()),
                },
            }
        })
        .collect())
}

/// A method's Monte Carlo outcome.
#[derive(Debug, Clone, PartialEq)]
pub struct MethodMonteCarlo {
    pub method: Method,
    /// Campaigns the method calibrated, and those it failed on.
    pub campaigns: usize,
    pub failures: usize,
    /// RMS over campaigns and poses of the position error left (um), in each campaign's
    /// measured frame (what the covariance predicts): at the plan's targets, over the workspace.
    pub inside_rms_um: f64,
    pub workspace_rms_um: f64,
    /// The same averaged prediction of the method's covariance (um), `None` without one.
    pub predicted_inside_rms_um: Option<f64>,
    pub predicted_workspace_rms_um: Option<f64>,
    /// RMS dtheta over campaigns and workspace poses (arcsec), and its prediction.
    pub workspace_theta_rms_arcsec: f64,
    pub predicted_workspace_theta_rms_arcsec: Option<f64>,
}

/// Mean squares of |dp| (mm^2) and of dtheta (rad^2) over poses of the stage `truth`
/// driven with `params`.
fn mean_sq(truth: &Prepared, params: &Prepared, poses: &[Pose]) -> Option<(f64, f64)> {
    let v: Vec<(f64, f64)> = poses.iter().filter_map(|t| target_error_prepared(truth, params, t)).collect();
    let n = v.len() as f64;
    (!v.is_empty())
        .then(|| (v.iter().map(|e| e.0 * e.0).sum::<f64>() / n, v.iter().map(|e| e.1 * e.1).sum::<f64>() / n))
}

/// One campaign's figures for one method: mean squares at the targets (|dp|), over the
/// workspace (|dp|, dtheta), and the predicted ones; None when it did not identify.
type Score = Option<(f64, (f64, f64), Option<(f64, f64, f64)>)>;

/// `n` simulated calibrations with the plan, campaign k seeded `stream_seed(seed, k)`.
#[allow(clippy::too_many_arguments)]
pub fn monte_carlo_methods(
    plan: &GridPlan,
    scenario: Scenario,
    tracker_um: f64,
    tolerance: &ParamVector,
    seed: u64,
    n: usize,
    methods: &[Method],
    s: &Scoring,
) -> Vec<MethodMonteCarlo> {
    let per_campaign: Vec<Vec<Score>> = (0..n)
        .into_par_iter()
        .map(|k| {
            let Ok(c) = campaign(plan, scenario, tracker_um, stream_seed(seed, k as u64)) else {
                return vec![None; methods.len()];
            };
            score_campaign(&c, tolerance, methods, s)
        })
        .collect();
    // Reduce in campaign order.
    methods.iter().enumerate().map(|(i, &m)| reduce(m, per_campaign.iter().map(|camp| camp[i]))).collect()
}

/// Each method's figures on one simulated campaign.
fn score_campaign(c: &crate::sim::Campaign, tolerance: &ParamVector, methods: &[Method], s: &Scoring) -> Vec<Score> {
    let Ok(assist) = campaign_assist(c) else { return vec![None; methods.len()] };
    let precision = campaign_precision(c);
    // The covariance describes the error against the true stage in the frames this
    // data set measures in (the world frame of its W points, its platform template).
    let floor = Prepared::new(&c.floor_params());
    methods
        .iter()
        .map(|&m| {
            let mut input = IdentifyInput::new(Params::nominal(), &c.grid, Some(&assist), precision);
            input.tolerance = *tolerance;
            let id = identify(&input, m).ok()?;
            let est = Prepared::new(&id.params);
            let pred = id.covariance.as_ref().map(|cov| {
                let (a, _) = predicted_dp_um(&s.inside_js, cov);
                let (b, _) = predicted_dp_um(&s.workspace_js, cov);
                let t = predicted_dtheta_arcsec(&s.workspace_js, cov);
                (a * a, b * b, t * t)
            });
            Some((mean_sq(&floor, &est, &s.inside)?.0, mean_sq(&floor, &est, &s.workspace)?, pred))
        })
        .collect()
}

/// One method's figures over the campaigns: the RMS of each, the campaigns that failed.
fn reduce(method: Method, scores: impl Iterator<Item = Score>) -> MethodMonteCarlo {
    let (mut a, mut b, mut pa, mut pb, mut ok, mut npred, mut fail) = (0.0, 0.0, 0.0, 0.0, 0usize, 0usize, 0);
    let (mut t, mut pt) = (0.0, 0.0);
    for score in scores {
        match score {
            Some((x, (y, theta), p)) => {
                a += x;
                b += y;
                t += theta;
                ok += 1;
                if let Some((u, v, w)) = p {
                    pa += u;
                    pb += v;
                    pt += w;
                    npred += 1;
                }
            }
            None => fail += 1,
        }
    }
    let rms = |s: f64, n: usize| if n == 0 { f64::NAN } else { (s / n as f64).sqrt() };
    MethodMonteCarlo {
        method,
        campaigns: ok,
        failures: fail,
        inside_rms_um: 1000.0 * rms(a, ok),
        workspace_rms_um: 1000.0 * rms(b, ok),
        predicted_inside_rms_um: (npred > 0).then(|| rms(pa, npred)),
        predicted_workspace_rms_um: (npred > 0).then(|| rms(pb, npred)),
        workspace_theta_rms_arcsec: rms(t, ok).to_degrees() * 3600.0,
        predicted_workspace_theta_rms_arcsec: (npred > 0).then(|| rms(pt, npred)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::jacobian;
    use crate::identify::tolerance;
    use crate::model::THETA0_DEG;
    use crate::region::MapArea;

    fn scoring(p: &Params, plan: &GridPlan) -> Scoring {
        let inside: Vec<Pose> = plan.commands(p).accepted.iter().map(|m| m.target).collect();
        let workspace: Vec<Pose> = MapArea::workspace_with_step(THETA0_DEG.to_radians(), 6.0)
            .unwrap()
            .nodes(p)
            .into_iter()
            .map(|(_, _, q)| q)
            .collect();
        Scoring {
            inside_js: inside.iter().filter_map(|q| jacobian(p, q)).collect(),
            workspace_js: workspace.iter().filter_map(|q| jacobian(p, q)).collect(),
            inside,
            workspace,
        }
    }

    #[test]
    fn fused_predicts_better_than_decoupled_and_monte_carlo_agrees_across_threads() {
        let p = Params::nominal();
        let plan = GridPlan::paper();
        let s = scoring(&p, &plan);
        let tol = tolerance(0.1, 0.1);
        let methods = [Method::Decoupled, Method::Fused];
        let pr = predict_methods(&plan, Scenario::Fig4, 10.0, &tol, 3, &methods, &s).unwrap();
        let (d, f) = (pr[0].workspace.unwrap().0, pr[1].workspace.unwrap().0);
        assert!(f < d, "fused {f} vs decoupled {d}");
        let run = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| monte_carlo_methods(&plan, Scenario::Fig4, 10.0, &tol, 5, 2, &methods[1..], &s))
        };
        let (a, b) = (run(1), run(2));
        assert_eq!(a, b);
        assert_eq!(a[0].campaigns, 2);
        // Two campaigns only (the test must stay quick): the realised error is within a
        // factor two of the prediction.
        let ratio = a[0].inside_rms_um / a[0].predicted_inside_rms_um.unwrap();
        assert!((0.5..2.0).contains(&ratio), "{a:?}");
    }
}
