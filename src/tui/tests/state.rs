//! The wizard as a state machine: actions in, state out, no rendering, no terminal.

use crate::tui::action::Action;
use crate::tui::state::{App, MemoryStore, RunConfig, Step, StepState};
use crate::tui::update::update;
use crate::tui::{keys, run_jobs_inline};
use std::time::Duration;

fn new_app(dir: &std::path::Path) -> App {
    let config = RunConfig { session_path: dir.join("s.ron"), move_delay: Duration::ZERO, seed: 7 };
    App::new(config, Box::new(MemoryStore::default()))
}

/// An App that saves to a real session file `s.ron` in `dir`, with the config to resume it.
fn saved_app(dir: &std::path::Path) -> (App, std::path::PathBuf, RunConfig) {
    let path = dir.join("s.ron");
    let config = RunConfig { session_path: path.clone(), move_delay: Duration::ZERO, seed: 7 };
    let store = crate::tui::session_file::SessionFile::create(&path).unwrap();
    (App::new(config.clone(), Box::new(store)), path, config)
}

fn act(app: &mut App, actions: &[Action]) {
    for a in actions {
        update(app, a.clone());
        run_jobs_inline(app);
    }
}

#[test]
fn a_simulated_session_walks_through_the_capture_steps() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = new_app(dir.path());
    assert_eq!(app.step, Step::Session);
    assert_eq!(app.step_state(Step::Session), StepState::InProgress);
    act(&mut app, &[Action::Confirm]);
    assert!(app.session.confirmed);
    assert_eq!(app.step, Step::WorldFrame);
    act(&mut app, &[Action::Confirm]);
    assert!(app.world.complete(), "{:?}", app.status);
    assert!(app.world_frame.is_some());
    let v = app.world_view.clone().unwrap();
    assert!((v.dist_x_mm.unwrap() - 20.0).abs() < 0.05, "{v:?}");
    assert_eq!(app.step_state(Step::WorldFrame), StepState::Done);
    act(&mut app, &[Action::NextStep, Action::Confirm]);
    assert!(app.assist.complete());
    assert!(app.assist_joints.is_some());
    assert!(app.template.is_some());
    act(&mut app, &[Action::NextStep]);
    assert_eq!(app.step, Step::Plan);
    assert_eq!(app.plan.view.as_ref().unwrap().accepted.len(), 49);
    act(&mut app, &[Action::NextStep, Action::Confirm]);
    assert_eq!(app.step, Step::Moves);
    assert_eq!(app.moves.measured(), 49, "{:?}", app.status);
    // Uncalibrated: tens of microns off.
    let obs = app.moves.observations();
    let worst = obs.iter().map(|o| o.error()[0].hypot(o.error()[1])).fold(0.0, f64::max);
    assert!(worst > 0.005 && worst < 1.0, "{worst}");
}

#[test]
fn undo_skip_and_redo() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = new_app(dir.path());
    act(&mut app, &[Action::Confirm, Action::Confirm]);
    let n = app.world.captured();
    act(&mut app, &[Action::Undo]);
    assert_eq!(app.world.captured(), n - 1);
    assert_eq!(app.step_state(Step::WorldFrame), StepState::InProgress);
    act(&mut app, &[Action::Confirm]);
    assert_eq!(app.world.captured(), n);
    act(&mut app, &[Action::GoTo(Step::Assist), Action::Confirm, Action::GoTo(Step::Moves)]);
    // Skip the first target, measure the rest, then redo the skipped one.
    act(&mut app, &[Action::Skip]);
    assert_eq!(app.moves.skipped(), 1);
    act(&mut app, &[Action::Confirm]);
    assert_eq!(app.moves.measured(), 48);
    assert!(app.moves.complete());
    act(&mut app, &vec![Action::Up; 60]);
    assert_eq!(app.moves.cursor, 0);
    act(&mut app, &[Action::Redo, Action::Confirm]);
    assert_eq!((app.moves.measured(), app.moves.skipped()), (49, 0));
    act(&mut app, &[Action::Undo]);
    assert_eq!(app.moves.measured(), 48);
}

#[test]
fn moves_need_a_world_frame_and_help_closes_on_any_key() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = new_app(dir.path());
    act(&mut app, &[Action::Confirm, Action::GoTo(Step::Moves), Action::Confirm]);
    assert_eq!(app.moves.measured(), 0);
    assert!(app.status.as_ref().unwrap().text.contains("world frame"), "{:?}", app.status);
    act(&mut app, &[Action::Help]);
    assert_eq!(app.mode(), keys::Mode::Help);
    // Up/Down scroll the overlay (it is longer than 24 rows); any other key closes it.
    act(&mut app, &[Action::Down, Action::Down]);
    assert!(app.help && app.help_scroll == 2);
    act(&mut app, &[Action::Skip]);
    assert!(!app.help);
    assert_eq!(app.moves.skipped(), 0, "the key that closed help did nothing else");
}

