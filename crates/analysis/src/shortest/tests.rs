use super::*;

#[test]
fn the_iso_cycles_are_the_fewest_that_see_below_one_reading() {
    // 3 / sqrt(10) = 0.95 < 1, 3 / sqrt(8) = 1.06: ten cycles.
    assert_eq!(iso_cycles_below_floor(1), 10);
    assert!(ISO_AP_FACTOR / (8f64).sqrt() >= 1.0);
    assert_eq!(iso_cycles_below_floor(4), 4);
    assert_eq!(iso_cycles_below_floor(10), 2);
}

#[test]
fn the_validation_set_is_the_fewest_poses_the_floor_test_needs() {
    let n = validation_poses_needed();
    let passes = |n: usize| chi2_quantile(0.99, n as f64) <= FLOOR_FACTOR * FLOOR_FACTOR * n as f64;
    assert!(passes(n) && !passes(n - 1), "{n}");
    // The tables: chi-square(10) 99 % = 23.21 > 22.5, chi-square(11) 99 % = 24.72 <= 24.75:
    // 11; Wilson-Hilferty is 0.2 % high at 11 and may ask for one more.
    assert!((11..=12).contains(&n), "{n}");
    let c = Candidate::sparsest(&GridPlan::paper(), n, IsoPlan::default(), &BenchTime::default());
    assert!(c.validation_targets >= n && c.validation_stride > 1, "{c:?}");
    let denser = Candidate::new(&GridPlan::paper(), c.validation_stride - 1, IsoPlan::default(), &BenchTime::default());
    assert!(denser.validation_targets > c.validation_targets && denser.moves > c.moves);
}

#[test]
fn a_plan_costs_two_moves_a_stop() {
    let c = default_plan(&BenchTime::default());
    assert_eq!(c.moves, 2 * (c.grid_targets + c.validation_targets + 150));
    assert_eq!(c.seconds, 5.0 * c.moves as f64);
    let e = BenchTime { seconds_per_move: 5.0, tracker_seconds_per_stop: 3.0 };
    assert_eq!(e.seconds(10), 130.0);
    // Four readings a stop cost the tracker four times: fewer cycles are not free.
    let four = IsoPlan { poses: 5, cycles: 4, readings: 4 };
    let c4 = Candidate::new(&GridPlan::paper(), 1, four, &e);
    let c1 = Candidate::new(&GridPlan::paper(), 1, IsoPlan { readings: 1, ..four }, &e);
    assert_eq!(c4.moves, c1.moves);
    assert_eq!(c4.seconds - c1.seconds, 20.0 * 3.0 * 3.0);
}

#[test]
fn the_search_returns_the_cheapest_plan_meeting_the_target_and_no_cheaper_one_does() {
    // A small family keeps the test quick; the target is one some but not all of it meet.
    let family = Family {
        radii_mm: vec![5.0, 10.0, 15.0],
        steps_mm: vec![2.5, 5.0],
        offsets_deg: vec![vec![0.0], vec![0.0, -3.0, 3.0]],
    };
    let target = Target { region: Region::disc(15.0), um: 2.0, arcsec: None };
    let s = Setting::default();
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap().install(|| search(&target, &family, &s))
    };
    let found = run(2).unwrap();
    assert_eq!(found, run(1).unwrap(), "the same whatever the thread count");
    let k = found.chosen.expect("a plan meets 2 um over r15");
    let chosen = &found.assessed[k];
    assert!(target.met_by(chosen.predicted.as_ref().unwrap()));
    assert!(k > 0, "the smallest plan of the family should not reach 2 um over r15");
    for cheaper in &found.assessed[..k] {
        assert!(cheaper.candidate.seconds <= chosen.candidate.seconds);
        assert!(!cheaper.meets, "{} meets the target too", cheaper.candidate.grid_words());
        // Assessed again alone, it still misses: the choice is not an artefact of the batch.
        assert!(!assess(&cheaper.candidate, &target, &s).meets);
    }
    assert_eq!(chosen.candidate.iso.cycles, 10);
}

#[test]
fn the_chosen_plans_truth_lies_under_its_stated_bound_in_most_campaigns() {
    let family = Family { radii_mm: vec![10.0], steps_mm: vec![2.5, 5.0], offsets_deg: vec![vec![0.0]] };
    let target = Target { region: Region::disc(15.0), um: 2.5, arcsec: Some(16.0) };
    let s = Setting::default();
    let found = search(&target, &family, &s).unwrap();
    let chosen = found.chosen().expect("the paper's grid reaches 2.5 um over r15");
    let t = truth_check(&chosen.candidate.grid, &target, &s, 20, 7);
    assert!(t.failed.is_empty(), "{:?}", t.failed);
    assert_eq!(t.rows.len(), 20);
    // A 95 % bound: 16 or more of 20 under it unless the coverage is below about 90 %
    // (binomial; at 95 % fewer than 16 has probability 0.3 %).
    let (um, arcsec) = t.covered();
    assert!(um >= 16 && arcsec >= 16, "{um}/20 in position, {arcsec}/20 in orientation: {:?}", t.rows);
    // Different campaigns: not one truth twenty times.
    assert!(t.rows.windows(2).any(|w| w[0].truth.rms_um != w[1].truth.rms_um));
}

#[test]
fn region_names() {
    assert_eq!(region_by_name("r15"), Some(Region::disc(15.0)));
    assert_eq!(region_by_name("r10"), Some(Region::disc_at_theta0(10.0)));
    assert_eq!(region_by_name("r12t0"), Some(Region::disc_at_theta0(12.0)));
    assert_eq!(region_by_name("x"), None);
    assert_eq!(region_by_name("r-1"), None);
}
