//! Step 1: the session's settings; starting builds the bench and the checklists.

use super::effects::save;
use super::input::form_key;
use super::plan::refresh_plan;
use crate::tui::action::Action;
use crate::tui::state::{App, BenchKind, FormEvent, PointStep, Step, Tone, WatchState, session_fields};
use prrcal::bench::galil::{Axes, LinkTimeouts, parse_address};
use prrcal::bench::{Bench, GalilBench, MoveSettings, TrackerFile};
use prrcal::export::params_file::load_params;
use prrcal::measure::labels::{ASSIST_LABELS, WORLD_LABELS};
use prrcal::model::nongeometric::Imperfections;
use prrcal::sim::{Scenario, SimStage};
use std::path::Path;
use std::sync::{Arc, Mutex};

/// The simulated stage of a session: the same truth, tracker and imperfections as
/// `prrcal simulate` with this scenario, seed and knobs.
fn simulated_stage(scenario: Scenario, seed: u64, tracker_um: f64, knobs: Imperfections) -> anyhow::Result<SimStage> {
    knobs.check()?;
    Ok(SimStage::of_scenario(scenario, seed, tracker_um)?.with_imperfections(knobs))
}

pub fn session_step(app: &mut App, action: Action) {
    if app.session.confirmed {
        if matches!(action, Action::Confirm) {
            app.say(Tone::Info, "the session has started; its settings are fixed (Tab: next step)");
        }
        return;
    }
    let event = form_key(&mut app.session.form, &action);
    app.session.read_form();
    if event == Some(FormEvent::Activated) {
        let on_start = app.session.form.fields[app.session.form.cursor].label == session_fields::START;
        if on_start {
            start_session(app);
        }
    }
}

/// Build the bench from the settings, save, and move on to the world frame. A controller
/// that does not answer keeps the session unstarted (its settings can still be corrected).
fn start_session(app: &mut App) {
    app.session.read_form();
    let applied = apply_session_settings(app);
    if applied && app.bench_kind() == BenchKind::Galil && !app.bench_link.as_ref().is_some_and(|l| l.connected) {
        app.session.confirmed = false;
        app.bench = None;
        app.watch = None;
        return;
    }
    if applied {
        save(app);
        app.step = Step::WorldFrame;
        let kind = app.bench_kind();
        // A controller's revision string stays in view as the capture starts.
        let link = app.bench_link.as_ref().map_or(String::new(), |l| format!(", {}", l.text));
        // What the tracker file holds already is not this session's captures until taken.
        let offered = if super::offered::offer_rows_in_file(app) > 0 {
            format!("; {}", super::offered::offered_words(app))
        } else {
            String::new()
        };
        app.say(Tone::Good, format!("session started on the {}{link}{offered}", kind.name()));
    }
}

/// Build the bench and checklists from the settings (no save: resuming uses it before the
/// captures are back). False, with the reason on the status line, when a setting is bad.
pub fn apply_session_settings(app: &mut App) -> bool {
    let settings = app.session.settings.clone();
    if let Some(stage) = &settings.stage_file {
        match load_params(stage) {
            Ok(p) => app.nominal = p,
            Err(e) => {
                app.say(Tone::Bad, format!("stage file: {e}"));
                return false;
            }
        }
    }
    let (rounds, watch) = (settings.rounds, settings.tracker_file.clone());
    if app.world.captured() == 0 && app.assist.captured() == 0 {
        app.world = PointStep::new(&WORLD_LABELS, rounds);
        app.assist = PointStep::new(&ASSIST_LABELS, rounds);
    }
    match app.bench_kind() {
        BenchKind::Simulated => {
            match simulated_stage(settings.scenario, app.config.seed, settings.tracker_um, settings.imperfections) {
                Ok(s) => app.bench = Some(Arc::new(Mutex::new(Box::new(s)))),
                Err(e) => {
                    app.say(Tone::Bad, format!("simulated stage: {}", prrcal::files::chain_text(&e)));
                    return false;
                }
            }
        }
        BenchKind::Manual => app.bench = None,
        BenchKind::Watched => {
            app.bench = None;
            app.watch = Some(WatchState::new(&watch));
        }
        BenchKind::Galil => {
            // The link is tested at once: the revision string, or why not, on the screen. A
            // controller that cannot be reached leaves the bench disconnected (a resumed
            // session still opens); Enter on a move step tries again.
            let mut port = match galil_port(app, &watch) {
                Ok(p) => p,
                Err(e) => {
                    app.say(Tone::Bad, format!("controller: {}", prrcal::files::chain_text(&e)));
                    return false;
                }
            };
            match port.connect() {
                Ok(_) => app.say(Tone::Good, port.link().map(|l| l.text).unwrap_or_default()),
                Err(e) => app.say(Tone::Bad, format!("controller: {e}")),
            }
            // The tracker's server is asked at once too: what it is, or why not.
            app.tracker_info = None;
            if let Some(t) = port.emscon.as_mut() {
                let addr = t.addr();
                match t.connect() {
                    Ok(info) => app.tracker_info = Some(format!("{addr}: {}", info.text())),
                    Err(e) => app.say(Tone::Bad, format!("emScon tracker: {e}")),
                }
            }
            app.bench_link = port.link();
            app.bench = Some(Arc::new(Mutex::new(Box::new(port))));
            app.watch = Some(WatchState::new(&watch));
        }
    }
    app.session.confirmed = true;
    refresh_plan(app);
    true
}

/// A new session's bench set to the Galil controller at `addr` (with its tracker file), as
/// `prrcal tui --controller ADDR --tracker FILE` asks: step 1 shows the choice, Enter starts.
pub fn choose_galil(app: &mut App, addr: &str, tracker: Option<&Path>, emscon: Option<&str>) {
    let mut s = app.session.settings.clone();
    s.bench = BenchKind::Galil;
    s.controller = addr.trim().to_string();
    if let Some(t) = tracker {
        s.tracker_file = t.to_path_buf();
    }
    if let Some(e) = emscon {
        let e = e.trim();
        s.emscon = e.strip_prefix("emscon:").unwrap_or(e).to_string();
    }
    app.session.show(s);
}

/// The Galil controller of the session's settings, connected.
fn galil_port(app: &App, tracker: &Path) -> anyhow::Result<GalilBench> {
    let s = &app.session.settings;
    let addr = parse_address(&s.controller)?;
    let axes = Axes::parse(&s.axes)
        .ok_or_else(|| anyhow::anyhow!("axes `{}`: expected three distinct letters among A-H", s.axes))?;
    let settings = MoveSettings { counts_per_mm: s.controller_counts_per_mm(), ..MoveSettings::default() };
    let bench = GalilBench::new(addr, axes, settings, LinkTimeouts::default(), Some(TrackerFile::new(tracker)));
    if s.emscon.is_empty() {
        return Ok(bench);
    }
    let at = prrcal::bench::emscon::parse_tracker_address(&format!("emscon:{}", s.emscon))
        .expect("an emscon: address")
        .map_err(|e| anyhow::anyhow!("emScon tracker {e}"))?;
    Ok(bench.with_emscon(prrcal::bench::emscon::EmsconTracker::new(at, Default::default())))
}

/// Captures need a started session: false, with a warning, before step 1 is done.
pub fn ensure_session_started(app: &mut App) -> bool {
    if !app.session.confirmed {
        app.say(Tone::Warn, "start the session first (step 1)");
        return false;
    }
    true
}
