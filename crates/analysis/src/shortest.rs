//! The shortest plan: the grid, validation set and ISO 9283 cycles that together reach a
//! stated predicted after, with its 95 % upper bound, in the fewest bench seconds.
//!
//! A plan's three parts do different work, so each is sized by what it must show:
//! - the grid decides the calibration, and so the predicted after: a candidate grid is
//!   simulated once (the same seeded stage for every candidate: common random numbers, so
//!   the candidates differ by their plan alone), identified as the workbench identifies it,
//!   and its 95 % upper bound on the RMS over the target region (`identify::uncertainty`,
//!   the weighted chi-square of the parameter covariance) is held against the target;
//! - the validation set is the grid interleaved (half a step off it), every `stride`-th
//!   point kept (`GridPlan::validation`): it does not enter the calibration, it must only let
//!   the verdict tell a calibrated stage at the floor. The verdict calls a measured after at
//!   the floor within `FLOOR_FACTOR` x the plan floor; on a calibrated stage the measured
//!   after's mean square in orientation over n poses is the floor's times chi-square(n) / n
//!   (one dof a pose; position has two and is less strict), so the set needs
//!   P(chi-square(n) > FLOOR_FACTOR^2 n) <= `VALIDATION_FALSE_ALARM`, and the sparsest stride
//!   that keeps that many targets is taken;
//! - the ISO 9283 test must see below the tracker's floor of one reading: a pose's AP is
//!   judged within `ISO_AP_FACTOR` x its tracker share, sqrt(2) sigma / sqrt(C R) for C cycles
//!   of R readings (`iso9283` (the core)), against one reading's sqrt(2) sigma; so the fewest C
//!   with ISO_AP_FACTOR / sqrt(C R) < 1, even (as many cycles from each side: the verdict
//!   accepts only a test from both sides).
//!
//! The bench time of a plan is its moves (a pre-position and the target for every grid,
//! validation and ISO stop) at the bench's seconds a move, plus the tracker's seconds a stop
//! where the tracker is driven apart from the move (emScon). Candidates are assessed in
//! parallel and collected in the family's order, so the choice is bit-identical whatever the
//! thread count.

use crate::identify::{AccuracyFigure, IdentifyInput, Method, PredictedError, Region, identify};
use crate::iso9283::chi2_quantile;
use crate::measure::grid_plan::GridPlan;
use crate::measure::iso9283::{FULL_REPORT_CYCLES, IsoPlan};
use crate::model::nongeometric::Imperfections;
use crate::model::{ParamVector, Params};
use crate::montecarlo::{campaign_assist, campaign_precision};
use crate::sim::evaluate::{EVAL_STEP_MM, EvalRegion};
use crate::sim::{CampaignConfig, EvalSet, Scenario, evaluate, simulate, stream_seed};
use crate::verdict::{FLOOR_FACTOR, ISO_AP_FACTOR};
use rayon::prelude::*;
use thiserror::Error;

/// Why no shortest plan could be searched for or checked.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ShortestError {
    #[error("target {what}; expected {expected}")]
    BadTarget { what: String, expected: &'static str },
    #[error("bench time {what}; expected a finite number >= 0")]
    BadBench { what: String },
    #[error("the searched family holds no plan: {0}")]
    EmptyFamily(String),
    #[error("campaign of seed {seed} with {plan}: {why}")]
    Campaign { seed: u64, plan: String, why: String },
}

/// What the calibration must reach: the 95 % upper bound on the predicted RMS over `region`
/// at most `um` in position and, when given, `arcsec` in orientation.
#[derive(Debug, Clone, PartialEq)]
pub struct Target {
    pub region: Region,
    pub um: f64,
    pub arcsec: Option<f64>,
}

impl Target {
    fn check(&self) -> Result<(), ShortestError> {
        let bad = |what: String| Err(ShortestError::BadTarget { what, expected: "a finite number > 0" });
        if !(self.um.is_finite() && self.um > 0.0) {
            return bad(format!("{} um", self.um));
        }
        if let Some(a) = self.arcsec.filter(|a| !(a.is_finite() && *a > 0.0)) {
            return bad(format!("{a} arcsec"));
        }
        if !(self.region.radius_mm.is_finite() && self.region.radius_mm > 0.0 && !self.region.theta_deg.is_empty()) {
            return Err(ShortestError::BadTarget {
                what: format!("region of radius {} mm", self.region.radius_mm),
                expected: "a disc of radius > 0 at one orientation or more",
            });
        }
        Ok(())
    }

