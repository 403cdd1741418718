//! `prrcal soak kill|fuzz` (hidden): the long runs that show nothing is lost, nothing read
//! wrong, nothing changed on open. Only in a build with the `soak` feature; run them from a
//! release build (`cargo run --release --features test-support -- soak kill`); each stops by itself after
//! its count and exits 1 when anything that must not happen happened. The test suite runs
//! short ones.
//!
//! - `soak kill [--kills 1000] [--max-ms 1500]`: whole simulated calibrations through the
//!   workbench's state machine (`prrcal tui-run`, a child process), SIGKILLed at random
//!   moments; after each kill the file must load, hold every acknowledged capture unchanged,
//!   pass `replay --check`, and be left byte for byte as it was by the workbench opening and
//!   quitting it. The next run resumes it.
//! - `soak fuzz [--inputs 1000000]`: `prrcal::fuzz` over every reader; each session that loads
//!   is also opened in the workbench (every `--open-every`-th) and quit, and must be unchanged.

use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use prrcal::session::derive::recompute;
use prrcal::session::replay::compare;
use prrcal::session::soak::captures_digest;
use prrcal::session::{Results, Store};
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

#[derive(Debug, Args)]
pub struct SoakArgs {
    #[command(subcommand)]
    pub what: Soak,
}

#[derive(Debug, Subcommand)]
pub enum Soak {
    /// SIGKILL the workbench's state machine at random moments
    Kill {
        /// SIGKILLs to deliver
        #[arg(long, default_value_t = 1000)]
        kills: usize,
        /// Longest wait after a start before the kill (ms)
        #[arg(long, default_value_t = 1500)]
        max_ms: u64,
        #[arg(long, default_value_t = 20_261_217)]
        seed: u64,
        /// Folder for the sessions (default: a temporary one, removed after)
        #[arg(long)]
        dir: Option<PathBuf>,
    },
    /// Every reader on mutated and random inputs
    Fuzz {
        #[arg(long, default_value_t = 1_000_000)]
        inputs: u64,
        #[arg(long, default_value_t = 0x9e37_79b9_7f4a_7c15)]
        seed: u64,
        /// Open every N-th session that loads in the workbench (0: none)
        #[arg(long, default_value_t = 20)]
        open_every: u64,
    },
}

pub fn run(a: &SoakArgs) -> Result<()> {
    match &a.what {
        Soak::Kill { kills, max_ms, seed, dir } => kill(*kills, *max_ms, *seed, dir.as_deref()),
        Soak::Fuzz { inputs, seed, open_every } => fuzz(*inputs, *seed, *open_every),
    }
}

/// What `replay --check` says of a file: `None` when it passes.
pub fn replay_check(path: &Path) -> Option<String> {
    let s = match prrcal::session::read_session(path) {
        Ok(s) => s,
        Err(e) => return Some(format!("does not load: {e}")),
    };
    if s.results.pending {
        let d = compare(&s.results, &Results::pending());
        return (!d.is_empty()).then(|| format!("pending, but stores {}", d[0]));
    }
    match recompute(&s, None) {
        Ok(r) => compare(&s.results, &r.results).first().map(|d| d.to_string()),
        Err(e) => Some(format!("does not replay: {e}")),
    }
}

/// Open the session file in the workbench and quit at once: `None` when the file is left
/// byte for byte as it was (and no backup appeared), else what changed.
pub fn open_and_quit_changes(path: &Path) -> Option<String> {
    use crate::tui::action::Action;
    use crate::tui::state::RunConfig;
    let before = std::fs::read(path).ok()?;
    let bak = PathBuf::from(format!("{}.bak", path.display()));
    let bak_before = std::fs::read(&bak).ok();
    let config = RunConfig { session_path: path.to_path_buf(), move_delay: Duration::ZERO, seed: 1 };
    // A file the workbench refuses (a plan it would refuse) must be left as it was too.
    if let Ok(mut app) = crate::tui::update::resume(path, config) {
        crate::tui::run_jobs_inline(&mut app);
        crate::tui::update::update(&mut app, Action::Quit);
        crate::tui::run_jobs_inline(&mut app);
        if !app.quit {
            return Some("q did not quit".into());
        }
    }
    let after = std::fs::read(path).ok();
    if after.as_deref() != Some(&before[..]) {
        return Some("the session file changed".into());
    }
    (std::fs::read(&bak).ok() != bak_before).then(|| "a backup was written".into())
}

