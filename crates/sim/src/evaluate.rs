//! The true residual error of a calibrated stage: command each target of dense lattices
//! by IK with the calibrated parameters, find where the true stage goes (FK with the
//! truth, seeded at the target), and summarise |dp| (um) and dtheta (arcsec).
//!
//! Parallel over lattice points with rayon; results are collected in index order and
//! reduced serially, so the numbers are bit-identical to a serial run.

use crate::identify::AccuracyFigure;
use crate::model::kinematics::{Prepared, Trig};
use crate::model::params::wrap_pi;
use crate::model::{Params, Pose, THETA0_DEG};
use rayon::prelude::*;
use std::collections::HashMap;

/// Lattice step of the standard evaluation regions (mm).
pub const EVAL_STEP_MM: f64 = 0.5;

pub use crate::model::arcsec;

/// A named set of targets.
#[derive(Debug, Clone, PartialEq)]
pub struct EvalRegion {
    pub name: String,
    pub targets: Vec<Pose>,
}

impl EvalRegion {
    /// Square lattice of step `step_mm` centred on the origin, inside the circle of
    /// radius `radius_mm`, at orientation `theta_deg`.
    pub fn disc(name: &str, radius_mm: f64, step_mm: f64, theta_deg: f64) -> EvalRegion {
        let n = (radius_mm / step_mm).floor() as i64;
        let r2 = radius_mm * radius_mm * (1.0 + 1e-12);
        let mut targets = Vec::new();
        for j in -n..=n {
            for i in -n..=n {
                let (x, y) = (i as f64 * step_mm, j as f64 * step_mm);
                if x * x + y * y <= r2 {
                    targets.push(Pose::from_deg(x, y, theta_deg));
                }
            }
        }
        EvalRegion { name: name.to_string(), targets }
    }
}

/// The regions an evaluation covers. Regions may overlap (r10 lies inside r15 at theta0):
/// each distinct target is run once and its error shared by every region that holds it.
#[derive(Debug, Clone, PartialEq)]
pub struct EvalSet {
    regions: Vec<EvalRegion>,
    /// The distinct targets of all regions, in order of first appearance, with their
    /// trigonometry (shared by IK and FK, and by every evaluation on the set).
    distinct: Vec<(Pose, Trig)>,
    /// Per region, the index in `distinct` of each of its targets.
    members: Vec<Vec<usize>>,
}

impl EvalSet {
    /// The regions the accuracy targets are stated for, at 0.5 mm: the 10 mm circle at
    /// theta0, the 15 mm circle at theta0 and at theta0 -/+ 3 deg.
    pub fn standard() -> EvalSet {
        EvalSet::with_step(EVAL_STEP_MM)
    }

    /// The same regions at another lattice step (coarser ones for quick loops and tests).
    pub fn with_step(step_mm: f64) -> EvalSet {
        let t0 = THETA0_DEG;
        EvalSet::new(vec![
            EvalRegion::disc("r10 theta0", 10.0, step_mm, t0),
            EvalRegion::disc("r15 theta0", 15.0, step_mm, t0),
            EvalRegion::disc("r15 theta0-3", 15.0, step_mm, t0 - 3.0),
            EvalRegion::disc("r15 theta0+3", 15.0, step_mm, t0 + 3.0),
        ])
    }

    /// A set of any regions (targets equal bit for bit are run once).
    pub fn new(regions: Vec<EvalRegion>) -> EvalSet {
        let mut index: HashMap<[u64; 3], usize> = HashMap::new();
        let mut distinct = Vec::new();
        let members = regions
            .iter()
            .map(|r| {
                r.targets
                    .iter()
                    .map(|t| {
                        *index.entry([t.x.to_bits(), t.y.to_bits(), t.theta.to_bits()]).or_insert_with(|| {
                            distinct.push((*t, Trig::of(t)));
                            distinct.len() - 1
                        })
                    })
                    .collect()
            })
            .collect();
        EvalSet { regions, distinct, members }
    }

    pub fn regions(&self) -> &[EvalRegion] {
        &self.regions
    }

    /// Targets over all regions, counted once per region.
    pub fn n_targets(&self) -> usize {
        self.regions.iter().map(|r| r.targets.len()).sum()
    }

    /// Targets actually run (each distinct one once).
    pub fn n_distinct(&self) -> usize {
        self.distinct.len()
    }
}

