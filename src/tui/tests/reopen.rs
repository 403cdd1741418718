//! What is opened is left as it was, and a resumed session goes on as if it had never
//! stopped: the workbench's state machine on real session files (no terminal).

use crate::cli::soak::{open_and_quit_changes, replay_check};
use crate::tui::action::Action;
use crate::tui::run_jobs_inline;
use crate::tui::session_file::{SessionFile, to_session};
use crate::tui::state::{App, RunConfig, Step, Store};
use crate::tui::update::{resume, update};
use prrcal::session::{Capture, Session, read_session, session_ron};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::Duration;

fn act(app: &mut App, actions: &[Action]) {
    for a in actions {
        update(app, a.clone());
        run_jobs_inline(app);
    }
}

fn config(path: &Path) -> RunConfig {
    RunConfig { session_path: path.to_path_buf(), move_delay: Duration::ZERO, seed: 7 }
}

fn shipped(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("sessions").join(name)
}

/// Every step as an operator presses Enter through it (what `prrcal tui-run` does).
fn finish(app: &mut App) {
    act(app, &[Action::GoTo(Step::Session), Action::Confirm]);
    for step in [Step::WorldFrame, Step::Assist, Step::Moves, Step::Identify, Step::Validate] {
        act(app, &[Action::GoTo(step), Action::Confirm]);
    }
    assert!(app.save_failure.is_none(), "{:?}", app.save_failure);
}

fn captures(s: &Session) -> Vec<Capture> {
    s.all_captures().iter().map(Capture::untimed).collect()
}

#[test]
fn opening_and_quitting_leaves_every_shipped_session_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap();
    let mut n = 0;
    for e in std::fs::read_dir(shipped("")).unwrap() {
        let from = e.unwrap().path();
        if from.extension().is_none_or(|x| x != "ron") {
            continue;
        }
        let path = dir.path().join(from.file_name().unwrap());
        std::fs::copy(&from, &path).unwrap();
        assert_eq!(open_and_quit_changes(&path), None, "{}", from.display());
        assert_eq!(std::fs::read(&path).unwrap(), std::fs::read(&from).unwrap());
        n += 1;
    }
    assert!(n >= 5, "{n} sessions");
    let left: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|f| !f.ends_with(".ron"))
        .collect();
    assert!(left.is_empty(), "no backup, lock or temporary file left: {left:?}");
}

#[test]
fn a_capture_after_a_resume_keeps_what_the_file_had() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.ron");
    std::fs::copy(shipped("fig5-seed2-interrupted.ron"), &path).unwrap();
    let before = read_session(&path).unwrap();
    let mut app = resume(&path, config(&path)).unwrap();
    assert_eq!(app.step, Step::Moves);
    act(&mut app, &[Action::Confirm]);
    let after = read_session(&path).unwrap();
    assert_eq!(after.captures.grid.len(), 49, "{:?}", app.status);
    // Everything the workbench did not change is as the file had it: notes, the stage by its
    // design and name (not 21 numbers), the method left to the default, no plan added.
    assert_eq!(after.notes, before.notes);
    assert_eq!(after.stage, before.stage);
    assert!(after.stage.design.is_some() && after.stage.chains.is_none());
    assert_eq!(after.choices, before.choices);
    assert_eq!(
        (after.operator.as_str(), &after.bench, after.created),
        (before.operator.as_str(), &before.bench, before.created)
    );
    assert_eq!(after.all_captures()[..130], before.all_captures()[..], "the captures it had, to the bit and time");
    assert_eq!(replay_check(&path), None);
}