fn fuzz(inputs: u64, seed: u64, open_every: u64) -> Result<()> {
    let dir = tempfile::tempdir().context("a temporary folder for the sessions opened")?;
    let (mut sessions, mut opened, mut changed) = (0u64, 0u64, Vec::new());
    let t0 = std::time::Instant::now();
    let counts = prrcal::fuzz::run(inputs, seed, |_, bytes| {
        sessions += 1;
        if open_every == 0 || sessions % open_every != 0 {
            return;
        }
        opened += 1;
        let path = dir.path().join(format!("f{opened}.ron"));
        if std::fs::write(&path, bytes).is_ok() {
            if let Some(why) = open_and_quit_changes(&path) {
                changed.push(format!("{}: {why}", path.display()));
            }
            let _ = std::fs::remove_file(&path);
        }
    });
    print!("{counts}");
    println!(
        "{sessions} sessions loaded, {opened} opened in the workbench and quit: {} changed on open ({:.0} s)",
        changed.len(),
        t0.elapsed().as_secs_f64()
    );
    for c in changed.iter().take(5) {
        println!("  {c}");
    }
    if !counts.clean() || !changed.is_empty() {
        anyhow::bail!(
            "soak fuzz: {} panics, {} refusals without a position, {} naming no file, {} files changed on open",
            counts.panics,
            counts.unpositioned,
            counts.unnamed,
            changed.len()
        );
    }
    Ok(())
}

/// What the kill soak found over its kills.
#[derive(Default)]
struct KillTally {
    kills: usize,
    during_save: usize,
    finished: usize,
    total_acked: usize,
    verified: usize,
    checked: usize,
    lost: Vec<String>,
    replay_failed: Vec<String>,
    changed_on_open: Vec<String>,
}

/// The session being captured: its file and what the workbench acknowledged saving.
struct Acked {
    path: PathBuf,
    count: usize,
    digest: u64,
}

fn kill(kills: usize, max_ms: u64, seed: u64, dir: Option<&Path>) -> Result<()> {
    let tmp = tempfile::tempdir().context("a temporary folder for the sessions")?;
    let dir = dir.unwrap_or(tmp.path());
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let bin = std::env::current_exe().context("finding this prrcal")?;
    let mut rng = prrcal::rng::seeded(seed);
    let mut session_no = 0;
    let mut acked = Acked { path: dir.join("s0.ron"), count: 0, digest: captures_digest(&[]) };
    let mut t = KillTally::default();
    let t0 = std::time::Instant::now();
    while t.kills < kills {
        let wait_ms = prrcal::rng::uniform(&mut rng, 0.0, max_ms as f64);
        let (ended, acks) = run_then_kill(&bin, &acked.path, Duration::from_micros((wait_ms * 1000.0) as u64))?;
        t.kills += usize::from(!ended);
        if let Some(&(n, d)) = acks.last() {
            if n < acked.count {
                t.lost.push(format!("after kill {}: {} acknowledged, then {n}", t.kills, acked.count));
            }
            t.total_acked += n.saturating_sub(acked.count);
            (acked.count, acked.digest) = (n, d);
        }
        // A file not there yet: the same session is run again (its captures are not in one).
        if !check_after_kill(&mut t, dir, &acked, ended, !acks.is_empty())? {
            continue;
        }
        if ended {
            t.finished += 1;
            session_no += 1;
            acked = Acked { path: dir.join(format!("s{session_no}.ron")), count: 0, digest: captures_digest(&[]) };
        }
    }
    let lost = (t.lost.len(), t.replay_failed.len(), t.changed_on_open.len());
    println!(
        "kill soak: {} SIGKILLs ({} during a save), {} calibrations finished, {} captures acknowledged, {} \
         acknowledged captures verified on disk; after each kill, {} files checked: {} lost or changed captures, {} \
         failing replay --check, {} changed by opening and quitting ({:.0} s)",
        t.kills,
        t.during_save,
        t.finished,
        t.total_acked,
        t.verified,
        t.checked,
        lost.0,
        lost.1,
        lost.2,
        t0.elapsed().as_secs_f64()
    );
    for l in t.lost.iter().chain(&t.replay_failed).chain(&t.changed_on_open).take(10) {
        println!("  {l}");
    }
    if lost != (0, 0, 0) || t.total_acked == 0 {
        anyhow::bail!(
            "soak kill: {} lost, {} failing replay --check, {} changed on open, {} acknowledged",
            lost.0,
            lost.1,
            lost.2,
            t.total_acked
        );
    }
    Ok(())
}

