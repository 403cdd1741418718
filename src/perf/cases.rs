//! The benchmark cases (the work an operator or a plan study waits for, each timed against an
//! independent numpy/scipy reference), each a function returning a [`PerfResult`].

use super::{PerfResult, time_runs};
use prrcal::analysis::maps::ErrorMap;
use prrcal::analysis::montecarlo::{campaign_assist, campaign_precision};
use prrcal::analysis::region::MapArea;
use prrcal::identify::{IdentifyInput, Method, PoseSigma, identify};
use prrcal::measure::AssistParams;
use prrcal::model::kinematics::Prepared;
use prrcal::model::{Joints, ParamKind, ParamVector, Params, Pose, THETA0_DEG, gauge};
use prrcal::rng::{normal, seeded, uniform};
use prrcal::session::derive::recompute;
use prrcal::session::read_session;
use prrcal::session::replay::compare;
use prrcal::sim::{Campaign, CampaignConfig, EvalSet, Scenario, evaluate, simulate};
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// How hard to run.
#[derive(Debug, Clone, Copy)]
pub struct Effort {
    pub warmup: usize,
    pub repeats: usize,
    /// Fraction of the full problem sizes (1.0 for the sizes the references were timed at).
    pub scale: f64,
}

impl Effort {
    pub const FULL: Effort = Effort { warmup: 2, repeats: 9, scale: 1.0 };
    pub const QUICK: Effort = Effort { warmup: 1, repeats: 3, scale: 0.1 };

    pub fn size(&self, n: usize) -> usize {
        ((n as f64 * self.scale).round() as usize).max(1)
    }
}

/// `n` poses spread uniformly over the 15 mm circle at theta0 +- 3 deg (seeded).
pub fn workspace_poses(n: usize, seed: u64) -> Vec<Pose> {
    let mut rng = seeded(seed);
    (0..n)
        .map(|_| {
            let r = 15.0 * uniform(&mut rng, 0.0, 1.0).sqrt();
            let a = uniform(&mut rng, 0.0, std::f64::consts::TAU);
            Pose::from_deg(r * a.cos(), r * a.sin(), THETA0_DEG + uniform(&mut rng, -3.0, 3.0))
        })
        .collect()
}

/// A stage with manufacturing errors of the paper's Fig. 3 size (0.1 deg, 0.01 mm sd).
pub fn perturbed_stage(seed: u64) -> Params {
    let mut rng = seeded(seed);
    let dq = ParamVector::from_fn(|j, _| {
        let sd = if ParamKind::ALL[j % 7].is_angle() { 0.1f64.to_radians() } else { 0.01 };
        sd * normal(&mut rng)
    });
    Params::nominal().perturbed(&dq)
}

/// Sum of all joints (a checksum that depends on every result, order-independent in value
/// because each chunk's sum is reduced in index order).
fn sum_joints(q: &[Joints]) -> f64 {
    q.iter().map(|j| j.0[0] + j.0[1] + j.0[2]).sum()
}

/// Case 1: IK for 1,000,000 poses over the 15 mm circle at theta0 +- 3 deg, both cores.
pub fn ik(effort: Effort) -> PerfResult {
    let n = effort.size(1_000_000);
    let poses = workspace_poses(n, 1);
    let k = Prepared::new(&Params::nominal());
    let mut out = vec![Joints::default(); n];
    let (times, checksum) = time_runs(effort.warmup, effort.repeats, || {
        out.par_chunks_mut(4096).zip(poses.par_chunks(4096)).for_each(|(o, p)| {
            for (oi, pi) in o.iter_mut().zip(p) {
                // Every pose of the 15 mm circle is reachable; a failure shows as NaN in the checksum.
                *oi = k.inverse(pi).unwrap_or(Joints([f64::NAN; 3]));
            }
        });
        sum_joints(&out)
    });
    PerfResult {
        name: "ik",
        what: format!("inverse kinematics, {n} poses in the 15 mm circle at theta0 +- 3 deg"),
        items: n,
        times_s: times,
        reference_s: Some(0.30 * n as f64 / 1e6),
        target_speedup: Some(10.0),
        budget_s: None,
        checksum,
    }
}

