//! The App's record as a session file (`prrcal::session`): the App holds the `Session`
//! its captures are recorded in, and each save writes it whole, atomically. Resuming, the
//! way back, is `update::resume`.

use super::state::{App, BenchKind, Store};
use prrcal::export::params_file::StageFile;
use prrcal::model::param_label;
use prrcal::session::derive::results_key;
use prrcal::session::{self, Bench, Results, Session, SessionLock};
use std::path::{Path, PathBuf};

/// The session file's bench description of the App's settings.
fn bench_of(app: &App) -> Bench {
    let s = &app.session.settings;
    let rows_read = app.watch.as_ref().map_or(0, |w| w.lines as u64);
    match s.bench {
        BenchKind::Simulated => Bench::Simulated {
            scenario: s.scenario.name().to_string(),
            seed: app.config.seed,
            stage: (!s.imperfections.is_ideal()).then_some(s.imperfections),
        },
        BenchKind::Manual => Bench::Manual,
        BenchKind::Watched => Bench::TrackerFile { path: s.tracker_file.display().to_string(), rows_read },
        BenchKind::Galil => Bench::Galil {
            address: s.controller.clone(),
            revision: app.bench_link.as_ref().map(|l| l.text.clone()).unwrap_or_default(),
            tracker_file: Some(s.tracker_file.display().to_string()),
            axes: s.axes.clone(),
            counts_per_mm: s.controller_counts_per_mm(),
            rows_read,
            emscon: app.tracker_info.clone().or_else(|| (!s.emscon.is_empty()).then(|| s.emscon.clone())),
        },
    }
}

/// The App's settings and choices as a session with no captures: what `sync_settings`
/// compares and puts into the record.
pub fn settings_session(app: &App) -> Session {
    let mut s = Session::new(
        StageFile::from_params("nominal", &app.nominal),
        bench_of(app),
        app.session.tracker_um(),
        &app.session.settings.operator,
        app.record.created,
    );
    s.choices.method = Some(app.identify.method);
    s.choices.assist_params = app.identify.take_assist.iter().map(|&j| param_label(j)).collect();
    s.choices.plan = Some(app.plan.choice());
    s.choices.rounds = Some(app.session.rounds() as u32);
    s
}

/// `now` where it differs from what was last put in (`seen`; every part when nothing was).
fn put<T: Clone + PartialEq>(into: &mut T, now: &T, seen: Option<&T>) {
    if seen != Some(now) {
        *into = now.clone();
    }
}

/// Put the settings and choices in `now` that differ from `seen` into `r`; the rest stays
/// as `r` has it (a resumed file's own words).
fn put_settings(r: &mut Session, now: &Session, seen: Option<&Session>) {
    put(&mut r.stage, &now.stage, seen.map(|s| &s.stage));
    put(&mut r.bench, &now.bench, seen.map(|s| &s.bench));
    put(&mut r.tracker_sigma_um, &now.tracker_sigma_um, seen.map(|s| &s.tracker_sigma_um));
    put(&mut r.operator, &now.operator, seen.map(|s| &s.operator));
    let (c, n) = (&mut r.choices, &now.choices);
    put(&mut c.method, &n.method, seen.map(|s| &s.choices.method));
    put(&mut c.assist_params, &n.assist_params, seen.map(|s| &s.choices.assist_params));
    put(&mut c.plan, &n.plan, seen.map(|s| &s.choices.plan));
    put(&mut c.rounds, &n.rounds, seen.map(|s| &s.choices.rounds));
}

/// Put the settings and choices the operator changed since the last call into the record.
pub fn sync_settings(app: &mut App) {
    let now = settings_session(app);
    put_settings(&mut app.record, &now, app.settings_seen.as_deref());
    app.settings_seen = Some(Box::new(now));
}

/// The session to write: the record, with the settings the operator changed put in, its
/// results stored only when they were computed for these captures and choices, else
/// marked pending (replay computes them).
pub fn to_session(app: &App) -> Session {
    let mut s = app.record.clone();
    put_settings(&mut s, &settings_session(app), app.settings_seen.as_deref());
    s.results = if app.results_key == Some(results_key(&s, None)) { app.results.clone() } else { Results::pending() };
    s
}

/// The session file behind the App, and its lock (one prrcal per session file).
pub struct SessionFile {
    path: PathBuf,
    store: Option<session::Store>,
    _lock: Option<SessionLock>,
}

impl SessionFile {
    /// A new session file at `path`, created at the first save (it must not exist).
    pub fn create(path: &Path) -> anyhow::Result<SessionFile> {
        if path.exists() {
            anyhow::bail!("{}: already exists; `prrcal tui {}` resumes it", path.display(), path.display());
        }
        let lock = SessionLock::acquire(path)?;
        Ok(SessionFile { path: path.to_path_buf(), store: None, _lock: lock })
    }

    /// An existing session file and what it holds; refused at once when another prrcal has
    /// it open.
    pub fn open(path: &Path) -> anyhow::Result<(SessionFile, Session)> {
        let lock = SessionLock::acquire(path)?;
        let (store, s) = session::Store::open(path)?;
        Ok((SessionFile { path: path.to_path_buf(), store: Some(store), _lock: lock }, s))
    }
}

impl SessionFile {
    /// The schema version of the file when it was an older one (migrated in memory; written
    /// as the current version at the first save).
    pub fn migrated_from(&self) -> Option<u32> {
        self.store.as_ref().and_then(session::Store::migrated_from)
    }
}

impl Store for SessionFile {
    fn save(&mut self, s: &Session) -> anyhow::Result<()> {
        match &mut self.store {
            Some(st) => st.save(s)?,
            None => self.store = Some(session::Store::create(&self.path, s)?),
        }
        Ok(())
    }

    fn path(&self) -> Option<PathBuf> {
        Some(self.path.clone())
    }
}
