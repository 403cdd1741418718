//! A whole simulated calibration campaign, measured as on the real bench:
//! assistant points over several rounds at home (with the joint readings there), then the
//! grid moves of a plan commanded by nominal IK, each pose measured by the tracker (P,
//! C1..C3), brought into the world frame built from the measured W points and fitted to
//! the as-built platform template (docs/model.md#measured-poses), then a validation set
//! commanded with the calibration under test (`CampaignConfig::validate_with`) and, when asked
//! for, an ISO 9283 pose test with the same parameters (`CampaignConfig::iso9283`).
//!
//! Grid and validation targets are approached from below (a pre-position first), so that a
//! stage with reversal error is calibrated and validated on one side; the ISO test alternates
//! the sides.

use super::scenario::Scenario;
use super::stage::{SimStage, assistant_labels};
use crate::bench::{Bench, BenchError, Stop, capture_stop};
use crate::measure::approach::Approach;
use crate::measure::grid_plan::{GridPlan, PlannedMove, RejectedTarget};
use crate::measure::iso9283::{IsoPlan, IsoStop};
use crate::measure::labels::{PLATFORM_LABELS, mean_point, platform_xy};
use crate::measure::platform_fit::{FitError, PlatformTemplate};
use crate::measure::world_frame::{FrameError, WorldFrame};
use crate::measure::{GridObservation, TrackerPoint};
use crate::model::nongeometric::Imperfections;
use crate::model::params::wrap_pi;
use crate::model::{Joints, Params, Pose, home, inverse};
use thiserror::Error;

