//! Resuming the shipped half-finished session: open it, record the rest of its campaign
//! through the capture API, saving after each capture, and the result holds exactly the
//! captures of the whole run.

use prrcal::analysis::campaign_session::from_campaign;
use prrcal::session::{Capture, Measured, Store, Timestamp};
use prrcal::sim::{CampaignConfig, Scenario, simulate};
use std::path::Path;

#[test]
fn the_interrupted_session_resumes_to_the_whole_campaign() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("resume.ron");
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("sessions/fig5-seed2-interrupted.ron");
    std::fs::copy(&shipped, &path).unwrap();
    let (mut store, mut s) = Store::open(&path).unwrap();
    let done = s.capture_count();
    assert!(s.captures.grid.len() < 49 && s.captures.validation.is_empty(), "it is half-finished");

    // The same campaign (scenario and seed of the session's bench), recorded whole.
    let c = simulate(&CampaignConfig::paper(Scenario::Fig5, 2)).unwrap();
    let whole = from_campaign(&c, "t", Timestamp::from_unix_ms(0), || None);
    for cap in whole.all_captures().into_iter().skip(done) {
        let now = Timestamp::now();
        match cap {
            Capture::Grid(g) => {
                s.record_grid(g.target.into(), prrcal::model::Joints(g.q_mm), g.measured, now);
            }
            Capture::Validation(v) => {
                let Measured::Pose(p) = v.measured else { panic!("validation moves are poses") };
                s.record_validation(v.target.into(), prrcal::model::Joints(v.q_mm), Measured::Pose(p), now);
            }
            other => panic!("the interruption came after the assistant captures: {other:?}"),
        }
        store.save(&s).unwrap();
    }
    let (_, back) = Store::open(&path).unwrap();
    let a: Vec<Capture> = back.all_captures().iter().map(Capture::untimed).collect();
    let b: Vec<Capture> = whole.all_captures().iter().map(Capture::untimed).collect();
    assert_eq!(a.len(), b.len());
    assert_eq!(a, b);
    assert!(back.all_captures()[done..].iter().all(|c| c.untimed() != *c), "every new capture has its time");
}