    /// Does a prediction's 95 % upper bound meet it?
    pub fn met_by(&self, p: &PredictedError) -> bool {
        p.rms_upper95_um <= self.um && self.arcsec.is_none_or(|a| p.theta_rms_upper95_arcsec <= a)
    }

    /// `1.5 um (and 20 arcsec) over r15 at theta0 +- 3 deg`.
    pub fn words(&self) -> String {
        let a = self.arcsec.map_or(String::new(), |a| format!(", {a} arcsec"));
        format!("95 % upper bound on the predicted RMS <= {} um{a} over {}", self.um, self.region.name)
    }
}

/// The bench's time: seconds a commanded move (the simulated stage's clock, a Galil program's
/// move and settle) and the tracker's seconds a stop where they add to it (emScon's go, find
/// and measure; 0 where the reading is part of the move's time).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BenchTime {
    pub seconds_per_move: f64,
    pub tracker_seconds_per_stop: f64,
}

impl Default for BenchTime {
    /// The simulated stage's default: 5 s a move, the reading in it.
    fn default() -> BenchTime {
        BenchTime {
            seconds_per_move: crate::model::nongeometric::DEFAULT_SECONDS_PER_MOVE,
            tracker_seconds_per_stop: 0.0,
        }
    }
}

impl BenchTime {
    fn check(&self) -> Result<(), ShortestError> {
        for (name, v) in [("a move", self.seconds_per_move), ("a stop", self.tracker_seconds_per_stop)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(ShortestError::BadBench { what: format!("{v} s {name}") });
            }
        }
        Ok(())
    }

    /// Seconds for `stops` stops of two moves each (a pre-position and the target).
    pub fn seconds(&self, stops: usize) -> f64 {
        self.seconds_with_readings(stops, 1)
    }

    /// The same with `readings` tracker readings a stop: each costs the tracker's time again.
    pub fn seconds_with_readings(&self, stops: usize, readings: usize) -> f64 {
        stops as f64 * (2.0 * self.seconds_per_move + readings.max(1) as f64 * self.tracker_seconds_per_stop)
    }
}

/// The grids searched: every radius by every step by every set of orientation offsets from
/// theta0 (one circle and step at each orientation, as `GridPlan::with_theta_offsets`).
#[derive(Debug, Clone, PartialEq)]
pub struct Family {
    pub radii_mm: Vec<f64>,
    pub steps_mm: Vec<f64>,
    pub offsets_deg: Vec<Vec<f64>>,
}

impl Default for Family {
    /// Radii 5 to 15 mm, steps 2.5 to 7.5 mm, one to three orientations within theta0 +- 6 deg
    /// (the workbench's step 4 ranges): from 5 targets to a few hundred.
    fn default() -> Family {
        Family {
            radii_mm: vec![5.0, 7.5, 10.0, 12.5, 15.0],
            steps_mm: vec![2.5, 3.0, 3.5, 4.0, 5.0, 6.0, 7.5],
            offsets_deg: vec![vec![0.0], vec![-3.0, 3.0], vec![0.0, -3.0, 3.0], vec![-6.0, 6.0], vec![0.0, -6.0, 6.0]],
        }
    }
}

impl Family {
    /// Every grid of the family, radius first, then step, then orientations.
    pub fn plans(&self) -> Vec<GridPlan> {
        let mut out = Vec::new();
        for &r in &self.radii_mm {
            for &s in &self.steps_mm {
                for o in &self.offsets_deg {
                    out.push(GridPlan::with_theta_offsets(r, s, o));
                }
            }
        }
        out
    }
}

/// The fewest cycles, even, with which an ISO 9283 test of `readings` tracker readings a stop
/// sees below one reading's tracker floor: ISO_AP_FACTOR / sqrt(C readings) < 1 (the module
/// doc). 10 for one reading a stop, 2 (one a side) from 10 readings on.
pub fn iso_cycles_below_floor(readings: usize) -> usize {
    let r = readings.max(1) as f64;
    let mut c = 2usize;
    while ISO_AP_FACTOR / (c as f64 * r).sqrt() >= 1.0 {
        c += 2;
    }
    c
}

/// A calibrated stage at the floor is called off the floor by a validation set this seldom
/// at most (one session in a hundred).
pub const VALIDATION_FALSE_ALARM: f64 = 0.01;

/// Validation strides tried: every point of the interleaved lattice up to every fourth.
pub const MAX_VALIDATION_STRIDE: usize = 4;

/// The fewest validation poses with which a calibrated stage at the floor passes the verdict's
/// floor test but in `VALIDATION_FALSE_ALARM` of sessions (the module doc): 11 at 1.5 x, 1 %.
pub fn validation_poses_needed() -> usize {
    let limit = FLOOR_FACTOR * FLOOR_FACTOR;
    (1..1000).find(|&n| chi2_quantile(1.0 - VALIDATION_FALSE_ALARM, n as f64) <= limit * n as f64).unwrap_or(1000)
}