/// Why a campaign could not run.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CampaignError {
    #[error(transparent)]
    Bench(#[from] BenchError),
    #[error("world frame: {0}")]
    Frame(#[from] FrameError),
    #[error("platform fit: {0}")]
    Fit(#[from] FitError),
    #[error("no reading of `{0}` among the assistant points")]
    Missing(String),
}

/// What to simulate.
#[derive(Debug, Clone, PartialEq)]
pub struct CampaignConfig {
    pub scenario: Scenario,
    pub seed: u64,
    /// Rounds of assistant measurements (each label measured once per round).
    pub rounds: usize,
    /// Tracker noise per coordinate (um).
    pub tracker_sd_um: f64,
    /// The grid used for identification.
    pub plan: GridPlan,
    /// A different set of targets, for validation.
    pub validation: GridPlan,
    /// The parameters the validation moves are commanded with: the calibration to
    /// validate (the paper's Figs. 15-18 measure the stage driven with it). `None`: the
    /// nominal ones, which validate nothing (there is no measured after).
    pub validate_with: Option<Params>,
    /// Tracker readings of each platform point per grid target (averaged).
    pub grid_rounds: usize,
    /// Distance of W_csx and W_csy from W_cso (mm; the paper's 20).
    pub w_axis_mm: f64,
    /// The stage's imperfections (repeatability, reversal, encoder, drift); ideal in
    /// [`CampaignConfig::paper`], so that the reference comparisons hold.
    pub stage: Imperfections,
    /// An ISO 9283 pose test after the validation set, commanded with `validate_with`.
    pub iso9283: Option<IsoPlan>,
}

impl CampaignConfig {
    /// The paper's campaign: 4 rounds, 10 um tracker, Fig. 7 plan, validation on the
    /// interleaved lattice.
    pub fn paper(scenario: Scenario, seed: u64) -> CampaignConfig {
        let plan = GridPlan::paper();
        CampaignConfig {
            scenario,
            seed,
            rounds: 4,
            tracker_sd_um: super::stage::TRACKER_SD_UM,
            validation: plan.interleaved(),
            validate_with: None,
            plan,
            grid_rounds: 1,
            w_axis_mm: super::stage::W_AXIS_MM,
            stage: Imperfections::ideal(),
            iso9283: None,
        }
    }
}

/// One stop of an ISO 9283 test as measured, with the truth beside it.
#[derive(Debug, Clone, PartialEq)]
pub struct IsoRecord {
    pub stop: IsoStop,
    /// Target, the joints the encoders read, the measured pose.
    pub obs: GridObservation,
    /// Raw tracker readings of P, C1..C3 (tracker frame).
    pub points: Vec<TrackerPoint>,
    /// The pose a perfect tracker would have measured: the true pose in the world frame and
    /// platform template this campaign measured in (for scoring only).
    pub true_measured: Pose,
}

/// A simulated data set and its truth.
#[derive(Debug, Clone, PartialEq)]
pub struct Campaign {
    pub config: CampaignConfig,
    /// The hidden true parameters (docs/model.md#gauges).
    pub truth: Params,
    /// Every assistant reading (tracker frame), round after round.
    pub assistant_points: Vec<TrackerPoint>,
    /// Joint readings at the assistant pose.
    pub assistant_joints: Joints,
    /// The true pose at which the assistant points were taken.
    pub assistant_pose: Pose,
    /// The world frame as measured (mean W points over rounds).
    pub world: WorldFrame,
    /// The as-built platform template from the assistant measurement.
    pub template: PlatformTemplate,
    /// Grid moves: target, joints commanded (nominal IK), measured pose.
    pub grid: Vec<GridObservation>,
    /// True pose at each grid move (for scoring only).
    pub grid_true: Vec<Pose>,
    /// Raw tracker readings of P, C1..C3 at each grid move (tracker frame).
    pub grid_points: Vec<Vec<TrackerPoint>>,
    pub grid_rejected: Vec<RejectedTarget>,
    pub validation: Vec<GridObservation>,
    pub validation_true: Vec<Pose>,
    pub validation_rejected: Vec<RejectedTarget>,
    /// How the measured world frame sits in the true one, in the plane: a true world point
    /// w appears at `R(psi) w + shift` (the error of building the frame from noisy W points).
    pub frame_error: PlanarTransform,
    /// The ISO 9283 test's stops (empty without `config.iso9283`).
    pub iso: Vec<IsoRecord>,
    /// The stage's clock at the middle of the grid moves (s): the drifting stage as the
    /// calibration saw it.
    pub grid_mid_s: f64,
    /// The stage's clock at the end of the campaign (s).
    pub elapsed_s: f64,
}

/// A planar rigid transform `w -> R(angle) w + shift`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanarTransform {
    pub angle: f64,
    pub shift_mm: [f64; 2],
}

impl PlanarTransform {
    pub fn apply(&self, w: [f64; 2]) -> [f64; 2] {
        let (s, c) = self.angle.sin_cos();
        [c * w[0] - s * w[1] + self.shift_mm[0], s * w[0] + c * w[1] + self.shift_mm[1]]
    }
}

/// Which measured-frame errors [`Campaign::floor_params_with`] applies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FloorShare {
    /// The world frame's and the platform template's.
    Both,
    WorldFrame,
    Template,
}

impl Campaign {
    /// The true stage described in the frames this data set measures in: the world frame
    /// built from the noisy W points and the platform frame of the noisy template. No
    /// identification from this data can do better; `evaluate(truth, floor_params())` is
    /// the accuracy floor the world frame and the template set.
    pub fn floor_params(&self) -> Params {
        self.floor_params_with(FloorShare::Both)
    }

    /// The true parameters as the grid saw them: its linkages drifted to the middle of the
    /// grid moves, its encoder offsets those of a stage approached from below (half the
    /// reversal), as the grid and validation approach it; the truth itself on an ideal stage.
    pub fn truth_during_grid(&self) -> Params {
        let k = &self.config.stage;
        k.approached_from_below(&k.drifted(&self.truth, self.grid_mid_s / 3600.0))
    }