#[test]
fn plan_fields_validate_inline_and_replan() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = new_app(dir.path());
    // From "accept": Up past "validate every" and the orientations and step to the radius.
    act(
        &mut app,
        &[Action::Confirm, Action::GoTo(Step::Plan), Action::Up, Action::Up, Action::Up, Action::Up, Action::Confirm],
    );
    assert!(app.editing());
    act(&mut app, &[Action::DeleteChar, Action::DeleteChar, Action::Input('x'), Action::Confirm]);
    assert!(app.plan.form.error.as_ref().unwrap().1.contains("not a number"));
    assert!(app.editing(), "a bad value stays in the field for correction");
    act(&mut app, &[Action::DeleteChar, Action::Input('2'), Action::Input('5'), Action::Confirm]);
    assert!(!app.editing());
    let v = app.plan.view.clone().unwrap();
    assert!(!v.rejected.is_empty(), "a 25 mm circle is beyond reach");
    assert_eq!(app.step_state(Step::Plan), StepState::NeedsAttention);
    act(&mut app, &[Action::Export]);
    let table = std::fs::read_to_string(dir.path().join("s.joints-nominal.csv")).unwrap();
    // Headed by what it is (comment lines), then the columns and one row per target.
    assert!(table.starts_with("# prrcal joint-command table"), "{table}");
    assert!(table.contains("# parameter set: nominal"), "{table}");
    let data: Vec<&str> = table.lines().filter(|l| !l.starts_with('#')).collect();
    assert_eq!(data[0], "target_x_mm,target_y_mm,target_theta_deg,q1_mm,q2_mm,q3_mm");
    assert_eq!(data.len(), v.accepted.len() + 1);
}

#[test]
fn a_resumed_record_keeps_what_the_workbench_does_not_show_and_appends_new_captures() {
    use crate::tui::update::resume;
    let dir = tempfile::tempdir().unwrap();
    let (mut app, path, config) = saved_app(dir.path());
    act(&mut app, &[Action::Confirm, Action::Confirm]);
    drop(app);
    // An angle round (no screen shows one) and the W points as the file wrote them.
    let mut file = prrcal::session::read_session(&path).unwrap();
    file.record_assist_angles(1, vec![("alpha_1_deg".into(), 0.5)], None);
    std::fs::write(&path, prrcal::session::session_ron(&file)).unwrap();
    let mut back = resume(&path, config).unwrap();
    act(&mut back, &[Action::GoTo(Step::Assist), Action::Confirm]);
    let s = prrcal::session::read_session(&path).unwrap();
    assert_eq!(s.captures.assist_angles, file.captures.assist_angles, "kept as the file had it");
    let w = file.captures.assist_points.len();
    assert_eq!(s.captures.assist_points[..w], file.captures.assist_points[..], "the file's captures untouched");
    assert!(s.captures.assist_points.len() > w, "the new captures appended");
    // Numbered on from the file's: each the number the workbench's checklist holds.
    assert!(s.captures.assist_points[w..].iter().all(|c| c.seq >= file.captures.next_seq));
    let shown: Vec<u64> = back.assist.order.iter().map(|&i| back.assist.items[i].stamp.seq).collect();
    assert!(shown.iter().all(|q| s.captures.assist_points.iter().any(|c| c.seq == *q)));
    assert_eq!(s.captures, back.record.captures, "the file holds the record the workbench holds");
}

#[test]
fn every_capture_is_saved_at_once_and_a_resumed_session_has_them_all() {
    use crate::tui::update::resume;
    let dir = tempfile::tempdir().unwrap();
    let (mut app, path, config) = saved_app(dir.path());
    act(&mut app, &[Action::Confirm, Action::Confirm]);
    let on_disk = prrcal::session::read_session(&path).unwrap();
    assert_eq!(on_disk.captures.assist_points.len(), app.world.captured(), "saved after each capture");
    act(&mut app, &[Action::NextStep, Action::Confirm, Action::GoTo(Step::Moves), Action::Confirm]);
    act(&mut app, &[Action::Undo]);
    let s = prrcal::session::read_session(&path).unwrap();
    assert_eq!(s.captures.grid.len(), 48);
    assert_eq!(s.captures.withdrawn.len(), 1, "an undone capture is kept as withdrawn");
    assert_eq!(s.captures.assist_joints.len(), 1);
    let before = app.moves.observations();
    drop(app);
    let back = resume(&path, config).unwrap();
    assert_eq!(back.world.captured(), 12);
    assert_eq!(back.assist.captured(), 52);
    assert_eq!(back.moves.measured(), 48);
    assert_eq!(back.moves.observations(), before, "poses refitted from the raw points, bit for bit");
    assert_eq!(back.step, Step::Moves, "resumes at the first step not done");
    assert!(back.assist_view.is_some() && back.template.is_some());
}

#[test]
fn a_resumed_session_keeps_the_grid_plan_and_checks_it() {
    use crate::tui::state::plan_fields;
    use crate::tui::update::resume;
    let dir = tempfile::tempdir().unwrap();
    let (mut app, path, config) = saved_app(dir.path());
    // The plan at three orientations instead of the default one, then a capture (which saves).
    act(&mut app, &[Action::Confirm, Action::GoTo(Step::Plan), Action::Up, Action::Up, Action::Confirm]);
    act(&mut app, &[Action::DeleteChar, Action::DeleteChar]);
    act(&mut app, &"57,60,63".chars().map(Action::Input).collect::<Vec<_>>());
    act(&mut app, &[Action::Confirm]);
    let targets = app.plan.view.as_ref().unwrap().accepted.len();
    assert!(targets > 100, "three orientations: {targets} targets");
    act(&mut app, &[Action::GoTo(Step::WorldFrame), Action::Confirm]);
    let on_disk = prrcal::session::read_session(&path).unwrap();
    let plan = on_disk.choices.plan.clone().expect("the plan settings are saved");
    assert_eq!((plan.radius_mm, plan.step_mm, plan.orientations_deg.clone()), (10.0, 2.5, vec![57.0, 60.0, 63.0]));
    drop(app);
    let back = resume(&path, config.clone()).unwrap();
    assert_eq!(back.plan.form.get(plan_fields::THETAS).text, "57,60,63");
    assert_eq!(back.plan.view.as_ref().unwrap().accepted.len(), targets, "the same moves are offered");
    // A value the plan step would refuse is refused on resume too, naming the field.
    let mut bad = on_disk;
    bad.choices.plan.as_mut().unwrap().radius_mm = 99.0;
    let bad_path = dir.path().join("bad.ron");
    std::fs::write(&bad_path, prrcal::session::session_ron(&bad)).unwrap();
    let err = format!("{:#}", resume(&bad_path, config).err().expect("a 99 mm radius is refused"));
    assert!(err.contains("choices.plan.radius_mm") && err.contains("outside"), "{err}");
}

