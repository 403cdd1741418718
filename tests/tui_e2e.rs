//! End to end: the real binary in a real terminal (tmux), a whole simulated calibration
//! with keystrokes only, then the saved session replays and the exported parameters are
//! as accurate as the identification makes them.
//!
//! tmux is needed (crossterm talks to a terminal; a bare pty does not answer). CI installs
//! it (`.ci/run`); elsewhere the test installs it with apt-get when it can, and otherwise
//! FAILS saying so: a drive of the real terminal that did not run must not pass.

mod common;
// The tmux driver and the processes beside the pane (a crate root finds its modules beside
// it, hence the paths into the folder named after it).
#[path = "tui_e2e/driver.rs"]
mod driver;
#[path = "tui_e2e/process.rs"]
mod process;

use driver::{OwnServer, Tmux, ensure_tmux, prrcal, terminal_after};
use process::{
    ask, exit_status, galil_and_emscon, galil_controller, gone_within, prrcal_pid, run, signal, start_with_pid,
};
use std::path::Path;
use std::time::{Duration, Instant};

/// The screen audit's records and their check (the binary writes the records of each frame
/// with PRRCAL_SCREEN_AUDIT=FILE; this compares them with the real terminal's rows).
#[allow(dead_code)]
#[path = "../src/tui/view/audit.rs"]
mod audit;

/// `calibrate` of the campaign `simulate --out sim` wrote in `dir`, exported to headless.csv.
fn calibrate_headless(dir: &Path) -> (bool, String) {
    let nominal = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/nominal.ron");
    let (assist, joints) = ("sim/assistant_points.csv", "sim/assistant_joints.csv");
    run(
        dir,
        &[
            "calibrate",
            "--nominal",
            nominal,
            "--assist",
            assist,
            "--assist-joints",
            joints,
            "--grid",
            "sim/grid.csv",
            "--export",
            "headless.csv",
        ],
    )
}