    /// [`Campaign::floor_params`] with only the world frame's error, only the template's, or
    /// both: which of the two sets the floor.
    pub fn floor_params_with(&self, share: FloorShare) -> Params {
        let frame = matches!(share, FloorShare::Both | FloorShare::WorldFrame);
        let template = matches!(share, FloorShare::Both | FloorShare::Template);
        let t = if frame { self.frame_error } else { PlanarTransform { angle: 0.0, shift_mm: [0.0, 0.0] } };
        // Template frame inside the true platform frame: fit the template to the true
        // local points (origin P, x axis C1 -> C2 of the truth).
        let true_tpl = PlatformTemplate::from_params(&self.truth);
        let local = if template { self.template.fit(true_tpl.points).unwrap_or_default() } else { Pose::default() };
        let (sp, cp) = local.theta.sin_cos();
        let mut p = self.truth_during_grid();
        for ch in &mut p.chains {
            let a = t.apply([ch.xa, ch.ya]);
            ch.xa = a[0];
            ch.ya = a[1];
            ch.alpha += t.angle;
            // C_i relative to P in the true platform frame, then in the template's frame.
            let (sb, cb) = ch.beta.sin_cos();
            let d = [-ch.l3 * cb - local.x, -ch.l3 * sb - local.y];
            let c_new = [cp * d[0] + sp * d[1], -sp * d[0] + cp * d[1]];
            ch.l3 = c_new[0].hypot(c_new[1]);
            ch.beta += wrap_pi((-c_new[1]).atan2(-c_new[0]) - ch.beta);
        }
        p
    }
}

/// The world frame from the mean W points of a set of readings.
pub fn world_from_points(points: &[TrackerPoint]) -> Result<WorldFrame, CampaignError> {
    let get = |l: &str| mean_point(points, l).ok_or_else(|| CampaignError::Missing(l.to_string()));
    Ok(WorldFrame::from_points(get("W_cso")?, get("W_csx")?, get("W_csy")?)?)
}

/// Measure every label `rounds` times (round after round).
pub fn measure_rounds<B: Bench>(
    bench: &mut B,
    labels: &[String],
    rounds: usize,
) -> Result<Vec<TrackerPoint>, BenchError> {
    let mut out = Vec::with_capacity(labels.len() * rounds);
    for _ in 0..rounds {
        for l in labels {
            out.push(bench.measure(l)?);
        }
    }
    Ok(out)
}

/// Run the moves of a checked plan, each approached from below, and measure each pose
/// (tracker -> world -> rigid fit). Returns the observations and the raw readings per move.
pub fn measure_moves<B: Bench>(
    bench: &mut B,
    moves: &[PlannedMove],
    world: &WorldFrame,
    template: &PlatformTemplate,
    rounds: usize,
) -> Result<(Vec<GridObservation>, Vec<Vec<TrackerPoint>>), CampaignError> {
    let mut obs = Vec::with_capacity(moves.len());
    let mut raw = Vec::with_capacity(moves.len());
    for (k, m) in moves.iter().enumerate() {
        let stop = Stop { readings: rounds.max(1), ..Stop::new(m.target, m.q, Approach::FromBelow) };
        let c = capture_stop(bench, k, &stop, &mut |_| {})?;
        let measured = template.fit_near(platform_xy(&c.points, world), m.target.theta)?;
        obs.push(GridObservation { target: m.target, q: c.q_read, measured });
        raw.push(c.points);
    }
    Ok((obs, raw))
}

