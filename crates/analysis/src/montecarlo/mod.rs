//! Accuracy study: every method on many simulated campaigns of one scenario, scored by the
//! true residual error (`sim::evaluate`) beside the uncalibrated stage and beside each
//! method's own predicted figure.
//!
//! Campaign k is simulated with seed `first_seed + k` (its own RNG streams); campaigns run
//! in parallel with rayon, results are collected in index order and reduced serially, so
//! the table is bit-identical to a serial run and across thread counts.
//!
//! Two references are scored:
//! - "measured frame": the true stage expressed in the world frame and platform template
//!   the campaign measured (`Campaign::floor_params`). This is what an identification can
//!   reach; the accuracy targets are stated for it.
//! - "true frame": the truth itself; it adds the error of building the world frame from
//!   three noisy W points 20 mm apart, common to every method (the "frame floor" row).

use crate::identify::{
    AccuracyFigure, IdentifyError, IdentifyInput, InUse, Method, PoseSigma, identify, predict_in_use,
};
use crate::measure::AssistParams;
use crate::measure::assist::{AssistInput, AssistOptions, assist};
use crate::measure::grid_plan::GridPlan;
use crate::model::Params;
use crate::model::nongeometric::{Imperfections, UseCase};
use crate::sim::{Campaign, CampaignConfig, EvalSet, Evaluation, Scenario, evaluate, simulate};
use rayon::prelude::*;
use std::fmt;

/// Options of a study.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyOptions {
    /// Seed of campaign 0; campaign k uses `first_seed + k`.
    pub first_seed: u64,
    /// Lattice step of the evaluation (mm); `sim::evaluate::EVAL_STEP_MM` (0.5) by default.
    pub eval_step_mm: f64,
    /// Lattice step of each method's prediction (mm); 1 by default.
    pub predict_step_mm: f64,
    /// The grid plan of every campaign (validation on its interleaved lattice).
    pub plan: GridPlan,
    /// The simulated stage's imperfections (ideal by default: the reference figures are
    /// stated for the ideal stage).
    pub stage: Imperfections,
    /// How the calibrated stage is used, scored beside the grid's time on a stage that is
    /// not ideal: from above, an hour after the grid by default.
    pub use_case: UseCase,
}

impl Default for StudyOptions {
    fn default() -> StudyOptions {
        StudyOptions {
            first_seed: 0,
            eval_step_mm: crate::sim::evaluate::EVAL_STEP_MM,
            predict_step_mm: 1.0,
            plan: GridPlan::paper(),
            stage: Imperfections::ideal(),
            use_case: UseCase { from_above: true, hours_after_grid: 1.0 },
        }
    }
}

/// An error figure of a study over one region (a truth or a prediction, as the row's field
/// says), with a prediction's 95 % upper bound on the RMS (0 for a truth); summed over
/// campaigns, the bound's field counts the share of campaigns whose truth lies under it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ErrorFigure {
    pub figure: AccuracyFigure,
    pub rms_upper_um: f64,
    pub rms_upper_arcsec: f64,
}

impl ErrorFigure {
    fn add(&mut self, o: &ErrorFigure) {
        let (f, g) = (&mut self.figure, &o.figure);
        f.rms_um += g.rms_um;
        f.max_um += g.max_um;
        f.rms_arcsec += g.rms_arcsec;
        f.max_arcsec += g.max_arcsec;
        self.rms_upper_um += o.rms_upper_um;
        self.rms_upper_arcsec += o.rms_upper_arcsec;
    }

    fn scaled(&self, k: f64) -> ErrorFigure {
        let f = &self.figure;
        ErrorFigure {
            figure: AccuracyFigure {
                rms_um: f.rms_um * k,
                max_um: f.max_um * k,
                rms_arcsec: f.rms_arcsec * k,
                max_arcsec: f.max_arcsec * k,
            },
            rms_upper_um: self.rms_upper_um * k,
            rms_upper_arcsec: self.rms_upper_arcsec * k,
        }
    }

    /// A method's own prediction over one region.
    pub fn predicted(p: &crate::identify::PredictedError) -> ErrorFigure {
        ErrorFigure { figure: p.figure, rms_upper_um: p.rms_upper95_um, rms_upper_arcsec: p.theta_rms_upper95_arcsec }
    }

