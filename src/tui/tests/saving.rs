//! Saving: a disk that fills up, a failed save that stops the captures, a session saved
//! elsewhere, the rounds in the file before the first completes.

use super::state::{act, saved_app, screen};
use crate::tui::action::Action;
use crate::tui::keys;
use crate::tui::state::{App, RunConfig, Step, StepState};
use std::time::Duration;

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