/// One plan: its grid, its validation set (the grid interleaved, every `validation_stride`-th
/// point), its ISO test, what they count and cost.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    pub grid: GridPlan,
    pub validation_stride: usize,
    /// Commandable targets of the grid and of its validation set (at the nominal stage).
    pub grid_targets: usize,
    pub validation_targets: usize,
    pub iso: IsoPlan,
    /// Commanded moves in all: a pre-position and the target at every stop.
    pub moves: usize,
    /// Bench time (s).
    pub seconds: f64,
}

impl Candidate {
    /// The plan of `grid`, its validation with `stride`, an ISO test of `iso`, timed by `bench`.
    pub fn new(grid: &GridPlan, stride: usize, iso: IsoPlan, bench: &BenchTime) -> Candidate {
        let nominal = Params::nominal();
        let grid_targets = grid.commands(&nominal).accepted.len();
        let validation_targets = grid.validation(stride).commands(&nominal).accepted.len();
        let iso_stops = iso.poses * iso.cycles;
        let stops = grid_targets + validation_targets + iso_stops;
        Candidate {
            grid: grid.clone(),
            validation_stride: stride.max(1),
            grid_targets,
            validation_targets,
            iso,
            moves: 2 * stops,
            seconds: bench.seconds(grid_targets + validation_targets)
                + bench.seconds_with_readings(iso_stops, iso.readings),
        }
    }

    /// The plan of `grid` with the sparsest validation that still holds `min_validation`
    /// targets (every point when even that holds fewer).
    pub fn sparsest(grid: &GridPlan, min_validation: usize, iso: IsoPlan, bench: &BenchTime) -> Candidate {
        (2..=MAX_VALIDATION_STRIDE)
            .rev()
            .map(|k| Candidate::new(grid, k, iso, bench))
            .find(|c| c.validation_targets >= min_validation)
            .unwrap_or_else(|| Candidate::new(grid, 1, iso, bench))
    }

    /// The validation plan.
    pub fn validation(&self) -> GridPlan {
        self.grid.validation(self.validation_stride)
    }

    /// `r10 step 2.5 at 60, 57, 63 deg`.
    pub fn grid_words(&self) -> String {
        describe(&self.grid)
    }
}

/// A grid plan in words: radius, step and its absolute orientations.
pub fn describe(plan: &GridPlan) -> String {
    match plan.layers.first() {
        None => "no layers".into(),
        Some(l) => {
            let t: Vec<String> = plan.layers.iter().map(|l| format!("{}", l.theta_deg)).collect();
            format!("r{} mm step {} mm at {} deg", l.radius_mm, l.step_mm, t.join(", "))
        }
    }
}

/// What one plan predicts: its identification's predicted after over the target region.
#[derive(Debug, Clone, PartialEq)]
pub struct Assessed {
    pub candidate: Candidate,
    /// `None` when the grid could not be identified (too few targets, no covariance).
    pub predicted: Option<PredictedError>,
    pub meets: bool,
}

/// How a search simulates and identifies: the stage, its tracker, the method, the tolerance.
#[derive(Debug, Clone, PartialEq)]
pub struct Setting {
    pub scenario: Scenario,
    /// Seed of the one campaign every candidate is simulated with.
    pub seed: u64,
    pub tracker_um: f64,
    pub stage: Imperfections,
    pub method: Method,
    /// The identification's 1-sigma tolerance (its prior on what it leaves unidentified).
    pub tolerance: ParamVector,
    pub bench: BenchTime,
    /// ISO 9283 test poses (5: the standard's) and tracker readings a stop.
    pub iso_poses: usize,
    pub iso_readings: usize,
}

impl Default for Setting {
    /// The workbench's default session: the fig4 stage with the default imperfections, a 10
    /// um tracker, the fused identification, 5 s a move, the standard's 5 ISO poses.
    fn default() -> Setting {
        Setting {
            scenario: Scenario::Fig4,
            seed: 1,
            tracker_um: crate::sim::stage::TRACKER_SD_UM,
            stage: Imperfections::default(),
            method: Method::Fused,
            tolerance: crate::identify::tolerance(0.1, 0.1),
            bench: BenchTime::default(),
            iso_poses: 5,
            iso_readings: 1,
        }
    }
}