#[test]
fn a_whole_simulated_calibration_reaches_the_identification_accuracy() {
    use prrcal::sim::{EvalSet, Scenario, evaluate, stream_seed};
    let dir = tempfile::tempdir().unwrap();
    let mut app = new_app(dir.path());
    // Chains on B, C, D: the exported program must drive those, not A, B, C.
    app.session.form.set_text(crate::tui::state::session_fields::AXES, "BCD".into());
    act(&mut app, &[Action::Confirm, Action::Confirm, Action::NextStep, Action::Confirm]);
    act(&mut app, &[Action::GoTo(Step::Moves), Action::Confirm, Action::NextStep]);
    assert_eq!(app.step, Step::Identify);
    act(&mut app, &[Action::Confirm]);
    let v = app.identify.view.clone().unwrap_or_else(|| panic!("{:?}", app.identify.error));
    assert_eq!(v.method, prrcal::identify::Method::Fused);
    assert_eq!(v.rows.len(), 21);
    assert!(app.results.identification.is_some(), "the session's results are stored");
    // The operator takes alpha_1 from the assistant measurement: re-identified off-thread,
    // the chosen column follows, the session records the choice.
    act(&mut app, &[Action::Assist]);
    let v = app.identify.view.clone().unwrap();
    assert_eq!(v.rows[0].chosen_from, "assistant");
    assert_eq!(Some(v.rows[0].chosen), v.rows[0].assist);
    assert_eq!(crate::tui::session_file::to_session(&app).choices.assist_params, vec!["alpha_1".to_string()]);
    act(&mut app, &[Action::NextStep, Action::Confirm]);
    assert_eq!(app.step, Step::Validate);
    assert!(app.validate.complete(), "{:?}", app.status);
    let r = app.validate_results.view.clone().unwrap();
    let before = r.before.unwrap();
    assert!(r.after.dp.rms * 3.0 < before.dp.rms, "{:?} vs {before:?}", r.after);
    assert!(app.results.validation.is_some());
    act(&mut app, &[Action::NextStep, Action::Confirm]);
    assert_eq!(app.step_state(Step::Export), StepState::Done, "{:?}", app.export.error);
    let dmc = std::fs::read_to_string(dir.path().join("s.dmc")).unwrap();
    assert!(dmc.contains("PAB=") && dmc.contains("PAD=") && !dmc.contains("PAA="), "the session's axes B, C, D");
    let exported = prrcal::export::params_file::load_params(&dir.path().join("s.params.csv")).unwrap();
    let truth = Scenario::Fig3.truth(stream_seed(7, 100));
    let e = evaluate(&truth, &exported, &EvalSet::standard());
    let nominal = evaluate(&truth, &prrcal::model::Params::nominal(), &EvalSet::standard());
    let (r10, r10_nominal) = (e.regions[0].rms_um.unwrap(), nominal.regions[0].rms_um.unwrap());
    assert!(r10 < 5.0 && r10 * 5.0 < r10_nominal, "calibrated {e:?}\nnominal {nominal:?}");
}

#[test]
fn manual_entry_captures_after_the_third_number() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = new_app(dir.path());
    act(&mut app, &vec![Action::Up; super::BENCH_UP]);
    act(&mut app, &[Action::Right]);
    act(&mut app, &vec![Action::Down; super::BENCH_UP]);
    act(&mut app, &[Action::Confirm]);
    assert_eq!(app.step, Step::WorldFrame);
    let typed = |app: &mut App, text: &str| {
        for c in text.chars() {
            act(app, &[Action::Input(c)]);
        }
        act(app, &[Action::Confirm]);
    };
    act(&mut app, &[Action::Confirm]);
    assert!(app.editing());
    typed(&mut app, "1.5");
    typed(&mut app, "2");
    assert_eq!(app.world.captured(), 0);
    typed(&mut app, "nan");
    assert!(app.world.manual.error.is_some(), "NaN is refused in place");
    act(&mut app, &[Action::DeleteChar, Action::DeleteChar, Action::DeleteChar]);
    typed(&mut app, "-3");
    assert_eq!(app.world.captured(), 1);
    let p = app.world.items[0].point.clone().unwrap();
    assert_eq!((p.label.as_str(), p.x_mm, p.y_mm, p.z_mm), ("W_cso", 1.5, 2.0, -3.0));
    assert_eq!(app.world.cursor, 1, "on to the next label");
}

