//! The ISO 9283 test in the workbench: its cost said first, more cycles after fewer, a resumed
//! test, the exports marked stale for their verdict.

use super::state::{act, calibrated, new_app, saved_app, to_validated};
use crate::tui::action::Action;
use crate::tui::run_jobs_inline;
use crate::tui::state::{App, Step, StepState};
use crate::tui::update::update;
use std::time::Duration;

#[test]
fn step_7_says_the_iso_tests_cost_before_it_runs_and_the_verdict_judges_on_it() {
    use crate::tui::view::{self, Theme};
    use prrcal::analysis::verdict::Evidence;
    let dir = tempfile::tempdir().unwrap();
    let mut app = new_app(dir.path());
    // Session, world, assistant points, plan, grid, identify, validate: Enter alone.
    to_validated(&mut app);
    assert_eq!(app.step, Step::Validate);
    let screen = |app: &App| {
        let mut t = ratatui::Terminal::new(ratatui::backend::TestBackend::new(120, 40)).unwrap();
        t.draw(|f| view::render(f, app, &Theme::plain())).unwrap();
        t.backend().to_string().replace("\"\n\"", " ").split_whitespace().collect::<Vec<_>>().join(" ")
    };
    // Poses x cycles x seconds per move, before the test starts.
    let before = screen(&app);
    // (The line wraps at 120 columns: its two halves.)
    assert!(
        before
            .contains("ISO 9283 5x10: 5 poses x 10 cycles = 50 stops, 100 moves (a pre-position and the pose) x 5 s ="),
        "{before}"
    );
    assert!(before.contains("8 min 20 s at the bench; i runs it"), "{before}");
    assert!(app.results.iso9283.is_none());
    act(&mut app, &[Action::IsoCycles]);
    assert_eq!(app.validate_results.iso_plan.cycles, 30);
    assert!(screen(&app).contains("5 poses x 30 cycles = 150 stops"), "the cost follows the plan");
    act(&mut app, &[Action::IsoCycles, Action::Iso9283]);
    assert!(app.iso.complete(), "{:?}", app.status);
    let iso = app.results.iso9283.as_ref().expect("the session's ISO figures");
    assert_eq!((iso.plan.as_str(), iso.commanded_with.as_str(), iso.poses.len()), ("5x10", "calibrated", 5));
    let v = app.verdict.as_ref().unwrap();
    assert_eq!(v.accuracy.evidence, Evidence::Iso9283, "{v:?}");
    let after = screen(&app);
    assert!(
        after.contains("ISO 9283 5x10 (calibrated parameters)") && after.contains("AP um") && after.contains("RP um"),
        "{after}"
    );
    // In the file, and the same figures from a replay of it.
    let s = crate::tui::session_file::to_session(&app);
    assert_eq!(s.captures.iso9283.len(), 50);
    let r = prrcal::session::derive::recompute(&s, None).unwrap();
    assert_eq!(r.results.iso9283.as_ref(), Some(iso));
}

#[test]
fn thirty_iso_cycles_after_ten_keep_the_first_ten() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = new_app(dir.path());
    to_validated(&mut app);
    act(&mut app, &[Action::Iso9283]);
    assert!(app.iso.complete() && app.iso.measured() == 50, "{:?}", app.status);
    let first: Vec<_> = app.iso.targets.iter().filter_map(|t| Some((t.iso?, t.obs?))).collect();
    // c goes on to the standard's 30 cycles; the 50 stops measured stay, i runs the other 100.
    act(&mut app, &[Action::IsoCycles]);
    assert_eq!((app.validate_results.iso_plan.cycles, app.iso.measured(), app.iso.targets.len()), (30, 50, 150));
    act(&mut app, &[Action::Iso9283]);
    assert!(app.iso.complete() && app.iso.measured() == 150, "{:?}", app.status);
    for (key, obs) in &first {
        let t = app.iso.targets.iter().find(|t| t.iso == Some(*key)).unwrap();
        assert_eq!(t.obs.as_ref(), Some(obs), "stop {key:?} kept as measured");
    }
    assert_eq!(app.results.iso9283.as_ref().unwrap().plan, "5x30");
    // Fixed at 30.
    act(&mut app, &[Action::IsoCycles]);
    assert_eq!(app.validate_results.iso_plan.cycles, 30);
}

#[test]
fn a_resumed_session_keeps_its_iso_stops_and_runs_the_rest() {
    use crate::tui::update::resume;
    let dir = tempfile::tempdir().unwrap();
    let (mut app, path, config) = saved_app(dir.path());
    to_validated(&mut app);
    // The test runs; pause it part way (the worker stops after its current stop).
    update(&mut app, Action::Iso9283);
    let job = app.pending.pop().expect("the ISO job");
    let cancel = job.cancel.clone();
    let mut moved = 0;
    crate::tui::worker::execute(job, Duration::ZERO, &mut |m| {
        if matches!(m, crate::tui::worker::WorkerMsg::Moved { .. }) {
            moved += 1;
            if moved == 7 {
                cancel.store(true, std::sync::atomic::Ordering::Relaxed);
            }
        }
        update(&mut app, Action::Worker(m));
    });
    run_jobs_inline(&mut app);
    let done = app.iso.measured();
    assert_eq!(done, 7, "paused after 7 stops");
    drop(app);
    let mut back = resume(&path, config).unwrap();
    run_jobs_inline(&mut back);
    assert_eq!(back.iso.measured(), done, "the captured stops are back");
    assert!(back.iso.targets.iter().all(|t| t.iso.is_some()));
    back.step = Step::Validate;
    act(&mut back, &[Action::Iso9283]);
    assert!(back.iso.complete(), "{:?}", back.status);
    let s = crate::tui::session_file::to_session(&back);
    assert_eq!(s.captures.iso9283.len(), 50);
    let mut stops: Vec<(u32, u32)> = s.captures.iso9283.iter().map(|c| (c.pose, c.cycle)).collect();
    stops.sort_unstable();
    stops.dedup();
    assert_eq!(stops.len(), 50, "every stop once");
    assert_eq!(back.results.iso9283.as_ref().map(|i| i.poses.len()), Some(5));
}

#[test]
fn an_iso_test_after_the_export_marks_the_files_stale_for_their_verdict() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = calibrated(dir.path(), true);
    act(&mut app, &[Action::GoTo(Step::Export), Action::Confirm]);
    assert!(app.stale.export.is_none(), "{:?}", app.stale);
    let header = std::fs::read_to_string(app.config.beside_session("params.csv")).unwrap();
    assert!(header.contains("# verdict: run ISO 9283 from both sides"), "{header}");
    // The ISO test changes the verdict the files' headers say: step 8 says so.
    act(&mut app, &[Action::GoTo(Step::Validate), Action::Iso9283]);
    assert!(app.iso.complete(), "{:?}", app.status);
    let now = crate::tui::compute::verdict_action(&app).unwrap();
    assert_ne!(now, "run ISO 9283 from both sides (step 7, i)");
    let why = app.stale.export.clone().expect("the files' verdict is no longer the screen's");
    assert!(why.contains("their verdict \"run ISO 9283 from both sides (step 7, i)\" is now"), "{why}");
    assert_eq!(app.step_state(Step::Export), StepState::NeedsAttention);
    // Written again, they agree with the screen.
    act(&mut app, &[Action::GoTo(Step::Export), Action::Confirm]);
    assert!(app.stale.export.is_none(), "{:?}", app.stale);
    let header = std::fs::read_to_string(app.config.beside_session("params.csv")).unwrap();
    assert!(header.contains(&format!("# verdict: {now}: ")), "{header}");
}