/// Run the workbench's scripted calibration on `path` and SIGKILL it after `wait` unless it
/// ended by itself first: whether it ended, and the saves it acknowledged (captures held,
/// their digest).
fn run_then_kill(bin: &Path, path: &Path, wait: Duration) -> Result<(bool, Vec<(usize, u64)>)> {
    let mut child = Command::new(bin)
        .arg("tui-run")
        .arg(path)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .context("starting prrcal tui-run")?;
    let out = child.stdout.take().context("its output")?;
    let reader = std::thread::spawn(move || {
        BufReader::new(out)
            .lines()
            .map_while(Result::ok)
            .filter_map(|l| {
                let mut w = l.strip_prefix("saved ")?.split(' ');
                Some((w.next()?.parse::<usize>().ok()?, u64::from_str_radix(w.next()?, 16).ok()?))
            })
            .collect::<Vec<(usize, u64)>>()
    });
    std::thread::sleep(wait);
    let ended = child.try_wait()?;
    if ended.is_none() {
        child.kill()?; // SIGKILL on Unix
    }
    let status = child.wait()?;
    let acks = reader.join().map_err(|_| anyhow::anyhow!("the output reader panicked"))?;
    if ended.is_some() && !status.success() {
        let mut err = String::new();
        std::io::Read::read_to_string(&mut child.stderr.take().context("its errors")?, &mut err)?;
        anyhow::bail!("tui-run ended by itself with {status}: {err}");
    }
    Ok((ended.is_some(), acks))
}

/// After a kill: the file holds every acknowledged capture unchanged, replays as stored,
/// and is not changed by opening and quitting it. False when there is no file yet.
fn check_after_kill(t: &mut KillTally, dir: &Path, acked: &Acked, ended: bool, any_acks: bool) -> Result<bool> {
    let (path, done) = (&acked.path, t.kills);
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp_prefix = format!(".{name}.tmp-");
    let mid_save = std::fs::read_dir(dir)?.flatten().any(|e| e.file_name().to_string_lossy().starts_with(&tmp_prefix));
    t.during_save += usize::from(mid_save && !ended);
    if !path.exists() {
        if any_acks {
            t.lost.push(format!("after kill {done}: the file is gone after an acknowledged save"));
        }
        return Ok(false);
    }
    match Store::open(path) {
        Err(e) => t.lost.push(format!("after kill {done}: the file does not load: {e}")),
        Ok((_, session)) => {
            let held = session.all_captures();
            if held.len() < acked.count || captures_digest(&held[..acked.count]) != acked.digest {
                t.lost.push(format!(
                    "after kill {done}: {} held, {} acknowledged, or one changed",
                    held.len(),
                    acked.count
                ));
            }
            t.verified += acked.count.min(held.len());
        }
    }
    t.checked += 1;
    if let Some(why) = replay_check(path) {
        t.replay_failed.push(format!("after kill {done} ({}): {why}", path.display()));
    }
    if let Some(why) = open_and_quit_changes(path) {
        t.changed_on_open.push(format!("after kill {done} ({}): {why}", path.display()));
    }
    Ok(true)
}