/// Case 2: FK for 100,000 joint vectors, seeded at the target: joints by nominal IK, pose
/// by the perturbed stage (the work `evaluate` does), both cores.
pub fn fk(effort: Effort) -> PerfResult {
    let n = effort.size(100_000);
    let targets = workspace_poses(n, 2);
    let nominal = Prepared::new(&Params::nominal());
    let truth = Prepared::new(&perturbed_stage(3));
    let q: Vec<Joints> = targets.iter().map(|t| nominal.inverse(t).expect("15 mm circle is reachable")).collect();
    let mut out = vec![Pose::default(); n];
    let (times, checksum) = time_runs(effort.warmup, effort.repeats, || {
        out.par_chunks_mut(1024).zip(q.par_chunks(1024).zip(targets.par_chunks(1024))).for_each(|(o, (qs, ts))| {
            for ((oi, qi), ti) in o.iter_mut().zip(qs).zip(ts) {
                *oi = truth.forward(qi, ti).unwrap_or(Pose::new(f64::NAN, f64::NAN, f64::NAN));
            }
        });
        out.iter().map(|p| p.x + p.y + p.theta).sum()
    });
    PerfResult {
        name: "fk",
        what: format!("forward kinematics (Newton, seeded at the target), {n} joint vectors"),
        items: n,
        times_s: times,
        reference_s: Some(0.38 * n as f64 / 1e5),
        target_speedup: Some(50.0),
        budget_s: None,
        checksum,
    }
}

/// Case 3: the J-based error map (paper Eq. 12, Fig. 8's scenario: every angle 0.01 deg,
/// every length 0.01 mm) on a 201 x 201 lattice over the reachable workspace at theta0.
pub fn error_map(effort: Effort) -> PerfResult {
    let side = if effort.scale >= 1.0 { 201 } else { 61 };
    let step = 80.0 / (side - 1) as f64;
    let region = MapArea::workspace_with_step(THETA0_DEG.to_radians(), step).expect("valid lattice");
    let dq = prrcal::identify::tolerance(0.01, 0.01);
    let p = Params::nominal();
    let (times, checksum) = time_runs(effort.warmup, effort.repeats, || {
        let m = ErrorMap::predicted(&p, &region, &dq).expect("the workspace is not empty");
        m.points().iter().map(|(_, _, e)| e.dp_mm()).sum()
    });
    PerfResult {
        name: "error_map",
        what: format!("J-based error map, {side} x {side} lattice over the reachable workspace"),
        items: side * side,
        times_s: times,
        reference_s: Some(0.050 * (side * side) as f64 / 40_000.0),
        target_speedup: Some(10.0),
        budget_s: None,
        checksum,
    }
}

/// A simulated paper campaign (Fig. 4 scenario: 49-point plan, 10 um tracker, 4 rounds)
/// and what identification needs from it.
fn paper_campaign(seed: u64) -> (Campaign, AssistParams, PoseSigma) {
    let c = simulate(&CampaignConfig::paper(Scenario::Fig4, seed)).expect("the paper campaign simulates");
    let a = campaign_assist(&c).expect("the simulated assistant points derive");
    let precision = campaign_precision(&c);
    (c, a, precision)
}