#[test]
fn the_watched_tracker_file_captures_each_new_row_into_the_current_step() {
    use crate::tui::watch;
    use std::io::Write;
    let dir = tempfile::tempdir().unwrap();
    let mut app = new_app(dir.path());
    act(&mut app, &vec![Action::Up; super::BENCH_UP]);
    act(&mut app, &[Action::Right, Action::Right]);
    assert_eq!(app.bench_kind(), crate::tui::state::BenchKind::Watched);
    super::down_to(&mut app, crate::tui::state::session_fields::WATCH);
    act(&mut app, &[Action::Confirm]);
    assert!(app.editing());
    act(&mut app, &vec![Action::DeleteChar; "tracker.csv".len()]);
    for c in dir.path().join("tracker.csv").display().to_string().chars() {
        act(&mut app, &[Action::Input(c)]);
    }
    act(&mut app, &[Action::Confirm]);
    act(&mut app, &vec![Action::Down; super::BENCH_UP]);
    act(&mut app, &[Action::Confirm]);
    assert_eq!(app.step, Step::WorldFrame, "{:?}", app.status);
    let path = dir.path().join("tracker.csv");
    let mut f = std::fs::File::create(&path).unwrap();
    writeln!(f, "label,x_mm,y_mm,z_mm\nW_csx,20,0,0\nW_cso,0,0,0\nX_L,1,2,3").unwrap();
    let nominal = app.nominal;
    let rows = watch::poll(app.watch.as_mut().unwrap(), &nominal).unwrap();
    act(&mut app, &[Action::Watched(rows)]);
    assert_eq!(app.world.captured(), 2);
    assert_eq!(app.world.items[1].point.as_ref().unwrap().x_mm, 20.0, "by label, not by order");
    // A row of step 3 arriving in step 2 goes to step 3's checklist (a tracker export may
    // hold every point in one go): kept, not dropped.
    assert_eq!(app.assist.captured(), 1, "X_L is the assistant step's");
    assert_eq!(app.assist.points()[0].label, "X_L");
}

#[test]
fn a_worker_panic_is_caught_reported_and_ends_the_run() {
    use crate::tui::worker::{self, WorkerMsg};
    use prrcal::bench::{Bench, BenchError};
    use prrcal::measure::TrackerPoint;
    use prrcal::model::{Joints, Pose};
    struct Broken;
    impl Bench for Broken {
        fn move_to(&mut self, _: &Joints, _: &Pose) -> Result<Joints, BenchError> {
            panic!("encoder cable pulled")
        }
        fn measure(&mut self, _: &str) -> Result<TrackerPoint, BenchError> {
            panic!("tracker lost the reflector")
        }
    }
    let dir = tempfile::tempdir().unwrap();
    let mut app = new_app(dir.path());
    act(&mut app, &[Action::Confirm]);
    app.bench = Some(std::sync::Arc::new(std::sync::Mutex::new(Box::new(Broken))));
    update(&mut app, Action::Confirm);
    let job = app.pending.pop().expect("a capture job");
    let (tx, rx) = std::sync::mpsc::channel();
    worker::spawn(job, Duration::ZERO, move |m| tx.send(m).unwrap()).unwrap();
    let msg = rx.recv_timeout(Duration::from_secs(10)).unwrap();
    assert!(matches!(&msg, WorkerMsg::Panicked { message, .. } if message.contains("reflector")), "{msg:?}");
    update(&mut app, Action::Worker(msg));
    assert!(app.quit);
    assert!(app.fatal.as_ref().unwrap().contains("panicked"));
}

#[test]
fn the_plan_advisor_predicts_accuracy_off_the_ui_thread_and_goes_stale_on_change() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = new_app(dir.path());
    act(&mut app, &[Action::Confirm, Action::GoTo(Step::Plan)]);
    app.plan.advice_methods = vec![prrcal::identify::Method::Fused];
    update(&mut app, Action::Advise);
    assert!(app.plan.advice.is_none(), "nothing computed on the UI thread");
    assert_eq!(app.pending.len(), 1);
    run_jobs_inline(&mut app);
    let adv = app.plan.advice.clone().expect("advice");
    let fused = &adv[0];
    assert_eq!(fused.method, "fused");
    let (inside, ws) = (fused.inside_rms_um.unwrap(), fused.workspace_rms_um.unwrap());
    assert!(inside > 0.0 && inside < 10.0 && ws >= inside, "{fused:?}");
    // A new radius makes the figures stale.
    act(&mut app, &vec![Action::Up; 4]);
    act(&mut app, &[Action::Confirm, Action::DeleteChar, Action::DeleteChar, Action::Input('8'), Action::Confirm]);
    assert!(app.plan.advice.is_none());
}

/// A disk that can fill up: saves fail with ENOSPC while `full`, and the last session that
/// reached it is kept.
#[derive(Clone, Default)]
struct Disk(std::sync::Arc<std::sync::Mutex<DiskState>>);

#[derive(Default)]
struct DiskState {
    full: bool,
    stored: Option<prrcal::session::Session>,
}

const DISK_PATH: &str = "/mnt/bench/s.ron";

impl Disk {
    fn set_full(&self, full: bool) {
        self.0.lock().unwrap().full = full;
    }

    fn stored(&self) -> prrcal::session::Session {
        self.0.lock().unwrap().stored.clone().expect("a session reached the disk")
    }
}

impl crate::tui::state::Store for Disk {
    fn save(&mut self, s: &prrcal::session::Session) -> anyhow::Result<()> {
        let mut d = self.0.lock().unwrap();
        if d.full {
            let enospc = std::io::Error::from_raw_os_error(28);
            return Err(prrcal::session::SessionError::io(std::path::Path::new(DISK_PATH), enospc).into());
        }
        d.stored = Some(s.clone());
        Ok(())
    }

