use super::*;

#[test]
fn reaching_or_passing_the_target_is_in_position() {
    // Forward move (dir +1): TE = commanded - read; an overshoot reads TE < 0.
    assert!(in_position(-500, 1, 20), "a 500-count overshoot has passed the target");
    assert!(in_position(500, -1, 20), "so has one of a reverse move");
    assert!(in_position(0, 1, 20) && in_position(12, 1, 20), "at it, or standing within the band short");
    assert!(!in_position(1_000, 1, 20), "1,000 counts short has not reached it");
    assert!(!in_position(-1_000, -1, 20), "nor has a reverse move 1,000 counts short");
    assert!(in_position(-15, 0, 20) && !in_position(-25, 0, 20), "an axis that does not move: the band");
}

#[test]
fn a_homed_stage_parked_away_from_a_small_plan_is_not_refused() {
    let p = crate::model::Params::nominal();
    let span = reachable_joint_span(&p);
    let home = crate::model::inverse(&p, &crate::model::home()).unwrap();
    // A 1 mm plan about home; the stage parked 30 mm (joint) away, inside its reach.
    let plan = [home, Joints(home.0.map(|v| v + 1.0))];
    let parked = Joints(home.0.map(|v| v + 30.0));
    for k in 0..3 {
        assert!(span[k].0 < home.0[k] && parked.0[k] < span[k].1, "joint {k}: {span:?}");
    }
    let letters = ['A', 'B', 'C'];
    assert_eq!(homed(letters, &parked, &plan, 10.0, &|| span), Ok(()));
    // Never homed: the encoders read near 0, far outside what the stage reaches.
    let e = homed(letters, &Joints([0.02, home.0[1], home.0[2]]), &plan, 10.0, &|| span).unwrap_err();
    assert!(matches!(e, BenchFault::NotHomed { axis: 'A', chain: 1, .. }), "{e}");
    assert!(e.to_string().contains("reads 0.020 mm") && e.to_string().contains("workspace"), "{e}");
}

#[test]
fn a_limit_counts_only_in_its_own_axis_direction_of_motion() {
    let letters = ['A', 'B', 'C'];
    let clear = AxisStatus(0b0000_1111);
    let forward_active = AxisStatus(0b0000_0111);
    let st = [clear, forward_active, clear];
    let from = [100, 200, 300];
    // B does not move (A and C do): its active forward limit is no fault.
    assert_eq!(limit_toward(letters, &st, &from, &[150, 200, 250]), None);
    // B moving away from it (reverse): no fault either.
    assert_eq!(limit_toward(letters, &st, &from, &[150, 150, 250]), None);
    // B moving toward it: named.
    let f = limit_toward(letters, &st, &from, &[100, 250, 300]).unwrap();
    assert_eq!(f, BenchFault::Limit { axis: 'B', chain: 2, side: "forward" });
    assert_eq!(f.to_string(), "limit switch: the forward limit of axis B (chain 2) is active");
}