/// Case 4: identification on the 49-point plan (one campaign). First what the
/// numpy references time: the paper's Eq. 14 solve alone, and the nonlinear fit alone
/// (start point, free-set selection, Levenberg-Marquardt). Then each method's whole
/// `identify` call (fit, covariance, identifiability and residual reports), which does more
/// than the references and so is reported without one.
pub fn identification(effort: Effort) -> Vec<PerfResult> {
    use prrcal::identify::stages;
    let (c, a, precision) = paper_campaign(11);
    let mut input = IdentifyInput::new(Params::nominal(), &c.grid, Some(&a), precision);
    // The fit, its covariance and the identifiability report: what the operator waits for
    // after the last move. The predicted error over the workspace is timed on its own.
    input.regions.clear();
    let obs = stages::usable(&input.nominal, input.grid).expect("the paper campaign is usable");
    let mut out = Vec::new();
    let (times, checksum) = time_runs(effort.warmup, effort.repeats * 10, || {
        let step = stages::eq14(&input.nominal, &obs.obs).expect("Eq. 14 solves the paper campaign");
        step.delta.sum()
    });
    out.push(PerfResult {
        name: "identify_eq14",
        what: format!(
            "paper Eq. 14 alone: FK to the reached poses, three {}x7 systems, SVD pseudo-inverse",
            obs.obs.len()
        ),
        items: 1,
        times_s: times,
        reference_s: Some(0.6e-3),
        target_speedup: Some(50.0),
        budget_s: None,
        checksum,
    });
    let (times, checksum) = time_runs(effort.warmup, effort.repeats * 3, || {
        let f = stages::fit(&input, &obs, Method::Nonlinear).expect("the paper campaign fits");
        f.fitted.to_vector().sum()
    });
    out.push(PerfResult {
        name: "identify_nonlin_fit",
        what: "nonlinear fit alone: free-set selection and Levenberg-Marquardt from nominal to the fitted parameters"
            .into(),
        items: 1,
        times_s: times,
        reference_s: Some(18e-3),
        target_speedup: Some(50.0),
        budget_s: None,
        checksum,
    });
    out.extend(Method::ALL.iter().map(|&m| {
        let (times, checksum) = time_runs(effort.warmup, effort.repeats, || {
            let id = identify(&input, m).expect("the paper campaign identifies");
            id.params.to_vector().sum()
        });
        let name = match m {
            Method::Decoupled => "identify_decoupled",
            Method::Nonlinear => "identify_nonlinear",
            Method::DecoupledIterated => "identify_dec_iter",
            Method::Combined => "identify_combined",
            Method::PaperReplace => "identify_paper_rep",
            Method::Fused => "identify_fused",
        };
        PerfResult {
            name,
            what: format!(
                "whole identify --method {} (fit + covariance + identifiability + residual reports)",
                m.name()
            ),
            items: 1,
            times_s: times,
            target_speedup: None,
            budget_s: None,
            reference_s: None,
            checksum,
        }
    }));
    out
}

/// Lattice step of the Monte Carlo's evaluation (mm): the 1 mm lattice the methods'
/// predictions use (`identify::Region::standard`), a quarter of the 0.5 mm lattice of
/// `prrcal evaluate`. The error fields are smooth, so the lattice RMS has converged: over
/// 40 simulated calibrations (nonlinear and fused, Fig. 4) x 4 regions the two lattices'
/// RMS differ by 1.6 % at worst, against a 20-30 % spread of the RMS between campaigns.
pub const MC_EVAL_STEP_MM: f64 = 1.0;

/// What each calibration of the Monte Carlo identifies with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum McIdentify {
    /// The fit alone (rank test, Levenberg-Marquardt, gauges): the parameters the
    /// evaluation needs, the work the numpy reference's identification does.
    Fit,
    /// The whole `identify` call (covariance, identifiability and residual reports too).
    Whole,
}

/// Case 5: a Monte Carlo of complete simulated calibrations (simulate the campaign, derive
/// the assistant parameters when the method uses them, identify, evaluate the true
/// residual on the standard regions), parallel over campaigns with one seed per campaign
/// index, reduced in index order.
pub fn monte_carlo(effort: Effort, method: Method, how: McIdentify) -> PerfResult {
    use prrcal::identify::stages;
    let n = effort.size(200);
    let set = EvalSet::with_step(MC_EVAL_STEP_MM);
    let (times, checksum) = time_runs(effort.warmup.min(1), effort.repeats.min(5), || {
        let rms: Vec<f64> = (0..n as u64)
            .into_par_iter()
            .map(|k| {
                let c =
                    simulate(&CampaignConfig::paper(Scenario::Fig4, 1000 + k)).expect("the paper campaign simulates");
                // nonlinear is grid-only: it has no use for the assistant measurements.
                let a =
                    method.needs_assist().then(|| campaign_assist(&c).expect("the simulated assistant points derive"));
                let mut input = IdentifyInput::new(Params::nominal(), &c.grid, a.as_ref(), campaign_precision(&c));
                // The true residual is measured, so the predicted one is not needed here.
                input.regions.clear();
                let params = match how {
                    McIdentify::Fit => {
                        let obs = stages::usable(&input.nominal, input.grid).expect("the paper campaign is usable");
                        let f = stages::fit(&input, &obs, method).expect("the paper campaign fits");
                        gauge::guide_gauge(&f.fitted)
                    }
                    McIdentify::Whole => identify(&input, method).expect("the paper campaign identifies").params,
                };
                let e = evaluate(&c.floor_params(), &params, &set);
                e.regions.iter().filter_map(|r| r.figure.map(|f| f.rms_um)).sum::<f64>()
            })
            .collect();
        rms.iter().sum()
    });
    let (name, reference_s, target_speedup) = match (method, how) {
        (Method::Fused, McIdentify::Fit) => ("montecarlo_fused", Some(3.6 * n as f64 / 200.0), Some(50.0)),
        (Method::Fused, McIdentify::Whole) => ("montecarlo_fused_whole", None, None),
        (_, McIdentify::Fit) => ("montecarlo_nonlin", Some(3.6 * n as f64 / 200.0), Some(50.0)),
        (_, McIdentify::Whole) => ("montecarlo_nonlin_whole", None, None),
    };
    let identify_what = match how {
        McIdentify::Fit => "fit",
        McIdentify::Whole => "whole identify call",
    };
    PerfResult {
        name,
        what: format!(
            "{n} simulated calibrations (simulate, {} {identify_what}, evaluate {} targets at {MC_EVAL_STEP_MM} mm)",
            method.name(),
            set.n_distinct()
        ),
        items: n,
        times_s: times,
        reference_s,
        target_speedup,
        budget_s: None,
        checksum,
    }
}

