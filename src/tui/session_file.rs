//! The App as a session file (`prrcal::session`): the App holds every capture with its
//! number and time, and each save writes the whole session atomically. Resuming, the way
//! back, is `update::resume`.

use super::state::{App, BenchKind, CheckItem, MoveTarget, Phase, Store, session_fields};
use prrcal::export::params_file::StageFile;
use prrcal::model::param_label;
use prrcal::session::derive::results_key;
use prrcal::session::schema::{AssistJointsCapture, IsoCapture, Withdrawn};
use prrcal::session::{self, AssistPointCapture, Bench, Capture, Measured, PoseCapture, Results, Session, SessionLock};
use std::path::{Path, PathBuf};

fn point_capture(it: &CheckItem) -> Option<AssistPointCapture> {
    Some(AssistPointCapture { seq: it.stamp.seq, at: it.stamp.at, round: it.round as u32, point: it.point.clone()? })
}

/// A target's capture: every target with a sequence number holds one (its raw points are
/// kept even when no pose could be fitted from them).
fn pose_capture(t: &MoveTarget) -> Option<PoseCapture> {
    if t.stamp.seq == 0 {
        return None;
    }
    let measured =
        if t.points.is_empty() { Measured::Pose(t.obs?.measured.into()) } else { Measured::Points(t.points.clone()) };
    let q = t.obs.map_or(t.q, |o| o.q);
    // A bench that reads its encoders reports joints of its own: the command is kept beside.
    let commanded_mm = (q != t.q).then_some(t.q.0);
    Some(PoseCapture {
        seq: t.stamp.seq,
        at: t.stamp.at,
        target: t.target.into(),
        q_mm: q.0,
        measured,
        commanded_mm,
        commanded_with: t.commanded_with.clone(),
        pairing: t.pairing.as_deref().cloned(),
        point_stats: t.stats.clone(),
    })
}

/// The capture an undo of this checklist item withdraws.
pub fn withdrawn_point(it: &CheckItem) -> Option<Withdrawn> {
    Some(Withdrawn { at: Some(session::Timestamp::now()), capture: Capture::AssistPoint(point_capture(it)?) })
}

/// The capture an undo or redo of this target withdraws.
pub fn withdrawn_move(phase: Phase, t: &MoveTarget) -> Option<Withdrawn> {
    let c = pose_capture(t)?;
    let capture = match phase {
        Phase::Validation => Capture::Validation(c),
        Phase::Iso9283 => Capture::Iso9283(iso_capture(t)?),
        _ => Capture::Grid(c),
    };
    Some(Withdrawn { at: Some(session::Timestamp::now()), capture })
}

/// An ISO 9283 stop's capture (its pose and cycle 1-based).
fn iso_capture(t: &MoveTarget) -> Option<IsoCapture> {
    let c = pose_capture(t)?;
    let (pose, cycle) = t.iso?;
    Some(IsoCapture {
        seq: c.seq,
        at: c.at,
        pose: pose as u32 + 1,
        cycle: cycle as u32 + 1,
        approach: t.approach,
        target: c.target,
        q_mm: c.q_mm,
        measured: c.measured,
        commanded_mm: c.commanded_mm,
        commanded_with: c.commanded_with,
    })
}

/// The session file's bench description of the App's settings.
fn bench_of(app: &App) -> Bench {
    let f = &app.session.form;
    match app.bench_kind() {
        BenchKind::Simulated => {
            let knobs = app.session.imperfections();
            Bench::Simulated {
                scenario: f.get(session_fields::SCENARIO).text.clone(),
                seed: app.config.seed,
                stage: (!knobs.is_ideal()).then_some(knobs),
            }
        }
        BenchKind::Manual => Bench::Manual,
        BenchKind::Watched => Bench::TrackerFile {
            path: f.get(session_fields::WATCH).text.clone(),
            rows_read: app.watch.as_ref().map_or(0, |w| w.lines as u64),
        },
        BenchKind::Galil => Bench::Galil {
            address: app.session.controller(),
            revision: app.bench_link.as_ref().map(|l| l.text.clone()).unwrap_or_default(),
            tracker_file: Some(f.get(session_fields::WATCH).text.clone()),
            axes: app.session.axes(),
            counts_per_mm: app.session.counts_per_mm(),
            rows_read: app.watch.as_ref().map_or(0, |w| w.lines as u64),
            emscon: app.tracker_info.clone().or_else(|| {
                let t = app.session.emscon();
                (!t.is_empty()).then_some(t)
            }),
        },
    }
}

