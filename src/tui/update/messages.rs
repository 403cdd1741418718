//! What arrives without a key: the worker's reports and rows of the watched tracker file.

use super::effects::{push_job, save};
use super::identify::replay_request;
use super::moves::{fail_target, on_moved};
use super::offered;
use super::points::record_point;
use super::validate::refresh_validation;
use crate::tui::state::{App, BenchKind, CheckItem, IdentifyView, JobKind, Phase, Stamp, Step, Tone, Work};
use crate::tui::worker::WorkerMsg;
use prrcal::measure::TrackerPoint;
use prrcal::measure::labels::{PLATFORM_LABELS, WORLD_LABELS};
use prrcal::model::Joints;
use prrcal::session::Results;

pub fn on_worker(app: &mut App, msg: WorkerMsg) {
    let progress = |app: &mut App| {
        if let Some(r) = &mut app.running {
            r.done += 1;
        }
    };
    match msg {
        WorkerMsg::Point { phase, item, point } => {
            progress(app);
            record_point(app, phase, item, point);
        }
        WorkerMsg::AssistJoints { q } => on_assist_joints(app, q),
        WorkerMsg::Moved { phase, index, q, points, pairing, stats } => {
            progress(app);
            on_moved(app, phase, index, q, points, pairing, stats);
        }
        WorkerMsg::Note(text) => app.say(Tone::Warn, text),
        WorkerMsg::Link(l) => app.bench_link = Some(l),
        WorkerMsg::Failed { phase, item, error } => {
            progress(app);
            if matches!(phase, Phase::Grid | Phase::Validation | Phase::Iso9283) {
                fail_target(app, phase, item, error);
            } else {
                app.say(Tone::Bad, error);
            }
        }
        WorkerMsg::Identified(r) => match r {
            Ok(v) => on_identified(app, *v),
            Err(e) => app.identify.error = Some(e),
        },
        WorkerMsg::Advised(r) => match r {
            Ok(a) => app.plan.advice = Some(a),
            Err(e) => app.say(Tone::Bad, format!("plan advisor: {e}")),
        },
        WorkerMsg::Recomputed(r) => match r {
            Ok(r) => {
                let (results, key) = *r;
                app.results = results;
                app.results_key = Some(key);
                refresh_validation(app);
                save(app);
            }
            Err(e) => app.say(Tone::Bad, format!("recomputing the results: {e}")),
        },
        WorkerMsg::Finished { kind, cancelled, stopped } => on_finished(app, kind, cancelled, stopped),
        WorkerMsg::Panicked { kind, message } => {
            app.running = None;
            app.fatal = Some(format!("the worker {} panicked: {message}", kind.name()));
            save(app);
            app.quit = true;
        }
    }
}

/// The joint readings at the assistant pose.
fn on_assist_joints(app: &mut App, q: Joints) {
    // Read again (the stage parked again): the reading it replaces is withdrawn, kept.
    let before = std::mem::take(&mut app.assist_joints_stamp);
    app.withdraw(before);
    let at = Some(prrcal::session::Timestamp::now());
    // The stage stays parked at the assistant pose for every round.
    let seq = app.record.record_assist_joints(1, q, at);
    app.assist_joints_stamp = Stamp { seq, at };
    app.assist_joints = Some(q);
    super::assist::refresh_assist(app);
    save(app);
}

/// An identification's view and the session's results, with the digest they were computed for.
fn on_identified(app: &mut App, (v, results, key): (IdentifyView, Results, u64)) {
    app.identify.view = Some(v);
    app.identify.view_inputs = app.identify.queued_inputs;
    app.results = results;
    app.results_key = Some(key);
    app.identify.error = None;
    // The validation table names the prediction of the result it now shows.
    refresh_validation(app);
    save(app);
    // A new result invalidates a validation commanded with the old one.
    if app.validate.measured() == 0 {
        app.validate.targets.clear();
    }
}

/// A job ended: stopped by a failure, done, or paused by the operator.
fn on_finished(app: &mut App, kind: JobKind, cancelled: bool, stopped: bool) {
    if stopped {
        // The fault is on the status line and on its target; Enter resumes there.
        app.running = None;
        app.paused = false;
    } else if !cancelled {
        let quiet = app.running.take().is_some_and(|r| r.quiet);
        app.paused = false;
        if !quiet {
            app.say(Tone::Good, format!("done {}", kind.name()));
        }
        if matches!(kind, JobKind::ValidationMoves | JobKind::IsoMoves) && app.identify.view.is_some() {
            // The session's validation summary, as replay computes it.
            let input = replay_request(app);
            push_job(app, JobKind::Recompute, 1, Work::Recompute(input));
        }
    } else {
        app.running = None;
        app.say(Tone::Info, format!("paused {} (p: resume)", kind.name()));
    }
}