    fn path(&self) -> Option<std::path::PathBuf> {
        Some(DISK_PATH.into())
    }
}

fn screen(app: &App) -> String {
    use ratatui::{Terminal, backend::TestBackend};
    let mut t = Terminal::new(TestBackend::new(160, 48)).unwrap();
    t.draw(|f| crate::tui::view::render(f, app, &crate::tui::view::Theme::plain())).unwrap();
    let buf = t.backend().buffer();
    let w = buf.area.width as usize;
    let cells: Vec<&str> = buf.content.iter().map(|c| c.symbol()).collect();
    cells.chunks(w).map(|row| row.concat()).collect::<Vec<_>>().join("\n")
}

#[test]
fn a_failed_save_stops_the_captures_says_why_and_a_retry_resumes_them() {
    let dir = tempfile::tempdir().unwrap();
    let disk = Disk::default();
    let config = RunConfig { session_path: dir.path().join("s.ron"), move_delay: Duration::ZERO, seed: 7 };
    let mut app = App::new(config, Box::new(disk.clone()));
    act(&mut app, &[Action::Confirm]);
    assert_eq!(disk.stored().capture_count(), 0, "the session started on disk");
    // The disk fills up during the W points: none of them reaches the file.
    disk.set_full(true);
    act(&mut app, &[Action::Confirm]);
    let failure = app.save_failure.clone().expect("the failed save stops the captures");
    assert_eq!(failure.path.as_deref(), Some(std::path::Path::new(DISK_PATH)));
    assert_eq!(app.mode(), keys::Mode::SaveFailed);
    let text = screen(&app);
    assert_eq!(text.matches("os error 28").count(), 1, "the OS error once:\n{text}");
    assert!(text.contains("No space left on device") && text.contains(DISK_PATH), "{text}");
    assert!(text.contains("in memory only") && text.contains("retry"), "{text}");
    // The capture keys do nothing: no capture, no job, no editing.
    let captured = (app.world.captured(), app.assist.captured());
    act(&mut app, &[Action::GoTo(Step::Assist), Action::Confirm, Action::Undo, Action::Pause]);
    assert_eq!((app.world.captured(), app.assist.captured()), captured);
    assert!(app.pending.is_empty() && app.running.is_none());
    assert!(app.status.as_ref().unwrap().text.contains("NOT SAVED"), "{:?}", app.status);
    // Quitting keeps the TUI open while nothing is saved.
    act(&mut app, &[Action::Quit]);
    assert!(!app.quit);
    // A retry on a full disk fails again, and says so.
    act(&mut app, &[Action::RetrySave]);
    assert!(app.save_failure.is_some());
    // Space freed: the retry saves everything held in memory, and captures resume.
    disk.set_full(false);
    act(&mut app, &[Action::RetrySave]);
    assert!(app.save_failure.is_none() && !app.dirty);
    assert!(app.status.as_ref().unwrap().text.contains("captures resume"), "{:?}", app.status);
    assert_eq!(disk.stored().captures.assist_points.len(), app.world.captured());
    assert!(!screen(&app).contains("os error"));
    act(&mut app, &[Action::Confirm]);
    assert_eq!(app.assist.captured(), 52, "{:?}", app.status);
    // Nothing the screen acknowledged is missing from the stored session.
    let stored = disk.stored();
    assert_eq!(stored.captures.assist_points.len(), app.world.captured() + app.assist.captured());
    assert_eq!(stored, crate::tui::session_file::to_session(&app));
}

#[test]
fn after_a_failed_save_the_session_can_be_saved_elsewhere() {
    let dir = tempfile::tempdir().unwrap();
    let disk = Disk::default();
    let config = RunConfig { session_path: dir.path().join("s.ron"), move_delay: Duration::ZERO, seed: 7 };
    let mut app = App::new(config, Box::new(disk.clone()));
    act(&mut app, &[Action::Confirm]);
    disk.set_full(true);
    act(&mut app, &[Action::Confirm]);
    assert!(app.save_failure.is_some());
    act(&mut app, &[Action::SaveElsewhere]);
    assert!(app.editing(), "a path prompt");
    assert!(screen(&app).contains("save to:"));
    let prompt = app.save_failure.as_ref().unwrap().prompt.clone().unwrap();
    act(&mut app, &vec![Action::DeleteChar; prompt.chars().count()]);
    // An existing file is refused, in the prompt.
    let taken = dir.path().join("taken.ron");
    std::fs::write(&taken, "precious").unwrap();
    act(&mut app, &taken.display().to_string().chars().map(Action::Input).collect::<Vec<_>>());
    act(&mut app, &[Action::Confirm]);
    let f = app.save_failure.as_ref().unwrap();
    assert!(f.prompt_error.as_ref().unwrap().contains("already exists"), "{f:?}");
    assert_eq!(std::fs::read_to_string(&taken).unwrap(), "precious");
    act(&mut app, &vec![Action::DeleteChar; "taken.ron".len()]);
    act(&mut app, &"elsewhere.ron".chars().map(Action::Input).collect::<Vec<_>>());
    act(&mut app, &[Action::Confirm]);
    assert!(app.save_failure.is_none(), "{:?}", app.save_failure);
    let elsewhere = dir.path().join("elsewhere.ron");
    assert_eq!(app.config.session_path, elsewhere);
    let on_disk = prrcal::session::read_session(&elsewhere).unwrap();
    assert_eq!(on_disk.captures.assist_points.len(), app.world.captured());
    // Captures go on, into the new file.
    act(&mut app, &[Action::NextStep, Action::Confirm]);
    assert_eq!(prrcal::session::read_session(&elsewhere).unwrap().captures.assist_points.len(), 64);
}