#[test]
fn a_whole_simulated_calibration_with_keystrokes_only() {
    assert!(
        ensure_tmux(),
        "tui_e2e needs tmux to drive the real terminal, and it is not installed and could not be installed: \
         run `apt-get install -y tmux` (CI's .ci/run installs it)"
    );
    let dir = tempfile::tempdir().unwrap();
    let seed = 11;
    let cmd = format!("'{}' tui s.ron --delay-ms 0 --seed {seed}", prrcal().display());
    let t = Tmux::start(dir.path(), &cmd, 100, 30);
    let long = Duration::from_secs(180);
    // A named file that does not exist: asked first.
    t.wait_for("s.ron does not exist", long);
    t.keys(&["y"]);
    t.wait_for("step 1/8 Session", long);
    t.keys(&["Enter"]);
    t.wait_for("step 2/8 World frame", long);
    t.keys(&["Enter"]);
    t.wait_for("done measuring the world-frame points", long);
    t.keys(&["Tab", "Enter"]);
    t.wait_for("done measuring the assistant points", long);
    t.keys(&["Tab"]);
    t.wait_for("49 targets, 49 commandable", long);
    t.keys(&["e"]);
    t.wait_for("joint-command table written", long);
    t.keys(&["Tab", "Enter"]);
    t.wait_for("done moving over the grid", long);
    t.keys(&["Tab", "Enter"]);
    let s = t.wait_for("done identifying", long);
    assert!(s.contains("< fused >"), "{s}");
    // The verdict is on screen after identify: a predicted after, named as such.
    let s = t.wait_for("verdict: ", long);
    assert!(s.contains("predicted after"), "{s}");
    t.keys(&["Tab", "Enter"]);
    let s = t.wait_for("done recomputing the results", long);
    // After validation the verdict judges the measured after, beside both floors.
    assert!(s.contains("verdict: ") && s.contains("measured after"), "{s}");
    assert!(s.contains("tracker"), "{s}");
    t.keys(&["?"]);
    t.wait_for("Keys and words", long);
    // Any key but Up/Down closes the overlay (not Escape here: an Escape followed at once by
    // Tab reads as Alt-Tab in a terminal).
    t.keys(&["?"]);
    t.wait_gone("Keys and words", long);
    t.keys(&["Tab", "Enter"]);
    t.wait_for("saved and exported", long);
    t.keys(&["C-s"]);
    t.wait_for("saved to", long);
    t.keys(&["q"]);
    t.wait_for("prrcal-exited-0", long);
    drop(t);

    // Resuming the saved session brings every capture back; `prrcal FILE.ron` opens it as
    // `prrcal tui FILE.ron` does.
    let open = format!("'{}' s.ron --delay-ms 0 --seed {seed}", prrcal().display());
    let t = Tmux::start(dir.path(), &open, 100, 30);
    let s = t.wait_for("resumed:", long);
    assert!(s.contains("step 8/8"), "every step done: resumes at the last\n{s}");
    t.keys(&["q"]);
    t.wait_for("prrcal-exited-0", long);
    drop(t);

    let d = dir.path();
    for f in ["s.ron", "s.params.csv", "s.params.ron", "s.joints-nominal.csv", "s.joints-calibrated.csv", "s.dmc"] {
        assert!(d.join(f).exists(), "{f} was not written");
    }
    // The saved session replays: every stored result is what its raw captures give.
    let (has_replay, _) = run(d, &["replay", "--help"]);
    if has_replay {
        let (ok, out) = run(d, &["replay", "s.ron", "--check"]);
        assert!(ok, "replay --check failed:\n{out}");
    } else {
        eprintln!("`prrcal replay` is not in this build: checking that the saved session loads instead");
        let s = prrcal::session::read_session(&d.join("s.ron")).expect("the saved session loads");
        assert_eq!(s.captures.grid.len(), 49);
        assert!(s.results.identification.is_some() && s.results.validation.is_some());
    }
    // The exported parameters against the simulated stage's hidden truth (the same truth
    // `prrcal simulate` draws for this scenario and seed).
    let (ok, out) = run(d, &["simulate", "--scenario", "fig3", "--seed", &seed.to_string(), "--out", "sim"]);
    assert!(ok, "{out}");
    // The TUI's session measured its own W points, so its world frame is not the one of
    // `simulate`'s campaign (whose truth.csv is expressed in that campaign's measured frames):
    // compare both calibrations with the stage in the true W-mark frame, which they share.
    let (ok, out) =
        run(d, &["evaluate", "--params", "s.params.csv", "--truth", "sim/truth_design_frame.csv", "--format", "csv"]);
    assert!(ok, "{out}");
    eprintln!("{out}");
    let rms = |region_prefix: &str, who: &str| -> f64 {
        out.lines()
            .map(|l| l.split(',').collect::<Vec<_>>())
            .find(|c| c.len() > 4 && c[0].starts_with(region_prefix) && c[1] == who)
            .and_then(|c| c[4].parse().ok())
            .unwrap_or_else(|| panic!("no {who} row for {region_prefix} in\n{out}"))
    };
    let (cal, nom) = (rms("r10", "calibrated"), rms("r10", "nominal"));
    // What the identification reaches on this stage: the true residual is set by the world
    // frame the W points give (10 um tracker, 20 mm axes: some microns, docs/model.md#gauges),
    // not by the fit. The headless pipeline on a campaign of the same stage is the yardstick
    // when this build has it; the uncalibrated stage always is.
    assert!(cal * 5.0 < nom, "calibrated {cal} um vs uncalibrated {nom} um inside r10");
    let (has_calibrate, _) = run(d, &["calibrate", "--help"]);
    if has_calibrate {
        let (ok, out) = calibrate_headless(d);
        assert!(ok, "{out}");
        let r10_calibrated = |truth: &str| {
            let (ok, out) = run(d, &["evaluate", "--params", "headless.csv", "--truth", truth, "--format", "csv"]);
            assert!(ok, "{out}");
            out.lines()
                .map(|l| l.split(',').collect::<Vec<_>>())
                .find(|c| c.len() > 4 && c[0].starts_with("r10") && c[1] == "calibrated")
                .and_then(|c| c[4].parse::<f64>().ok())
                .expect("headless r10 row")
        };
        let headless = r10_calibrated("sim/truth_design_frame.csv");
        // In the campaign's own frames (the gauges of docs/model.md#gauges) the headless fused calibration is
        // at the tracker's noise floor.
        let in_gauge = r10_calibrated("sim/truth.csv");
        assert!(in_gauge < 3.0, "headless fused r10 RMS in the measured frames: {in_gauge} um");
        eprintln!("r10 RMS: TUI {cal:.2} um, headless {headless:.2} um, uncalibrated {nom:.2} um");
        assert!(cal < 2.0 * headless + 2.0, "TUI {cal} um vs headless {headless} um");
    } else {
        eprintln!("`prrcal calibrate` is not in this build: compared with the uncalibrated stage only");
        assert!(cal < 25.0, "calibrated RMS inside r10 is {cal} um");
    }
}

