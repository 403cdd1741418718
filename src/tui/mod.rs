//! The step-by-step workbench (ratatui + crossterm). Elm-style: `App` is plain state,
//! `update(&mut App, Action)` the only place it changes, `view::render` draws it. Work that
//! takes time runs in `worker` threads and reports by messages.
//!
//! This is the only module that touches the terminal.

pub mod action;
pub mod compute;
pub mod keys;
pub mod offer;
pub mod session_file;
#[cfg(feature = "test-support")]
pub mod soak;
pub mod state;
pub mod tty;
pub mod update;
pub mod view;
pub mod watch;
pub mod worker;

#[cfg(test)]
mod tests;

use action::Action;
use anyhow::Context;
use crossterm::event::{self, Event, KeyEventKind};
use ratatui::Terminal;
use ratatui::backend::Backend;
use state::App;
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender};
use std::time::{Duration, Instant};
use view::Theme;

/// How often the clock ticks (spinner, watched file).
pub const TICK: Duration = Duration::from_millis(100);

/// What reaches the run loop.
#[derive(Debug)]
pub enum Input {
    /// A key press (dispatched through the key table in the loop: it depends on the mode).
    Key(event::KeyEvent),
    /// The terminal changed size: redraw.
    Resize,
    /// An action from elsewhere (a worker).
    Action(Action),
}

/// Start every job `update` asked for.
pub fn start_jobs(app: &mut App, tx: &Sender<Input>) -> anyhow::Result<()> {
    for job in std::mem::take(&mut app.pending) {
        let tx = tx.clone();
        worker::spawn(job, app.config.move_delay, move |m| {
            // The loop may be gone (quitting): nothing left to tell.
            let _ = tx.send(Input::Action(Action::Worker(m)));
        })
        .context("starting a worker thread")?;
    }
    Ok(())
}

/// The run loop, generic over the backend: draws, waits for input or a tick, updates.
/// Resize bursts and worker floods are drained before the next draw, so it draws once per batch.
pub fn run_loop<B: Backend>(
    terminal: &mut Terminal<B>,
    app: &mut App,
    theme: &Theme,
    rx: &Receiver<Input>,
    tx: &Sender<Input>,
) -> anyhow::Result<()>
where
    B::Error: Send + Sync + 'static,
{
    let mut next_tick = Instant::now() + TICK;
    #[cfg(feature = "test-support")]
    let mut audit = ScreenAudit::from_env();
    while !app.quit {
        if signalled() || terminal_gone() {
            // SIGTERM or SIGHUP, or the terminal gone without one: `q`, and no second chance
            // to ask.
            quit_now(app);
            break;
        }
        if let Err(e) = terminal.draw(|f| view::render(f, app, theme)) {
            if TTY.get().is_some_and(Option::is_some) {
                // The real terminal cannot be drawn on: it has gone (EIO). End as on SIGHUP.
                GONE.store(true, std::sync::atomic::Ordering::Relaxed);
                quit_now(app);
                break;
            }
            return Err(anyhow::Error::from(e).context("drawing the screen"));
        }
        #[cfg(feature = "test-support")]
        audit.frame_drawn();
        let wait = next_tick.saturating_duration_since(Instant::now());
        let mut batch = Vec::new();
        match rx.recv_timeout(wait) {
            Ok(i) => batch.push(i),
            Err(RecvTimeoutError::Timeout) => {}
            Err(RecvTimeoutError::Disconnected) => break,
        }
        batch.extend(rx.try_iter());
        for input in batch {
            match input {
                Input::Key(k) => {
                    // Behind "terminal too small" keys do nothing but quit.
                    let small = terminal
                        .size()
                        .map(|s| s.width < view::MIN_WIDTH || s.height < view::MIN_HEIGHT)
                        .unwrap_or(false);
                    if let Some(a) = keys::dispatch(app.mode(), &k).and_then(|a| keys::gate(small, a)) {
                        update::update(app, a);
                    }
                }
                Input::Resize => terminal.autoresize().context("resizing")?,
                Input::Action(a) => update::update(app, a),
            }
        }
        if Instant::now() >= next_tick {
            next_tick = Instant::now() + TICK;
            update::update(app, Action::Tick);
            let nominal = app.nominal;
            if let Some(w) = app.watch.as_mut() {
                match watch::poll(w, &nominal) {
                    Ok(points) if points.is_empty() => {}
                    Ok(points) => update::update(app, Action::Watched(points)),
                    Err(e) => update::update(app, Action::WatchError(e)),
                }
            }
        }
        start_jobs(app, tx)?;
    }
    leave_bench_safe(app);
    if let Some(f) = &app.fatal {
        anyhow::bail!("{f}");
    }
    if let Some(u) = &app.unsaved_at_exit {
        anyhow::bail!("{u}");
    }
    Ok(())
}

