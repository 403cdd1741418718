//! What an operator meets first: plain `prrcal` offers the unfinished sessions, the default
//! calibration takes under 60 keystrokes, assistant points failing far beyond noise are shown
//! apart from the warnings.

use super::state::{act, new_app, saved_app};
use crate::tui::action::Action;
use crate::tui::state::{App, Step};
use crate::tui::update::update;
use crate::tui::{keys, run_jobs_inline};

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
