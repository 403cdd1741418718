//! A newcomer never has to guess: the eleven findings of a first walk through the workbench,
//! each as the screen now reads (insta snapshots at 80x24, checked whole by the screen audit)
//! and as the behaviour that was wrong. The default seed (1) is the one `prrcal` starts with.

use super::snap;
use super::snapshots::screen;
use crate::tui::action::Action;
use crate::tui::run_jobs_inline;
use crate::tui::session_file::SessionFile;
use crate::tui::state::{App, MemoryStore, RunConfig, Step, StepState};
use crate::tui::update::{resume, update};
use std::path::{Path, PathBuf};
use std::time::Duration;

fn act(app: &mut App, actions: &[Action]) {
    for a in actions {
        update(app, a.clone());
        run_jobs_inline(app);
    }
}

fn config(dir: &Path, seed: u64) -> RunConfig {
    RunConfig { session_path: dir.join("s.ron"), move_delay: Duration::ZERO, seed }
}

/// A new session on the default seed, saved to `dir/s.ron`.
fn saved(dir: &Path) -> App {
    let c = config(dir, 1);
    let store = SessionFile::create(&c.session_path).unwrap();
    App::new(c, Box::new(store))
}

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

/// Enter until the step is `step` (at most `n` presses).
fn enter_until(app: &mut App, step: Step, n: usize) -> usize {
    let mut k = 0;
    while app.step != step && k < n {
        act(app, &[Action::Confirm]);
        k += 1;
    }
    k
}

/// Finding 1: On the default seed the identification is done (the assistant confirms the value far
/// off nominal: a note, no check) and Enter moves on; where a genuine check stands, the
/// screen says what to do and Enter still moves on.
#[test]
fn item_1_the_default_walk_is_not_stopped_at_step_6() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = saved(dir.path());
    enter_until(&mut app, Step::Identify, 20);
    act(&mut app, &[Action::Confirm]);
    let v = app.identify.view.clone().expect("identified");
    assert!(v.check_reasons().is_empty(), "{:?}", v.check_reasons());
    assert_eq!(app.step_state(Step::Identify), StepState::Done);
    assert!(v.notes.iter().any(|(_, n)| n.starts_with("xa_1 = ") && n.contains("no check")), "{:?}", v.notes);
    snap("item1_identify_default_seed_80x24", screen(&app, 80, 24), dir.path());
    assert!(crate::tui::keys::working_hints(&app).contains(&("Enter", "next step")));
    // A check that stands: the reason and what to do are on screen, and Enter moves on.
    app.identify.view.as_mut().unwrap().preview[2].agree = Some(false);
    let s = screen(&app, 80, 24);
    assert!(s.contains("check: alpha_2 differs") && s.contains("what to do:"), "{s}");
    snap("item1_identify_check_stands_80x24", s, dir.path());
    act(&mut app, &[Action::Confirm]);
    assert_eq!(app.step, Step::Validate, "Enter moved on past the standing check");
}

/// Finding 2: Enter on step 3 before the world frame exists measures nothing and says why.
#[test]
fn item_2_assistant_points_wait_for_the_world_frame() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = saved(dir.path());
    act(&mut app, &[Action::Confirm, Action::NextStep, Action::Confirm]);
    assert_eq!(app.step, Step::Assist);
    assert_eq!(app.assist.captured(), 0, "nothing captured without the world frame");
    assert!(app.pending.is_empty() && app.running.is_none());
    let s = screen(&app, 80, 24);
    assert!(s.contains("measure the world frame first"), "{s}");
    assert!(!s.contains("re-measure") && !s.contains("l2 mm"), "{s}");
    snap("item2_assist_before_world_80x24", s, dir.path());
}

/// Finding 3: At 80x24 the parameter table shows five parameters or more with the selected one,
/// also with a check standing and after `a` on the last row.
#[test]
fn item_3_the_parameter_table_is_usable_at_80x24() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = saved(dir.path());
    enter_until(&mut app, Step::Identify, 20);
    act(&mut app, &[Action::Confirm]);
    let rows = |s: &str| s.lines().filter(|l| l.contains(" deg ") || l.contains(" mm  ")).count();
    let s = screen(&app, 80, 24);
    assert!(s.contains("parameters 1-5 of 21") && rows(&s) >= 5, "{s}");
    act(&mut app, &vec![Action::Down; 20]);
    app.identify.view.as_mut().unwrap().preview[2].agree = Some(false);
    let s = screen(&app, 80, 24);
    assert!(s.contains("l2_3 mm") && s.contains("17-21 of 21"), "the selected (last) row shows:\n{s}");
    act(&mut app, &[Action::Assist]);
    let s = screen(&app, 80, 24);
    assert!(s.contains("* assistant value") && s.contains("l2_3 mm"), "{s}");
    snap("item3_table_after_a_on_the_last_row_80x24", s, dir.path());
}