#[test]
fn the_rounds_chosen_are_in_the_file_before_the_first_round_completes() {
    use crate::tui::state::session_fields;
    use crate::tui::update::resume;
    let dir = tempfile::tempdir().unwrap();
    let (mut app, path, config) = saved_app(dir.path());
    // Manual bench (one key per point), 4 rounds.
    act(&mut app, &vec![Action::Up; super::BENCH_UP]);
    act(&mut app, &[Action::Right]);
    super::down_to(&mut app, session_fields::ROUNDS);
    assert_eq!(app.session.form.fields[app.session.form.cursor].label, session_fields::ROUNDS);
    act(&mut app, &[Action::Confirm, Action::DeleteChar, Action::Input('4'), Action::Confirm]);
    act(&mut app, &[Action::Down, Action::Down, Action::Confirm]);
    assert_eq!(app.step, Step::WorldFrame, "{:?}", app.status);
    assert_eq!(prrcal::session::read_session(&path).unwrap().choices.rounds, Some(4), "saved at the start");
    // Seven W points (two rounds and one point), then the process dies.
    for k in 0..7 {
        for v in [k as f64, 0.5, 0.0] {
            act(&mut app, &[Action::Confirm]);
            act(&mut app, &v.to_string().chars().map(Action::Input).collect::<Vec<_>>());
            act(&mut app, &[Action::Confirm]);
        }
    }
    assert_eq!(app.world.captured(), 7);
    drop(app);
    let back = resume(&path, config).unwrap();
    assert_eq!(back.session.form.get(session_fields::ROUNDS).value(), Some(4.0));
    assert_eq!(back.world.items.len(), 12, "4 rounds of 3 W points");
    assert_eq!(back.world.captured(), 7);
    assert_ne!(back.step_state(Step::WorldFrame), StepState::Done);
    assert_eq!(back.step_state(Step::Assist), StepState::ToDo);
    assert_eq!(back.step, Step::WorldFrame);
}

/// A whole calibration through Identify (and optionally Validate), by the actions the keys give.
fn calibrated(dir: &std::path::Path, validate: bool) -> App {
    let mut app = new_app(dir);
    act(&mut app, &[Action::Confirm, Action::Confirm, Action::NextStep, Action::Confirm]);
    act(&mut app, &[Action::GoTo(Step::Moves), Action::Confirm, Action::NextStep, Action::Confirm]);
    if validate {
        act(&mut app, &[Action::NextStep, Action::Confirm]);
    }
    app
}

#[test]
fn a_thinner_validation_set_is_chosen_at_step_4_saved_resumed_and_measured() {
    use crate::tui::state::plan_fields;
    use crate::tui::update::resume;
    let dir = tempfile::tempdir().unwrap();
    let (mut app, path, config) = saved_app(dir.path());
    // From "accept" one Up to "validate every": every point first, then every 2nd (the default).
    act(&mut app, &[Action::Confirm, Action::GoTo(Step::Plan), Action::Up, Action::Left]);
    assert_eq!(app.plan.choice().validation_stride, 1);
    let every = app.plan.bench.clone().unwrap();
    assert!(every.contains("validation 52 ") && every.contains("302 moves, 25 min 10 s"), "{every}");
    act(&mut app, &[Action::Right]);
    assert_eq!(app.plan.choice().validation_stride, 2);
    let bench = app.plan.bench.clone().unwrap();
    assert!(bench.contains("validation 13 ") && bench.contains("224 moves, 18 min 40 s"), "{bench}");
    // The rest as `calibrated` walks it.
    act(&mut app, &[Action::GoTo(Step::WorldFrame), Action::Confirm, Action::NextStep, Action::Confirm]);
    act(&mut app, &[Action::GoTo(Step::Moves), Action::Confirm, Action::NextStep, Action::Confirm]);
    act(&mut app, &[Action::NextStep, Action::Confirm]);
    assert_eq!(app.step, Step::Validate);
    assert_eq!(app.validate.targets.len(), 13, "every second point of the 52 interleaved");
    assert!(app.validate.complete(), "{:?}", app.status);
    let on_disk = prrcal::session::read_session(&path).unwrap();
    assert_eq!(on_disk.choices.plan.as_ref().unwrap().validation_stride, 2);
    assert_eq!(on_disk.captures.validation.len(), 13);
    drop(app);
    let back = resume(&path, config).unwrap();
    assert_eq!(back.plan.form.get(plan_fields::VALIDATION_EVERY).text, "every 2nd point");
    assert_eq!(back.validate.targets.len(), 13);
}

#[test]
fn a_method_change_reidentifies_and_marks_the_validation_stale() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = calibrated(dir.path(), true);
    assert!(app.stale.validate.is_none() && app.stale.identify.is_none(), "{:?}", app.stale);
    assert_eq!(app.step_state(Step::Validate), StepState::Done);
    act(&mut app, &[Action::GoTo(Step::Export), Action::Confirm]);
    assert!(app.stale.export.is_none(), "{:?}", app.stale);
    // Right: the next method; the table follows it (never the old numbers under a new name).
    act(&mut app, &[Action::GoTo(Step::Identify), Action::Right]);
    let v = app.identify.view.clone().unwrap();
    assert_eq!(v.method, app.identify.method, "the table is the chosen method's");
    let why = app.stale.validate.clone().expect("the validation was commanded with the fused result");
    assert!(why.contains("commanded with another parameter set") && why.contains("alpha_1"), "{why}");
    assert_eq!(app.step_state(Step::Validate), StepState::NeedsAttention);
    assert!(app.stale.export.as_deref().is_some_and(|e| e.contains("chosen parameters changed")), "{:?}", app.stale);
    // Back to fused: the same parameters as the validation was commanded with, nothing stale.
    act(&mut app, &[Action::Left]);
    assert!(app.stale.validate.is_none(), "{:?}", app.stale);
}