/// The default session (`prrcal` in an empty folder, the default seed) with Enter alone, at
/// 80x24, to the exported files: every step's own Enter does its work, the next moves on.
/// `PRRCAL_E2E_DELAY_MS` sets the simulated stage's visible delay (default 0 here; the
/// workbench's own default is 120 ms).
#[test]
fn enter_alone_walks_the_default_session_to_its_exports_at_80x24() {
    assert!(ensure_tmux(), "tui_e2e needs tmux (apt-get install -y tmux)");
    let dir = tempfile::tempdir().unwrap();
    let delay = std::env::var("PRRCAL_E2E_DELAY_MS").unwrap_or_else(|_| "0".into());
    let t = Tmux::start(dir.path(), &format!("'{}' --delay-ms {delay}", prrcal().display()), 80, 24);
    let long = Duration::from_secs(300);
    t.wait_for("step 1/8 Session", long);
    let t0 = Instant::now();
    let mut presses = 0;
    let exported = || dir.path().join("prrcal-session.params.csv").exists();
    while !exported() && presses < 30 {
        let before = t.settle(long);
        t.keys(&["Enter"]);
        presses += 1;
        assert!(t.changed_from(&before, Duration::from_secs(10)), "Enter #{presses} did nothing:\n{before}");
        t.settle(long);
    }
    let seconds = t0.elapsed().as_secs_f64();
    let s = t.settle(long);
    eprintln!("Enter alone at 80x24 (delay {delay} ms): {presses} keys, {seconds:.1} s");
    assert!(exported(), "no export after {presses} Enter presses:\n{s}");
    assert!(s.contains("saved and exported") && s.contains("+ 8 Save & export"), "{s}");
    assert!(presses <= 13, "{presses} Enter presses (the README says 13)");
    for f in ["ron", "params.csv", "params.ron", "joints-calibrated.csv", "dmc", "arrays.qd"] {
        assert!(dir.path().join(format!("prrcal-session.{f}")).exists(), "prrcal-session.{f} was not written");
    }
    let params = std::fs::read_to_string(dir.path().join("prrcal-session.params.csv")).unwrap();
    assert!(
        params.contains("# verdict: run ISO 9283 from both sides") && params.contains("scenario fig3, seed 1"),
        "{params}"
    );
    t.keys(&["q"]);
    t.wait_for("prrcal-exited-0", long);
}

/// Each example session opened in the real terminal: no screen (the resume offer, steps 1-8,
/// the help) has a cut line, at 80x24 and 120x40.
#[test]
fn no_screen_of_any_example_session_has_a_cut_line_at_80x24_and_120x40() {
    assert!(ensure_tmux(), "tui_e2e needs tmux (apt-get install -y tmux)");
    let dir = tempfile::tempdir().unwrap();
    let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("sessions");
    let mut names: Vec<String> = std::fs::read_dir(&examples)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".ron"))
        .collect();
    names.sort();
    assert!(names.len() >= 5, "{names:?}");
    for n in &names {
        std::fs::copy(examples.join(n), dir.path().join(n)).unwrap();
    }
    let audit_file = dir.path().join("screen-audit.txt");
    let env = [("PRRCAL_SCREEN_AUDIT", audit_file.to_str().unwrap())];
    let long = Duration::from_secs(120);
    for (w, h) in [(80u16, 24u16), (120, 40)] {
        // The resume offer lists them all.
        let t = Tmux::start_with(dir.path(), &format!("'{}' --delay-ms 0", prrcal().display()), w, h, &env);
        t.wait_for("resume a session?", long);
        t.assert_whole(&audit_file, &format!("resume offer at {w}x{h}"));
        t.keys(&["q"]);
        t.wait_for("prrcal-exited-0", long);
        drop(t);
        for n in &names {
            let cmd = format!("'{}' tui '{n}' --delay-ms 0", prrcal().display());
            let t = Tmux::start_with(dir.path(), &cmd, w, h, &env);
            t.wait_for("resumed:", long);
            for key in ["1", "2", "3", "4", "5", "6", "7", "8", "?"] {
                t.keys(&[key]);
                t.assert_whole(&audit_file, &format!("{n}, key {key}, at {w}x{h}"));
            }
            t.keys(&["Left", "q"]);
            t.wait_for("prrcal-exited-0", long);
        }
    }
}

