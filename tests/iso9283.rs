//! ISO 9283 validation on a stage as imperfect as a real one, checked against the simulated
//! truth: the measured AP agrees with the true AP (the truth's mean error at the test poses,
//! in the frames the campaign measures in) within its stated uncertainty, the measured RP with
//! the simulated repeatability, and the verdict names the repeatability as the limit without
//! asking for a re-measurement.

use prrcal::analysis::campaign_session::from_campaign;
use prrcal::analysis::verdict::{Action, NumberedPose, VerdictInput, judge, wording};
use prrcal::identify::PoseSigma;
use prrcal::iso9283::{Iso9283Summary, IsoReading, rp_of_covariance, summarize};
use prrcal::measure::GridObservation;
use prrcal::measure::iso9283::IsoPlan;
use prrcal::model::nongeometric::Imperfections;
use prrcal::session::Timestamp;
use prrcal::session::derive::{Recomputed, recompute};
use prrcal::sim::campaign::Campaign;
use prrcal::sim::{CampaignConfig, Scenario, simulate};

/// A campaign calibrated from its own grid (the session's chosen parameters, as `simulate
/// --session` does), then validated and ISO-tested with that calibration on the same stage.
fn calibrated(scenario: Scenario, seed: u64, knobs: Imperfections, plan: IsoPlan) -> (Campaign, Recomputed) {
    let mut cfg = CampaignConfig::paper(scenario, seed);
    cfg.stage = knobs;
    let first = simulate(&cfg).unwrap();
    let mut s = from_campaign(&first, "t", Timestamp::from_unix_ms(0), || None);
    s.captures.validation.clear();
    let chosen = recompute(&s, None).unwrap().chosen.expect("a calibration");
    cfg.validate_with = Some(chosen);
    cfg.iso9283 = Some(plan);
    let c = simulate(&cfg).unwrap();
    let s = from_campaign(&c, "t", Timestamp::from_unix_ms(0), || None);
    let s = prrcal::session::parse_session(std::path::Path::new("s.ron"), &prrcal::session::session_ron(&s)).unwrap();
    let r = recompute(&s, None).unwrap();
    (c, r)
}

/// The truth at the test's stops: the pose a perfect tracker would have read.
fn true_readings(c: &Campaign) -> Vec<IsoReading> {
    c.iso
        .iter()
        .map(|r| IsoReading {
            pose: r.stop.pose,
            approach: r.stop.approach,
            obs: GridObservation { target: r.obs.target, q: r.obs.q, measured: r.true_measured },
            tracker_readings: 1,
        })
        .collect()
}

/// The truth's ISO figures (a tracker of no noise).
fn truth_summary(c: &Campaign) -> Iso9283Summary {
    summarize("truth", "calibrated", &true_readings(c), &PoseSigma { xy_mm: 1e-12, theta_rad: 1e-15 }).unwrap()
}

fn knobs_on(repeatability_um: f64) -> Imperfections {
    Imperfections { repeatability_um, reversal_um: 2.0, drift_um_per_h: 2.0, ..Imperfections::default() }
}

#[test]
fn measured_ap_agrees_with_the_true_ap_within_its_stated_uncertainty_in_every_scenario() {
    // Each pose's measured AP within 3 x its stated tracker share of the true AP (the two
    // barycentres differ by the tracker's noise of the mean only: the stage's own scatter,
    // reversal and drift are in both), and the share is the right size: the barycentres'
    // differences, in units of their stated share, have a mean square near 1 over the poses.
    let (mut sum_sq, mut sum_sq_t, mut n) = (0.0, 0.0, 0.0);
    for (k, s) in Scenario::ALL.into_iter().enumerate() {
        let knobs = knobs_on(Imperfections::default().repeatability_um);
        let (c, r) = calibrated(s, 30 + k as u64, knobs, IsoPlan { poses: 5, cycles: 30, readings: 1 });
        let iso = r.results.iso9283.as_ref().expect("the session's ISO figures");
        assert_eq!(iso.commanded_with, "calibrated", "{s}");
        let truth = truth_summary(&c);
        for (m, t) in iso.poses.iter().zip(&truth.poses) {
            assert_eq!(m.label, t.label);
            let u = m.ap_agreement_um();
            assert!(
                (m.ap_um - t.ap_um).abs() <= u,
                "{s} {}: AP {:.2} um, true {:.2} um, 3 x share {:.2}",
                m.label,
                m.ap_um,
                t.ap_um,
                u
            );
            let ut = m.ap_agreement_arcsec();
            assert!(
                (m.ap_arcsec - t.ap_arcsec).abs() <= ut,
                "{s} {}: AP {:.1} arcsec, true {:.1} arcsec, 3 x share {:.1}",
                m.label,
                m.ap_arcsec,
                t.ap_arcsec,
                ut
            );
            // The stated share is sqrt(2) sigma / sqrt(n) of a 10 um tracker's 5 um per axis.
            assert!((m.ap_tracker_um - 50f64.sqrt() / 30f64.sqrt()).abs() < 1e-9, "{}", m.ap_tracker_um);
            let d = (m.ap_dx_um - t.ap_dx_um).hypot(m.ap_dy_um - t.ap_dy_um);
            sum_sq += (d / m.ap_tracker_um).powi(2);
            sum_sq_t += ((m.ap_arcsec - t.ap_arcsec) / m.ap_tracker_arcsec).powi(2);
            n += 1.0;
        }
        // The calibrated stage is well inside the tracker's floor of one reading (7.1 um).
        assert!(iso.overall.ap_um < 7.0, "{s}: {:?}", iso.overall);
    }
    // 15 poses: chi-square of 30 (position) and 15 (orientation) degrees of freedom over n.
    for (what, v) in [("position", sum_sq / n), ("orientation", sum_sq_t / n)] {
        assert!((0.4..1.8).contains(&v), "{what}: mean square of the differences over their share {v:.2}");
    }
}

