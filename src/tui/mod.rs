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
#[cfg(feature = "soak")]
pub mod soak;
pub mod state;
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
    let mut audit = ScreenAudit::from_env();
    while !app.quit {
        if signalled() {
            // SIGTERM or SIGHUP (the terminal closed): `q`, and no second chance to ask.
            update::quit(app);
            if !app.quit {
                update::quit(app);
            }
            break;
        }
        terminal.draw(|f| view::render(f, app, theme)).context("drawing the screen")?;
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
    if let Some(f) = &app.fatal {
        anyhow::bail!("{f}");
    }
    if let Some(u) = &app.unsaved_at_exit {
        anyhow::bail!("{u}");
    }
    Ok(())
}

/// `PRRCAL_SCREEN_AUDIT=FILE`: after every frame that differs from the last, FILE holds what
/// each text widget was asked to show (view::audit), so that the tmux test can compare the
/// real terminal's rows with it. Off (and free) without the variable.
struct ScreenAudit {
    file: Option<std::path::PathBuf>,
    last: String,
}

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

/// Terminal events on their own thread; only key presses (Windows also sends releases).
fn spawn_events(tx: Sender<Input>) {
    std::thread::spawn(move || {
        loop {
            let input = match event::read() {
                Ok(Event::Key(k)) if k.kind == KeyEventKind::Press => Input::Key(k),
                Ok(Event::Resize(_, _)) => Input::Resize,
                Ok(_) => continue,
                Err(_) => break,
            };
            if tx.send(input).is_err() {
                break;
            }
        }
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
    ratatui::restore();
    result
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
    let mut audit = ScreenAudit::from_env();
    let mut on_signal = Some(on_signal);
    let result = loop {
        if signalled() {
            break Ok(on_signal.take().expect("taken once"));
        }
        if let Err(e) = terminal.draw(|f| draw(f, &theme)) {
            break Err(anyhow::Error::from(e).context("drawing the screen"));
        }
        audit.frame_drawn();
        match event::poll(TICK) {
            Ok(false) => continue,
            Ok(true) => {}
            Err(e) => break Err(anyhow::Error::from(e).context("reading the keyboard")),
        }
        match event::read() {
            Ok(Event::Key(k)) if k.kind == KeyEventKind::Press => {
                if let Some(c) = key(&k) {
                    break Ok(c);
                }
            }
            Ok(_) => {}
            Err(e) => break Err(anyhow::Error::from(e).context("reading the keyboard")),
        }
    };
    ratatui::restore();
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