/// Quitting while the stage moves: the run was cancelled (its move interrupted, the axes
/// stopped and their motors turned off by the bench); wait for the worker to let go of the
/// bench (bounded) and make sure of it.
fn leave_bench_safe(app: &App) {
    let (Some(_), Some(bench)) = (&app.running, &app.bench) else { return };
    let until = Instant::now() + Duration::from_secs(15);
    while Instant::now() < until {
        match bench.try_lock() {
            Ok(mut b) => {
                b.make_safe();
                return;
            }
            // A worker that panicked mid-move: the stage is still what it last reported.
            Err(std::sync::TryLockError::Poisoned(p)) => {
                p.into_inner().make_safe();
                return;
            }
            Err(std::sync::TryLockError::WouldBlock) => std::thread::sleep(Duration::from_millis(20)),
        }
    }
}

/// `q` without a second chance to ask (a signal, the terminal gone).
fn quit_now(app: &mut App) {
    update::quit(app);
    if !app.quit {
        update::quit(app);
    }
}

/// `PRRCAL_SCREEN_AUDIT=FILE`: after every frame that differs from the last, FILE holds what
/// each text widget was asked to show (view::audit), so that the tmux test can compare the
/// real terminal's rows with it. Off (and free) without the variable; test scaffolding, so
/// not in the release build (feature `test-support`).
#[cfg(feature = "test-support")]
struct ScreenAudit {
    file: Option<std::path::PathBuf>,
    last: String,
}

#[cfg(feature = "test-support")]
impl ScreenAudit {
    fn from_env() -> ScreenAudit {
        let file = std::env::var_os("PRRCAL_SCREEN_AUDIT").map(std::path::PathBuf::from);
        if file.is_some() {
            view::audit::start();
        }
        ScreenAudit { file, last: String::new() }
    }

    fn frame_drawn(&mut self) {
        let Some(file) = &self.file else { return };
        let text = view::audit::encode(&view::audit::take());
        if text != self.last {
            // Best effort, atomically (a reader never sees half a frame): a test aid.
            let _ = prrcal::files::write_atomic(file, text.as_bytes());
            self.last = text;
        }
    }
}

/// Set by SIGTERM and SIGHUP (see [`catch_signals`]).
static SIGNALLED: std::sync::OnceLock<std::sync::Arc<std::sync::atomic::AtomicBool>> = std::sync::OnceLock::new();

/// SIGTERM (a `kill`, a shutdown) and SIGHUP (the terminal window closed) end the workbench
/// as `q` does: the session saved, the terminal restored. Their default action would end the
/// process at once, with the terminal raw and on the alternate screen.
fn catch_signals() {
    #[cfg(unix)]
    {
        let flag = SIGNALLED.get_or_init(Default::default).clone();
        for sig in [signal_hook::consts::SIGTERM, signal_hook::consts::SIGHUP] {
            let _ = signal_hook::flag::register(sig, flag.clone());
        }
    }
}

fn signalled() -> bool {
    SIGNALLED.get().is_some_and(|f| f.load(std::sync::atomic::Ordering::Relaxed))
}

