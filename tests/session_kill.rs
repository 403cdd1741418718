//! Nothing acknowledged is ever lost: the real binary runs a long capture run that saves
//! after every capture and prints `saved SEQ` once each save has returned; we SIGKILL it at
//! random moments, many times, and after each kill the file on disk must load and hold
//! every acknowledged capture, exactly. Each run resumes the file the previous one left.

use prrcal::session::{Store, read_session, soak};
use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::time::Duration;

const KILLS: usize = 40;

#[test]
fn sigkill_at_random_moments_never_loses_an_acknowledged_capture() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.ron");
    let mut rng = prrcal::rng::seeded(20_261_214);
    let (mut acked, mut killed_mid_run, mut verified) = (0u64, 0usize, 0usize);
    for kill in 0..KILLS {
        let mut child = Command::new(env!("CARGO_BIN_EXE_prrcal"))
            .args(["capture-run", path.to_str().unwrap(), "--until", "1000000"])
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let out = child.stdout.take().unwrap();
        let reader = std::thread::spawn(move || {
            BufReader::new(out)
                .lines()
                .map_while(Result::ok)
                .map(|l| l.strip_prefix("saved ").and_then(|n| n.parse::<u64>().ok()).expect("an ack line"))
                .collect::<Vec<u64>>()
        });
        // From before the first save of a run to well into it.
        let wait_ms = prrcal::rng::uniform(&mut rng, 0.0, 120.0);
        std::thread::sleep(Duration::from_micros((wait_ms * 1000.0) as u64));
        if child.try_wait().unwrap().is_none() {
            killed_mid_run += 1;
        }
        child.kill().unwrap(); // SIGKILL on Unix
        child.wait().unwrap();
        let acks = reader.join().unwrap();
        if let Some(&last) = acks.last() {
            assert!(last > acked, "kill {kill}: acks go on from the previous run ({acked}) to {last}");
            acked = last;
        }
        if !path.exists() {
            assert_eq!(acked, 0, "kill {kill}: the file is gone after {acked} acknowledged captures");
            continue;
        }
        let (_, session) = Store::open(&path).unwrap_or_else(|e| panic!("kill {kill}: file does not load: {e}"));
        let held = session.all_captures();
        assert!(held.len() as u64 >= acked, "kill {kill}: {} captures held, {acked} acknowledged", held.len());
        for (i, c) in held.iter().enumerate() {
            assert_eq!(*c, soak::capture(i as u64 + 1), "kill {kill}: capture {} differs", i + 1);
        }
        verified += held.len();
        let bak = path.with_extension("ron.bak");
        if bak.exists() {
            let b = read_session(&bak).unwrap_or_else(|e| panic!("kill {kill}: backup does not load: {e}"));
            assert!(b.capture_count() + 1 >= held.len(), "the backup is the previous save");
        }
    }
    eprintln!(
        "kill test: {KILLS} SIGKILLs ({killed_mid_run} mid-run), {acked} captures acknowledged, {verified} captures \
         verified on disk across the kills"
    );
    assert!(killed_mid_run >= KILLS / 2, "most kills must land while the run is writing");
    assert!(acked >= KILLS as u64, "the runs made progress: {acked} captures");
}

/// The TUI soak (issue 18), not in CI: `PRRCAL_SOAK_KILLS` SIGKILLs (default 1000) of the
/// workbench's own state machine running whole simulated calibrations (`prrcal tui-run`:
/// `update`, the simulated stage, every save the TUI makes), at random moments up to
/// `PRRCAL_SOAK_MAX_MS` (default 1500) after each start. After each kill the file loads, holds
/// every acknowledged capture unchanged (same digest), and the next run resumes it. Kills
/// that leave a save's temporary file behind landed during a save; they are counted.
/// `PRRCAL_SOAK_BIN` picks the binary (a release build runs many more kills per minute):
/// `PRRCAL_SOAK_BIN=target/release/prrcal cargo test --test session_kill -- --ignored --nocapture`.
#[test]
#[ignore]
fn tui_sigkill_soak_never_loses_an_acknowledged_capture() {
    use prrcal::session::soak::captures_digest;
    let env = |k: &str, d: u64| std::env::var(k).ok().and_then(|v| v.parse().ok()).unwrap_or(d);
    let kills = env("PRRCAL_SOAK_KILLS", 1000) as usize;
    let max_ms = env("PRRCAL_SOAK_MAX_MS", 1500) as f64;
    let bin = std::env::var("PRRCAL_SOAK_BIN").unwrap_or_else(|_| env!("CARGO_BIN_EXE_prrcal").to_string());
    let dir = tempfile::tempdir().unwrap();
    let mut rng = prrcal::rng::seeded(20_261_217);
    let mut session_no = 0;
    let mut path = dir.path().join("s0.ron");
    let (mut acked, mut digest) = (0usize, captures_digest(&[]));
    let (mut done, mut during_save, mut total_acked, mut verified, mut finished) = (0, 0, 0usize, 0usize, 0);
    while done < kills {
        let mut child =
            Command::new(&bin).arg("tui-run").arg(&path).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
        let out = child.stdout.take().unwrap();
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
        let wait_ms = prrcal::rng::uniform(&mut rng, 0.0, max_ms);
        std::thread::sleep(Duration::from_micros((wait_ms * 1000.0) as u64));
        let ended = child.try_wait().unwrap();
        if ended.is_none() {
            child.kill().unwrap(); // SIGKILL on Unix
            done += 1;
        }
        let status = child.wait().unwrap();
        let acks = reader.join().unwrap();
        if let Some(s) = ended {
            let mut err = String::new();
            std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
            assert!(s.success(), "run ended by itself with {status}: {err}");
        }
        if let Some(&(n, d)) = acks.last() {
            assert!(n >= acked, "acknowledged captures never go back: {acked} then {n}");
            total_acked += n - acked;
            (acked, digest) = (n, d);
        }
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let tmp_prefix = format!(".{name}.tmp-");
        let mid_save = std::fs::read_dir(dir.path())
            .unwrap()
            .any(|e| e.unwrap().file_name().to_string_lossy().starts_with(&tmp_prefix));
        during_save += usize::from(mid_save && ended.is_none());
        if !path.exists() {
            assert!(acks.is_empty(), "the file is gone after an acknowledged save");
            continue;
        }
        let (_, session) = Store::open(&path).unwrap_or_else(|e| panic!("after kill {done}: file does not load: {e}"));
        let held = session.all_captures();
        assert!(held.len() >= acked, "after kill {done}: {} captures held, {acked} acknowledged", held.len());
        assert_eq!(captures_digest(&held[..acked]), digest, "after kill {done}: an acknowledged capture changed");
        verified += acked;
        if ended.is_some() {
            // A whole calibration done: start the next one.
            finished += 1;
            session_no += 1;
            path = dir.path().join(format!("s{session_no}.ron"));
            (acked, digest) = (0, captures_digest(&[]));
        }
    }
    eprintln!(
        "TUI kill soak: {done} SIGKILLs ({during_save} during a save), {finished} calibrations finished, \
         {total_acked} captures acknowledged, {verified} acknowledged captures verified on disk across the kills, \
         0 lost"
    );
    assert!(total_acked > 0);
}
