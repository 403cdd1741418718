//! `prrcal capture-run` (hidden): a long capture run that saves after every capture and
//! prints `saved SEQ` once each save has returned. The workload of the kill test
//! (`tests/session_kill.rs`); resumes the file when it exists.

use anyhow::{Context, Result};
use clap::Args;
use prrcal::session::{Store, soak};
use std::io::Write;
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct CaptureRunArgs {
    /// Session file (created, or resumed when it exists)
    pub session: PathBuf,
    /// Stop when the session holds this many captures
    #[arg(long, default_value_t = 1000)]
    pub until: u64,
}

pub fn run(a: &CaptureRunArgs) -> Result<()> {
    let (mut store, mut session) =
        Store::open_or_create(&a.session, soak::start).with_context(|| format!("opening {}", a.session.display()))?;
    let mut out = std::io::stdout().lock();
    while session.captures.next_seq <= a.until {
        let seq = session.captures.next_seq;
        soak::record(&mut session, seq);
        store.save(&session)?;
        writeln!(out, "saved {seq}")?;
        out.flush()?;
    }
    Ok(())
}