    /// A truth over one region (no bound).
    pub fn truth(figure: AccuracyFigure) -> ErrorFigure {
        ErrorFigure { figure, ..ErrorFigure::default() }
    }
}

/// The error inside r10 at theta0 and inside r15 at theta0 -3/0/+3 deg.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RegionFigures {
    pub r10: ErrorFigure,
    pub r15: ErrorFigure,
}

impl RegionFigures {
    /// From an evaluation of `EvalSet::standard()`-like regions ("r10 theta0", "r15 theta0",
    /// "r15 theta0-3", "r15 theta0+3"): r15 pooled over its three orientations.
    pub fn from_evaluation(e: &Evaluation) -> Option<RegionFigures> {
        let r10 = e.region("r10 theta0")?.figure?;
        let (mut s2p, mut s2t, mut n) = (0.0, 0.0, 0usize);
        let (mut max_um, mut max_arcsec) = (0.0f64, 0.0f64);
        for name in ["r15 theta0", "r15 theta0-3", "r15 theta0+3"] {
            let r = e.region(name)?;
            let (f, ok) = (r.figure?, r.n - r.failed);
            s2p += f.rms_um.powi(2) * ok as f64;
            s2t += f.rms_arcsec.powi(2) * ok as f64;
            n += ok;
            max_um = max_um.max(f.max_um);
            max_arcsec = max_arcsec.max(f.max_arcsec);
        }
        let n = n.max(1) as f64;
        let r15 = AccuracyFigure { rms_um: (s2p / n).sqrt(), max_um, rms_arcsec: (s2t / n).sqrt(), max_arcsec };
        Some(RegionFigures { r10: ErrorFigure::truth(r10), r15: ErrorFigure::truth(r15) })
    }

    /// A method's prediction over `Region::standard()` (r10 at theta0, r15 at theta0 +- 3).
    pub fn predicted(p: &[crate::identify::PredictedError]) -> RegionFigures {
        RegionFigures {
            r10: p.first().map(ErrorFigure::predicted).unwrap_or_default(),
            r15: p.get(1).map(ErrorFigure::predicted).unwrap_or_default(),
        }
    }

    fn add(&mut self, o: &RegionFigures) {
        self.r10.add(&o.r10);
        self.r15.add(&o.r15);
    }

    fn scaled(&self, k: f64) -> RegionFigures {
        RegionFigures { r10: self.r10.scaled(k), r15: self.r15.scaled(k) }
    }
}

/// One row of the table: a method (or the uncalibrated stage), averaged over campaigns.
#[derive(Debug, Clone, PartialEq)]
pub struct AccuracyRow {
    /// Method name, or "uncalibrated".
    pub label: String,
    pub method: Option<Method>,
    /// Mean over campaigns, measured frame.
    pub measured_frame: RegionFigures,
    /// Mean over campaigns, true frame.
    pub true_frame: RegionFigures,
    /// Mean over campaigns of the method's own prediction (measured frame); `None` for
    /// the uncalibrated stage.
    pub predicted: Option<RegionFigures>,
    /// Campaigns the method ran on.
    pub campaigns: usize,
    /// Campaigns where it failed, with the first error.
    pub failures: usize,
    pub first_failure: Option<String>,
    /// Campaigns whose truth (measured frame) lies under the predicted 95 % upper bound on the
    /// RMS: r10 position, r10 orientation, r15 position, r15 orientation.
    pub covered: [usize; 4],
    /// On a stage that is not ideal, the stage in use (`StudyOptions::use_case`).
    pub in_use: Option<InUseRow>,
}

/// The stage in use, averaged over campaigns: its truth (measured frame, with the scatter of
/// one move in quadrature), the prediction with what use adds, and two coverages of the truth
/// in use: under the in-use bound, and under the grid-time bound (what was stated before).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct InUseRow {
    pub truth: RegionFigures,
    pub predicted: RegionFigures,
    pub covered: [usize; 4],
    pub covered_by_grid_bound: [usize; 4],
}