#[test]
fn an_undo_after_identifying_marks_the_identification_stale_until_it_runs_again() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = calibrated(dir.path(), true);
    assert!(app.stale.identify.is_none());
    act(&mut app, &[Action::GoTo(Step::Moves), Action::Undo]);
    let why = app.stale.identify.clone().expect("a grid capture was withdrawn after identifying");
    assert!(why.contains("changed since this fused identification"), "{why}");
    assert!(app.stale.validate.as_deref().is_some_and(|v| v.contains("identification is stale")), "{:?}", app.stale);
    assert_eq!(app.step_state(Step::Identify), StepState::NeedsAttention);
    act(&mut app, &[Action::GoTo(Step::Identify), Action::Confirm]);
    assert!(app.stale.identify.is_none(), "{:?}", app.stale);
}

#[test]
fn the_title_says_saved_only_once_the_file_exists() {
    let dir = tempfile::tempdir().unwrap();
    let (mut app, path, _) = saved_app(dir.path());
    assert!(!app.on_disk && !path.exists());
    act(&mut app, &[Action::Confirm]);
    assert!(app.on_disk && path.exists());
}

#[test]
fn the_footer_lists_only_keys_that_work_here() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = new_app(dir.path());
    act(&mut app, &[Action::Confirm]);
    let labels = |app: &App| keys::working_hints(app).into_iter().map(|(l, _)| l).collect::<Vec<_>>();
    assert!(!labels(&app).contains(&"u") && !labels(&app).contains(&"p"), "{:?}", labels(&app));
    act(&mut app, &[Action::Confirm]);
    assert!(labels(&app).contains(&"u"), "a capture to undo: {:?}", labels(&app));
    assert!(keys::working_hints(&app).contains(&("Enter", "next step")), "the W points are done: Enter moves on");
}

#[test]
fn a_validation_undo_updates_the_verdict() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = calibrated(dir.path(), true);
    let n = app.verdict.as_ref().unwrap().accuracy.poses;
    act(&mut app, &[Action::Undo]);
    assert_eq!(app.verdict.as_ref().unwrap().accuracy.poses, n - 1, "the verdict follows the undo");
}

#[test]
fn the_verdict_is_there_after_identify_and_after_validation() {
    use prrcal::analysis::verdict::Evidence;
    let dir = tempfile::tempdir().unwrap();
    let mut app = new_app(dir.path());
    assert!(app.verdict.is_err());
    app = calibrated(dir.path(), false);
    assert_eq!(app.verdict.as_ref().unwrap().accuracy.evidence, Evidence::PredictedAfter);
    act(&mut app, &[Action::NextStep, Action::Confirm]);
    let v = app.verdict.clone().unwrap();
    assert_eq!(v.accuracy.evidence, Evidence::MeasuredAfter);
    assert_eq!(v.accuracy.poses, app.validate.measured());
}

#[test]
fn plain_prrcal_offers_the_unfinished_sessions_newest_first() {
    use crate::tui::offer::{Choice, ResumeOffer, unfinished_sessions};
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // An older session with grid moves, a newer one with points only, a finished one
    // (its parameters exported beside it) and a parameter file: only the first two are offered.
    let (mut a, pa, _) = saved_app(d);
    act(&mut a, &[Action::Confirm, Action::Confirm, Action::NextStep, Action::Confirm]);
    act(&mut a, &[Action::GoTo(Step::Moves), Action::Confirm]);
    drop(a);
    let older = d.join("older.ron");
    std::fs::rename(&pa, &older).unwrap();
    std::thread::sleep(std::time::Duration::from_millis(20));
    let (mut b, pb, _) = saved_app(d);
    act(&mut b, &[Action::Confirm, Action::Confirm]);
    drop(b);
    let newer = d.join("newer.ron");
    std::fs::rename(&pb, &newer).unwrap();
    // An example session exported (its chosen parameters beside it) is finished; one whose
    // parameter file holds other parameters (an earlier export) is not.
    let example = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("sessions/fig4-seed1.ron");
    let chosen = prrcal::session::read_session(&example).unwrap().results.chosen.unwrap().params();
    for (name, params) in [("done", chosen), ("earlier", prrcal::model::Params::nominal())] {
        std::fs::copy(&example, d.join(format!("{name}.ron"))).unwrap();
        prrcal::export::params_file::save_params(&d.join(format!("{name}.params.csv")), "p", &params).unwrap();
    }
    std::fs::write(d.join("x.params.ron"), "(name: \"p\")").unwrap();
    let found = unfinished_sessions(d);
    let names: Vec<String> = found.iter().map(|s| s.path.file_name().unwrap().to_string_lossy().into_owned()).collect();
    assert_eq!(names, ["earlier.ron", "newer.ron", "older.ron"], "the finished one is not offered: {found:?}");
    assert_eq!(found[0].step, "8 Save & export (to do)", "validated; its parameter file is of another set");
    assert_eq!(found[2].step, "6 Identify (to do)", "every grid move is measured");
    assert!(found[2].counts.contains("49 grid"), "{}", found[2].counts);
    assert_eq!(found[1].step, "3 Assistant points (to do)", "its world frame is complete");
    assert!(found[1].counts.starts_with("12 W, 0 assistant points"), "{}", found[1].counts);
    let found: Vec<_> = found.into_iter().skip(1).collect();
    let mut offer = ResumeOffer::new(found);
    assert_eq!(offer.key(&Action::Confirm), Some(Choice::Resume(newer.clone())), "Enter resumes the newest");
    offer.key(&Action::Down);
    assert_eq!(offer.key(&Action::Confirm), Some(Choice::Resume(older)));
    offer.key(&Action::Down);
    offer.key(&Action::Down);
    assert_eq!(offer.key(&Action::Confirm), Some(Choice::New), "the last row starts a new session");
    assert_eq!(offer.key(&Action::Quit), Some(Choice::Quit));
}

