//! Every identification method judged against the truth of simulated stages, in position AND
//! orientation: the calibrated stage must beat the uncalibrated one, and each method's own
//! covariance-propagated prediction must describe what it reaches. These are the tests that
//! would have caught a calibration that made the orientation worse than uncalibrated.

use prrcal::analysis::montecarlo::{AccuracyRow, AccuracyTable, ErrorFigure, StudyOptions, accuracy_study};
use prrcal::identify::Method;
use prrcal::measure::grid_plan::GridPlan;
use prrcal::model::nongeometric::Imperfections;
use prrcal::sim::Scenario;

const METHODS: [Method; 5] =
    [Method::Decoupled, Method::DecoupledIterated, Method::Nonlinear, Method::Combined, Method::Fused];

/// Stated factor between a method's true error, averaged over a few campaigns, and its
/// prediction (either way). Over 100 campaigns the exact methods meet their prediction
/// within 10 % (the Monte Carlo test below holds them to 20 %); the mean of 4 campaigns
/// scatters by up to about 1.6x in orientation, which few parameters dominate. The
/// decoupled method linearises once at nominal: with 0.1 deg or 0.1 mm errors its
/// first-order floor (not in its covariance) adds up to 1.7x in orientation (measured over
/// 20 campaigns: 20.7 against 14.7 arcsec in fig3, 23.6 against 14.2 in fig5).
fn stated_factor(m: Method) -> f64 {
    match m {
        Method::Decoupled => 2.5,
        _ => 2.0,
    }
}

fn study(scenario: Scenario, plan: GridPlan, campaigns: usize) -> AccuracyTable {
    let opts =
        StudyOptions { first_seed: 40, eval_step_mm: 1.0, predict_step_mm: 2.0, plan, ..StudyOptions::default() };
    accuracy_study(scenario, campaigns, &METHODS, &opts)
}

fn check_row(t: &AccuracyTable, row: &AccuracyRow, uncal: &AccuracyRow) {
    let m = row.method.unwrap();
    let name = format!("{} {} ({} orientation(s))", t.scenario, m, t.options.plan.layers.len());
    assert_eq!(row.failures, 0, "{name}: {:?}", row.first_failure);
    let pairs: [(&str, &ErrorFigure, &ErrorFigure, &ErrorFigure); 2] = [
        ("r10", &row.measured_frame.r10, &uncal.measured_frame.r10, &row.predicted.unwrap().r10),
        ("r15", &row.measured_frame.r15, &uncal.measured_frame.r15, &row.predicted.unwrap().r15),
    ];
    for (region, after, before, predicted) in pairs {
        // Better than uncalibrated in both, by a margin.
        assert!(
            after.figure.rms_um < before.figure.rms_um / 3.0,
            "{name} {region}: {} um vs uncalibrated {} um",
            after.figure.rms_um,
            before.figure.rms_um
        );
        assert!(
            after.figure.rms_arcsec < before.figure.rms_arcsec / 2.0,
            "{name} {region}: {} arcsec vs uncalibrated {} arcsec",
            after.figure.rms_arcsec,
            before.figure.rms_arcsec
        );
        // Within the stated factor of its own prediction.
        let k = stated_factor(m);
        for (what, got, want) in [
            ("position", after.figure.rms_um, predicted.figure.rms_um),
            ("orientation", after.figure.rms_arcsec, predicted.figure.rms_arcsec),
        ] {
            let r = got / want;
            assert!(
                r < k && r > 1.0 / k,
                "{name} {region} {what}: true {got:.3}, predicted {want:.3} ({r:.2}x, stated {k}x)"
            );
        }
    }
}

fn check(t: &AccuracyTable) {
    let uncal = &t.rows[0];
    assert_eq!(uncal.label, "uncalibrated");
    for row in &t.rows[1..] {
        check_row(t, row, uncal);
    }
}

#[test]
fn every_method_beats_the_uncalibrated_stage_in_position_and_orientation_one_orientation_plan() {
    for s in Scenario::ALL {
        check(&study(s, GridPlan::paper(), 4));
    }
}

#[test]
fn every_method_beats_the_uncalibrated_stage_in_position_and_orientation_three_orientation_plan() {
    for s in Scenario::ALL {
        check(&study(s, GridPlan::paper_three_orientations(), 3));
    }
}