/// The real terminal, once a screen has been set up on it.
static TTY: std::sync::OnceLock<Option<tty::Tty>> = std::sync::OnceLock::new();
/// Set once the terminal is seen gone (hung up, closed, not drawable).
static GONE: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);
/// Where terminal events go: the screen showing now.
static SINK: std::sync::Mutex<Option<Sender<Input>>> = std::sync::Mutex::new(None);

/// The terminal has gone away (each screen's loop asks on every tick): seen by the event
/// thread, by a failed draw, or by asking the tty now.
pub fn terminal_gone() -> bool {
    use std::sync::atomic::Ordering::Relaxed;
    if GONE.load(Relaxed) {
        return true;
    }
    let gone = TTY.get().and_then(Option::as_ref).is_some_and(|t| t.wait(Duration::ZERO) == tty::TtyState::Gone);
    if gone {
        GONE.store(true, Relaxed);
    }
    gone
}

fn send(input: Input) -> bool {
    let sink = SINK.lock().unwrap_or_else(|p| p.into_inner());
    sink.as_ref().is_some_and(|tx| tx.send(input).is_ok())
}

/// Terminal events to `tx` (the screen showing now), from one thread for the whole process
/// (a second reader would steal the next screen's keys); only key presses (Windows also sends
/// releases). crossterm is asked only when the tty has bytes: a tty that hung up ends the
/// thread, and `terminal_gone` says so; an error reading it is the same.
fn spawn_events(tx: Sender<Input>) {
    *SINK.lock().unwrap_or_else(|p| p.into_inner()) = Some(tx);
    static STARTED: std::sync::Once = std::sync::Once::new();
    STARTED.call_once(|| {
        let _ = TTY.set(tty::Tty::open());
        std::thread::spawn(|| {
            let gone = || GONE.store(true, std::sync::atomic::Ordering::Relaxed);
            loop {
                if let Some(t) = TTY.get().and_then(Option::as_ref)
                    && t.wait(TICK) == tty::TtyState::Gone
                {
                    return gone();
                }
                // Every event there is (crossterm parses all it read at once; a resize comes
                // through its own signal pipe, with no byte on the tty).
                loop {
                    let wait = if TTY.get().is_some_and(Option::is_some) { Duration::ZERO } else { TICK };
                    match event::poll(wait) {
                        Ok(false) => break,
                        Ok(true) => {}
                        Err(_) => return gone(),
                    }
                    let input = match event::read() {
                        Ok(Event::Key(k)) if k.kind == KeyEventKind::Press => Input::Key(k),
                        Ok(Event::Resize(_, _)) => Input::Resize,
                        Ok(_) => continue,
                        Err(_) => return gone(),
                    };
                    // No screen listening (between two): the key is dropped.
                    let _ = send(input);
                }
            }
        });
    });
}

/// Run the workbench on the real terminal. The terminal is restored on quit, on every error
/// and on a panic (ratatui's hook, installed by `try_init`, restores before the default hook
/// prints; a panic in a worker thread is caught there and ends the run with an error).
pub fn run(mut app: App) -> anyhow::Result<()> {
    // Identification may use rayon; a panic in a spawned rayon job would otherwise abort
    // with the terminal still raw.
    let _ = rayon::ThreadPoolBuilder::new()
        .panic_handler(|_| {
            ratatui::restore();
        })
        .build_global();
    let theme = Theme::from_env();
    catch_signals();
    let mut terminal = ratatui::try_init().context("setting up the terminal")?;
    let (tx, rx) = mpsc::channel();
    spawn_events(tx.clone());
    let result = run_loop(&mut terminal, &mut app, &theme, &rx, &tx);
    leave(terminal);
    result
}