/// Simulate a whole campaign. Seeded: the same config gives the same data bit for bit.
pub fn simulate(cfg: &CampaignConfig) -> Result<Campaign, CampaignError> {
    let mut stage = SimStage::of_scenario(cfg.scenario, cfg.seed, cfg.tracker_sd_um)?
        .with_w_axis_mm(cfg.w_axis_mm)
        .with_imperfections(cfg.stage);
    let truth = *stage.truth();
    let nominal = Params::nominal();

    // Assistant measurement at home, commanded by nominal IK.
    let h = home();
    let q_home = inverse(&nominal, &h).map_err(BenchError::from)?;
    let assistant_joints = stage.move_to(&q_home, &h)?;
    let assistant_pose = stage.true_pose();
    let assistant_points = measure_rounds(&mut stage, &assistant_labels(), cfg.rounds.max(1))?;
    let world = world_from_points(&assistant_points)?;
    let seen = |w: [f64; 2]| {
        let m = world.to_world(stage.to_tracker([w[0], w[1], 0.0]));
        [m[0], m[1]]
    };
    let (o, x) = (seen([0.0, 0.0]), seen([1000.0, 0.0]));
    let frame_error = PlanarTransform { angle: (x[1] - o[1]).atan2(x[0] - o[0]), shift_mm: o };
    let template = PlatformTemplate::from_world(platform_xy(&assistant_points, &world))?;

    let run = |stage: &mut SimStage, plan: &GridPlan, commanded: &Params| -> Result<_, CampaignError> {
        let report = plan.commands(commanded);
        let mut truths = Vec::with_capacity(report.accepted.len());
        let mut obs = Vec::with_capacity(report.accepted.len());
        let mut raw = Vec::with_capacity(report.accepted.len());
        let start = stage.elapsed_s();
        for m in &report.accepted {
            let (o, r) = measure_moves(stage, std::slice::from_ref(m), &world, &template, cfg.grid_rounds)?;
            truths.push(stage.true_pose());
            obs.extend(o);
            raw.extend(r);
        }
        let mid_s = 0.5 * (start + stage.elapsed_s());
        Ok((obs, truths, raw, report.rejected, mid_s))
    };
    let (grid, grid_true, grid_points, grid_rejected, grid_mid_s) = run(&mut stage, &cfg.plan, &nominal)?;
    let commanded = cfg.validate_with.as_ref().unwrap_or(&nominal);
    let (validation, validation_true, _, validation_rejected, _) = run(&mut stage, &cfg.validation, commanded)?;
    let iso = match &cfg.iso9283 {
        Some(plan) => iso_test(&mut stage, plan, &cfg.validation, commanded, &world, &template)?,
        None => Vec::new(),
    };
    Ok(Campaign {
        config: cfg.clone(),
        truth,
        assistant_points,
        assistant_joints,
        assistant_pose,
        world,
        template,
        grid,
        grid_true,
        grid_points,
        grid_rejected,
        validation,
        validation_true,
        validation_rejected,
        frame_error,
        iso,
        grid_mid_s,
        elapsed_s: stage.elapsed_s(),
    })
}

/// The disc an ISO 9283 test is run in: the validated region (the validation plan's first
/// layer: its radius and orientation).
pub fn iso_region(validation: &GridPlan) -> (f64, f64) {
    validation.layers.first().map_or((10.0, crate::model::THETA0_DEG), |l| (l.radius_mm, l.theta_deg))
}

