//! Steps 2 and 3: the labelled-point checklists (world frame, assistant points): capture by
//! the simulated stage, by hand or from the watched file, and undo.

use super::capture::{no_run_going, pause, start_capture, stop, withdraw};
use super::effects::{push_job, save};
use super::input::{manual_entry, move_cursor};
use super::session::ensure_session_started;
use super::{assist, world};
use crate::tui::action::Action;
use crate::tui::state::{App, BenchKind, FormEvent, JobKind, Phase, Stamp, Tone, Work};
use prrcal::measure::TrackerPoint;
use prrcal::session::Timestamp;

pub fn point_step(app: &mut App, action: Action) {
    let phase = Phase::of_step(app.step);
    let manual = app.bench_kind() == BenchKind::Manual;
    // The assistant points are located in the world frame: without it they would give
    // numbers and advice about the wrong thing.
    if phase == Phase::Assist
        && action == Action::Confirm
        && app.world_frame.is_none()
        && (app.world.captured() > 0 || app.assist.captured() == 0)
    {
        let why = if app.session.confirmed {
            "measure the world frame first (step 2): the assistant points are located in it"
        } else {
            "start the session first (step 1)"
        };
        return app.say(Tone::Warn, why);
    }
    match action {
        Action::Up | Action::Down if !app.point_step_mut(phase).manual.is_editing() => {
            let s = app.point_step_mut(phase);
            s.cursor = move_cursor(s.cursor, s.items.len(), &action);
        }
        Action::Confirm | Action::Input(_) | Action::DeleteChar | Action::Cancel if manual => {
            if !ensure_session_started(app) {
                return;
            }
            manual_point(app, phase, action);
        }
        Action::Confirm => start_capture(
            app,
            |app| start_points(app, phase),
            |app| {
                let file = app.watch.as_ref().map(|w| w.path().display().to_string()).unwrap_or_default();
                format!("waiting for new rows in {file}")
            },
        ),
        Action::Pause => pause(app, |app| start_points(app, phase)),
        Action::Cancel => stop(app),
        Action::Undo => undo_point(app, phase),
        _ => {}
    }
}

/// Withdraw the last capture of the step.
fn undo_point(app: &mut App, phase: Phase) {
    if !no_run_going(app, "undoing") {
        return;
    }
    let s = app.point_step_mut(phase);
    let Some(i) = s.order.pop() else { return };
    let item = &mut s.items[i];
    let (label, round) = (item.label.clone(), item.round);
    let stamp = std::mem::take(&mut item.stamp);
    item.point = None;
    s.cursor = i;
    withdraw(app, stamp, |app| refresh_points(app, phase));
    app.say(Tone::Info, format!("withdrew {label} (round {round})"));
}

fn start_points(app: &mut App, phase: Phase) {
    let Some(bench) = app.bench.clone() else { return };
    // A controller moves the stage to the assistant pose and reads its joints; the points
    // themselves come from the tracker file (the watched rows).
    let tracker_brings_points = app.bench_kind() == BenchKind::Galil;
    let s = app.point_step_mut(phase);
    let items: Vec<(usize, String)> = if tracker_brings_points {
        Vec::new()
    } else {
        s.outstanding().into_iter().map(|i| (i, s.items[i].label.clone())).collect()
    };
    let park = if phase == Phase::Assist { assist::park_pose(app) } else { None };
    if items.is_empty() && park.is_none() {
        return app.say(Tone::Info, "every point of this step is captured (u: undo the last)");
    }
    let total = items.len().max(1);
    push_job(app, JobKind::capturing(phase), total, Work::Points { bench, phase, items, park });
}

fn manual_point(app: &mut App, phase: Phase, action: Action) {
    let s = app.point_step_mut(phase);
    let Some(target) = s.next_to_capture() else {
        return app.say(Tone::Info, "every point of this step is captured");
    };
    s.cursor = target;
    let (event, values) = manual_entry(&mut s.manual, &action);
    if let Some(v) = values {
        let label = s.items[target].label.clone();
        record_point(app, phase, target, TrackerPoint { label, x_mm: v[0], y_mm: v[1], z_mm: v[2] });
    }
    // Enter on a fresh form starts typing x at once.
    let s = app.point_step_mut(phase);
    if action == Action::Confirm && event == Some(FormEvent::Unchanged) && s.manual.editing.as_deref() == Some("0") {
        s.manual.editing = Some(String::new());
    }
}

/// A point arrived for checklist item `item` (ignored if it has one already).
pub fn record_point(app: &mut App, phase: Phase, item: usize, point: TrackerPoint) {
    let s = app.point_step_mut(phase);
    if item >= s.items.len() || s.items[item].point.is_some() {
        return;
    }
    let round = s.items[item].round as u32;
    let at = Some(Timestamp::now());
    let seq = app.record.record_assist_point(round, point.clone(), at);
    let s = app.point_step_mut(phase);
    s.items[item].stamp = Stamp { seq, at };
    s.items[item].point = Some(point);
    s.order.push(item);
    s.cursor = s.outstanding().first().copied().unwrap_or(item);
    refresh_points(app, phase);
    save(app);
}

/// Recompute what the point steps show (and the frame and template they give).
pub fn refresh_points(app: &mut App, phase: Phase) {
    world::refresh_world(app);
    if phase == Phase::Assist || app.assist.captured() > 0 {
        assist::refresh_assist(app);
    }
}