#[test]
fn a_version_1_file_is_written_as_version_2_only_when_saved_and_keeps_its_fields() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("old.ron");
    let v1 = include_str!("../../../crates/session/src/fixtures/v1.ron");
    std::fs::write(&path, v1).unwrap();
    assert_eq!(open_and_quit_changes(&path), None);
    assert!(!dir.path().join("old.ron.v1").exists(), "nothing migrated on open");
    let mut app = resume(&path, config(&path)).unwrap();
    assert!(app.status.as_ref().unwrap().text.contains("schema version 1"), "{:?}", app.status);
    act(&mut app, &[Action::Save]);
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains("version: 2,"), "{text}");
    assert_eq!(std::fs::read_to_string(dir.path().join("old.ron.v1")).unwrap(), v1, "the old text is kept");
    let s = read_session(&path).unwrap();
    let migrated = prrcal::session::parse_session(Path::new("v1.ron"), v1).unwrap();
    assert_eq!(s.stage, migrated.stage);
    assert!(s.stage.design.is_some() && s.stage.name.starts_with("paper 3PRR"));
    assert!(s.notes.starts_with("Table 5 points, C3 x entered as -27.29"), "{}", s.notes);
    assert_eq!(s.choices.method, Some(prrcal::identify::Method::Combined));
    assert_eq!(captures(&s), captures(&migrated));
}

#[test]
fn a_resumed_validation_offers_the_rest_of_its_moves() {
    use prrcal::analysis::campaign_session::from_campaign;
    use prrcal::session::record::first_captures;
    use prrcal::sim::{CampaignConfig, Scenario, simulate};
    // `prrcal simulate --scenario fig5 --seed 3 --session s.ron --stop-after 170`: the
    // assistant points, the grid and 20 of the 52 validation moves.
    let c = simulate(&CampaignConfig::paper(Scenario::Fig5, 3)).unwrap();
    let mut s = first_captures(&from_campaign(&c, "t", prrcal::session::Timestamp::from_unix_ms(0), || None), 170);
    s.results = prrcal::session::derive::recompute(&s, None).unwrap().results;
    assert_eq!(s.captures.validation.len(), 20);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.ron");
    std::fs::write(&path, session_ron(&s)).unwrap();
    let mut app = resume(&path, config(&path)).unwrap();
    assert_eq!(app.step, Step::Validate, "not on step 8 with 20 of 20");
    assert_eq!(app.validate.targets.len(), 52);
    assert_eq!((app.validate.measured(), app.validate.outstanding().len()), (20, 32));
    assert_ne!(app.step_state(Step::Validate), crate::tui::state::StepState::Done);
    act(&mut app, &[Action::Confirm]);
    assert_eq!(app.validate.measured(), 52, "{:?}", app.status);
    assert_eq!(read_session(&path).unwrap().captures.validation.len(), 52);
}

/// The file as it stood after each save, kept when it held `at` captures: where a kill would
/// have left it. Every save is checked as `replay --check` checks it.
#[derive(Clone, Default)]
struct Recorder {
    inner: Arc<Mutex<RecorderState>>,
}

#[derive(Default)]
struct RecorderState {
    at: Vec<usize>,
    kept: Vec<Session>,
    checked: usize,
    pending: usize,
}

struct Recording(Box<dyn Store>, Recorder);

impl Store for Recording {
    fn save(&mut self, s: &Session) -> anyhow::Result<()> {
        self.0.save(s)?;
        let mut r = self.1.inner.lock().unwrap();
        let n = s.capture_count();
        if r.at.contains(&n) && !r.kept.iter().any(|k| k.capture_count() == n) {
            r.kept.push(s.clone());
        }
        if s.results.pending {
            assert_eq!(s.results, prrcal::session::Results::pending(), "pending results are empty");
            r.pending += 1;
        } else {
            let again = prrcal::session::derive::recompute(s, None).unwrap().results;
            let d = prrcal::session::replay::compare(&s.results, &again);
            assert!(d.is_empty(), "a save with {n} captures fails replay --check: {}", d[0]);
            r.checked += 1;
        }
        Ok(())
    }

    fn path(&self) -> Option<PathBuf> {
        self.0.path()
    }
}

