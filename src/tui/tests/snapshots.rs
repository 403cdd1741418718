//! Every step of the workbench rendered at 80x24 and 160x48 on ratatui's TestBackend,
//! snapshotted with insta. The simulated stage is seeded, so the screens are stable; temp
//! paths are filtered.

use crate::tui::action::Action;
use crate::tui::run_jobs_inline;
use crate::tui::state::{App, MemoryStore, RunConfig, Step};
use crate::tui::update::update;
use crate::tui::view::{self, Theme};
use ratatui::Terminal;
use ratatui::backend::TestBackend;
use std::time::Duration;

fn act(app: &mut App, actions: &[Action]) {
    for a in actions {
        update(app, a.clone());
        run_jobs_inline(app);
    }
}

/// The screen as text; every text widget on it is checked whole (view::audit): a cut line
/// fails the test that drew it.
pub fn screen(app: &App, w: u16, h: u16) -> String {
    let mut t = Terminal::new(TestBackend::new(w, h)).unwrap();
    view::audit::start();
    t.draw(|f| view::render(f, app, &Theme::plain())).unwrap();
    let expects = view::audit::take();
    let buf = t.backend().buffer().clone();
    let rows: Vec<String> =
        (0..h).map(|y| (0..w).map(|x| buf[(x, y)].symbol().to_string()).collect::<String>()).collect();
    let cuts = view::audit::check(&rows, &expects);
    let text = t.backend().to_string();
    assert!(cuts.is_empty() || w < view::MIN_WIDTH || h < view::MIN_HEIGHT, "cut at {w}x{h}: {cuts:#?}\n{text}");
    text
}

fn snap(app: &App, name: &str, dir: &std::path::Path) {
    snap_at(app, name, dir, &[(80, 24), (120, 40), (160, 48)]);
}

/// Steps 6-8 with their verdict also at 120x40.
fn snap_verdict(app: &App, name: &str, dir: &std::path::Path) {
    snap_at(app, name, dir, &[(80, 24), (120, 40), (160, 48)]);
    for (w, h) in [(80, 24), (120, 40)] {
        let s = screen(app, w, h);
        assert!(s.lines().any(|l| l.contains("verdict: ")), "{name} at {w}x{h} shows no verdict line:\n{s}");
    }
}

fn snap_at(app: &App, name: &str, dir: &std::path::Path, sizes: &[(u16, u16)]) {
    let mut settings = insta::Settings::clone_current();
    let d = dir.display().to_string();
    settings.add_filter(&super::regex_escape(&d), "[TMP]");
    settings.set_snapshot_path("snapshots");
    settings.set_prepend_module_to_snapshot(false);
    settings.bind(|| {
        for &(w, h) in sizes {
            insta::assert_snapshot!(format!("{name}_{w}x{h}"), screen(app, w, h));
        }
    });
}

#[test]
fn every_step_at_80x24_120x40_and_160x48() {
    let dir = tempfile::tempdir().unwrap();
    let config = RunConfig { session_path: dir.path().join("s.ron"), move_delay: Duration::ZERO, seed: 3 };
    let mut app = App::new(config, Box::new(MemoryStore::default()));
    let d = dir.path();
    snap(&app, "1_session", d);
    act(&mut app, &[Action::Confirm]);
    act(&mut app, &[Action::Confirm]);
    snap(&app, "2_world", d);
    act(&mut app, &[Action::NextStep, Action::Confirm]);
    snap(&app, "3_assist", d);
    act(&mut app, &[Action::NextStep]);
    snap(&app, "4_plan", d);
    act(&mut app, &[Action::NextStep, Action::Confirm]);
    snap(&app, "5_moves", d);
    act(&mut app, &[Action::NextStep, Action::Confirm]);
    snap_verdict(&app, "6_identify", d);
    act(&mut app, &[Action::NextStep, Action::Confirm]);
    snap_verdict(&app, "7_validate", d);
    // The ISO 9283 test said with its cost before it runs (above), then its table and picture.
    act(&mut app, &[Action::Iso9283]);
    snap_verdict(&app, "7_iso9283", d);
    // 30 cycles after 10: the first 10 kept, the table and the verdict on all 30.
    act(&mut app, &[Action::IsoCycles, Action::Iso9283]);
    snap_verdict(&app, "7_iso9283_5x30", d);
    act(&mut app, &[Action::NextStep, Action::Confirm]);
    snap_verdict(&app, "8_export", d);
    act(&mut app, &[Action::Help]);
    snap(&app, "help", d);
}