impl Setting {
    /// The ISO test every searched plan carries: the standard's poses by the fewest cycles
    /// that see below the tracker floor.
    pub fn iso(&self) -> IsoPlan {
        IsoPlan {
            poses: self.iso_poses,
            cycles: iso_cycles_below_floor(self.iso_readings),
            readings: self.iso_readings,
        }
    }

    fn config(&self, grid: &GridPlan, seed: u64) -> CampaignConfig {
        let mut cfg = CampaignConfig::paper(self.scenario, seed);
        cfg.plan = grid.clone();
        // The validation set and the ISO test do not enter the calibration: not simulated.
        cfg.validation = GridPlan { layers: Vec::new(), max_cond: grid.max_cond };
        cfg.tracker_sd_um = self.tracker_um;
        cfg.stage = Imperfections { seconds_per_move: self.bench.seconds_per_move, ..self.stage };
        cfg
    }
}

/// A calibration of `grid` on the campaign of `seed`: the campaign and its identification,
/// predicted over `regions`.
fn calibrate(
    s: &Setting,
    grid: &GridPlan,
    seed: u64,
    regions: Vec<Region>,
) -> Result<(crate::sim::Campaign, crate::identify::Identification), ShortestError> {
    let err = |why: String| ShortestError::Campaign { seed, plan: describe(grid), why };
    let c = simulate(&s.config(grid, seed)).map_err(|e| err(e.to_string()))?;
    let assist = campaign_assist(&c).map_err(err)?;
    let mut input = IdentifyInput::new(Params::nominal(), &c.grid, Some(&assist), campaign_precision(&c));
    input.tolerance = s.tolerance;
    input.regions = regions;
    let id = identify(&input, s.method).map_err(|e| err(e.to_string()))?;
    Ok((c, id))
}

/// The predicted after of one plan (its grid simulated and identified once).
pub fn assess(candidate: &Candidate, target: &Target, s: &Setting) -> Assessed {
    let predicted = calibrate(s, &candidate.grid, s.seed, vec![target.region.clone()])
        .ok()
        .and_then(|(_, id)| id.predicted.into_iter().next());
    let validated = candidate.validation_targets >= validation_poses_needed();
    let meets = validated && predicted.as_ref().is_some_and(|p| target.met_by(p));
    Assessed { candidate: candidate.clone(), predicted, meets }
}

/// Plans assessed together (in parallel) before the search looks for one meeting the target.
pub const SEARCH_BATCH: usize = 16;

/// The outcome of a search: the plans of the family assessed, in order of bench time (ties:
/// fewer moves, then the family's order): every one up to the first that meets the target
/// and the rest of its batch (all of them when none does).
#[derive(Debug, Clone, PartialEq)]
pub struct Search {
    pub target: Target,
    pub assessed: Vec<Assessed>,
    /// Index in `assessed` of the shortest plan meeting the target.
    pub chosen: Option<usize>,
}

impl Search {
    pub fn chosen(&self) -> Option<&Assessed> {
        self.chosen.map(|k| &self.assessed[k])
    }
}

/// Search the family for the shortest plan whose predicted after meets `target`.
pub fn search(target: &Target, family: &Family, s: &Setting) -> Result<Search, ShortestError> {
    target.check()?;
    s.bench.check()?;
    let iso = s.iso();
    iso.check().map_err(ShortestError::EmptyFamily)?;
    let mut candidates: Vec<Candidate> = family
        .plans()
        .iter()
        .map(|g| Candidate::sparsest(g, validation_poses_needed(), iso, &s.bench))
        .filter(|c| c.grid_targets > 0)
        .collect();
    if candidates.is_empty() {
        return Err(ShortestError::EmptyFamily("no grid of it has a commandable target".into()));
    }
    // Stable: equal times keep the family's order.
    candidates.sort_by(|a, b| a.seconds.total_cmp(&b.seconds).then(a.moves.cmp(&b.moves)));
    // In order of bench time, a batch at a time, stopping after the batch that holds the
    // first plan meeting the target: no longer plan can be the shortest. The batch is a fixed
    // size (not the thread count), so the plans assessed are the same on any machine.
    let mut assessed: Vec<Assessed> = Vec::with_capacity(candidates.len());
    for batch in candidates.chunks(SEARCH_BATCH) {
        assessed.extend(batch.par_iter().map(|c| assess(c, target, s)).collect::<Vec<_>>());
        if assessed.iter().any(|a| a.meets) {
            break;
        }
    }
    let chosen = assessed.iter().position(|a| a.meets);
    Ok(Search { target: target.clone(), assessed, chosen })
}

