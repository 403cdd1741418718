//! What is read from a tracker file is the step's: rows the file holds before the step
//! reading it starts are offered (counted, on screen, `t` takes them), never taken by
//! themselves; and a plan for a controller is checked row by row before anything is sent.

use crate::tui::action::Action;
use crate::tui::keys;
use crate::tui::run_jobs_inline;
use crate::tui::state::{App, MemoryStore, RunConfig, Step};
use crate::tui::update::update;
use crate::tui::watch;
use std::io::Write;
use std::path::Path;
use std::time::Duration;

fn act(app: &mut App, actions: &[Action]) {
    for a in actions {
        update(app, a.clone());
        run_jobs_inline(app);
    }
}

/// A new App on the watched tracker file `tracker`, its session started (step 2).
pub(super) fn watched_app(dir: &Path, tracker: &Path) -> App {
    let config = RunConfig { session_path: dir.join("s.ron"), move_delay: Duration::ZERO, seed: 7 };
    let mut app = App::new(config, Box::new(MemoryStore::default()));
    super::start_watched(&mut app, tracker);
    app
}

/// New rows of the watched file, as the event loop's tick delivers them.
fn tick(app: &mut App) {
    let nominal = app.nominal;
    let rows = watch::poll(app.watch.as_mut().unwrap(), &nominal).unwrap();
    if !rows.is_empty() {
        act(app, &[Action::Watched(rows)]);
    }
}

fn takes_hint(app: &App) -> bool {
    keys::working_hints(app).iter().any(|(k, what)| *k == "t" && what.contains("earlier rows"))
}

#[test]
fn an_old_sessions_readings_in_the_file_are_offered_not_taken_as_assistant_rounds() {
    let dir = tempfile::tempdir().unwrap();
    let tracker = dir.path().join("tracker.csv");
    // A tracker file of an earlier session: its grid moves' P, C1, C2, C3, three moves.
    let mut f = std::fs::File::create(&tracker).unwrap();
    writeln!(f, "label,x_mm,y_mm,z_mm").unwrap();
    for k in 0..3 {
        for (l, x) in [("P", 0.0), ("C1", -24.2), ("C2", 24.2), ("C3", 0.0)] {
            writeln!(f, "{l},{},{},0", x + k as f64 * 2.5, 14.0).unwrap();
        }
    }
    writeln!(f, "W_csy,0,20,0").unwrap();
    f.flush().unwrap();
    let mut app = watched_app(dir.path(), &tracker);
    assert_eq!(app.assist.captured(), 0, "none of the old rows became assistant rounds");
    assert_eq!(app.world.captured(), 0);
    assert_eq!(app.watch_offered.len(), 13);
    let status = app.status.as_ref().map(|s| s.text.clone()).unwrap_or_default();
    assert!(status.contains("13 row(s) from before this step") && status.contains("t takes them"), "{status}");
    assert!(takes_hint(&app), "the footer offers t: {:?}", keys::working_hints(&app));
    assert!(keys::BINDINGS.iter().any(|b| b.action == Action::TakeOffered && b.label == "t"), "in the help");
    // Rows that arrive once the step reads the file are its own.
    writeln!(f, "W_cso,0,0,0\nW_csx,20,0,0").unwrap();
    f.flush().unwrap();
    tick(&mut app);
    assert_eq!(app.world.captured(), 2);
    assert_eq!(app.assist.captured(), 0);
    // The operator takes the offered rows: the W point and the platform points, by label.
    act(&mut app, &[Action::TakeOffered]);
    assert!(app.watch_offered.is_empty());
    assert!(!takes_hint(&app));
    assert_eq!(app.world.captured(), 3, "W_csy taken");
    assert!(app.world_frame.is_some());
    assert_eq!(app.assist.captured(), 12, "taken on request: {:?}", app.status);
}

#[test]
fn rows_that_arrive_while_no_step_reads_the_file_wait_for_the_next_one() {
    let dir = tempfile::tempdir().unwrap();
    let tracker = dir.path().join("tracker.csv");
    let mut app = watched_app(dir.path(), &tracker);
    assert!(app.watch_offered.is_empty(), "no file yet: nothing offered");
    let mut f = std::fs::File::create(&tracker).unwrap();
    writeln!(f, "label,x_mm,y_mm,z_mm\nW_cso,0,0,0").unwrap();
    f.flush().unwrap();
    tick(&mut app);
    assert_eq!(app.world.captured(), 1);
    // On the plan step nothing reads the file: a row arriving there is offered to step 2.
    act(&mut app, &[Action::GoTo(Step::Plan)]);
    writeln!(f, "W_csx,20,0,0").unwrap();
    f.flush().unwrap();
    tick(&mut app);
    assert_eq!(app.world.captured(), 1);
    assert_eq!(app.watch_offered.len(), 1);
    act(&mut app, &[Action::GoTo(Step::WorldFrame)]);
    assert_eq!(app.world.captured(), 1, "going back does not take it");
    act(&mut app, &[Action::TakeOffered]);
    assert_eq!(app.world.captured(), 2);
    act(&mut app, &[Action::TakeOffered]);
    let status = app.status.as_ref().map(|s| s.text.clone()).unwrap_or_default();
    assert!(status.contains("no rows"), "{status}");
}

#[test]
fn on_the_galil_bench_a_target_outside_the_sliders_travel_is_refused_before_the_first_move() {
    use prrcal::galil_emu::{ControllerConfig, SimController};
    use prrcal::sim::Scenario;
    let dir = tempfile::tempdir().unwrap();
    let tracker = dir.path().join("track.csv");
    // The emulator's tracker has measured the W and assistant points before the session.
    let mut cfg = ControllerConfig::new("127.0.0.1:0".parse().unwrap(), Scenario::Fig4, 5);
    cfg.time_scale = 50.0;
    cfg.max_runtime = Duration::from_secs(120);
    cfg.tracker_out = Some(tracker.clone());
    cfg.assist_rounds = 1;
    let ctl = SimController::start(cfg).unwrap();
    let config = RunConfig { session_path: dir.path().join("s.ron"), move_delay: Duration::ZERO, seed: 7 };
    let mut app = App::new(config, Box::new(MemoryStore::default()));
    crate::tui::update::choose_galil(&mut app, &ctl.local_addr().to_string(), Some(&tracker), None);
    act(&mut app, &[Action::Confirm]);
    assert_eq!(app.step, Step::WorldFrame, "{:?}", app.status);
    // Measured before the session started: offered, then taken on request.
    assert_eq!(app.world.captured(), 0);
    assert!(!app.watch_offered.is_empty());
    act(&mut app, &[Action::TakeOffered]);
    assert!(app.world_frame.is_some(), "{:?}", app.status);
    act(&mut app, &[Action::GoTo(Step::Plan), Action::GoTo(Step::Moves)]);
    assert_eq!(app.moves.targets.len(), 49, "{:?}", app.status);
    // A slipped digit in target 7's first joint.
    let q = &mut app.moves.targets[6].q;
    q.0[0] *= 10.0;
    act(&mut app, &[Action::Confirm]);
    let status = app.status.as_ref().map(|s| s.text.clone()).unwrap_or_default();
    assert!(
        status.contains("target 7 of the plan is refused: q1_mm") && status.contains("outside the slider's travel"),
        "{status}"
    );
    assert!(status.contains("nothing was sent"), "{status}");
    assert!(app.running.is_none() && app.pending.is_empty(), "no run started");
    assert_eq!(app.moves.measured(), 0);
    assert!(app.moves.targets.iter().all(|t| t.failed.is_none()));
}