#[test]
fn over_a_monte_carlo_the_exact_methods_meet_their_prediction_within_20_percent() {
    // Averaged over campaigns the sampling error of the mean shrinks: the prediction (mean
    // over draws of the parameter error of the lattice RMS) must then hold within 20 %, in
    // position and in orientation, inside r10 and r15.
    let opts = StudyOptions { first_seed: 100, eval_step_mm: 1.0, predict_step_mm: 2.0, ..StudyOptions::default() };
    let t = accuracy_study(Scenario::Fig4, 40, &[Method::Nonlinear, Method::Combined, Method::Fused], &opts);
    for row in &t.rows[1..] {
        let p = row.predicted.unwrap();
        for (region, got, want) in [("r10", row.measured_frame.r10, p.r10), ("r15", row.measured_frame.r15, p.r15)] {
            for (what, a, b) in [
                ("position", got.figure.rms_um, want.figure.rms_um),
                ("orientation", got.figure.rms_arcsec, want.figure.rms_arcsec),
            ] {
                assert!(
                    (a / b - 1.0).abs() < 0.2,
                    "{} {region} {what}: Monte Carlo {a:.3}, predicted {b:.3}\n{t}",
                    row.label
                );
            }
        }
    }
}

#[test]
fn fused_reaches_the_reference_figures_in_every_scenario() {
    // The independent reference's MAP figures: 1.2 um inside r10 at theta0 and 1.5 um inside
    // r15 at theta0 +- 3 deg; fused within 10 % of them or better, orientation at most
    // 8.5 arcsec inside r10 (the reference's range for fused is 0.8 - 8.5).
    for s in Scenario::ALL {
        let opts = StudyOptions { first_seed: 0, eval_step_mm: 1.0, predict_step_mm: 2.0, ..StudyOptions::default() };
        let t = accuracy_study(s, 40, &[Method::Fused], &opts);
        let f = &t.rows[1].measured_frame;
        assert!(f.r10.figure.rms_um < 1.2 * 1.1 && f.r15.figure.rms_um < 1.5 * 1.1, "{s}: {:?}\n{t}", f);
        assert!(f.r10.figure.rms_arcsec < 8.5, "{s}: {:?}\n{t}", f);
    }
}

#[test]
fn with_repeatability_reversal_and_drift_on_every_method_stays_at_its_prediction() {
    // The default knobs (0.3 um repeatability, 1 um reversal, 0.05 um encoder, 1 um/h drift)
    // and a stage five times less repeatable: the grid approaches every target from below, so
    // the reversal is one constant offset the identification absorbs (d0), the repeatability
    // is in the weights and so in each method's prediction, and the drift of a campaign's
    // quarter of an hour stays far below the floor. Position and orientation, r10 and r15,
    // the truth as the grid saw it.
    for stage in [
        Imperfections::default(),
        Imperfections { repeatability_um: 1.5, reversal_um: 3.0, ..Imperfections::default() },
    ] {
        for s in Scenario::ALL {
            let opts = StudyOptions {
                first_seed: 60,
                eval_step_mm: 1.0,
                predict_step_mm: 2.0,
                stage,
                ..StudyOptions::default()
            };
            check(&accuracy_study(s, 4, &METHODS, &opts));
        }
    }
}

#[test]
fn with_the_knobs_on_fused_meets_its_prediction_over_a_monte_carlo_within_20_percent() {
    let stage = Imperfections { repeatability_um: 1.5, reversal_um: 3.0, ..Imperfections::default() };
    let opts =
        StudyOptions { first_seed: 200, eval_step_mm: 1.0, predict_step_mm: 2.0, stage, ..StudyOptions::default() };
    let t = accuracy_study(Scenario::Fig4, 40, &[Method::Fused], &opts);
    let row = &t.rows[1];
    let p = row.predicted.unwrap();
    for (region, got, want) in [("r10", row.measured_frame.r10, p.r10), ("r15", row.measured_frame.r15, p.r15)] {
        for (what, a, b) in [
            ("position", got.figure.rms_um, want.figure.rms_um),
            ("orientation", got.figure.rms_arcsec, want.figure.rms_arcsec),
        ] {
            assert!((a / b - 1.0).abs() < 0.2, "fused {region} {what}: Monte Carlo {a:.3}, predicted {b:.3}\n{t}");
        }
    }
}