/// The four coverage tests of a truth against a prediction's bounds.
fn under(truth: &RegionFigures, bound: &RegionFigures) -> [bool; 4] {
    [
        truth.r10.figure.rms_um <= bound.r10.rms_upper_um,
        truth.r10.figure.rms_arcsec <= bound.r10.rms_upper_arcsec,
        truth.r15.figure.rms_um <= bound.r15.rms_upper_um,
        truth.r15.figure.rms_arcsec <= bound.r15.rms_upper_arcsec,
    ]
}

/// One method on one campaign.
struct MethodScore {
    measured: RegionFigures,
    true_frame: RegionFigures,
    predicted: RegionFigures,
    /// The truth in use and the in-use prediction.
    in_use: Option<(RegionFigures, RegionFigures)>,
}

/// The result of a study.
#[derive(Debug, Clone, PartialEq)]
pub struct AccuracyTable {
    pub scenario: Scenario,
    pub campaigns: usize,
    pub options: StudyOptions,
    pub rows: Vec<AccuracyRow>,
    /// Error of the true stage described in the measured frames (the world-frame floor).
    pub frame_floor: RegionFigures,
    /// Campaigns that could not be simulated or whose assistant points could not be derived.
    pub skipped_campaigns: Vec<String>,
}

/// What one campaign gives.
struct CampaignScore {
    floor: RegionFigures,
    uncal: (RegionFigures, RegionFigures),
    /// Per method, or the error.
    methods: Vec<Result<MethodScore, String>>,
}

/// The RMS scatter one move adds over the study's regions (r15 pooled), position and
/// orientation, in quadrature onto a truth.
fn with_scatter(f: &RegionFigures, stage: &Imperfections, truth: &Params, set: &EvalSet) -> RegionFigures {
    let poses = |names: &[&str]| -> Vec<crate::model::Pose> {
        set.regions().iter().filter(|r| names.contains(&r.name.as_str())).flat_map(|r| r.targets.clone()).collect()
    };
    let add = |e: &ErrorFigure, s: Option<(f64, f64)>| {
        let (um, arcsec) = s.unwrap_or_default();
        let f = AccuracyFigure {
            rms_um: e.figure.rms_um.hypot(um),
            rms_arcsec: e.figure.rms_arcsec.hypot(arcsec),
            ..e.figure
        };
        ErrorFigure { figure: f, ..*e }
    };
    RegionFigures {
        r10: add(&f.r10, stage.scatter_rms(truth, &poses(&["r10 theta0"]))),
        r15: add(&f.r15, stage.scatter_rms(truth, &poses(&["r15 theta0", "r15 theta0-3", "r15 theta0+3"]))),
    }
}

/// The assistant parameters a campaign's points give (as `prrcal calibrate` derives them).
pub fn campaign_assist(c: &Campaign) -> Result<AssistParams, String> {
    let input = AssistInput::from_points(&c.assistant_points, vec![c.assistant_joints]);
    let opt = AssistOptions { tracker_sd_um: c.config.tracker_sd_um, ..AssistOptions::default() };
    assist(&input, &opt).map(|r| r.assist).map_err(|e| e.to_string())
}

/// Pose sigma of a campaign's measured poses (P, C1..C3 of the nominal platform), with the
/// stage's own repeatability in quadrature (as a session of the campaign weighs them).
pub fn campaign_precision(c: &Campaign) -> PoseSigma {
    let rounds = c.config.grid_rounds.max(1) as f64;
    let nominal = Params::nominal();
    let t = PoseSigma::tracker_um(c.config.tracker_sd_um / rounds.sqrt(), nominal.chains[0].l3);
    match c.config.stage.pose_covariance(&nominal, &crate::model::home()) {
        Some(cov) if !c.config.stage.is_ideal() => t.with_scatter(&cov),
        _ => t,
    }
}