/// The true accuracy over one region: statistics of the true stage's deviation from each target.
#[derive(Debug, Clone, PartialEq)]
pub struct RegionAccuracy {
    pub name: String,
    /// Targets evaluated.
    pub n: usize,
    /// Targets the calibrated parameters cannot command (IK out of reach) or the true
    /// stage cannot reach in its working mode; excluded from the statistics.
    pub failed: usize,
    /// The true error over the targets run; `None` when none could be.
    pub figure: Option<AccuracyFigure>,
}

/// Error statistics over every region of a set.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    pub regions: Vec<RegionAccuracy>,
}

impl Evaluation {
    /// The region of that name.
    pub fn region(&self, name: &str) -> Option<&RegionAccuracy> {
        self.regions.iter().find(|r| r.name == name)
    }
}

/// The calibrated parameters beside the nominal ones, on the same targets.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    pub calibrated: Evaluation,
    pub nominal: Evaluation,
}

/// True pose error at one target: (|dp| mm, dtheta rad), or `None` if it cannot be run.
pub fn target_error(truth: &Params, params: &Params, target: &Pose) -> Option<(f64, f64)> {
    target_error_prepared(&Prepared::new(truth), &Prepared::new(params), target)
}

/// [`target_error`] with both parameter sets prepared (the fast path in loops).
pub fn target_error_prepared(truth: &Prepared, params: &Prepared, target: &Pose) -> Option<(f64, f64)> {
    target_error_at(truth, params, target, Trig::of(target))
}

fn target_error_at(truth: &Prepared, params: &Prepared, target: &Pose, trig: Trig) -> Option<(f64, f64)> {
    let x = params.round_trip_at(truth, target, trig).ok()?;
    let d = x.minus(target);
    // |dp| is microns to millimetres: the plain root needs none of hypot's overflow care.
    Some(((d[0] * d[0] + d[1] * d[1]).sqrt(), wrap_pi(d[2])))
}

fn summarise(name: &str, errs: &[Option<(f64, f64)>]) -> RegionAccuracy {
    let (mut s2p, mut mp, mut s2t, mut mt, mut n_ok) = (0.0, 0.0f64, 0.0, 0.0f64, 0usize);
    for (dp, dt) in errs.iter().flatten() {
        s2p += dp * dp;
        mp = mp.max(*dp);
        s2t += dt * dt;
        mt = mt.max(dt.abs());
        n_ok += 1;
    }
    let ok = n_ok > 0;
    let nf = n_ok as f64;
    RegionAccuracy {
        name: name.to_string(),
        n: errs.len(),
        failed: errs.len() - n_ok,
        figure: ok.then(|| AccuracyFigure {
            rms_um: (s2p / nf).sqrt() * 1e3,
            max_um: mp * 1e3,
            rms_arcsec: arcsec((s2t / nf).sqrt()),
            max_arcsec: arcsec(mt),
        }),
    }
}

/// The true residual error of a stage whose true parameters are `truth`, commanded with
/// `params`, over every region of `set`.
pub fn evaluate(truth: &Params, params: &Params, set: &EvalSet) -> Evaluation {
    let (truth, params) = (Prepared::new(truth), Prepared::new(params));
    let one = |(t, trig): &(Pose, Trig)| target_error_at(&truth, &params, t, *trig);
    // Called from inside a parallel loop (a Monte Carlo over campaigns) the cores are busy
    // already: splitting again only adds scheduling. Either way the results are collected
    // in index order, so they are the same bits.
    let errs: Vec<Option<(f64, f64)>> = if rayon::current_thread_index().is_some() {
        set.distinct.iter().map(one).collect()
    } else {
        set.distinct.par_iter().with_min_len(256).map(one).collect()
    };
    let regions = set
        .regions
        .iter()
        .zip(&set.members)
        .map(|(r, m)| summarise(&r.name, &m.iter().map(|&k| errs[k]).collect::<Vec<_>>()))
        .collect();
    Evaluation { regions }
}