/// Run an ISO 9283 test: every stop approached from its side, commanded with `commanded`,
/// measured like the grid, and the true pose in the measured frames beside it.
fn iso_test(
    stage: &mut SimStage,
    plan: &IsoPlan,
    validation: &GridPlan,
    commanded: &Params,
    world: &WorldFrame,
    template: &PlatformTemplate,
) -> Result<Vec<IsoRecord>, CampaignError> {
    let (radius, theta) = iso_region(validation);
    let poses = plan.test_poses(radius, theta);
    let q: Vec<Joints> =
        poses.iter().map(|p| inverse(commanded, p)).collect::<Result<_, _>>().map_err(BenchError::from)?;
    let mut out = Vec::with_capacity(plan.poses * plan.cycles);
    for (k, stop) in plan.stops().into_iter().enumerate() {
        let (target, qc) = (poses[stop.pose], q[stop.pose]);
        let at = Stop { readings: plan.readings.max(1), ..Stop::new(target, qc, stop.approach) };
        let c = capture_stop(stage, k, &at, &mut |_| {})?;
        let (read, points) = (c.q_read, c.points);
        let measured = template.fit_near(platform_xy(&points, world), target.theta)?;
        let exact: Vec<TrackerPoint> = PLATFORM_LABELS
            .iter()
            .filter_map(|l| {
                let t = stage.to_tracker(stage.world_point(l)?);
                Some(TrackerPoint { label: l.to_string(), x_mm: t[0], y_mm: t[1], z_mm: t[2] })
            })
            .collect();
        let true_measured = template.fit_near(platform_xy(&exact, world), target.theta)?;
        out.push(IsoRecord { stop, obs: GridObservation { target, q: read, measured }, points, true_measured });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rms(v: impl Iterator<Item = f64>) -> f64 {
        let (s, n) = v.fold((0.0, 0.0), |(s, n), x| (s + x * x, n + 1.0));
        (s / n).sqrt()
    }

    #[test]
    fn campaign_is_reproducible_bit_for_bit() {
        let cfg = CampaignConfig::paper(Scenario::Fig4, 42);
        let a = simulate(&cfg).unwrap();
        let b = simulate(&cfg).unwrap();
        assert_eq!(a, b);
        assert_eq!(a.grid.len(), 49);
        assert_eq!(a.assistant_points.len(), 4 * assistant_labels().len());
        assert!(!a.validation.is_empty());
        let c = simulate(&CampaignConfig::paper(Scenario::Fig4, 43)).unwrap();
        assert_ne!(a.grid[0].measured, c.grid[0].measured);
    }

    #[test]
    fn measured_poses_track_the_true_poses_within_tracker_noise() {
        let c = simulate(&CampaignConfig::paper(Scenario::Fig3, 7)).unwrap();
        // Position: four points of 10 um plus the world-frame error: tens of um at most.
        let dp = rms(c.grid.iter().zip(&c.grid_true).map(|(o, t)| (o.measured.x - t.x).hypot(o.measured.y - t.y)));
        let dth = rms(c.grid.iter().zip(&c.grid_true).map(|(o, t)| o.measured.theta - t.theta));
        assert!(dp < 0.03, "rms position error of measured poses {dp} mm");
        assert!(dth.to_degrees() * 3600.0 < 200.0, "rms theta error {} arcsec", dth.to_degrees() * 3600.0);
        // The uncalibrated stage misses its targets by far more than that in fig3.
        let miss = rms(c.grid.iter().zip(&c.grid_true).map(|(o, t)| (o.target.x - t.x).hypot(o.target.y - t.y)));
        assert!(miss > 3.0 * dp, "{miss} vs {dp}");
    }

    #[test]
    fn floor_params_reproduce_the_measured_poses() {
        // Commanded joints through the floor parameters' FK give the measured pose up to
        // the grid's own tracker noise: the floor stage is the truth in the measured frames.
        let c = simulate(&CampaignConfig::paper(Scenario::Fig3, 5)).unwrap();
        let floor = c.floor_params();
        let mut cfg = c.config.clone();
        cfg.tracker_sd_um = 0.0;
        for o in c.grid.iter().take(5) {
            let x = crate::model::forward_robust(&floor, &o.q, &o.target).unwrap();
            assert!((x.x - o.measured.x).hypot(x.y - o.measured.y) < 0.04, "{x} vs {}", o.measured);
        }
        // and with a perfect tracker the floor is the truth itself
        let q = simulate(&cfg).unwrap();
        assert!((q.floor_params().to_vector() - q.truth.to_vector()).amax() < 1e-9);
    }

    #[test]
    fn longer_w_base_shrinks_the_frame_floor() {
        // The world frame's rotation error scales with 1 / (W point distance).
        let rot = |w: f64| {
            let mut cfg = CampaignConfig::paper(Scenario::Fig4, 0);
            let mut s = 0.0;
            for seed in 0..20 {
                cfg.seed = seed;
                cfg.w_axis_mm = w;
                s += simulate(&cfg).unwrap().frame_error.angle.powi(2);
            }
            (s / 20.0).sqrt()
        };
        let (a, b) = (rot(20.0), rot(100.0));
        assert!(b < 0.35 * a, "{a} rad at 20 mm, {b} rad at 100 mm");
    }

    #[test]
    fn noise_free_campaign_measures_exact_poses() {
        let mut cfg = CampaignConfig::paper(Scenario::Fig5, 1);
        cfg.tracker_sd_um = 0.0;
        let c = simulate(&cfg).unwrap();
        for (o, t) in c.grid.iter().zip(&c.grid_true) {
            assert!((o.measured.x - t.x).abs() < 1e-9 && (o.measured.theta - t.theta).abs() < 1e-11, "{o:?} {t}");
        }
    }
}