fn score_campaign(
    scenario: Scenario,
    seed: u64,
    methods: &[Method],
    set: &EvalSet,
    options: &StudyOptions,
) -> Result<CampaignScore, String> {
    let mut config = CampaignConfig::paper(scenario, seed);
    config.validation = options.plan.interleaved();
    config.plan = options.plan.clone();
    config.stage = options.stage;
    let c = simulate(&config).map_err(|e| format!("campaign {seed}: {e}"))?;
    let a = campaign_assist(&c).map_err(|e| format!("campaign {seed}: assistant points: {e}"))?;
    let floor_params = c.floor_params();
    let figs = |truth: &Params, p: &Params| {
        RegionFigures::from_evaluation(&evaluate(truth, p, set)).ok_or_else(|| "evaluation region missing".to_string())
    };
    let nominal = Params::nominal();
    // A drifting stage is scored as the grid saw it (the truth itself without drift).
    let truth = c.truth_during_grid();
    let floor = figs(&truth, &floor_params)?;
    let uncal = (figs(&floor_params, &nominal)?, figs(&truth, &nominal)?);
    let precision = campaign_precision(&c);
    let methods = methods
        .iter()
        .map(|&m| {
            let mut input = IdentifyInput::new(nominal, &c.grid, Some(&a), precision);
            input.tolerance = scenario.sd();
            for r in &mut input.regions {
                r.step_mm = options.predict_step_mm;
            }
            let id = identify(&input, m).map_err(|e: IdentifyError| e.to_string())?;
            let predicted = RegionFigures::predicted(&id.predicted);
            let in_use = match (&id.covariance, options.stage.is_ideal()) {
                (Some(cov), false) => {
                    let u = options.use_case;
                    let (joint_shift_mm, linkage_shift_mm) = u.shifts_mm(&options.stage);
                    let joint_sd_mm = options.stage.joint_variance_mm2().sqrt();
                    let what = InUse { joint_shift_mm, linkage_shift_mm, joint_sd_mm };
                    let pred: Vec<_> =
                        input.regions.iter().map(|r| predict_in_use(&id.params, cov, r, &what)).collect();
                    let used = options.stage.in_use(&floor_params, &u);
                    let t = with_scatter(&figs(&used, &id.params)?, &options.stage, &used, set);
                    Some((t, RegionFigures::predicted(&pred)))
                }
                _ => None,
            };
            Ok(MethodScore {
                measured: figs(&floor_params, &id.params)?,
                true_frame: figs(&truth, &id.params)?,
                predicted,
                in_use,
            })
        })
        .collect();
    Ok(CampaignScore { floor, uncal, methods })
}

/// Run `methods` on `n_campaigns` simulated campaigns of `scenario` (paper campaign: 49-point
/// plan, 10 um tracker, 4 assistant rounds).
pub fn accuracy_study(
    scenario: Scenario,
    n_campaigns: usize,
    methods: &[Method],
    options: &StudyOptions,
) -> AccuracyTable {
    let set = EvalSet::with_step(options.eval_step_mm);
    let scores: Vec<Result<CampaignScore, String>> = (0..n_campaigns)
        .into_par_iter()
        .map(|k| score_campaign(scenario, options.first_seed + k as u64, methods, &set, options))
        .collect();
    // Serial reduction in index order.
    let mut floor = RegionFigures::default();
    let mut uncal = (RegionFigures::default(), RegionFigures::default());
    let mut acc: Vec<Acc> = vec![Default::default(); methods.len()];
    let mut n_ok = 0usize;
    let mut skipped = Vec::new();
    for s in &scores {
        match s {
            Err(e) => skipped.push(e.clone()),
            Ok(s) => {
                n_ok += 1;
                floor.add(&s.floor);
                uncal.0.add(&s.uncal.0);
                uncal.1.add(&s.uncal.1);
                for (a, r) in acc.iter_mut().zip(&s.methods) {
                    add_method(a, r);
                }
            }
        }
    }
    let inv = |n: usize| if n == 0 { 0.0 } else { 1.0 / n as f64 };
    let mut rows = vec![AccuracyRow {
        label: "uncalibrated".into(),
        method: None,
        measured_frame: uncal.0.scaled(inv(n_ok)),
        true_frame: uncal.1.scaled(inv(n_ok)),
        predicted: None,
        campaigns: n_ok,
        failures: 0,
        first_failure: None,
        covered: [0; 4],
        in_use: None,
    }];
    for (m, a) in methods.iter().zip(acc) {
        rows.push(AccuracyRow {
            label: m.name().to_string(),
            method: Some(*m),
            measured_frame: a.0.scaled(inv(a.3)),
            true_frame: a.1.scaled(inv(a.3)),
            predicted: Some(a.2.scaled(inv(a.3))),
            campaigns: a.3,
            failures: a.4,
            first_failure: a.5,
            covered: a.6,
            in_use: a.7.map(|r| InUseRow {
                truth: r.truth.scaled(inv(a.3)),
                predicted: r.predicted.scaled(inv(a.3)),
                ..r
            }),
        });
    }
    AccuracyTable {
        scenario,
        campaigns: n_campaigns,
        options: options.clone(),
        rows,
        frame_floor: floor.scaled(inv(n_ok)),
        skipped_campaigns: skipped,
    }
}