/// Case 8: `advise --shortest`'s search, in process: every plan of the default family
/// simulated and identified once, for the default plan's own bound over r15 +- 3 deg.
pub fn shortest(effort: Effort) -> PerfResult {
    use prrcal::analysis::shortest::{Family, Setting, Target, search};
    let target = Target { region: prrcal::identify::Region::disc(15.0), um: 2.25, arcsec: Some(15.0) };
    let (family, setting) = (Family::default(), Setting::default());
    let plans = family.plans().len();
    let (times, checksum) = time_runs(effort.warmup.min(1), effort.repeats.min(5), || {
        let found = search(&target, &family, &setting).expect("the default family searches");
        found.assessed.iter().filter_map(|a| a.predicted.as_ref()).map(|p| p.rms_upper95_um).sum::<f64>()
            + found.chosen.unwrap_or(0) as f64
    });
    PerfResult {
        name: "shortest_search",
        what: format!(
            "advise --shortest, 2.25 um / 15 arcsec over r15: of {plans} plans, in order of bench time, each simulated and \
             identified (fused) up to the first that meets it"
        ),
        items: plans,
        times_s: times,
        reference_s: None,
        target_speedup: None,
        budget_s: None,
        checksum,
    }
}

/// The largest session file in `sessions/` (of the current folder, else of this source tree).
pub fn largest_session() -> Option<PathBuf> {
    let dirs = [PathBuf::from("sessions"), Path::new(env!("CARGO_MANIFEST_DIR")).join("sessions")];
    let dir = dirs.iter().find(|d| d.is_dir())?;
    std::fs::read_dir(dir)
        .ok()?
        .filter_map(|e| e.ok())
        .filter(|e| e.path().extension().is_some_and(|x| x == "ron"))
        .max_by_key(|e| e.metadata().map(|m| m.len()).unwrap_or(0))
        .map(|e| e.path())
}

/// Case 6: `replay --check` of the largest shipped session, in process: read and parse the
/// file, recompute every derived result from the raw captures, compare with the stored ones.
pub fn replay(effort: Effort) -> Option<PerfResult> {
    let path = largest_session()?;
    let bytes = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
    let (times, checksum) = time_runs(effort.warmup, effort.repeats, || {
        let s = read_session(&path).expect("shipped sessions load");
        let r = recompute(&s, None).expect("shipped sessions replay");
        let diffs = compare(&s.results, &r.results);
        diffs.len() as f64 + r.chosen.map(|p| p.to_vector().sum()).unwrap_or(0.0)
    });
    Some(PerfResult {
        name: "replay_check",
        what: format!("replay --check of {} ({} kB)", path.display(), bytes / 1024),
        items: 1,
        times_s: times,
        reference_s: None,
        target_speedup: None,
        budget_s: Some(0.050),
        checksum,
    })
}