/// Does the current step read the watched tracker file?
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Reads {
    /// Yes: the rows that arrive are its captures.
    Step,
    /// The controller's run pairs the rows with its moves itself (the Galil bench's moves).
    Run,
    /// No step reads it now: what arrives is offered to the next one that does.
    Nobody,
}

fn reads(app: &App) -> Reads {
    match app.step {
        Step::WorldFrame | Step::Assist => Reads::Step,
        Step::Moves | Step::Validate if app.bench_kind() == BenchKind::Galil => Reads::Run,
        Step::Moves | Step::Validate => Reads::Step,
        _ => Reads::Nobody,
    }
}

/// `t`: the rows offered, taken by the current step as if they had just arrived.
pub fn take_offered(app: &mut App) {
    if app.watch_offered.is_empty() {
        return app.say(Tone::Info, "no rows of the tracker file are waiting to be taken");
    }
    match reads(app) {
        Reads::Step => {
            let rows = std::mem::take(&mut app.watch_offered);
            let n = rows.len();
            let before = app.status.clone();
            take_rows(app, rows);
            // A row's own warning (left out, kept aside) stays on screen; else the count.
            let warned =
                app.status != before && app.status.as_ref().is_some_and(|s| matches!(s.tone, Tone::Warn | Tone::Bad));
            if !warned {
                app.say(
                    Tone::Good,
                    format!("took the {n} row(s) that were in {} before this step", offered::watched_name(app)),
                );
            }
        }
        Reads::Run => app.say(
            Tone::Info,
            "the controller's run pairs each move with the readings that arrive during it: rows already in the \
             file are not this run's (steps 2 and 3 take them)",
        ),
        Reads::Nobody => app.say(Tone::Info, "the steps that read the tracker file (2, 3) take them"),
    }
}

/// Rows appended to the watched tracker file: each goes to the current step when it reads
/// the file; offered to the next step that does when none does now.
pub fn on_watched(app: &mut App, points: Vec<TrackerPoint>) {
    match reads(app) {
        Reads::Step => take_rows(app, points),
        // The controller's run pairs these rows with its moves itself.
        Reads::Run => {}
        Reads::Nobody => {
            app.watch_offered.extend(points);
            let words = offered::offered_words(app);
            app.say(Tone::Warn, format!("rows arrived outside a step that reads them: {words}"));
        }
    }
}

/// Rows the current step takes: each goes to its checklist or target.
fn take_rows(app: &mut App, points: Vec<TrackerPoint>) {
    for p in points {
        match app.step {
            Step::WorldFrame | Step::Assist => {
                // A row goes to the checklist that still lacks its label, the current step's
                // first: a tracker export may hold the W and the assistant points in one go.
                let here = Phase::of_step(app.step);
                let other = if here == Phase::World { Phase::Assist } else { Phase::World };
                let found = [here, other].into_iter().find_map(|phase| {
                    let s = app.point_step_mut(phase);
                    s.outstanding().into_iter().find(|&i| s.items[i].label == p.label).map(|i| (phase, i))
                });
                match found {
                    Some((phase, i)) => record_point(app, phase, i, p),
                    // One more reading of a known assistant label (a guide point between X_L
                    // and X_R, a further round): a row of its own, nothing read is dropped.
                    None if prrcal::measure::tracker_csv::is_known_label(&p.label)
                        && !WORLD_LABELS.contains(&p.label.as_str()) =>
                    {
                        let s = app.point_step_mut(Phase::Assist);
                        let round = s.items.iter().filter(|it| it.label == p.label).count() + 1;
                        s.items.push(CheckItem { label: p.label.clone(), round, point: None, stamp: Stamp::default() });
                        let i = s.items.len() - 1;
                        record_point(app, Phase::Assist, i, p);
                    }
                    None => {
                        app.say(Tone::Warn, format!("row `{}` is not outstanding in steps 2 and 3: left out", p.label))
                    }
                }
            }
            Step::Moves | Step::Validate => {
                if !PLATFORM_LABELS.contains(&p.label.as_str()) {
                    app.say(Tone::Warn, format!("row `{}` is not a platform point (P, C1..C3): kept aside", p.label));
                    continue;
                }
                app.watch_pending.retain(|q| q.label != p.label);
                app.watch_pending.push(p);
                if app.watch_pending.len() == PLATFORM_LABELS.len() {
                    let platform_points = std::mem::take(&mut app.watch_pending);
                    let phase = Phase::of_step(app.step);
                    let s = app.move_step(phase);
                    let next = if s.targets[s.cursor].obs.is_none() {
                        Some(s.cursor)
                    } else {
                        s.outstanding().first().copied()
                    };
                    if let Some(i) = next {
                        let q = s.targets[i].q;
                        on_moved(app, phase, i, q, platform_points, None, Vec::new());
                    }
                }
            }
            _ => app.watch_offered.push(p),
        }
    }
}