/// A whole calibration in the real terminal through the controller's own protocol: the
/// workbench on `prrcal simulate-controller` over TCP on loopback, the simulated tracker
/// appending its readings to a file (the W and assistant points first, as an operator would
/// have measured them, then P, C1, C2, C3 after each settled move). The points the file
/// held before the session started are offered, not taken: `t` takes them once; Enter alone
/// walks the rest to the exports; the calibration is as good against the hidden truth as
/// the headless one of the same stage.
#[test]
fn a_whole_calibration_through_the_galil_controller_over_tcp() {
    assert!(ensure_tmux(), "tui_e2e needs tmux (apt-get install -y tmux)");
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (scenario, seed) = ("fig3", "11");
    // The hardest tracker: every stop read at once (pre-positions too), point by point 0.5 s
    // apart, each row written 2 s after its point was measured.
    let (_ctl, addr) = galil_controller(
        d,
        &["--scenario", scenario, "--seed", seed, "--time-scale", "50", "--tracker-stable-ms", "0"],
        &["--tracker-delay-ms", "2000", "--tracker-spacing-ms", "500"],
    );
    let cmd = format!("'{}' tui s.ron --new --controller {addr} --tracker track.csv", prrcal().display());
    let t = Tmux::start(d, &cmd, 100, 30);
    let long = Duration::from_secs(300);
    let s = t.wait_for("step 1/8 Session", long);
    assert!(s.contains("Galil controller"), "{s}");
    let t0 = Instant::now();
    let mut seen_connected = false;
    let (presses, s) = walk_to_export(&t, d, &mut |screen| {
        seen_connected |= screen.contains("connected") && screen.contains("prrcal simulated controller");
    });
    eprintln!("Galil bench in tmux: {presses} presses (Enter; t once), {:.1} s", t0.elapsed().as_secs_f64());
    assert!(s.contains("connected"), "the title shows the link:\n{s}");
    // Step 1 shows the controller's revision string, as it answered.
    t.keys(&["1"]);
    let one = t.wait_for("Controller: connected to DMC4040", long);
    seen_connected |= one.contains("prrcal simulated controller");
    assert!(seen_connected, "the revision string was shown:\n{one}");
    t.keys(&["q"]);
    t.wait_for("prrcal-exited-0", long);
    drop(t);

    // The session holds the joints as the encoders read them, with the commands beside.
    let session = prrcal::session::read_session(&d.join("s.ron")).unwrap();
    assert_eq!(session.captures.grid.len(), 49);
    assert!(session.captures.grid.iter().all(|g| g.commanded_mm.is_some()), "joints read at the bench");
    // Every grid and validation capture is the emulator's reading of its own stop.
    let (track, log) = (d.join("track.csv"), d.join("log.csv"));
    assert_eq!(common::assert_each_capture_is_its_own_stop(&session.captures.grid, &track, &log), 49);
    let v = common::assert_each_capture_is_its_own_stop(&session.captures.validation, &track, &log);
    assert!(v > 0, "validation moves captured");
    // Commanded with the chosen set, recorded with each move: a measured after stands.
    assert!(session.captures.validation.iter().all(|c| c.commanded_with.is_some()));
    let validation = session.results.validation.as_ref().expect("validation results");
    assert_eq!(validation.commanded_with, "calibrated");
    assert!(validation.measured_after.is_some(), "a measured after on the Galil bench");
    assert!(matches!(session.bench, prrcal::session::Bench::Galil { .. }));
    let (ok, out) = run(d, &["replay", "s.ron", "--check"]);
    assert!(ok, "replay --check:\n{out}");

    // Against the truth, in the true W-mark frame both calibrations share: as good as the
    // headless calibration of `simulate`'s campaign of the same stage.
    let (ok, out) = run(d, &["simulate", "--scenario", scenario, "--seed", seed, "--out", "sim"]);
    assert!(ok, "{out}");
    let (ok, out) = calibrate_headless(d);
    assert!(ok, "{out}");
    let r10 = |params: &str| -> (f64, f64, f64) {
        let (ok, out) =
            run(d, &["evaluate", "--params", params, "--truth", "sim/truth_design_frame.csv", "--format", "csv"]);
        assert!(ok, "{out}");
        let row = |who: &str| -> Vec<String> {
            out.lines()
                .map(|l| l.split(',').map(str::to_string).collect::<Vec<_>>())
                .find(|c| c.len() > 6 && c[0].starts_with("r10") && c[1] == who)
                .unwrap_or_else(|| panic!("no {who} r10 row in\n{out}"))
        };
        let (c, n) = (row("calibrated"), row("nominal"));
        (c[4].parse().unwrap(), c[6].parse().unwrap(), n[4].parse().unwrap())
    };
    let (tcp_um, tcp_as, nom_um) = r10("s.params.csv");
    let (head_um, head_as, _) = r10("headless.csv");
    eprintln!(
        "r10 RMS in the true frame: over TCP {tcp_um:.2} um {tcp_as:.1} arcsec; headless {head_um:.2} um \
         {head_as:.1} arcsec; uncalibrated {nom_um:.2} um"
    );
    assert!(tcp_um * 5.0 < nom_um, "{tcp_um} vs uncalibrated {nom_um}");
    assert!(tcp_um < 2.0 * head_um + 2.0 && tcp_as < 2.0 * head_as + 20.0, "{tcp_um} {tcp_as} vs {head_um} {head_as}");
}

