//! Work that must not block the UI: jobs in, messages out. Simulated moves and measurements
//! (with their visible delay), identification and the plan advisor run on their own thread
//! and report by messages; the same `execute` runs inline in tests.

use super::compute;
use super::state::{Advice, BenchLink, IdentifyView, Job, JobKind, Phase, SharedBench, Work};
use prrcal::bench::{Bench, PairingEvidence, RunEnd, Stop, StopEvent, run_stops};
use prrcal::measure::TrackerPoint;
use prrcal::measure::approach::Approach;
use prrcal::model::{Joints, Pose};
use prrcal::session::Results;
use prrcal::session::derive::results_key;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, MutexGuard};
use std::time::Duration;

/// What a job reports.
#[derive(Debug, Clone, PartialEq)]
pub enum WorkerMsg {
    /// A point was measured for checklist item `item`.
    Point { phase: Phase, item: usize, point: TrackerPoint },
    /// The joint readings at the assistant pose.
    AssistJoints { q: Joints },
    /// A target was reached (joint readings `q`) and its platform points measured (with what
    /// proves them the stop's, when paired from a tracker file).
    Moved {
        phase: Phase,
        index: usize,
        q: Joints,
        points: Vec<TrackerPoint>,
        pairing: Option<Box<PairingEvidence>>,
        /// What a tracker measuring on request said of each point.
        stats: Vec<prrcal::bench::emscon::PointStats>,
    },
    /// Something the operator should know that is not a failure (a reading asked for again).
    Note(String),
    /// The controller's link, after each move.
    Link(BenchLink),
    /// One step failed (the job goes on with the next, unless the bench stops on failure).
    Failed { phase: Phase, item: usize, error: String },
    /// The identification's view and the session's results, with the digest of the captures
    /// and choices they were computed for (`session::derive::results_key`).
    Identified(Result<Box<(IdentifyView, Results, u64)>, String>),
    /// The plan advisor's figures.
    Advised(Result<Vec<Advice>, String>),
    /// The session's results recomputed (after validation captures), with their digest.
    Recomputed(Result<Box<(Results, u64)>, String>),
    /// The job ended (by itself or cancelled).
    Finished {
        kind: JobKind,
        cancelled: bool,
        /// A failure stopped it (the bench's fault, said already).
        stopped: bool,
    },
    /// The job panicked; the message says where.
    Panicked { kind: JobKind, message: String },
}

fn lock(bench: &SharedBench) -> MutexGuard<'_, Box<dyn Bench + Send>> {
    // A poisoned bench only means an earlier job panicked mid-move; the stage state is
    // still what it last reported.
    bench.lock().unwrap_or_else(|p| p.into_inner())
}

/// Run a job to its end, sending each message as it happens.
pub fn execute(job: Job, delay: Duration, send: &mut dyn FnMut(WorkerMsg)) {
    let cancelled = || job.cancel.load(Ordering::Relaxed);
    let mut stopped = false;
    let wait = || {
        if !delay.is_zero() {
            std::thread::sleep(delay);
        }
    };
    match job.work {
        Work::Points { ref bench, phase, ref items, park } => {
            measure_points(bench, phase, items, park, &wait, &cancelled, send);
        }
        Work::Moves { ref bench, phase, ref items } => {
            stopped = make_moves(bench, phase, items, &job.cancel, &wait, &cancelled, send);
        }
        Work::Identify(ref input) => {
            let key = results_key(&input.session, Some(input.method));
            let r = compute::identify(input).map(|(v, results)| Box::new((v, results, key)));
            send(WorkerMsg::Identified(r.map_err(|e| format!("{e:#}"))));
        }
        Work::Advise(ref input) => {
            send(WorkerMsg::Advised(compute::advise(input).map_err(|e| format!("{e:#}"))));
        }
        Work::Recompute(ref input) => {
            let r = compute::recompute_results(&input.session, input.method);
            let key = results_key(&input.session, Some(input.method));
            send(WorkerMsg::Recomputed(r.map(|results| Box::new((results, key))).map_err(|e| format!("{e:#}"))));
        }
    }
    send(WorkerMsg::Finished { kind: job.kind, cancelled: cancelled(), stopped });
}