#[test]
fn a_session_resumed_anywhere_measures_what_the_uninterrupted_one_measures_and_every_save_replays() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("whole.ron");
    let rec = Recorder::default();
    // Stops in step 2, mid step 3 (24 of 52), mid grid, mid validation (7 of 13).
    rec.inner.lock().unwrap().at = vec![5, 12 + 1 + 24, 12 + 1 + 52 + 20, 12 + 1 + 52 + 49 + 7];
    let mut app =
        App::new(config(&path), Box::new(Recording(Box::new(SessionFile::create(&path).unwrap()), rec.clone())));
    finish(&mut app);
    let whole = read_session(&path).unwrap();
    assert_eq!(whole.captures.validation.len(), 13, "{:?}", app.status);
    drop(app);
    let (kept, checked, pending) = {
        let r = rec.inner.lock().unwrap();
        (r.kept.clone(), r.checked, r.pending)
    };
    assert_eq!(kept.len(), 4);
    assert!(checked >= 2 && pending > 100, "{checked} current, {pending} pending saves");
    for stopped in kept {
        let n = stopped.capture_count();
        let p = dir.path().join(format!("stopped-{n}.ron"));
        std::fs::write(&p, session_ron(&stopped)).unwrap();
        let mut back = resume(&p, config(&p)).unwrap();
        finish(&mut back);
        let resumed = read_session(&p).unwrap();
        let (a, b) = (captures(&resumed), captures(&whole));
        assert_eq!(a.len(), b.len(), "stopped at {n}");
        if let Some(k) = (0..a.len()).find(|&k| a[k] != b[k]) {
            panic!("stopped at {n}: capture {} differs:\n{:?}\n{:?}", k + 1, a[k], b[k]);
        }
        assert_eq!(replay_check(&p), None, "stopped at {n}");
    }
}

/// A disk that fills up on demand, in front of a real session file.
#[derive(Clone, Default)]
struct Full(Arc<Mutex<bool>>);

struct OnDisk(SessionFile, Full);

impl Store for OnDisk {
    fn save(&mut self, s: &Session) -> anyhow::Result<()> {
        if *self.1.0.lock().unwrap() {
            let path = self.0.path().unwrap_or_default();
            return Err(prrcal::session::SessionError::io_at(
                &path,
                "writing the new version in its folder",
                std::io::Error::from_raw_os_error(28),
            )
            .into());
        }
        self.0.save(s)
    }

    fn path(&self) -> Option<PathBuf> {
        self.0.path()
    }
}

#[test]
fn after_a_failed_save_the_notice_counts_what_is_not_on_disk_and_q_twice_quits() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.ron");
    std::fs::copy(shipped("fig5-seed2-interrupted.ron"), &path).unwrap();
    let (file, _) = SessionFile::open(&path).unwrap();
    let full = Full::default();
    let mut app = App::new(config(&path), Box::new(OnDisk(file, full.clone())));
    let s = read_session(&path).unwrap();
    crate::tui::update::from_session(&mut app, &s).unwrap();
    *full.0.lock().unwrap() = true;
    // The grid run: its first move is the 131st capture, and its save fails.
    act(&mut app, &[Action::Confirm]);
    let f = app.save_failure.clone().expect("the save failed");
    // 130 captures are on disk; what the run measured after them is not (here every move of
    // the run, as the inline runner delivers them all; the real worker stops after one).
    let in_memory = to_session(&app).capture_count() as u64;
    assert!(in_memory > 130);
    assert_eq!(f.unsaved, in_memory - 130, "not the {in_memory} captures in memory");
    assert!(f.error.contains("cannot save") && f.error.contains("No space left"), "{}", f.error);
    // q: not yet (it says what would be lost and offers w); q again: quits anyway.
    act(&mut app, &[Action::Quit]);
    assert!(!app.quit);
    let status = app.status.clone().unwrap().text;
    assert!(
        status.contains(&format!("{} capture(s) are in no file", f.unsaved)) && status.contains("w: save"),
        "{status}"
    );
    act(&mut app, &[Action::Quit]);
    assert!(app.quit);
    let said = app.unsaved_at_exit.clone().unwrap();
    assert!(
        said.contains(&format!("{} capture(s) not saved", f.unsaved))
            && said.contains("s.ron holds the session as of its last save"),
        "{said}"
    );
    assert_eq!(read_session(&path).unwrap().capture_count(), 130);
}

