//! The screens say what the bench they are on does, and every text on them fits, wraps or
//! pages visibly at 80x24: the simulated stage claims no tracker file, a controller's link
//! stays in the title, a range message and a long plan's labels are whole, step 3's
//! uncertainties are a PgDn away, and the Galil bench is told its own keys (insta snapshots
//! at 80x24, checked whole by the screen audit).

use super::snap;
use super::snapshots::screen;
use crate::tui::action::Action;
use crate::tui::run_jobs_inline;
use crate::tui::session_file::SessionFile;
use crate::tui::state::{App, MemoryStore, RunConfig, Step, plan_fields, session_fields};
use crate::tui::update::{resume, update};
use prrcal::galil_emu::{ControllerConfig, SimController};
use std::path::Path;
use std::time::Duration;

fn act(app: &mut App, actions: &[Action]) {
    for a in actions {
        update(app, a.clone());
        run_jobs_inline(app);
    }
}

fn config(dir: &Path) -> RunConfig {
    RunConfig { session_path: dir.join("s.ron"), move_delay: Duration::ZERO, seed: 3 }
}

/// The snapshot `name`, with the temporary folder and a controller's port filtered.
fn title(s: &str) -> &str {
    s.lines().next().unwrap_or_default()
}

/// The cursor of `form` on the field labelled `label` (up to the top, then down to it).
fn to_field(app: &mut App, form: fn(&App) -> &crate::tui::state::Form, label: &str) {
    let n = form(app).fields.len();
    act(app, &vec![Action::Up; n]);
    for _ in 0..n {
        let f = form(app);
        if f.fields[f.cursor].label == label {
            return;
        }
        act(app, &[Action::Down]);
    }
    panic!("no field {label}");
}

fn plan_form(app: &App) -> &crate::tui::state::Form {
    &app.plan.form
}

fn session_form(app: &App) -> &crate::tui::state::Form {
    &app.session.form
}

/// Type `text` into the field the cursor of the current step's form is on.
fn type_in(app: &mut App, text: &str) {
    act(app, &[Action::Confirm]);
    act(app, &vec![Action::DeleteChar; 12]);
    act(app, &text.chars().map(Action::Input).collect::<Vec<_>>());
    act(app, &[Action::Confirm]);
}

#[test]
fn the_simulated_stage_and_manual_entry_claim_no_tracker_file() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = App::new(config(dir.path()), Box::new(MemoryStore::default()));
    let s = screen(&app, 80, 24);
    assert!(!s.contains(session_fields::WATCH), "{s}");
    snap("simulated_session_no_tracker_file_80x24", s, dir.path());
    // Manual entry types its readings: no file either; the watched file and the controller
    // read one and say which.
    let shown = |app: &App| app.session.form.visible().any(|(_, f)| f.label == session_fields::WATCH);
    to_field(&mut app, session_form, session_fields::BENCH);
    let mut seen = Vec::new();
    for _ in 0..4 {
        seen.push((app.bench_kind(), shown(&app)));
        act(&mut app, &[Action::Right]);
    }
    use crate::tui::state::BenchKind::*;
    assert_eq!(seen, [(Simulated, false), (Manual, false), (Watched, true), (Galil, true)]);
}

#[test]
fn a_number_out_of_its_range_is_said_whole_at_80x24() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = App::new(config(dir.path()), Box::new(MemoryStore::default()));
    act(&mut app, &[Action::Confirm, Action::GoTo(Step::Plan)]);
    to_field(&mut app, plan_form, plan_fields::RADIUS);
    type_in(&mut app, "-10");
    let (_, msg) = app.plan.form.error.clone().expect("-10 mm is refused");
    assert!(msg.contains("-10 is outside"), "{msg}");
    // `screen` fails on a cut row: the message is on screen whole, wrapped.
    let s = screen(&app, 80, 24);
    let words: String = s.split_whitespace().collect::<Vec<_>>().join(" ");
    assert!(words.contains(msg.split(' ').take(4).collect::<Vec<_>>().join(" ").as_str()), "{s}");
    snap("plan_range_message_80x24", s, dir.path());
    // Step 1's longest message too.
    let mut app = App::new(config(dir.path()), Box::new(MemoryStore::default()));
    to_field(&mut app, session_form, session_fields::REPEATABILITY);
    type_in(&mut app, "200");
    assert!(app.session.form.error.is_some());
    snap("session_range_message_80x24", screen(&app, 80, 24), dir.path());
}

