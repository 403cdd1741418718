//! A simulated campaign recorded as a session and read back through the replay: what the
//! file holds is what the replay sees, captures it cannot use are named.

use prrcal_analysis::campaign_session::from_campaign;
use prrcal_core::measure::GridObservation;
use prrcal_core::measure::platform_fit::PlatformTemplate;
use prrcal_core::model::Pose;
use prrcal_session::replay::observations;
use prrcal_session::schema::Measured;
use prrcal_session::timestamp::Timestamp;
use prrcal_sim::{CampaignConfig, Scenario, simulate};
use std::path::Path;

#[test]
fn a_recorded_campaign_replays_to_the_simulated_stages_true_poses() {
    let c = simulate(&CampaignConfig::paper(Scenario::Fig4, 3)).unwrap();
    let s = from_campaign(&c, "t", Timestamp::from_unix_ms(0), || None);
    // Through the file and back: the replay sees exactly what the file holds.
    let s = prrcal_session::parse_session(Path::new("s.ron"), &prrcal_session::session_ron(&s)).unwrap();
    let obs = observations(&s).unwrap();
    assert!(obs.world_from_w_points);
    assert_eq!(obs.assist_joints, vec![c.assistant_joints]);
    // The truth the fit must find: the stage's true pose, seen in the frames the data
    // measures in (the world frame of the noisy W points, the as-built template's origin
    // on the true platform), so that only the grid's own tracker noise is left.
    let local = c.template.fit(PlatformTemplate::from_params(&c.truth).points).unwrap();
    let seen = |t: &Pose| {
        let (s, co) = t.theta.sin_cos();
        let p = c.frame_error.apply([t.x + co * local.x - s * local.y, t.y + s * local.x + co * local.y]);
        Pose::new(p[0], p[1], t.theta + local.theta + c.frame_error.angle)
    };
    // A pose of four points read at `sd` each: its position within a few sd, its angle
    // within a few sd over the points' spread (the template's smallest vertex distance).
    let sd = c.config.tracker_sd_um * 1e-3;
    let pts: Vec<[f64; 2]> = c.template.points.iter().flatten().copied().collect();
    let spread = (0..pts.len())
        .flat_map(|i| (0..i).map(move |j| (i, j)))
        .map(|(i, j)| (pts[i][0] - pts[j][0]).hypot(pts[i][1] - pts[j][1]))
        .fold(f64::INFINITY, f64::min);
    let judge = |got: &[GridObservation], recorded: &[GridObservation], truth: &[Pose]| {
        assert_eq!(got.len(), truth.len());
        let mut sum_dp2 = 0.0;
        for ((a, b), t) in got.iter().zip(recorded).zip(truth) {
            assert_eq!(a.q, b.q);
            assert!((a.target.theta - b.target.theta).abs() <= 2e-16 * b.target.theta.abs());
            let want = seen(t);
            let dp = (a.measured.x - want.x).hypot(a.measured.y - want.y);
            let dth = (a.measured.theta - want.theta).abs();
            assert!(dp < 4.0 * sd, "position {dp} mm from the true pose {want} (tracker sd {sd} mm)");
            assert!(dth < 4.0 * sd / spread, "theta {dth} rad from the true pose {want}");
            sum_dp2 += dp * dp;
        }
        // Over the poses the error is the noise's, not a bias of the fit.
        let rms = (sum_dp2 / got.len() as f64).sqrt();
        assert!(rms < 1.5 * sd, "rms position error {rms} mm (tracker sd {sd} mm)");
    };
    judge(&obs.grid, &c.grid, &c.grid_true);
    judge(&obs.validation, &c.validation, &c.validation_true);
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
