//! `prrcal` (no arguments) and `prrcal tui [SESSION.ron]`: the step-by-step workbench.

use crate::tui::session_file::SessionFile;
use crate::tui::state::{App, RunConfig};
use crate::tui::update::resume;
use clap::Args;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// Options of the workbench.
#[derive(Debug, Args, Default)]
pub struct TuiArgs {
    /// Session file: resumed if it exists, created otherwise (default: a new
    /// `prrcal-session.ron` in the current folder, never overwriting one).
    pub session: Option<PathBuf>,
    /// Visible delay of the simulated stage per move or measurement (ms).
    #[arg(long, default_value_t = 120)]
    pub delay_ms: u64,
    /// Seed of the simulated stage (hidden errors, tracker frame, noise).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Start a new session in SESSION.ron without asking first (it must not exist)
    #[arg(long)]
    pub new: bool,
    /// A new session's bench: the Galil controller at HOST[:PORT] (step 1 shows it chosen)
    #[arg(long)]
    pub controller: Option<String>,
    /// With --controller: the tracker's export file its readings come through
    #[arg(long, requires = "controller")]
    pub tracker: Option<PathBuf>,
    /// With --controller: the tracker's emScon server, HOST[:PORT] (port 700), which prrcal
    /// points at each platform point and measures after each stop settled (the W and
    /// assistant points still come through --tracker)
    #[arg(long, requires = "controller")]
    pub emscon: Option<String>,
}

/// The first `prrcal-session[-N].ron` in `dir` that does not exist yet.
fn fresh_session_path(dir: &Path) -> PathBuf {
    (1..)
        .map(|n| dir.join(if n == 1 { "prrcal-session.ron".to_string() } else { format!("prrcal-session-{n}.ron") }))
        .find(|p| !p.exists())
        .unwrap_or_else(|| dir.join("prrcal-session.ron"))
}

pub fn run(args: &TuiArgs) -> anyhow::Result<()> {
    let session_path = match &args.session {
        Some(p) if args.new && p.exists() => {
            return Err(super::error::BadInput(format!(
                "{}: already exists; --new starts a new session only under a name not taken (without --new it is \
                 resumed)",
                p.display()
            ))
            .into());
        }
        // A named file that does not exist: a new session only when the operator says so (a
        // mistyped name must not start one silently).
        Some(p) if !args.new && !p.exists() => {
            if !crate::tui::confirm_new(p)? {
                use std::io::Write;
                // A terminal that went away takes this line with it: not eprintln!, which panics.
                let _ =
                    writeln!(std::io::stderr(), "{} does not exist; no session started, nothing written", p.display());
                return Ok(());
            }
            p.clone()
        }
        Some(p) => p.clone(),
        None => {
            // Unfinished sessions here: offer to resume one rather than start another file.
            let found = crate::tui::offer::unfinished_sessions(Path::new("."));
            if found.is_empty() {
                fresh_session_path(Path::new("."))
            } else {
                use crate::tui::ask;
                use crate::tui::offer::{Choice, ResumeOffer};
                match ask(ResumeOffer::new(found))? {
                    Choice::Resume(p) => p,
                    Choice::New => fresh_session_path(Path::new(".")),
                    Choice::Quit => return Ok(()),
                }
            }
        }
    };
    let config = RunConfig { session_path, move_delay: Duration::from_millis(args.delay_ms), seed: args.seed };
    let app = if config.session_path.exists() {
        resume(&config.session_path.clone(), config)?
    } else {
        let file = SessionFile::create(&config.session_path)?;
        let mut app = App::new(config, Box::new(file));
        if let Some(addr) = &args.controller {
            crate::tui::update::choose_galil(&mut app, addr, args.tracker.as_deref(), args.emscon.as_deref());
        }
        app
    };
    crate::tui::run(app)
}