#[test]
fn step_5_with_a_long_plan_keeps_its_labels_whole_at_80x24() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = App::new(config(dir.path()), Box::new(MemoryStore::default()));
    act(&mut app, &[Action::Confirm, Action::GoTo(Step::Plan)]);
    for (label, v) in [(plan_fields::RADIUS, "11"), (plan_fields::STEP, "1.25")] {
        to_field(&mut app, plan_form, label);
        type_in(&mut app, v);
    }
    act(&mut app, &[Action::GoTo(Step::Moves)]);
    let n = app.moves.targets.len();
    assert!(n >= 200, "a long plan: {n} targets");
    let s = screen(&app, 80, 24);
    assert!(s.contains(&format!("0 measured, 0 skipped of {n}")), "{s}");
    assert!(s.contains("|dp|"), "{s}");
    snap("moves_long_plan_80x24", s, dir.path());
}

#[test]
fn step_3_pages_to_its_uncertainties_at_80x24() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = App::new(config(dir.path()), Box::new(MemoryStore::default()));
    act(&mut app, &[Action::Confirm, Action::Confirm, Action::NextStep, Action::Confirm]);
    assert_eq!(app.step, Step::Assist);
    let first = screen(&app, 80, 24);
    assert!(first.contains("(PgDn)"), "the panel says it pages:\n{first}");
    act(&mut app, &[Action::PageDown]);
    let second = screen(&app, 80, 24);
    assert_ne!(first, second, "PgDn turns the page");
    assert!(second.contains("± 1 sigma") && second.contains("±0.0013"), "{second}");
    snap("assist_uncertainties_page_2_80x24", second, dir.path());
    act(&mut app, &[Action::PageUp]);
    assert_eq!(screen(&app, 80, 24), first, "PgUp turns it back");
}

/// The emulator of a Galil controller whose tracker measured the W and assistant points
/// before the session (in `dir/track.csv`).
fn controller(dir: &Path) -> SimController {
    let mut cfg = ControllerConfig::new("127.0.0.1:0".parse().unwrap(), prrcal::sim::Scenario::Fig4, 5);
    cfg.time_scale = 50.0;
    cfg.max_runtime = Duration::from_secs(600);
    cfg.tracker_out = Some(dir.join("track.csv"));
    cfg.assist_rounds = 4;
    SimController::start(cfg).unwrap()
}

fn galil_app(dir: &Path, ctl: &SimController) -> App {
    let c = config(dir);
    let mut app = App::new(c.clone(), Box::new(SessionFile::create(&c.session_path).unwrap()));
    crate::tui::update::choose_galil(&mut app, &ctl.local_addr().to_string(), Some(&dir.join("track.csv")), None);
    app
}

#[test]
fn on_the_galil_bench_the_title_keeps_the_link_and_step_3_names_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let ctl = controller(d);
    let mut app = galil_app(d, &ctl);
    act(&mut app, &[Action::Confirm]);
    assert_eq!(app.step, Step::WorldFrame, "{:?}", app.status);
    act(&mut app, &[Action::TakeOffered]);
    for step in [Step::WorldFrame, Step::Assist, Step::Plan, Step::Identify] {
        act(&mut app, &[Action::GoTo(step)]);
        let s = screen(&app, 80, 24);
        assert!(title(&s).contains("Galil controller connected"), "{step:?}:\n{s}");
    }
    // The assistant points the tracker measured before: taken; no joints read yet.
    act(&mut app, &[Action::GoTo(Step::Assist), Action::TakeOffered]);
    assert!(app.assist_joints.is_none());
    let notes = app.assist_view.as_ref().expect("derived").notes.join("\n");
    assert!(!notes.contains("--joints"), "{notes}");
    assert!(notes.contains("Enter moves the stage to the assistant pose"), "{notes}");
    // The note on the panel's last page, whole.
    let mut s = screen(&app, 80, 24);
    for _ in 0..4 {
        if s.split_whitespace().collect::<Vec<_>>().join(" ").contains("reads its joints there") {
            break;
        }
        act(&mut app, &[Action::PageDown]);
        s = screen(&app, 80, 24);
    }
    let words: String = s.split_whitespace().collect::<Vec<_>>().join(" ");
    assert!(words.contains("reads its joints there") && !words.contains("--joints"), "{s}");
    snap("galil_assist_before_the_joints_80x24", s, d);
    // Enter does what it says: the joints at home are read, and the note is gone.
    act(&mut app, &[Action::Confirm]);
    assert!(app.assist_joints.is_some(), "{:?}", app.status);
    let v = app.assist_view.as_ref().expect("derived");
    assert!(!v.notes.iter().any(|n| n.starts_with(prrcal::measure::assist::NO_JOINTS)), "{:?}", v.notes);
    act(&mut app, &[Action::Save]);
    drop(app);
    // Resumed: the link is tested again and stays in the title.
    let app = resume(&d.join("s.ron"), config(d)).expect("resumes");
    let s = screen(&app, 80, 24);
    assert!(title(&s).contains("Galil controller connected"), "{s}");
    snap("galil_resumed_title_80x24", s, d);
    let wide = screen(&app, 120, 40);
    assert!(title(&wide).contains("Galil controller connected"), "{wide}");
}

