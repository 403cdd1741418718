//! The wizard as a state machine: actions in, state out, no rendering, no terminal.

use crate::tui::action::Action;
use crate::tui::state::{App, MemoryStore, RunConfig, Step, StepState};
use crate::tui::update::update;
use crate::tui::{keys, run_jobs_inline};
use std::time::Duration;

pub(super) fn new_app(dir: &std::path::Path) -> App {
    let config = RunConfig { session_path: dir.join("s.ron"), move_delay: Duration::ZERO, seed: 7 };
    App::new(config, Box::new(MemoryStore::default()))
}

/// An App that saves to a real session file `s.ron` in `dir`, with the config to resume it.
pub(super) fn saved_app(dir: &std::path::Path) -> (App, std::path::PathBuf, RunConfig) {
    let path = dir.join("s.ron");
    let config = RunConfig { session_path: path.clone(), move_delay: Duration::ZERO, seed: 7 };
    let store = crate::tui::session_file::SessionFile::create(&path).unwrap();
    (App::new(config.clone(), Box::new(store)), path, config)
}

pub(super) fn act(app: &mut App, actions: &[Action]) {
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
    let (r10, r10_nominal) = (e.regions[0].figure.unwrap().rms_um, nominal.regions[0].figure.unwrap().rms_um);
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

/// A whole calibration through Identify (and optionally Validate), by the actions the keys give.
pub(super) fn calibrated(dir: &std::path::Path, validate: bool) -> App {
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
pub(super) fn to_validated(app: &mut App) {
    for _ in 0..40 {
        if app.step == Step::Validate && app.validate.complete() {
            break;
        }
        act(app, &[Action::Confirm]);
    }
}

/// The screen as text at 80x24.
pub(super) fn screen(app: &App) -> String {
    use ratatui::{Terminal, backend::TestBackend};
    let mut t = Terminal::new(TestBackend::new(160, 48)).unwrap();
    t.draw(|f| crate::tui::view::render(f, app, &crate::tui::view::Theme::plain())).unwrap();
    let buf = t.backend().buffer();
    let w = buf.area.width as usize;
    let cells: Vec<&str> = buf.content.iter().map(|c| c.symbol()).collect();
    cells.chunks(w).map(|row| row.concat()).collect::<Vec<_>>().join("\n")
}