/// The workbench on the Galil controller with the tracker on emScon: the W and assistant
/// points come through the tracker's file (measured before the session), every grid and
/// validation stop is measured by prrcal over emScon after it settled. Enter alone (and `t`
/// once) walks it to the exports; each capture keeps its points' standard deviations and the
/// air, and the session names the tracker.
#[test]
fn a_whole_calibration_through_the_galil_controller_and_the_emscon_tracker() {
    assert!(ensure_tmux(), "tui_e2e needs tmux (apt-get install -y tmux)");
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // The file's tracker never takes a stop (its stability time is longer than the run):
    // the file holds the assistant rounds only.
    let (_ctl, addr, emscon) = galil_and_emscon(
        d,
        &["--scenario", "fig3", "--seed", "11", "--time-scale", "50", "--tracker-stable-ms", "1e9"],
    );
    let cmd =
        format!("'{}' tui s.ron --new --controller {addr} --tracker track.csv --emscon {emscon}", prrcal().display());
    let t = Tmux::start(d, &cmd, 100, 30);
    let long = Duration::from_secs(300);
    t.wait_for("step 1/8 Session", long);
    let t0 = Instant::now();
    let (presses, s) = walk_to_export(&t, d, &mut |_| {});
    eprintln!("Galil bench with the emScon tracker in tmux: {presses} presses, {:.1} s", t0.elapsed().as_secs_f64());
    assert!(s.contains("Galil controller connected"), "{s}");
    // Step 1 shows the tracker's link beside the controller's.
    t.keys(&["1"]);
    t.wait_for("emScon tracker at", long);
    t.keys(&["q"]);
    t.wait_for("prrcal-exited-0", long);
    drop(t);
    let session = prrcal::session::read_session(&d.join("s.ron")).unwrap();
    assert_eq!(session.captures.grid.len(), 49);
    for c in session.captures.grid.iter().chain(&session.captures.validation) {
        assert_eq!(c.point_stats.len(), 4, "each point measured over emScon: {c:?}");
        assert!(c.pairing.is_none(), "nothing paired from the file");
    }
    assert!(!session.captures.validation.is_empty());
    let prrcal::session::Bench::Galil { emscon: Some(named), .. } = &session.bench else {
        panic!("{:?}", session.bench)
    };
    assert!(named.contains(&emscon) && named.contains("serial 390117"), "{named}");
    let (ok, out) = run(d, &["replay", "s.ron", "--check"]);
    assert!(ok, "replay --check:\n{out}");
}