/// A validated session on the default seed, saved and reopened from its file.
fn validated_and_reopened(dir: &Path) -> App {
    let mut app = saved(dir);
    enter_until(&mut app, Step::Export, 30);
    drop(app);
    resume(&dir.join("s.ron"), config(dir, 1)).unwrap()
}

/// Finding 4: After `a` on a reopened session, everything derived from the changed set is marked at
/// once: the sidebar, the validation table's column, step 8 before exporting.
#[test]
fn item_4_after_a_everything_derived_from_the_old_set_is_stale() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = validated_and_reopened(dir.path());
    run_jobs_inline(&mut app);
    assert_eq!(app.step_state(Step::Validate), StepState::Done);
    act(&mut app, &[Action::GoTo(Step::Identify), Action::Assist]);
    assert_eq!(app.verdict.as_ref().unwrap().accuracy.evidence, prrcal::analysis::verdict::Evidence::ModelResidual);
    assert_eq!(app.step_state(Step::Validate), StepState::NeedsAttention, "{:?}", app.stale);
    act(&mut app, &[Action::GoTo(Step::Validate)]);
    let s = screen(&app, 80, 24);
    assert!(s.contains("STALE:") && s.contains("measured, old set") && !s.contains("measured after  "), "{s}");
    snap("item4_validate_after_a_80x24", s, dir.path());
    assert!(crate::tui::keys::working_hints(&app).contains(&("Enter", "measure again")));
    act(&mut app, &[Action::GoTo(Step::Export)]);
    let s = screen(&app, 80, 24);
    assert!(s.contains("no measured after yet"), "{s}");
    snap("item4_export_after_a_80x24", s, dir.path());
    // Enter on step 7 measures the set again with the chosen parameters: a measured after.
    act(&mut app, &[Action::GoTo(Step::Validate), Action::Confirm]);
    assert!(app.stale.validate.is_none(), "{:?}", app.stale);
    assert_eq!(app.verdict.as_ref().unwrap().accuracy.evidence, prrcal::analysis::verdict::Evidence::MeasuredAfter);
    assert_eq!(
        app.record
            .captures
            .withdrawn
            .iter()
            .filter(|w| matches!(w.capture, prrcal::session::Capture::Validation(_)))
            .count(),
        app.plan.validation_plan().commands(&app.nominal).accepted.len(),
        "every move of the old set withdrawn"
    );
}

/// Finding 5: The resume list names each example session at the step it opens at, and a session is
/// finished once its export step is done.
#[test]
fn item_5_the_resume_list_agrees_with_where_a_session_opens() {
    use crate::tui::offer::{ResumeOffer, unfinished_sessions};
    let dir = tempfile::tempdir().unwrap();
    for e in std::fs::read_dir(repo("sessions")).unwrap() {
        let p = e.unwrap().path();
        std::fs::copy(&p, dir.path().join(p.file_name().unwrap())).unwrap();
    }
    let found = unfinished_sessions(dir.path());
    assert_eq!(found.len(), 5, "none exported yet: {found:?}");
    let opened = |p: &Path| RunConfig { session_path: p.to_path_buf(), ..config(dir.path(), 1) };
    for entry in &found {
        let app = resume(&entry.path, opened(&entry.path)).unwrap();
        let opens = format!("{} {}", app.step.index() + 1, app.step.title());
        assert!(entry.step.starts_with(&opens), "{}: listed at {}, opens at {opens}", entry.path.display(), entry.step);
    }
    let step_of = |name: &str| found.iter().find(|e| e.path.ends_with(name)).unwrap().step.clone();
    assert_eq!(step_of("fig5-seed2-interrupted.ron"), "5 Grid moves (in progress)");
    assert_eq!(step_of("fig4-seed1.ron"), "8 Save & export (to do)");
    // fig4 exported from the workbench (its export step done): finished, no longer offered.
    let fig4 = dir.path().join("fig4-seed1.ron");
    let mut app = resume(&fig4, opened(&fig4)).unwrap();
    run_jobs_inline(&mut app);
    act(&mut app, &[Action::GoTo(Step::Export), Action::Confirm]);
    assert_eq!(app.step_state(Step::Export), StepState::Done, "{:?}", app.export.error);
    drop(app);
    let after = unfinished_sessions(dir.path());
    assert!(!after.iter().any(|e| e.path.ends_with("fig4-seed1.ron")), "{after:?}");
    let back = resume(&fig4, opened(&fig4)).unwrap();
    assert_eq!((back.step, back.step_state(Step::Export)), (Step::Export, StepState::Done), "opens with step 8 done");
    let mut t = ratatui::Terminal::new(ratatui::backend::TestBackend::new(80, 24)).unwrap();
    let offer = ResumeOffer::new(after);
    crate::tui::view::audit::start();
    t.draw(|f| crate::tui::view::offer(f, &offer, &crate::tui::view::Theme::plain())).unwrap();
    let cuts = crate::tui::view::audit::check(&rows_of(&t), &crate::tui::view::audit::take());
    assert!(cuts.is_empty(), "{cuts:?}");
    snap("item5_resume_offer_80x24", t.backend().to_string(), dir.path());
}