/// Measure labelled points (checklist item, label), after parking at `park` (the assistant
/// pose, whose joint readings are reported) when given.
fn measure_points(
    bench: &SharedBench,
    phase: Phase,
    items: &[(usize, String)],
    park: Option<(Joints, Pose)>,
    wait: &dyn Fn(),
    cancelled: &dyn Fn() -> bool,
    send: &mut dyn FnMut(WorkerMsg),
) {
    if let Some((q, pose)) = park {
        wait();
        let mut b = lock(bench);
        let r = b.move_to(&q, &pose);
        let link = b.link();
        drop(b);
        if let Some(l) = link {
            send(WorkerMsg::Link(l));
        }
        match r {
            Ok(q) => send(WorkerMsg::AssistJoints { q }),
            Err(e) => send(WorkerMsg::Failed { phase, item: usize::MAX, error: format!("{e:#}") }),
        }
    }
    for (item, label) in items {
        if cancelled() {
            break;
        }
        wait();
        match lock(bench).measure(label) {
            Ok(point) => send(WorkerMsg::Point { phase, item: *item, point }),
            Err(e) => send(WorkerMsg::Failed { phase, item: *item, error: format!("{label}: {e:#}") }),
        }
    }
}

/// The one capture driver over the targets: each approached through its pre-position, the
/// platform read there, a reading that does not come asked for once more. True when a
/// failure stopped the run.
fn make_moves(
    bench: &SharedBench,
    phase: Phase,
    items: &[(usize, Pose, Joints, Approach)],
    cancel: &Arc<AtomicBool>,
    wait: &dyn Fn(),
    cancelled: &dyn Fn() -> bool,
    send: &mut dyn FnMut(WorkerMsg),
) -> bool {
    let mut b = lock(bench);
    let stops: Vec<(usize, Stop)> =
        items.iter().map(|(index, target, q, approach)| (*index, Stop::new(*target, *q, *approach))).collect();
    let joints: Vec<Joints> = items.iter().flat_map(|(_, _, q, a)| [a.pre_position(q), *q]).collect();
    // Quitting the workbench interrupts the move in progress and leaves the axes safe.
    b.set_cancel(cancel.clone());
    let prepared = b.begin_step().and_then(|_| b.prepare(&joints));
    if let Some(l) = b.link() {
        send(WorkerMsg::Link(l));
    }
    if let Err(e) = prepared {
        let item = items.first().map_or(usize::MAX, |i| i.0);
        send(WorkerMsg::Failed { phase, item, error: e.to_string() });
        return b.stops_on_failure() || e.stops_the_run();
    }
    let end = run_stops(
        &mut **b,
        &stops,
        &mut |_, _, _| {
            // The simulated stage's visible delay, per move.
            wait();
            Ok(())
        },
        &mut |e| send(stop_message(phase, e)),
        cancelled,
    );
    if let Some(l) = b.link() {
        send(WorkerMsg::Link(l));
    }
    // A controller's fault left the motors off: no next target.
    matches!(end, RunEnd::Stopped { .. })
}

/// The driver's event as the workbench's message.
fn stop_message(phase: Phase, e: StopEvent) -> WorkerMsg {
    match e {
        StopEvent::Captured { index, capture } => {
            let capture = *capture;
            WorkerMsg::Moved {
                phase,
                index,
                q: capture.q_read,
                points: capture.points,
                pairing: capture.evidence.map(Box::new),
                stats: capture.stats,
            }
        }
        StopEvent::Retrying { index, why } => {
            WorkerMsg::Note(format!("target {}: {why}; approaching it again", index + 1))
        }
        StopEvent::Failed { index, error } => WorkerMsg::Failed { phase, item: index, error: error.to_string() },
    }
}

/// Run a job on its own thread; its messages (and a panic, caught) go to `send`.
pub fn spawn(job: Job, delay: Duration, send: impl Fn(WorkerMsg) + Send + 'static) -> std::io::Result<()> {
    let kind = job.kind;
    std::thread::Builder::new().name(format!("prrcal-{kind:?}")).spawn(move || {
        let send = &send;
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| execute(job, delay, &mut |m| send(m))));
        if let Err(p) = r {
            let message = p
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| p.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            send(WorkerMsg::Panicked { kind, message });
        }
    })?;
    Ok(())
}
