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

/// The workbench under SIGKILL, a bounded share in the test run: `prrcal soak kill` kills
/// `prrcal tui-run` (whole simulated calibrations through the workbench's state machine and
/// its saves) at random moments; after each kill the file must load, hold every acknowledged
/// capture unchanged, pass `replay --check`, and be left byte for byte as it was by the
/// workbench opening and quitting it. The long run (1000 kills) is
/// `cargo run --release --features test-support -- soak kill --kills 1000`.
#[test]
fn the_workbench_killed_at_random_moments_loses_nothing_and_leaves_files_that_replay() {
    let out = Command::new(env!("CARGO_BIN_EXE_prrcal"))
        .args(["soak", "kill", "--kills", "12", "--max-ms", "900", "--seed", "22"])
        .output()
        .unwrap();
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    eprintln!("{text}");
    assert!(out.status.success(), "{text}");
    assert!(text.contains("kill soak: 12 SIGKILLs"), "{text}");
    assert!(
        text.contains("0 lost or changed captures, 0 failing replay --check, 0 changed by opening and quitting"),
        "{text}"
    );
}