fn rows_of(t: &ratatui::Terminal<ratatui::backend::TestBackend>) -> Vec<String> {
    let buf = t.backend().buffer();
    (0..buf.area.height).map(|y| (0..buf.area.width).map(|x| buf[(x, y)].symbol().to_string()).collect()).collect()
}

/// Finding 6: Texts that were cut at 80x24 fit, wrap or page visibly: the About panel, the advisor's
/// list (with arcsec), the title with a long file name, the table header after `a`.
#[test]
fn item_6_nothing_is_cut_at_80x24() {
    let dir = tempfile::tempdir().unwrap();
    let long = dir.path().join("fig5-seed2-interrupted-bench-b.ron");
    let c = RunConfig { session_path: long.clone(), move_delay: Duration::ZERO, seed: 1 };
    let mut app = App::new(c, Box::new(SessionFile::create(&long).unwrap()));
    let s = screen(&app, 80, 24);
    assert!(s.contains("Enter: edit a value,") && s.contains("or start."), "the About panel whole:\n{s}");
    snap("item6_session_about_80x24", s, dir.path());
    act(&mut app, &[Action::Confirm]);
    let s = screen(&app, 80, 24);
    assert!(s.contains("fig5-seed2-interrupted-bench-b.ron"), "the file name whole in the title:\n{s}");
    act(&mut app, &[Action::Confirm, Action::Confirm, Action::Confirm, Action::Confirm]);
    assert_eq!(app.step, Step::Plan);
    app.plan.advice_methods = vec![prrcal::identify::Method::Fused, prrcal::identify::Method::Nonlinear];
    act(&mut app, &[Action::Advise]);
    let s = screen(&app, 80, 24);
    assert!(s.contains("Checks 1-") && s.contains("(PgDn)"), "the advice pages visibly:\n{s}");
    act(&mut app, &[Action::PageDown]);
    let s = screen(&app, 80, 24);
    assert!(s.contains("arcsec") && s.contains("weak: "), "{s}");
    snap("item6_plan_advice_page_2_80x24", s, dir.path());
}

/// Finding 7: The status line is of the step it is on and says what happened: no "done measuring the
/// world-frame points" on step 3, no "done identifying" on opening a file, the folder named
/// after `e` on a session opened by a relative path.
#[test]
fn item_7_the_status_line_is_current_and_true() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = saved(dir.path());
    act(&mut app, &[Action::Confirm, Action::Confirm]);
    assert!(app.status.as_ref().unwrap().text.contains("world-frame points"));
    act(&mut app, &[Action::Confirm]);
    assert_eq!(app.step, Step::Assist);
    assert!(!screen(&app, 80, 24).contains("done measuring the world-frame points"));
    enter_until(&mut app, Step::Export, 30);
    drop(app);
    let mut back = resume(&dir.path().join("s.ron"), config(dir.path(), 1)).unwrap();
    run_jobs_inline(&mut back);
    let s = screen(&back, 80, 24);
    assert!(s.contains("resumed: ") && !s.contains("done identifying"), "{s}");
    snap("item7_resumed_80x24", s, dir.path());
    // A session named by a relative path (as `prrcal s.ron` in its folder): the folder is said.
    let rel = RunConfig { session_path: PathBuf::from("s.ron"), ..config(dir.path(), 1) };
    back.config = rel;
    act(&mut back, &[Action::GoTo(Step::Export)]);
    back.export.written = vec![
        ("session".into(), PathBuf::from("s.ron")),
        ("controller parameters".into(), PathBuf::from("s.params.csv")),
    ];
    let s = screen(&back, 80, 24);
    assert!(s.contains("in the current folder:") && s.contains(".params.csv (controller parameters)"), "{s}");
    assert!(!s.contains("in :"), "{s}");
}

/// Finding 8: Numbers say their unit and what they are.
#[test]
fn item_8_numbers_carry_their_units() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = saved(dir.path());
    act(&mut app, &[Action::Confirm, Action::Confirm, Action::Confirm, Action::Confirm]);
    // The joints close step 3's panel: on its second page at 80x24.
    act(&mut app, &[Action::PageDown]);
    let s = screen(&app, 80, 24);
    assert!(s.contains("q1 126.224 mm, q2 126.224 mm"), "{s}");
    act(&mut app, &[Action::Confirm]);
    let s = screen(&app, 80, 24);
    assert!(s.contains("worst J1 condition number 26.6 (how") && s.contains("limit 50"), "{s}");
    snap("item8_plan_checks_80x24", s, dir.path());
}