#[test]
fn a_second_workbench_on_one_file_is_told_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.ron");
    std::fs::copy(shipped("fig4-seed1.ron"), &path).unwrap();
    let first = resume(&path, config(&path)).unwrap();
    let e = format!("{:#}", resume(&path, config(&path)).err().expect("refused"));
    assert!(e.contains("s.ron: open in another prrcal") && e.contains("process"), "{e}");
    let e = format!(
        "{:#}",
        SessionFile::create(&dir.path().join("new.ron"))
            .and_then(|_| SessionFile::create(&dir.path().join("new.ron")))
            .err()
            .expect("refused")
    );
    assert!(e.contains("open in another prrcal"), "{e}");
    drop(first);
    assert!(resume(&path, config(&path)).is_ok(), "free again once the first one quit");
}

#[test]
fn a_new_session_quit_before_it_starts_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("typo.ron");
    let mut app = App::new(config(&path), Box::new(SessionFile::create(&path).unwrap()));
    act(&mut app, &[Action::Quit]);
    assert!(app.quit);
    drop(app);
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0, "no session, no lock file");
}

#[test]
fn step_6_says_why_no_grid_move_can_be_used() {
    // The W points, no assistant points, the grid moved and measured (the screen fits the
    // platform to the nominal template meanwhile): 49 measured, none usable by the session,
    // whose poses are fitted to the as-built platform of the assistant points.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.ron");
    let mut app = App::new(config(&path), Box::new(crate::tui::state::MemoryStore::default()));
    act(&mut app, &[Action::Confirm, Action::Confirm, Action::GoTo(Step::Moves), Action::Confirm]);
    assert_eq!(app.moves.measured(), 49, "{:?}", app.status);
    act(&mut app, &[Action::GoTo(Step::Identify), Action::Confirm]);
    let e = app.identify.error.clone().expect("no identification");
    assert!(!e.contains("no grid moves captured"), "{e}");
    assert!(e.contains("none of the 49 grid moves captured can be used") && e.contains("P, C1 and C2"), "{e}");
    assert!(to_session(&app).results.pending);
}

#[test]
fn a_resumed_watched_file_is_read_on_from_where_the_session_stopped() {
    use crate::tui::watch;
    use std::io::Write;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.ron");
    let tracker = dir.path().join("tracker.csv");
    let mut app = App::new(config(&path), Box::new(SessionFile::create(&path).unwrap()));
    // Step 1: the watched tracker file as the bench.
    super::start_watched(&mut app, &tracker);
    let mut f = std::fs::File::create(&tracker).unwrap();
    writeln!(f, "label,x_mm,y_mm,z_mm\nW_cso,0,0,0\nW_csx,20,0,0").unwrap();
    let nominal = app.nominal;
    let rows = watch::poll(app.watch.as_mut().unwrap(), &nominal).unwrap();
    act(&mut app, &[Action::Watched(rows)]);
    assert_eq!(app.world.captured(), 2);
    drop(app);
    // Stopped; the tracker wrote one more row meanwhile: in the file before the step read
    // it again, so offered, not taken.
    writeln!(f, "W_csy,0,20,0").unwrap();
    let mut back = resume(&path, config(&path)).unwrap();
    let offered: Vec<&str> = back.watch_offered.iter().map(|p| p.label.as_str()).collect();
    assert_eq!(offered, ["W_csy"], "only the new row");
    assert_eq!(back.world.captured(), 2);
    assert!(watch::poll(back.watch.as_mut().unwrap(), &nominal).unwrap().is_empty());
    act(&mut back, &[Action::TakeOffered]);
    assert_eq!(back.world.captured(), 3);
    let s = read_session(&path).unwrap();
    assert_eq!(s.captures.assist_points.len(), 3);
    assert!(matches!(s.bench, prrcal::session::Bench::TrackerFile { rows_read: 3, .. }), "{:?}", s.bench);
}