/// `i` on the Galil bench: the ISO 9283 test runs through the controller as on the simulated
/// stage, each stop approached from its side through its pre-position and paired with the
/// tracker file's reading of it; the footer offers `i` and the table and verdict follow.
#[test]
fn on_the_galil_bench_i_runs_the_iso_9283_test_through_the_controller() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let ctl = controller(d);
    let mut app = galil_app(d, &ctl);
    act(&mut app, &[Action::Confirm, Action::TakeOffered]);
    assert!(app.world_frame.is_some(), "{:?}", app.status);
    // Enter alone from the assistant points on: the joints at home, the plan, the grid, the
    // identification, the validation.
    act(&mut app, &[Action::GoTo(Step::Assist)]);
    let mut presses = 0;
    while !(app.step == Step::Validate && app.validate.complete()) && presses < 20 {
        act(&mut app, &[Action::Confirm]);
        presses += 1;
    }
    assert!(app.validate.complete(), "validation measured: {:?}", app.status);
    assert!(app.assist_joints.is_some());
    // Offered by the key table (the footer, where it has room) and by the step's words.
    assert!(crate::tui::keys::working_hints(&app).contains(&("i", "ISO 9283 test")));
    let before = screen(&app, 80, 24);
    assert!(before.contains("i runs it"), "{before}");
    act(&mut app, &[Action::Iso9283]);
    let stops = app.validate_results.iso_plan.poses * app.validate_results.iso_plan.cycles;
    assert_eq!(app.iso.measured(), stops, "{:?}", app.status);
    assert!(app.iso.targets.iter().all(|t| t.failed.is_none()));
    // Both sides approached, each stop read at its own pose.
    use prrcal::measure::approach::Approach;
    for side in [Approach::FromBelow, Approach::FromAbove] {
        assert!(app.iso.targets.iter().any(|t| t.approach == side), "{side:?}");
    }
    for t in &app.iso.targets {
        let e = t.err.as_ref().expect("measured");
        assert!(e.dp_um < 50.0, "a stop read far from its pose: {} um", e.dp_um);
    }
    let iso = app.results.iso9283.as_ref().expect("the session's ISO 9283 summary");
    assert_eq!(iso.poses.len(), app.validate_results.iso_plan.poses);
    assert_eq!(iso.commanded_with, "calibrated");
    let s = screen(&app, 80, 24);
    assert!(s.contains("ISO 9283") && s.contains("verdict: "), "{s}");
    snap("galil_iso9283_80x24", s, d);
    let wide = screen(&app, 120, 40);
    assert!(title(&wide).contains("Galil controller connected") && wide.contains(" i ISO 9283 test"), "{wide}");
    snap("galil_iso9283_120x40", wide, d);
    // The session holds the stops as the controller's encoders read them.
    act(&mut app, &[Action::Save]);
    let session = prrcal::session::read_session(&d.join("s.ron")).unwrap();
    assert_eq!(session.captures.iso9283.len(), stops);
}
