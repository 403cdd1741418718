//! A simulated campaign recorded as a session and read back through the replay: what the
//! file holds is what the replay sees, captures it cannot use are named.

use prrcal_analysis::campaign_session::from_campaign;
use prrcal_session::replay::observations;
use prrcal_session::schema::Measured;
use prrcal_session::timestamp::Timestamp;
use prrcal_sim::{CampaignConfig, Scenario, simulate};
use std::path::Path;

#[test]
fn a_recorded_campaign_replays_to_the_same_measured_poses() {
    let c = simulate(&CampaignConfig::paper(Scenario::Fig4, 3)).unwrap();
    let s = from_campaign(&c, "t", Timestamp::from_unix_ms(0), || None);
    // Through the file and back: the replay sees exactly what the file holds.
    let s = prrcal_session::parse_session(Path::new("s.ron"), &prrcal_session::session_ron(&s)).unwrap();
    let obs = observations(&s).unwrap();
    assert!(obs.world_from_w_points);
    assert_eq!(obs.grid.len(), c.grid.len());
    for (a, b) in obs.grid.iter().zip(&c.grid) {
        assert_eq!(a.q, b.q);
        assert_eq!(a.measured, b.measured, "the fit of the stored points is the campaign's fit");
        assert!((a.target.theta - b.target.theta).abs() <= 2e-16 * b.target.theta.abs());
    }
    assert_eq!(obs.validation, c.validation);
    assert_eq!(obs.assist_joints, vec![c.assistant_joints]);
}

#[test]
fn captures_without_a_pose_are_skipped_naming_them() {
    let c = simulate(&CampaignConfig::paper(Scenario::Fig4, 3)).unwrap();
    let mut s = from_campaign(&c, "t", Timestamp::from_unix_ms(0), || None);
    if let Measured::Points(p) = &mut s.captures.grid[5].measured {
        p.truncate(1);
    }
    let obs = observations(&s).unwrap();
    assert_eq!(obs.grid.len(), c.grid.len() - 1);
    assert_eq!(obs.skipped.len(), 1);
    let first = obs.skipped[0].to_string();
    assert!(first.starts_with("captures.grid[5] (seq ") && first.contains("at least two"), "{first}");
    assert_eq!((obs.skipped[0].list, obs.skipped[0].index), ("grid", 5));
    s.captures.assist_points.retain(|a| a.point.label != "C2");
    let obs = observations(&s).unwrap();
    assert!(obs.grid.is_empty() && obs.skipped.len() == c.grid.len(), "{:?}", obs.skipped);
    assert!(obs.skipped[0].why.contains("P, C1 and C2"), "{}", obs.skipped[0]);
}

#[test]
fn a_move_out_of_reach_is_left_out_and_named_not_a_refusal() {
    let c = simulate(&CampaignConfig::paper(Scenario::Fig4, 3)).unwrap();
    let mut s = from_campaign(&c, "t", Timestamp::from_unix_ms(0), || None);
    s.captures.grid[0].target.theta_deg = 600.0;
    let obs = observations(&s).unwrap();
    assert_eq!(obs.grid.len(), c.grid.len() - 1);
    assert!(
        obs.skipped[0].to_string().starts_with("captures.grid[0] (seq ")
            && obs.skipped[0].why.contains("out of the nominal stage's reach"),
        "{:?}",
        obs.skipped
    );
    let r = prrcal_session::derive::recompute(&s, None).expect("the rest replays");
    assert!(r.results.identification.is_some());
    assert!(r.results.notes.iter().any(|n| n.starts_with("left out: captures.grid[0]")), "{:?}", r.results.notes);
}