/// One method's sums over the campaigns: measured-frame, true-frame and predicted figures,
/// campaigns calibrated and failed, the first failure, the coverage counts, and the in-use row.
type Acc = (RegionFigures, RegionFigures, RegionFigures, usize, usize, Option<String>, [usize; 4], Option<InUseRow>);

/// Add one campaign's result of a method to its sums.
fn add_method(a: &mut Acc, r: &Result<MethodScore, String>) {
    match r {
        Ok(ms) => {
            for (k, ok) in under(&ms.measured, &ms.predicted).into_iter().enumerate() {
                a.6[k] += usize::from(ok);
            }
            if let Some((t, p)) = &ms.in_use {
                let row = a.7.get_or_insert_with(InUseRow::default);
                row.truth.add(t);
                row.predicted.add(p);
                for (k, (ok, grid_ok)) in under(t, p).into_iter().zip(under(t, &ms.predicted)).enumerate() {
                    row.covered[k] += usize::from(ok);
                    row.covered_by_grid_bound[k] += usize::from(grid_ok);
                }
            }
            a.0.add(&ms.measured);
            a.1.add(&ms.true_frame);
            a.2.add(&ms.predicted);
            a.3 += 1;
        }
        Err(e) => {
            a.4 += 1;
            if a.5.is_none() {
                a.5 = Some(e.clone());
            }
        }
    }
}

impl fmt::Display for AccuracyTable {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let plan = &self.options.plan;
        writeln!(
            f,
            "accuracy study: {}, {} campaigns (seeds {}..), plan of {} targets at {} orientation(s), 10 um tracker, 4 assistant rounds, lattice {} mm",
            self.scenario,
            self.campaigns,
            self.options.first_seed,
            plan.targets().len(),
            plan.layers.len(),
            self.options.eval_step_mm
        )?;
        writeln!(
            f,
            "true residual after calibration, mean over campaigns, measured frame (the true stage in the measured world frame): |dp| RMS um and dtheta RMS arcsec; r10 at theta0, r15 at theta0 -3/0/+3 deg; pred = the predicted after (the method's own covariance-propagated prediction)"
        )?;
        writeln!(
            f,
            "{:<20} {:>8} {:>8} {:>8} {:>8} | {:>8} {:>8} {:>8} {:>8} | {:>8} {:>8} | {:>4}",
            "method",
            "r10 um",
            "r10 \"",
            "r15 um",
            "r15 \"",
            "pred um",
            "pred \"",
            "pred um",
            "pred \"",
            "true um",
            "true \"",
            "fail"
        )?;
        writeln!(
            f,
            "{:<20} {:>35} | {:>35} | {:>17} |",
            "", "after (truth)", "predicted after r10 | r15", "true frame r10"
        )?;
        for r in &self.rows {
            let m = &r.measured_frame;
            let p = r
                .predicted
                .map(|p| {
                    format!(
                        "{:>8.2} {:>8.1} {:>8.2} {:>8.1}",
                        p.r10.figure.rms_um, p.r10.figure.rms_arcsec, p.r15.figure.rms_um, p.r15.figure.rms_arcsec
                    )
                })
                .unwrap_or_else(|| format!("{:>8} {:>8} {:>8} {:>8}", "-", "-", "-", "-"));
            writeln!(
                f,
                "{:<20} {:>8.2} {:>8.1} {:>8.2} {:>8.1} | {p} | {:>8.2} {:>8.1} | {:>4}",
                r.label,
                m.r10.figure.rms_um,
                m.r10.figure.rms_arcsec,
                m.r15.figure.rms_um,
                m.r15.figure.rms_arcsec,
                r.true_frame.r10.figure.rms_um,
                r.true_frame.r10.figure.rms_arcsec,
                r.failures
            )?;
        }
        writeln!(
            f,
            "95 % upper bound on the predicted RMS (mean over campaigns) and its coverage: campaigns whose truth lies under it"
        )?;
        for r in self.rows.iter().filter(|r| r.predicted.is_some() && r.campaigns > 0) {
            let p = r.predicted.unwrap_or_default();
            let c = |k: usize| format!("{}/{}", r.covered[k], r.campaigns);
            writeln!(
                f,
                "{:<20} r10 <= {:.2} um ({}), <= {:.1} arcsec ({}); r15 <= {:.2} um ({}), <= {:.1} arcsec ({})",
                r.label,
                p.r10.rms_upper_um,
                c(0),
                p.r10.rms_upper_arcsec,
                c(1),
                p.r15.rms_upper_um,
                c(2),
                p.r15.rms_upper_arcsec,
                c(3)
            )?;
        }
        self.fmt_in_use(f)?;
        let fl = &self.frame_floor;
        writeln!(
            f,
            "frame floor (truth vs the true stage in the measured frame): r10 {:.2} um {:.1} arcsec, r15 {:.2} um {:.1} arcsec RMS: in every 'true frame' column",
            fl.r10.figure.rms_um, fl.r10.figure.rms_arcsec, fl.r15.figure.rms_um, fl.r15.figure.rms_arcsec
        )?;
        for r in self.rows.iter().filter(|r| r.failures > 0) {
            writeln!(
                f,
                "{} failed on {} campaign(s); first: {}",
                r.label,
                r.failures,
                r.first_failure.as_deref().unwrap_or("")
            )?;
        }
        for s in &self.skipped_campaigns {
            writeln!(f, "skipped: {s}")?;
        }
        Ok(())
    }
}