/// The RP the knobs give at one test pose: its covariance through the kinematics (true stage).
fn simulated_rp_at_um(c: &Campaign, knobs: &Imperfections, pose: usize) -> f64 {
    let truth = c.truth_during_grid();
    let target = c.iso.iter().find(|r| r.stop.pose == pose).unwrap().obs.target;
    let cov = knobs.pose_covariance(&truth, &target).unwrap();
    rp_of_covariance([[cov[0][0], cov[0][1]], [cov[1][0], cov[1][1]]]) * 1e3
}

#[test]
fn measured_rp_of_the_stage_agrees_with_the_simulated_repeatability_and_its_bound_covers_it() {
    // 5 um per joint puts about 2.8 um per axis on the platform, under the 5 um of one
    // tracker reading of a pose; four readings a stop halve the tracker's share, and the 30
    // stops of a pose then resolve the stage's own scatter (at most poses) once the tracker's
    // variance is taken out. Each pose's estimate scatters by about 17 %: their mean over the 15 poses is within
    // 15 % of the simulated RP, and each pose's 95 % bound lies above its simulated RP.
    let (mut ratio, mut ratio_t, mut n, mut covered, mut resolved) = (0.0, 0.0, 0.0, 0, 0);
    for (k, s) in Scenario::ALL.into_iter().enumerate() {
        let knobs = knobs_on(5.0);
        let (c, r) = calibrated(s, 50 + k as u64, knobs, IsoPlan { poses: 5, cycles: 30, readings: 4 });
        let iso = r.results.iso9283.as_ref().unwrap();
        let truth = truth_summary(&c);
        for (p, (m, t)) in iso.poses.iter().zip(&truth.poses).enumerate() {
            let want = simulated_rp_at_um(&c, &knobs, p);
            resolved += usize::from(m.rp_stage_resolved);
            ratio += m.rp_stage_um / want;
            ratio_t += t.rp_stage_um / want;
            covered += usize::from(m.rp_stage_bound_um >= want);
            n += 1.0;
            // As read, RP carries the tracker too: above the stage's own.
            assert!(m.rp_um > m.rp_stage_um, "{m:?}");
        }
        // The "all" row is the worst pose's, never tighter than a pose.
        let o = &iso.overall;
        assert!(o.rp_stage_resolved, "{s}: {o:?}");
        assert!(
            iso.poses.iter().all(|p| o.rp_stage_bound_um >= p.rp_stage_bound_um
                && (!p.rp_stage_resolved || o.rp_stage_um >= p.rp_stage_um))
        );
    }
    let (ratio, ratio_t) = (ratio / n, ratio_t / n);
    assert!((ratio - 1.0).abs() < 0.15, "measured stage RP / simulated, mean over the poses: {ratio:.3}");
    // The truth's own readings show the same repeatability (the knob is what the stage does).
    assert!((ratio_t - 1.0).abs() < 0.1, "the truth's RP / simulated: {ratio_t:.3}");
    assert!(covered >= 13, "the bound covers the simulated RP at {covered} of 15 poses");
    // Resolved at 95 % over the 5 poses of a test together (99 % each): most poses.
    assert!(resolved >= 10, "resolved at {resolved} of 15 poses");
}