/// Enter on every step (and `t` where the W and assistant points measured before the session
/// are offered) until `d/s.params.csv` is exported; each screen before a key is shown to
/// `seen`. The presses and the last screen.
fn walk_to_export(t: &Tmux, d: &Path, seen: &mut dyn FnMut(&str)) -> (usize, String) {
    let long = Duration::from_secs(300);
    let mut presses = 0;
    let exported = || d.join("s.params.csv").exists();
    while !exported() && presses < 30 {
        let before = t.settle(long);
        seen(&before);
        if std::env::var("PRRCAL_E2E_SHOW").is_ok() {
            eprintln!("--- before Enter #{}:\n{before}", presses + 1);
        }
        let key = if before.contains("t take earlier rows") { "t" } else { "Enter" };
        t.keys(&[key]);
        presses += 1;
        assert!(t.changed_from(&before, Duration::from_secs(20)), "{key} #{presses} did nothing:\n{before}");
        t.settle(long);
    }
    let s = t.settle(long);
    assert!(exported(), "no export after {presses} presses:\n{s}");
    (presses, s)
}

/// `q` in the workbench while the Galil bench moves the stage: the move is interrupted, the
/// axes stopped and their motors turned off before prrcal exits; the session keeps its
/// captures.
#[test]
fn quitting_the_workbench_mid_move_leaves_the_galil_axes_stopped_and_off() {
    assert!(ensure_tmux(), "tui_e2e needs tmux (apt-get install -y tmux)");
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // Real time (x2): a move lasts about half a second.
    let (_ctl, addr) = galil_controller(d, &["--time-scale", "2"], &["--tracker-stable-ms", "100"]);
    let cmd = format!("'{}' tui s.ron --new --controller {addr} --tracker track.csv", prrcal().display());
    let t = Tmux::start(d, &cmd, 100, 30);
    let long = Duration::from_secs(120);
    t.wait_for("step 1/8 Session", long);
    let moving = || {
        ["A", "B", "C"]
            .iter()
            .any(|a| ask(&addr, &format!("TS{a}")).parse::<f64>().is_ok_and(|v| (v as u32) & 0x80 != 0))
    };
    let t0 = Instant::now();
    // Enter (and `t` once) until the grid moves run, then quit while an axis moves.
    loop {
        assert!(t0.elapsed() < Duration::from_secs(240), "never reached a grid move:\n{}", t.screen());
        if t.screen().contains("running: grid moves") {
            if moving() {
                break;
            }
            std::thread::sleep(Duration::from_millis(20));
            continue;
        }
        let s = t.settle(long);
        if s.contains("running: grid moves") {
            continue;
        }
        let key = if s.contains("t take earlier rows") { "t" } else { "Enter" };
        t.keys(&[key]);
        let _ = t.changed_from(&s, Duration::from_secs(20));
    }
    let before = t.screen();
    assert!(before.contains("step 5/8 Grid moves"), "{before}");
    t.keys(&["q"]);
    t.wait_for("prrcal-exited-0", long);
    eprintln!("quit at {:.1} s, mid-move:\n{before}", t0.elapsed().as_secs_f64());
    assert!(!moving(), "no axis moves after the workbench ended");
    for a in ["A", "B", "C"] {
        assert_eq!(ask(&addr, &format!("MG _MO{a}")).parse::<f64>().ok(), Some(1.0), "axis {a}'s motor is off");
    }
    let (ok, out) = run(d, &["replay", "s.ron", "--check"]);
    assert!(ok, "replay --check:\n{out}");
}

#[test]
fn sigterm_and_sighup_end_the_workbench_as_q_does() {
    assert!(ensure_tmux(), "tui_e2e needs tmux");
    let long = Duration::from_secs(180);
    for sig in ["-TERM", "-HUP"] {
        let dir = tempfile::tempdir().unwrap();
        let t = start_with_pid(dir.path(), "tui s.ron --new --delay-ms 40 --seed 3");
        t.wait_for("step 1/8 Session", long);
        t.keys(&["Enter"]);
        t.wait_for("step 2/8 World frame", long);
        t.keys(&["Enter"]);
        t.wait_for("measuring the world-frame points", long);
        std::thread::sleep(Duration::from_millis(150));
        signal(dir.path(), sig);
        let s = t.wait_for("sig-exit-", long);
        assert!(s.contains("sig-exit-0"), "{sig}: {s}");
        let s = t.wait_for("mode-", long);
        let (alternate, _) = terminal_after(&t);
        assert!(!alternate, "{sig}: the pane is left on the alternate screen:\n{s}");
        assert!(s.contains("mode-icanon") && !s.contains("mode--icanon"), "{sig}: the terminal is left raw:\n{s}");
        // What was captured is in the file (the save `q` makes).
        let saved = prrcal::session::read_session(&dir.path().join("s.ron")).expect("the session was saved");
        assert!(saved.choices.rounds.is_some(), "{sig}");
        assert!(!dir.path().join("s.ron.lock").exists(), "{sig}: the lock goes at exit");
    }
}