/// Restore the terminal. One that has gone away cannot be written to, and ratatui reports
/// that with `eprintln!` (in `restore` and in the terminal's drop), which panics when stderr
/// is that terminal: then the restore is tried quietly and the terminal value forgotten.
fn leave<B: Backend>(terminal: Terminal<B>) {
    if terminal_gone() {
        std::mem::forget(terminal);
        let _ = ratatui::try_restore();
    } else {
        drop(terminal);
        ratatui::restore();
    }
}

/// A small screen before the workbench: drawn by `draw`, key presses to `key` until it
/// chooses; SIGTERM or SIGHUP choose `on_signal`. The terminal is restored before returning.
fn small_screen<T>(
    draw: impl Fn(&mut ratatui::Frame, &Theme),
    mut key: impl FnMut(&event::KeyEvent) -> Option<T>,
    on_signal: T,
) -> anyhow::Result<T> {
    let theme = Theme::from_env();
    catch_signals();
    let mut terminal = ratatui::try_init().context("setting up the terminal")?;
    #[cfg(feature = "test-support")]
    let mut audit = ScreenAudit::from_env();
    let (tx, rx) = mpsc::channel();
    spawn_events(tx);
    let mut on_signal = Some(on_signal);
    let result = loop {
        // A signal, or the terminal gone (its keys will never come): as `q`.
        if signalled() || terminal_gone() {
            break Ok(on_signal.take().expect("taken once"));
        }
        if let Err(e) = terminal.draw(|f| draw(f, &theme)) {
            if TTY.get().is_some_and(Option::is_some) {
                GONE.store(true, std::sync::atomic::Ordering::Relaxed);
                break Ok(on_signal.take().expect("taken once"));
            }
            break Err(anyhow::Error::from(e).context("drawing the screen"));
        }
        #[cfg(feature = "test-support")]
        audit.frame_drawn();
        match rx.recv_timeout(TICK) {
            Ok(Input::Key(k)) => {
                if let Some(c) = key(&k) {
                    break Ok(c);
                }
            }
            Ok(_) | Err(RecvTimeoutError::Timeout) => {}
            Err(RecvTimeoutError::Disconnected) => break Ok(on_signal.take().expect("taken once")),
        }
    };
    *SINK.lock().unwrap_or_else(|p| p.into_inner()) = None;
    leave(terminal);
    result
}

/// Offer the unfinished sessions on the terminal (restored before returning).
pub fn ask(offer: offer::ResumeOffer) -> anyhow::Result<offer::Choice> {
    use keys::{Mode, dispatch};
    let offer = std::cell::RefCell::new(offer);
    small_screen(
        |f, theme| view::offer(f, &offer.borrow(), theme),
        |k| dispatch(Mode::Normal(state::Step::Session), k).and_then(|a| offer.borrow_mut().key(&a)),
        offer::Choice::Quit,
    )
}

/// A session file named on the command line that does not exist: ask before creating it
/// (a mistyped name must not start a new session silently). Enter or `y` creates it; `q`,
/// Esc or `n` quits with nothing written.
pub fn confirm_new(path: &std::path::Path) -> anyhow::Result<bool> {
    use crossterm::event::{KeyCode, KeyModifiers};
    small_screen(
        |f, theme| view::confirm_new(f, path, theme),
        |k| match k.code {
            KeyCode::Enter | KeyCode::Char('y' | 'Y') => Some(true),
            KeyCode::Char('c') if k.modifiers.contains(KeyModifiers::CONTROL) => Some(false),
            KeyCode::Esc | KeyCode::Char('q' | 'n' | 'N') => Some(false),
            _ => None,
        },
        false,
    )
}

/// Run every pending job on this thread, feeding its messages to `update`, until none is
/// left (tests and headless drivers: the same work, no threads, no delay).
pub fn run_jobs_inline(app: &mut App) {
    while !app.pending.is_empty() {
        for job in std::mem::take(&mut app.pending) {
            let mut msgs = Vec::new();
            worker::execute(job, Duration::ZERO, &mut |m| msgs.push(m));
            for m in msgs {
                update::update(app, Action::Worker(m));
            }
        }
    }
}