#[test]
fn below_80x24_says_terminal_too_small() {
    let config = RunConfig { session_path: "s.ron".into(), move_delay: Duration::ZERO, seed: 3 };
    let app = App::new(config, Box::new(MemoryStore::default()));
    let s = screen(&app, 79, 24);
    assert!(s.contains("terminal too small") && s.contains("79x24"), "{s}");
    assert!(screen(&app, 80, 23).contains("terminal too small"));
    assert!(!screen(&app, 80, 24).contains("terminal too small"));
    let mut settings = insta::Settings::clone_current();
    settings.set_prepend_module_to_snapshot(false);
    settings.bind(|| insta::assert_snapshot!("too_small_60x10", screen(&app, 60, 10)));
}

#[test]
fn manual_entry_shows_each_number_checked_in_place() {
    let config = RunConfig { session_path: "s.ron".into(), move_delay: Duration::ZERO, seed: 3 };
    let mut app = App::new(config, Box::new(MemoryStore::default()));
    // Bench: manual entry.
    act(&mut app, &vec![Action::Up; super::BENCH_UP]);
    act(&mut app, &[Action::Right]);
    assert_eq!(app.bench_kind(), crate::tui::state::BenchKind::Manual);
    act(&mut app, &vec![Action::Down; super::BENCH_UP]);
    act(&mut app, &[Action::Confirm]);
    assert_eq!(app.step, Step::WorldFrame);
    act(&mut app, &[Action::Confirm, Action::Input('1'), Action::Input('x'), Action::Confirm]);
    let mut settings = insta::Settings::clone_current();
    settings.set_prepend_module_to_snapshot(false);
    settings.bind(|| insta::assert_snapshot!("manual_entry_error_80x24", screen(&app, 80, 24)));
}

/// A "check" on step 6: its whole reason is readable at 80x24 and 120x40 (wrapped, not cut),
/// with rank, condition and chi2/dof.
#[test]
fn the_reason_for_check_is_readable_at_80x24_and_120x40() {
    let dir = tempfile::tempdir().unwrap();
    let config = RunConfig { session_path: dir.path().join("s.ron"), move_delay: Duration::ZERO, seed: 3 };
    let mut app = App::new(config, Box::new(MemoryStore::default()));
    act(&mut app, &[Action::Confirm, Action::Confirm, Action::NextStep, Action::Confirm, Action::NextStep]);
    act(&mut app, &[Action::NextStep, Action::Confirm, Action::NextStep, Action::Confirm]);
    let v = app.identify.view.as_mut().expect("identified");
    // As if alpha_2 disagreed with the assistant's (the state the check reports).
    v.preview[2].agree = Some(false);
    let reasons = v.check_reasons();
    assert_eq!(reasons.len(), 1, "{reasons:?}");
    assert_eq!(app.step_state(Step::Identify), crate::tui::state::StepState::NeedsAttention);
    for (w, h) in [(80, 24), (120, 40)] {
        let s = screen(&app, w, h);
        for needle in ["rank 21 of 21", "condition", "chi2/dof"] {
            assert!(s.contains(needle), "{needle} at {w}x{h}:\n{s}");
        }
        let words: String = s.split_whitespace().collect::<Vec<_>>().join(" ");
        for word in format!("check: {}", reasons[0]).split(' ') {
            assert!(words.contains(word), "`{word}` of the reason missing at {w}x{h}:\n{s}");
        }
        assert!(s.contains("uncertainty"), "the reason's last words at {w}x{h}:\n{s}");
    }
}

#[test]
fn step_2_counts_the_rows_the_tracker_file_held_before_it() {
    let dir = tempfile::tempdir().unwrap();
    let tracker = dir.path().join("tracker.csv");
    std::fs::write(&tracker, "label,x_mm,y_mm,z_mm\nP,0,14,0\nC1,-24.2,14,0\nC2,24.2,14,0\nC3,0,14,0\n").unwrap();
    let app = super::offered::watched_app(dir.path(), &tracker);
    snap(&app, "offered_rows_world", dir.path());
}