impl AccuracyTable {
    /// The stage in use: truth, prediction, bound, and the truth's coverage by the in-use bound
    /// and by the grid-time bound.
    fn fmt_in_use(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let rows: Vec<(&AccuracyRow, &InUseRow)> =
            self.rows.iter().filter_map(|r| r.in_use.as_ref().map(|u| (r, u))).collect();
        if rows.is_empty() {
            return Ok(());
        }
        let k = &self.options.stage;
        writeln!(
            f,
            "in use ({}; reversal {} um, drift {} um/h, repeatability {} um): truth with one move's scatter | predicted in use | its 95 % bound (coverage) | coverage by the grid-time bound",
            self.options.use_case.words(),
            k.reversal_um,
            k.drift_um_per_h,
            k.repeatability_um
        )?;
        for (r, u) in rows {
            let (t, p) = (&u.truth, &u.predicted);
            let c = |v: &[usize; 4], i: usize| format!("{}/{}", v[i], r.campaigns);
            writeln!(
                f,
                "{:<20} r10 {:.2} um {:.1}\" | {:.2} um {:.1}\" | <= {:.2} um ({}) <= {:.1}\" ({}) | {} {}; r15 {:.2} um {:.1}\" | {:.2} um {:.1}\" | <= {:.2} um ({}) <= {:.1}\" ({}) | {} {}",
                r.label,
                t.r10.figure.rms_um,
                t.r10.figure.rms_arcsec,
                p.r10.figure.rms_um,
                p.r10.figure.rms_arcsec,
                p.r10.rms_upper_um,
                c(&u.covered, 0),
                p.r10.rms_upper_arcsec,
                c(&u.covered, 1),
                c(&u.covered_by_grid_bound, 0),
                c(&u.covered_by_grid_bound, 1),
                t.r15.figure.rms_um,
                t.r15.figure.rms_arcsec,
                p.r15.figure.rms_um,
                p.r15.figure.rms_arcsec,
                p.r15.rms_upper_um,
                c(&u.covered, 2),
                p.r15.rms_upper_arcsec,
                c(&u.covered, 3),
                c(&u.covered_by_grid_bound, 2),
                c(&u.covered_by_grid_bound, 3),
            )?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests;