/// Finding 9: The workbench's exports say what they are: the two joint tables differ in their
/// parameter set; the parameter file gives the bench, the measured after and the verdict.
#[test]
fn item_9_the_exports_say_what_they_are() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = saved(dir.path());
    enter_until(&mut app, Step::Plan, 20);
    act(&mut app, &[Action::Export]);
    enter_until(&mut app, Step::Export, 30);
    act(&mut app, &[Action::Confirm]);
    let read = |suffix: &str| std::fs::read_to_string(dir.path().join(format!("s.{suffix}"))).unwrap();
    let head = |t: &str| t.lines().take_while(|l| l.starts_with('#')).collect::<Vec<_>>().join("\n");
    let (nominal, calibrated) = (head(&read("joints-nominal.csv")), head(&read("joints-calibrated.csv")));
    for (t, set) in [(&nominal, "# parameter set: nominal"), (&calibrated, "# parameter set: calibrated")] {
        assert!(
            t.contains(set) && t.contains("# session: ") && t.contains("# date: ") && t.contains("# units: "),
            "{t}"
        );
        assert!(t.contains("# bench: simulated stage (not a real one), scenario fig3, seed 1"), "{t}");
    }
    let p = head(&read("params.csv"));
    for key in [
        "# bench: simulated stage",
        "# measured after: RMS |dp|",
        "# verdict: run ISO 9283 from both sides",
        "# grid model residual: ",
    ] {
        assert!(p.contains(key), "{key}:\n{p}");
    }
    // As written (the date and the folder filtered; sigma lines left out).
    let stable = |t: &str| {
        t.lines().filter(|l| !l.starts_with("# date:") && !l.starts_with("#   ")).collect::<Vec<_>>().join("\n")
    };
    snap("item9_params_csv_header", stable(&p), dir.path());
    snap("item9_joints_tables_headers", format!("{}\n\n{}", stable(&nominal), stable(&calibrated)), dir.path());
    let exported = prrcal::export::params_file::load_params(&dir.path().join("s.params.csv")).unwrap();
    assert!(crate::tui::compute::changed_params(&exported, &app.identify.view.as_ref().unwrap().chosen).is_empty());
}

/// Finding 11: one vocabulary: the words are defined in `?` (and the README, tests/cli_readme.rs);
/// no screen says "predicted true" or "predicted meas.".
#[test]
fn item_11_one_vocabulary_defined_in_help_and_used_on_every_screen() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = App::new(config(dir.path(), 3), Box::new(MemoryStore::default()));
    let mut screens = Vec::new();
    for _ in 0..14 {
        act(&mut app, &[Action::Confirm]);
        screens.push(screen(&app, 80, 24));
        screens.push(screen(&app, 120, 40));
    }
    assert_eq!(app.step, Step::Export);
    for s in &screens {
        for old in ["predicted true", "pred. true", "predicted meas", "pred. meas", "meas. after"] {
            assert!(!s.contains(old), "`{old}`:\n{s}");
        }
    }
    assert!(screens.iter().any(|s| s.contains("plan floor") && s.contains("predicted after")));
    act(&mut app, &[Action::Help]);
    act(&mut app, &vec![Action::Down; 26]);
    let s = screen(&app, 80, 24);
    for (word, _) in prrcal::analysis::verdict::VOCABULARY {
        assert!(s.contains(&format!("{word}: ")), "`{word}` defined in the help:\n{s}");
    }
    snap("item11_help_words_80x24", s, dir.path());
}

/// Finding 6 on every example session: each step and the help, at 80x24 and 120x40, with nothing cut
/// (`screen` fails on a cut line). The tmux test does the same on the real terminal.
#[test]
fn item_6_no_screen_of_an_example_session_is_cut() {
    let dir = tempfile::tempdir().unwrap();
    for e in std::fs::read_dir(repo("sessions")).unwrap() {
        let p = e.unwrap().path();
        let copy = dir.path().join(p.file_name().unwrap());
        std::fs::copy(&p, &copy).unwrap();
        let c = RunConfig { session_path: copy.clone(), move_delay: Duration::ZERO, seed: 1 };
        let mut app = resume(&copy, c).unwrap();
        run_jobs_inline(&mut app);
        for step in Step::ALL {
            act(&mut app, &[Action::GoTo(step)]);
            for (w, h) in [(80, 24), (120, 40)] {
                screen(&app, w, h);
            }
        }
        act(&mut app, &[Action::Help]);
        for (w, h) in [(80, 24), (120, 40)] {
            screen(&app, w, h);
        }
    }
}