#[test]
fn a_mistyped_name_is_asked_about_and_q_writes_nothing() {
    assert!(ensure_tmux(), "tui_e2e needs tmux");
    let dir = tempfile::tempdir().unwrap();
    let long = Duration::from_secs(120);
    let cmd = format!("'{}' fig4-sed1.ron", prrcal().display());
    let t = Tmux::start(dir.path(), &cmd, 100, 30);
    t.wait_for("fig4-sed1.ron does not exist", long);
    t.keys(&["q"]);
    t.wait_for("prrcal-exited-0", long);
    let left: Vec<String> =
        std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert!(left.is_empty(), "nothing written: {left:?}");
}

#[test]
fn a_terminal_that_goes_away_ends_prrcal_on_every_screen() {
    assert!(ensure_tmux(), "tui_e2e needs tmux");
    let long = Duration::from_secs(180);
    // The opening screen offering a folder's unfinished sessions.
    let dir = tempfile::tempdir().unwrap();
    let interrupted = dir.path().join("fig5-seed2-interrupted.ron");
    std::fs::copy(Path::new(env!("CARGO_MANIFEST_DIR")).join("sessions/fig5-seed2-interrupted.ron"), &interrupted)
        .unwrap();
    let before = std::fs::read(&interrupted).unwrap();
    let t = OwnServer::start(dir.path(), "");
    t.wait_for("Unfinished sessions in this folder", long);
    let pid = prrcal_pid(dir.path());
    t.kill();
    let took = gone_within(&pid, Duration::from_secs(5));
    assert!(took.is_some(), "the offer screen: prrcal (pid {pid}) still runs 5 s after its terminal went away");
    eprintln!("the offer screen ended {took:?} after its terminal went away");
    assert_eq!(exit_status(dir.path()), "0", "the offer screen ends as on q, not by a panic");
    assert_eq!(std::fs::read(&interrupted).unwrap(), before, "the offered session is left as it was");
    assert!(!dir.path().join("fig5-seed2-interrupted.ron.lock").exists(), "no lock left behind");

    // A name that does not exist: the question before a new session.
    let dir = tempfile::tempdir().unwrap();
    let t = OwnServer::start(dir.path(), "typo.ron");
    t.wait_for("typo.ron does not exist", long);
    let pid = prrcal_pid(dir.path());
    t.kill();
    assert!(gone_within(&pid, Duration::from_secs(5)).is_some(), "the new-session question: pid {pid} still runs");
    assert_eq!(exit_status(dir.path()), "0", "the new-session question ends as on q");
    assert!(!dir.path().join("typo.ron").exists(), "nothing written");

    // The workbench mid-step: saved as on SIGHUP, the lock released.
    let dir = tempfile::tempdir().unwrap();
    let t = OwnServer::start(dir.path(), "tui s.ron --new --delay-ms 40 --seed 3");
    t.wait_for("step 1/8 Session", long);
    t.keys("Enter");
    t.wait_for("step 2/8 World frame", long);
    let pid = prrcal_pid(dir.path());
    t.kill();
    assert!(gone_within(&pid, Duration::from_secs(5)).is_some(), "the workbench: pid {pid} still runs");
    assert_eq!(exit_status(dir.path()), "0", "the workbench ends as on q");
    let saved = prrcal::session::read_session(&dir.path().join("s.ron")).expect("the session was saved");
    assert!(saved.choices.rounds.is_some(), "step 1's choices are in the file");
    assert!(!dir.path().join("s.ron.lock").exists(), "the lock goes at exit");
}