#[test]
fn no_impossible_value_in_120_iso_pose_rows() {
    // 24 tests of 5 poses (5x10, 5x30 and 5x30x4, every scenario, the default stage; fig4 seed 8
    // 5x30 among them, where a bound from the sample's own scatter once collapsed to 0): every
    // figure finite, every bound above zero and above its estimate, no "< 0.0", the stage's RP
    // below the RP as read, and the "all" row no tighter than any pose.
    let plans = [
        IsoPlan { poses: 5, cycles: 10, readings: 1 },
        IsoPlan { poses: 5, cycles: 30, readings: 1 },
        IsoPlan { poses: 5, cycles: 30, readings: 4 },
    ];
    let mut rows = 0;
    for k in 0..24u64 {
        let (s, seed, plan) = (Scenario::ALL[(k % 3) as usize], 8 + k / 3, plans[(k / 8) as usize % 3]);
        let (_, r) = calibrated(s, seed, Imperfections::default(), plan);
        let iso = r.results.iso9283.as_ref().unwrap();
        let o = &iso.overall;
        for p in iso.poses.iter().chain(std::iter::once(o)) {
            let what = format!("{s} seed {seed} {} {}", plan.label(), p.label);
            for v in [p.ap_um, p.ap_arcsec, p.rp_um, p.rp_arcsec, p.rp_stage_bound_um, p.rp_stage_bound_arcsec] {
                assert!(v.is_finite(), "{what}: {p:?}");
            }
            assert!(p.rp_stage_bound_um > 0.0 && p.rp_stage_bound_arcsec > 0.0, "{what}: {p:?}");
            assert!(p.rp_stage_bound_um >= p.rp_stage_um && p.rp_stage_bound_arcsec >= p.rp_stage_arcsec, "{what}");
            for t in [p.stage_rp_text(), p.stage_rp_arcsec_text()] {
                assert!(t != "< 0.0" && t != "0.0" && !t.starts_with('-'), "{what}: {t}");
            }
            assert!(p.rp_stage_um <= p.rp_um && p.ap_tracker_um > 0.0, "{what}: {p:?}");
            assert!(p.reversal_se_um.is_some_and(|u| u > 0.0) && p.reversal_se_arcsec.is_some_and(|u| u > 0.0));
        }
        assert!(iso.poses.iter().all(|p| o.rp_stage_bound_um >= p.rp_stage_bound_um
            && o.rp_stage_bound_arcsec >= p.rp_stage_bound_arcsec
            && o.rp_um >= p.rp_um));
        rows += iso.poses.len();
    }
    assert_eq!(rows, 120);
}

#[test]
fn with_repeatability_5_um_the_verdict_names_it_as_the_limit_and_asks_for_no_remeasurement() {
    let (c, r) = calibrated(Scenario::Fig4, 70, knobs_on(5.0), IsoPlan { poses: 5, cycles: 30, readings: 4 });
    let s = {
        let mut s = from_campaign(&c, "t", Timestamp::from_unix_ms(0), || None);
        s.results = r.results.clone();
        s
    };
    let obs = prrcal::session::replay::observations(&s).unwrap();
    let (grid, validation) = (NumberedPose::numbered(&obs.grid), NumberedPose::numbered(&obs.validation));
    let v = judge(&VerdictInput {
        results: &s.results,
        tracker_sigma_um: 10.0,
        l3_mm: 28.0,
        grid: &grid,
        validation: &validation,
        validation_planned: None,
    })
    .unwrap();
    let w = wording(&v);
    assert!(!matches!(v.action, Action::RemeasurePoses(_)), "{w}");
    assert_eq!(v.action, Action::Accept, "{w}");
    assert_eq!(v.limit, Some(prrcal::analysis::verdict::Limit::Repeatability), "{w}");
    assert!(w.contains("ISO 9283") && w.contains("calibration cannot do better than the repeatability"), "{w}");
    let o = &r.results.iso9283.as_ref().unwrap().overall;
    assert!(w.contains(&format!("repeatability RP {} um", o.stage_rp_text())), "{w}");
}

#[test]
fn with_every_knob_at_zero_the_campaign_is_todays_ideal_one_bit_for_bit() {
    // The reference comparisons stay valid: an ideal stage's campaign has the same data as
    // before the knobs existed (the scatter has its own stream; approach moves change nothing).
    let cfg = CampaignConfig::paper(Scenario::Fig3, 12);
    let a = simulate(&cfg).unwrap();
    let mut cfg2 = cfg.clone();
    cfg2.stage = Imperfections { seconds_per_move: 60.0, ..Imperfections::ideal() };
    let b = simulate(&cfg2).unwrap();
    assert_eq!(a.grid, b.grid);
    assert_eq!(a.validation, b.validation);
    assert_eq!(a.assistant_points, b.assistant_points);
    for o in &a.grid {
        let q = prrcal::model::inverse(&prrcal::model::Params::nominal(), &o.target).unwrap();
        assert_eq!(o.q, q, "the ideal encoders read the command exactly");
    }
    // With the knobs on, the encoders read whole counts and the poses differ.
    let mut cfg3 = cfg.clone();
    cfg3.stage = Imperfections::default();
    let d = simulate(&cfg3).unwrap();
    assert_ne!(a.grid[0].measured, d.grid[0].measured);
    for v in d.grid[0].q.0 {
        assert!((v * 20_000.0 - (v * 20_000.0).round()).abs() < 1e-6, "{v} is not a count");
    }
}