/// [`evaluate`] for `params` and for the nominal parameters beside it.
pub fn evaluate_against_nominal(truth: &Params, params: &Params, set: &EvalSet) -> Comparison {
    Comparison { calibrated: evaluate(truth, params, set), nominal: evaluate(truth, &Params::nominal(), set) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Scenario;

    #[test]
    fn standard_lattices_have_the_expected_sizes() {
        let s = EvalSet::standard();
        // pi r^2 / step^2 to within the boundary ring.
        let n10 = s.regions()[0].targets.len() as f64;
        let n15 = s.regions()[1].targets.len() as f64;
        assert!((n10 / (std::f64::consts::PI * 400.0) - 1.0).abs() < 0.02, "{n10}");
        assert!((n15 / (std::f64::consts::PI * 900.0) - 1.0).abs() < 0.02, "{n15}");
    }

    #[test]
    fn truth_commanded_with_truth_has_zero_error() {
        let truth = Scenario::Fig3.truth(2);
        let e = evaluate(&truth, &truth, &EvalSet::with_step(2.5));
        for r in &e.regions {
            assert_eq!(r.failed, 0, "{r:?}");
            let f = r.figure.unwrap();
            assert!(f.max_um < 1e-6 && f.max_arcsec < 1e-6, "{r:?}");
        }
    }

    #[test]
    fn nominal_error_grows_with_the_scenario_and_matches_first_order_model() {
        use crate::model::PoseModel;
        let set = EvalSet::with_step(2.5);
        let mut rms = Vec::new();
        for s in [Scenario::Fig4, Scenario::Fig3] {
            let truth = s.truth(9);
            let c = evaluate_against_nominal(&truth, &truth, &set);
            rms.push(c.nominal.regions[0].figure.unwrap().rms_um);
        }
        assert!(rms[1] > 3.0 * rms[0], "{rms:?}");
        // At one target the exact error agrees with J dq to first order (fig4 is small).
        let truth = Scenario::Fig4.truth(9);
        let dq = truth.to_vector() - Params::nominal().to_vector();
        let t = Pose::from_deg(5.0, -2.5, 60.0);
        let pred = PoseModel::at(&Params::nominal(), &t).unwrap().predict(&dq).unwrap();
        let (dp, dth) = target_error(&truth, &Params::nominal(), &t).unwrap();
        assert!((dp - pred[0].hypot(pred[1])).abs() < 1e-3 * dp.max(1e-3) + 1e-6, "{dp} vs {pred:?}");
        assert!((dth - pred[2]).abs() < 1e-2 * dth.abs() + 1e-9, "{dth} vs {}", pred[2]);
    }

    #[test]
    fn parallel_equals_serial_bit_for_bit() {
        let truth = Scenario::Fig5.truth(4);
        let set = EvalSet::with_step(2.0);
        let par = evaluate(&truth, &Params::nominal(), &set);
        let serial: Vec<RegionAccuracy> = set
            .regions()
            .iter()
            .map(|r| {
                let errs: Vec<_> = r.targets.iter().map(|t| target_error(&truth, &Params::nominal(), t)).collect();
                summarise(&r.name, &errs)
            })
            .collect();
        assert_eq!(par.regions, serial);
    }

    #[test]
    fn a_1_mm_lattice_gives_the_rms_of_the_0_5_mm_one() {
        // The Monte Carlo benchmark evaluates at 1 mm: the error fields are smooth (a few
        // low-order terms in x, y), so the lattice RMS has converged at that step.
        for (scenario, seed) in [(Scenario::Fig4, 3), (Scenario::Fig3, 8)] {
            let truth = scenario.truth(seed);
            let mut p = truth.to_vector();
            // A calibrated-like stage: the truth with a micron-size error left.
            p[0] += 2e-6;
            p[8] -= 1e-3;
            p[20] += 1e-3;
            for params in [Params::nominal(), Params::nominal().with_vector(&p)] {
                let fine = evaluate(&truth, &params, &EvalSet::with_step(0.5));
                let coarse = evaluate(&truth, &params, &EvalSet::with_step(1.0));
                for (rf, rc) in fine.regions.iter().zip(&coarse.regions) {
                    let (f, c) = (rf.figure.unwrap().rms_um, rc.figure.unwrap().rms_um);
                    assert!((c / f - 1.0).abs() < 5e-3, "{scenario:?} {}: {c} um at 1 mm, {f} um at 0.5 mm", rf.name);
                }
            }
        }
    }

    #[test]
    fn overlapping_regions_run_each_target_once() {
        let set = EvalSet::with_step(1.0);
        // r10 at theta0 lies inside r15 at theta0: only the three r15 discs are run.
        let r15 = set.regions()[1].targets.len();
        assert_eq!(set.n_distinct(), 3 * r15);
        assert_eq!(set.n_targets(), 3 * r15 + set.regions()[0].targets.len());
        // and the shared errors are those of the region run alone
        let truth = Scenario::Fig4.truth(6);
        let alone = evaluate(&truth, &Params::nominal(), &EvalSet::new(vec![set.regions()[0].clone()]));
        assert_eq!(evaluate(&truth, &Params::nominal(), &set).regions[0], alone.regions[0]);
    }
}