/// A first-time operator must get from a fresh start to an exported result with the defaults
/// in under 60 keystrokes, through the key table (every key a real press).
#[test]
fn a_default_calibration_takes_under_60_keystrokes() {
    use crossterm::event::{KeyCode, KeyEvent, KeyModifiers};
    let dir = tempfile::tempdir().unwrap();
    let (mut app, path, _) = saved_app(dir.path());
    let press = |app: &mut App, code: KeyCode| {
        if let Some(a) = keys::dispatch(app.mode(), &KeyEvent::new(code, KeyModifiers::NONE)) {
            update(app, a);
            run_jobs_inline(app);
        }
    };
    // Enter alone, as the footer offers it: each step does its work, then the next Enter
    // accepts it and moves on (step 4's suggested plan is accepted with one Enter).
    let mut presses = 0usize;
    let mut steps = Vec::new();
    while !path.with_file_name("s.params.csv").exists() && presses < 100 {
        press(&mut app, KeyCode::Enter);
        presses += 1;
        steps.push(app.step);
    }
    assert!(steps.contains(&Step::Plan) && steps.contains(&Step::Identify), "{steps:?}");
    assert!(app.world.complete() && app.assist.complete() && app.moves.complete() && app.validate.complete());
    assert!(app.verdict.is_ok(), "{:?}", app.verdict);
    assert!(path.with_file_name("s.params.csv").exists(), "{:?}", app.export.error);
    eprintln!("keystrokes from a fresh start to an exported result: {presses}");
    assert!(presses < 60, "{presses} keystrokes");
}

/// Assistant points that fail a check far beyond tracker noise (the paper's printed C3: the
/// CLI refuses them) are shown apart from the warnings, in the bad tone, and the step asks
/// for attention.
#[test]
fn assistant_failures_beyond_noise_are_shown_apart_from_warnings() {
    use prrcal::measure::assist::{AssistInput, AssistOptions, assist};
    use prrcal::measure::tracker_csv::read_tracker_csv;
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/paper/table5_printed_c3.csv");
    let file = read_tracker_csv(&path).unwrap();
    let report = assist(&AssistInput::from_file(&file, vec![]), &AssistOptions::default()).unwrap();
    let view = crate::tui::compute::assist_view(&report);
    assert!(view.failures.iter().any(|f| f.contains("B3-C3")), "{:?}", view.failures);
    assert!(view.failures.iter().all(|f| !view.warnings.contains(f)), "{:?}", view.warnings);
    let dir = tempfile::tempdir().unwrap();
    let mut app = new_app(dir.path());
    app.step = Step::Assist;
    app.assist_view = Some(view);
    let mut t = ratatui::Terminal::new(ratatui::backend::TestBackend::new(160, 48)).unwrap();
    t.draw(|f| crate::tui::view::render(f, &app, &crate::tui::view::Theme::plain())).unwrap();
    let screen = t.backend().to_string();
    assert!(screen.contains("!! beyond noise, re-measure: "), "{screen}");
    // The clean points of Table 5 show none.
    let clean =
        read_tracker_csv(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/paper/table5.csv")).unwrap();
    let report = assist(&AssistInput::from_file(&clean, vec![]), &AssistOptions::default()).unwrap();
    assert!(crate::tui::compute::assist_view(&report).failures.is_empty());
}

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

#[test]
fn the_plan_step_is_done_only_once_its_plan_is_accepted() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = new_app(dir.path());
    act(&mut app, &[Action::Confirm, Action::Confirm, Action::NextStep, Action::Confirm]);
    act(&mut app, &[Action::GoTo(Step::Plan)]);
    assert_eq!(app.step_state(Step::Plan), StepState::InProgress, "looked at, not accepted");
    act(&mut app, &[Action::GoTo(Step::Identify), Action::GoTo(Step::Plan)]);
    assert_eq!(app.step_state(Step::Plan), StepState::InProgress, "passing by accepts nothing");
    // Enter on "accept" takes it and moves on.
    act(&mut app, &[Action::Confirm]);
    assert_eq!((app.step, app.step_state(Step::Plan)), (Step::Moves, StepState::Done));
}

/// Enter alone from a new session until step 7's validation set is measured (session, world,
/// assistant points, plan, grid, identify, validate).
fn to_validated(app: &mut App) {
    for _ in 0..40 {
        if app.step == Step::Validate && app.validate.complete() {
            break;
        }
        act(app, &[Action::Confirm]);
    }
}