/// The session as the App holds it, before what the file had is put back.
pub fn own_session(app: &App) -> Session {
    let mut s = Session::new(
        StageFile::from_params("nominal", &app.nominal),
        bench_of(app),
        app.session.tracker_um(),
        &app.session.form.get(session_fields::OPERATOR).text,
        app.created,
    );
    let c = &mut s.captures;
    for step in [&app.world, &app.assist] {
        c.assist_points.extend(step.order.iter().filter_map(|&i| point_capture(&step.items[i])));
    }
    if let Some(q) = app.assist_joints {
        let st = app.assist_joints_stamp;
        // The stage stays parked at the assistant pose for every round.
        c.assist_joints.push(AssistJointsCapture { seq: st.seq, at: st.at, round: 1, q_mm: q.0 });
    }
    c.grid.extend(app.moves.targets.iter().filter_map(pose_capture));
    c.validation.extend(app.validate.targets.iter().filter_map(pose_capture));
    c.grid.sort_by_key(|p| p.seq);
    c.validation.sort_by_key(|p| p.seq);
    c.iso9283.extend(app.iso.targets.iter().filter_map(iso_capture));
    c.iso9283.sort_by_key(|p| p.seq);
    c.assist_points.sort_by_key(|p| p.seq);
    c.withdrawn = app.withdrawn.clone();
    c.next_seq = app.next_seq;
    s.choices.method = Some(app.identify.method);
    s.choices.assist_params = app.identify.take_assist.iter().map(|&j| param_label(j)).collect();
    s.choices.plan = Some(app.plan.choice());
    s.choices.rounds = Some(app.session.rounds() as u32);
    s
}

/// `ours` where it differs from what the App held at the resume (`then`), else the file's.
fn kept<T: Clone + PartialEq>(ours: &T, then: &T, file: &T) -> T {
    if ours == then { file.clone() } else { ours.clone() }
}

/// The App's session with what the resumed file had put back: every field the App did not
/// change is written as the file had it (notes, the stage as written, `method: None`, a
/// missing plan), every capture the App holds unchanged is the file's own, and captures the
/// App does not show (angle rounds, joint readings of later rounds) are kept as they were.
fn merged(own: Session, base: &Session, then: &Session) -> Session {
    let mut s = own;
    s.version = base.version;
    s.created = base.created;
    s.notes = base.notes.clone();
    s.stage = kept(&s.stage, &then.stage, &base.stage);
    s.bench = kept(&s.bench, &then.bench, &base.bench);
    s.tracker_sigma_um = kept(&s.tracker_sigma_um, &then.tracker_sigma_um, &base.tracker_sigma_um);
    s.operator = kept(&s.operator, &then.operator, &base.operator);
    let (c, t, b) = (&s.choices, &then.choices, &base.choices);
    s.choices = prrcal::session::Choices {
        method: kept(&c.method, &t.method, &b.method),
        assist_params: kept(&c.assist_params, &t.assist_params, &b.assist_params),
        plan: kept(&c.plan, &t.plan, &b.plan),
        rounds: kept(&c.rounds, &t.rounds, &b.rounds),
    };
    // Capture by capture: the file's where the App holds the same as at the resume.
    let base_caps = base.all_captures();
    let then_caps = then.all_captures();
    let own_caps = s.all_captures();
    let withdrawn: std::collections::HashSet<u64> = s.captures.withdrawn.iter().map(|w| w.capture.seq()).collect();
    let mut out: Vec<Capture> = own_caps
        .into_iter()
        .map(|c| {
            let seq = c.seq();
            match (then_caps.iter().find(|x| x.seq() == seq), base_caps.iter().find(|x| x.seq() == seq)) {
                (Some(t), Some(b)) if *t == c => b.clone(),
                _ => c,
            }
        })
        .collect();
    for b in base_caps {
        let seq = b.seq();
        if !out.iter().any(|c| c.seq() == seq) && !withdrawn.contains(&seq) {
            out.push(b);
        }
    }
    out.sort_by_key(Capture::seq);
    let cap = &mut s.captures;
    let (withdrawn, next_seq) = (std::mem::take(&mut cap.withdrawn), cap.next_seq);
    *cap = prrcal::session::Captures { next_seq, withdrawn, ..Default::default() };
    for c in out {
        match c {
            Capture::AssistPoint(x) => cap.assist_points.push(x),
            Capture::AssistJoints(x) => cap.assist_joints.push(x),
            Capture::AssistAngles(x) => cap.assist_angles.push(x),
            Capture::Grid(x) => cap.grid.push(x),
            Capture::Validation(x) => cap.validation.push(x),
            Capture::Iso9283(x) => cap.iso9283.push(x),
        }
    }
    s
}

/// The whole session as the App holds it (with what its resumed file had, kept), its
/// results stored only when they were computed for these captures and choices, else
/// marked pending (replay computes them).
pub fn to_session(app: &App) -> Session {
    let own = own_session(app);
    let mut s = match (&app.base, &app.base_view) {
        (Some(base), Some(then)) => merged(own, base, then),
        _ => own,
    };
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