/// The plan the workbench runs by default: the paper's Fig. 7 grid, its interleaved
/// validation set and the standard's full ISO 9283 report (5 x 30).
pub fn default_plan(bench: &BenchTime) -> Candidate {
    Candidate::new(&GridPlan::paper(), 1, IsoPlan { poses: 5, cycles: FULL_REPORT_CYCLES, readings: 1 }, bench)
}

/// One simulated calibration with a plan, against the simulator's truth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TruthRow {
    pub seed: u64,
    /// The true figure over the target region (0.5 mm lattice), the true stage in the
    /// measured frames (what the prediction is of).
    pub truth: AccuracyFigure,
    /// The calibration's own 95 % upper bounds over the region.
    pub bound_um: f64,
    pub bound_arcsec: f64,
}

impl TruthRow {
    pub fn covered_um(&self) -> bool {
        self.truth.rms_um <= self.bound_um
    }
    pub fn covered_arcsec(&self) -> bool {
        self.truth.rms_arcsec <= self.bound_arcsec
    }
}

/// A plan's calibrations on `n` seeded campaigns (campaign k seeded `stream_seed(seed, k)`).
#[derive(Debug, Clone, PartialEq)]
pub struct TruthCheck {
    pub region: String,
    pub rows: Vec<TruthRow>,
    /// Campaigns that could not be simulated or identified, with why.
    pub failed: Vec<String>,
}

impl TruthCheck {
    /// RMS over campaigns of each campaign's RMS (um, arcsec), and the worst campaign's max.
    pub fn summary(&self) -> AccuracyFigure {
        let n = self.rows.len().max(1) as f64;
        let rms = |f: &dyn Fn(&AccuracyFigure) -> f64| {
            (self.rows.iter().map(|r| f(&r.truth).powi(2)).sum::<f64>() / n).sqrt()
        };
        let worst = |f: &dyn Fn(&AccuracyFigure) -> f64| self.rows.iter().map(|r| f(&r.truth)).fold(0.0f64, f64::max);
        AccuracyFigure {
            rms_um: rms(&|t| t.rms_um),
            max_um: worst(&|t| t.max_um),
            rms_arcsec: rms(&|t| t.rms_arcsec),
            max_arcsec: worst(&|t| t.max_arcsec),
        }
    }

    /// Campaigns whose true RMS lies under the stated bound: position, orientation.
    pub fn covered(&self) -> (usize, usize) {
        (self.rows.iter().filter(|r| r.covered_um()).count(), self.rows.iter().filter(|r| r.covered_arcsec()).count())
    }
}

/// Calibrate with `grid` on `n` simulated campaigns and judge each against the truth over the
/// target region: what the plan really gives, beside what it said it would.
pub fn truth_check(grid: &GridPlan, target: &Target, s: &Setting, n: usize, seed: u64) -> TruthCheck {
    let mut at_half = target.region.clone();
    at_half.step_mm = EVAL_STEP_MM;
    let set = EvalSet::new(vec![EvalRegion { name: target.region.name.clone(), targets: at_half.poses() }]);
    let rows: Vec<Result<TruthRow, String>> = (0..n)
        .into_par_iter()
        .map(|k| {
            let seed = stream_seed(seed, k as u64);
            let (c, id) = calibrate(s, grid, seed, vec![target.region.clone()]).map_err(|e| e.to_string())?;
            let p = id.predicted.first().ok_or_else(|| format!("campaign {seed}: no covariance"))?;
            let e = evaluate(&c.floor_params(), &id.params, &set);
            let truth = e.regions[0].figure.ok_or_else(|| format!("campaign {seed}: no pose of the region reached"))?;
            Ok(TruthRow { seed, truth, bound_um: p.rms_upper95_um, bound_arcsec: p.theta_rms_upper95_arcsec })
        })
        .collect();
    let (mut ok, mut failed) = (Vec::new(), Vec::new());
    for r in rows {
        match r {
            Ok(r) => ok.push(r),
            Err(e) => failed.push(e),
        }
    }
    TruthCheck { region: target.region.name.clone(), rows: ok, failed }
}

/// A region by name: `r10` (at theta0), `r15` (at theta0 -3, 0, +3 deg), or `rN` / `rN0`
/// (radius N at theta0 +- 3 deg or at theta0 alone).
pub fn region_by_name(name: &str) -> Option<Region> {
    let rest = name.strip_prefix('r')?;
    let (num, only_theta0) = match rest.strip_suffix("t0") {
        Some(n) => (n, true),
        None => (rest, name == "r10"),
    };
    let r: f64 = num.parse().ok().filter(|r: &f64| r.is_finite() && *r > 0.0)?;
    Some(if only_theta0 { Region::disc_at_theta0(r) } else { Region::disc(r) })
}

#[cfg(test)]
mod tests;