/// Case 7: one frame of each workbench step at 160x48 on ratatui's TestBackend (the App is
/// walked through a whole simulated calibration first, so every step has its data).
pub fn tui_frames(effort: Effort) -> Vec<PerfResult> {
    use crate::tui::action::Action;
    use crate::tui::state::{App, MemoryStore, RunConfig};
    use crate::tui::{run_jobs_inline, update::update, view};
    use ratatui::{Terminal, backend::TestBackend};
    let config = RunConfig {
        session_path: std::env::temp_dir().join("prrcal-perf-session.ron"),
        move_delay: std::time::Duration::ZERO,
        seed: 3,
    };
    let mut app = App::new(config, Box::new(MemoryStore::default()));
    let act = |app: &mut App, actions: &[Action]| {
        for a in actions {
            update(app, a.clone());
            run_jobs_inline(app);
        }
    };
    let theme = view::Theme::plain();
    let mut term = Terminal::new(TestBackend::new(160, 48)).expect("a test backend never fails");
    let repeats = (effort.repeats * 20).max(20);
    let mut out = Vec::new();
    let script: [&[Action]; 8] = [
        &[],
        &[Action::Confirm, Action::Confirm],
        &[Action::NextStep, Action::Confirm],
        &[Action::NextStep],
        &[Action::NextStep, Action::Confirm],
        &[Action::NextStep, Action::Confirm],
        &[Action::NextStep, Action::Confirm],
        &[Action::NextStep, Action::Confirm],
    ];
    for (k, actions) in script.iter().enumerate() {
        act(&mut app, actions);
        let (times, checksum) = time_runs(effort.warmup.max(3), repeats, || {
            term.draw(|f| view::render(f, &app, &theme)).expect("a test backend never fails");
            term.backend().buffer().content.len() as f64
        });
        out.push(PerfResult {
            name: FRAME_NAMES[k],
            what: format!("one frame of step {} ({}) at 160x48", k + 1, app.step.title()),
            items: 1,
            times_s: times,
            reference_s: None,
            target_speedup: None,
            budget_s: Some(0.005),
            checksum,
        });
    }
    out
}

const FRAME_NAMES: [&str; 8] = [
    "frame_1_session",
    "frame_2_world",
    "frame_3_assist",
    "frame_4_plan",
    "frame_5_moves",
    "frame_6_identify",
    "frame_7_validate",
    "frame_8_export",
];

/// The groups of cases, by the name prefix `--only` selects them with.
pub const GROUPS: [&str; 8] = ["ik", "fk", "error_map", "identify", "montecarlo", "shortest", "replay", "frame"];

/// The cases of the selected groups (all when `only` is empty), in the order of [`GROUPS`].
pub fn all(effort: Effort, only: &[String]) -> Vec<PerfResult> {
    let want = |g: &str| only.is_empty() || only.iter().any(|o| o == g);
    let mut out = Vec::new();
    if want("ik") {
        out.push(ik(effort));
    }
    if want("fk") {
        out.push(fk(effort));
    }
    if want("error_map") {
        out.push(error_map(effort));
    }
    if want("identify") {
        out.extend(identification(effort));
    }
    if want("montecarlo") {
        for how in [McIdentify::Fit, McIdentify::Whole] {
            out.push(monte_carlo(effort, Method::Nonlinear, how));
            out.push(monte_carlo(effort, Method::Fused, how));
        }
    }
    if want("shortest") {
        out.push(shortest(effort));
    }
    if want("replay") {
        out.extend(replay(effort));
    }
    if want("frame") {
        out.extend(tui_frames(effort));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tiny_runs_produce_finite_checksums() {
        let e = Effort { warmup: 0, repeats: 1, scale: 1e-4 };
        for r in [ik(e), fk(e), error_map(Effort { warmup: 0, repeats: 1, scale: 0.1 })].into_iter().chain(replay(e)) {
            assert!(r.checksum.is_finite(), "{}: {}", r.name, r.checksum);
            assert_eq!(r.times_s.len(), 1);
        }
    }

    #[test]
    fn parallel_ik_is_bit_identical_to_serial() {
        let poses = workspace_poses(5000, 9);
        let k = Prepared::new(&Params::nominal());
        let serial: Vec<Joints> = poses.iter().map(|p| k.inverse(p).unwrap()).collect();
        let par: Vec<Joints> = poses.par_iter().map(|p| k.inverse(p).unwrap()).collect();
        assert_eq!(serial, par);
    }
}
