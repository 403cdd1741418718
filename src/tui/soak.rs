//! The workload of the TUI kill soak (`prrcal tui-run`, hidden; `tests/session_kill.rs`):
//! the workbench's own state machine (`update`, the simulated stage, the session file,
//! every save the TUI makes), without a terminal. Each save that returns is acknowledged on
//! stdout as `saved COUNT DIGEST`: the live captures in the file and a digest of them in
//! sequence order. A kill at any moment must leave a file that loads and holds every
//! acknowledged capture unchanged (the first COUNT captures by sequence number, same digest).

use super::action::Action;
use super::run_jobs_inline;
use super::session_file::SessionFile;
use super::state::{App, RunConfig, Step, Store};
use super::update::{resume, update};
use prrcal::session::Session;
use prrcal::session::soak::captures_digest;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// The session file, acknowledging each save that returned.
struct Acking(Box<dyn Store>);

impl Store for Acking {
    fn save(&mut self, s: &Session) -> anyhow::Result<()> {
        self.0.save(s)?;
        let caps = s.all_captures();
        let mut out = std::io::stdout().lock();
        writeln!(out, "saved {} {:016x}", caps.len(), captures_digest(&caps))?;
        out.flush()?;
        Ok(())
    }

    fn path(&self) -> Option<PathBuf> {
        self.0.path()
    }
}

/// Run a whole simulated calibration into `path` (resuming it when it exists), step by
/// step as an operator would press Enter; returns when every step is done.
pub fn run(path: &Path, seed: u64) -> anyhow::Result<()> {
    let config = RunConfig { session_path: path.to_path_buf(), move_delay: Duration::ZERO, seed };
    let mut app = if path.exists() {
        resume(path, config)?
    } else {
        let file = SessionFile::create(path)?;
        App::new(config, Box::new(file))
    };
    let file = std::mem::replace(&mut app.store, Box::new(super::state::MemoryStore::default()));
    app.store = Box::new(Acking(file));
    run_jobs_inline(&mut app);
    let mut act = |a: Action| {
        update(&mut app, a);
        run_jobs_inline(&mut app);
    };
    act(Action::GoTo(Step::Session));
    act(Action::Confirm);
    for step in [Step::WorldFrame, Step::Assist, Step::Moves, Step::Identify, Step::Validate] {
        act(Action::GoTo(step));
        act(Action::Confirm);
    }
    if let Some(f) = &app.save_failure {
        anyhow::bail!("save failed: {}", f.error);
    }
    Ok(())
}
