//! End to end: the real binary in a real terminal (tmux), a whole simulated calibration
//! with keystrokes only, then the saved session replays and the exported parameters are
//! as accurate as the identification makes them.
//!
//! tmux is needed (crossterm talks to a terminal; a bare pty does not answer). CI installs
//! it (`.ci/run`); elsewhere the test installs it with apt-get when it can, and otherwise
//! FAILS saying so: a drive of the real terminal that did not run must not pass.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

/// The screen audit's records and their check (the binary writes the records of each frame
/// with PRRCAL_SCREEN_AUDIT=FILE; this compares them with the real terminal's rows).
#[allow(dead_code)]
#[path = "../src/tui/view/audit.rs"]
mod audit;

fn have_tmux() -> bool {
    Command::new("tmux").arg("-V").output().is_ok_and(|o| o.status.success())
}

fn ensure_tmux() -> bool {
    if have_tmux() {
        return true;
    }
    let _ = Command::new("apt-get").args(["install", "-y", "tmux"]).output();
    have_tmux()
}

struct Tmux {
    name: String,
}

impl Tmux {
    fn start(dir: &Path, cmd: &str, w: u16, h: u16) -> Tmux {
        Tmux::start_with(dir, cmd, w, h, &[])
    }

    fn start_with(dir: &Path, cmd: &str, w: u16, h: u16, env: &[(&str, &str)]) -> Tmux {
        // A new name per session: a killed session's server may still be shutting down
        // when the next one starts, and a reused name would race with it.
        static STARTED: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let k = STARTED.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let name = format!("prrcal-e2e-{}-{k}", std::process::id());
        let vars: String = env.iter().map(|(k, v)| format!("{k}='{v}' ")).collect();
        let full = format!("cd '{}' && {vars}{cmd}; echo prrcal-exited-$?; sleep 600", dir.display());
        let mut last = String::new();
        // On a loaded machine tmux's server start can fail transiently: try a few times.
        for attempt in 0..5 {
            let out = Command::new("tmux")
                .args(["new-session", "-d", "-s", &name, "-x", &w.to_string(), "-y", &h.to_string(), &full])
                .env("NO_COLOR", "1")
                .output()
                .expect("tmux runs");
            if out.status.success() {
                return Tmux { name };
            }
            last = format!("attempt {}: {}", attempt + 1, String::from_utf8_lossy(&out.stderr));
            std::thread::sleep(Duration::from_millis(300));
        }
        panic!("tmux new-session failed five times; last: {last}");
    }

    fn screen(&self) -> String {
        let out = Command::new("tmux").args(["capture-pane", "-p", "-t", &self.name]).output().expect("capture-pane");
        String::from_utf8_lossy(&out.stdout).into_owned()
    }

    fn keys(&self, keys: &[&str]) {
        for k in keys {
            let ok = Command::new("tmux").args(["send-keys", "-t", &self.name, k]).status().expect("send-keys");
            assert!(ok.success());
        }
    }

    /// Poll the screen until it shows `text` (never a blind sleep).
    fn wait_for(&self, text: &str, timeout: Duration) -> String {
        let t0 = Instant::now();
        loop {
            let s = self.screen();
            if s.contains(text) {
                return s;
            }
            assert!(t0.elapsed() < timeout, "waited {timeout:?} for `{text}`; the screen shows:\n{s}");
            std::thread::sleep(Duration::from_millis(50));
        }
    }
}

impl Tmux {
    /// Poll until the screen is the same twice, 250 ms apart, with no job running (the
    /// sidebar says "running:" while one is).
    fn settle(&self, timeout: Duration) -> String {
        let t0 = Instant::now();
        let mut last = self.screen();
        loop {
            std::thread::sleep(Duration::from_millis(250));
            let now = self.screen();
            if now == last && !now.contains("running:") {
                return now;
            }
            assert!(t0.elapsed() < timeout, "the screen did not settle in {timeout:?}:\n{now}");
            last = now;
        }
    }

    /// Poll until the screen is not `before` (a key took effect), at most `timeout`.
    fn changed_from(&self, before: &str, timeout: Duration) -> bool {
        let t0 = Instant::now();
        while t0.elapsed() < timeout {
            if self.screen() != before {
                return true;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        false
    }

    /// The settled screen has no cut line: each row the binary recorded (audit) is whole on
    /// the real terminal. Retried while the screen and the records are mid-frame.
    fn assert_whole(&self, audit_file: &Path, what: &str) {
        let t0 = Instant::now();
        loop {
            let before = self.settle(Duration::from_secs(120));
            let records = audit::decode(&std::fs::read_to_string(audit_file).unwrap_or_default());
            let after = self.screen();
            let rows: Vec<String> = after.lines().map(str::to_string).collect();
            let cuts = audit::check(&rows, &records);
            if before == after && !records.is_empty() && cuts.is_empty() {
                return;
            }
            assert!(t0.elapsed() < Duration::from_secs(20), "{what}: cut lines {cuts:#?}\n{after}");
            std::thread::sleep(Duration::from_millis(300));
        }
    }

    /// Poll until the screen no longer shows `text`.
    fn wait_gone(&self, text: &str, timeout: Duration) {
        let t0 = Instant::now();
        while self.screen().contains(text) {
            assert!(t0.elapsed() < timeout, "waited {timeout:?} for `{text}` to go");
            std::thread::sleep(Duration::from_millis(50));
        }
    }
}

impl Drop for Tmux {
    fn drop(&mut self) {
        let _ = Command::new("tmux").args(["kill-session", "-t", &self.name]).status();
    }
}

fn prrcal() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_prrcal"))
}

fn run(dir: &Path, args: &[&str]) -> (bool, String) {
    let out = Command::new(prrcal()).current_dir(dir).args(args).output().expect("prrcal runs");
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    (out.status.success(), text)
}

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

/// `prrcal simulate-controller` with its emScon tracker in `d` (the tracker file `track.csv`
/// with 4 assistant rounds), killed when dropped; the controller's and the tracker's addresses.
fn galil_and_emscon(d: &Path, stage: &[&str]) -> (Kill, String, String) {
    use std::io::BufRead;
    let mut ctl = Command::new(prrcal())
        .args(["simulate-controller", "--listen", "127.0.0.1:0", "--assist-rounds", "4", "--max-runtime-s", "600"])
        .args(["--emscon-listen", "127.0.0.1:0"])
        .args(stage)
        .arg("--tracker-out")
        .arg(d.join("track.csv"))
        .stdout(std::process::Stdio::piped())
        .spawn()
        .expect("simulate-controller starts");
    let mut out = std::io::BufReader::new(ctl.stdout.take().unwrap());
    let mut line = String::new();
    out.read_line(&mut line).unwrap();
    let addr = line.trim().strip_prefix("listening on ").expect("the port").to_string();
    line.clear();
    out.read_line(&mut line).unwrap();
    let emscon = line.trim().strip_prefix("emscon listening on ").expect("the emScon port").to_string();
    (Kill(ctl), addr, emscon)
}

/// `prrcal simulate-controller` in `d` (its tracker file `track.csv` with 4 assistant rounds,
/// its log `log.csv`), killed when dropped; and its address.
fn galil_controller(d: &Path, stage: &[&str], tracker: &[&str]) -> (Kill, String) {
    use std::io::BufRead;
    let mut ctl = Command::new(prrcal())
        .args(["simulate-controller", "--listen", "127.0.0.1:0", "--assist-rounds", "4", "--max-runtime-s", "600"])
        .args(stage)
        .args(tracker)
        .arg("--tracker-log")
        .arg(d.join("log.csv"))
        .arg("--tracker-out")
        .arg(d.join("track.csv"))
        .stdout(std::process::Stdio::piped())
        .spawn()
        .expect("simulate-controller starts");
    let mut line = String::new();
    std::io::BufReader::new(ctl.stdout.take().unwrap()).read_line(&mut line).unwrap();
    let addr = line.trim().strip_prefix("listening on ").expect("the port").to_string();
    (Kill(ctl), addr)
}

struct Kill(std::process::Child);

impl Drop for Kill {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// One command to the controller at `addr` on a handle of its own; the reply's data.
fn ask(addr: &str, cmd: &str) -> String {
    use std::io::{Read, Write};
    let mut s = std::net::TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    s.write_all(format!("{cmd}\r").as_bytes()).unwrap();
    let mut buf = Vec::new();
    let mut b = [0u8; 1];
    while s.read(&mut b).unwrap_or(0) == 1 {
        buf.push(b[0]);
        if buf == b":" || buf == b"?" || buf.ends_with(b"\r\n:") {
            break;
        }
    }
    String::from_utf8_lossy(&buf).trim_end_matches(':').trim().to_string()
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

/// The pane's state after prrcal ended: the shell prints whether the terminal is in
/// canonical (cooked) mode, and tmux whether the pane is still on the alternate screen.
fn terminal_after(t: &Tmux) -> (bool, String) {
    let out = Command::new("tmux").args(["display", "-p", "-t", &t.name, "#{alternate_on}"]).output().unwrap();
    let alternate = String::from_utf8_lossy(&out.stdout).trim() == "1";
    (alternate, t.screen())
}

/// prrcal in a pane, its process id written to `pid` (`exec` keeps it), the terminal's mode
/// said after it ends.
fn start_with_pid(dir: &Path, args: &str) -> Tmux {
    let cmd = format!(
        "sh -c 'echo $$ > pid; exec {} {args}'; echo sig-exit-$?; stty -a | tr ' ' '\\n' | grep -x -e icanon -e -icanon | sed 's/^/mode-/'",
        prrcal().display()
    );
    Tmux::start(dir, &cmd, 100, 30)
}

fn signal(dir: &Path, sig: &str) {
    let pid = std::fs::read_to_string(dir.join("pid")).unwrap();
    let ok = Command::new("kill").args([sig, pid.trim()]).status().unwrap();
    assert!(ok.success(), "kill {sig} {pid}");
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

/// A tmux server of its own (`-L`): the test kills it whole, as an SSH drop or `tmux
/// kill-server` takes the terminal away, without touching any other tmux server.
struct OwnServer {
    socket: String,
}

impl OwnServer {
    fn start(dir: &Path, args: &str) -> OwnServer {
        static STARTED: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let k = STARTED.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let socket = format!("prrcal-gone-{}-{k}", std::process::id());
        // The shell ignores SIGHUP, waits for prrcal and writes its exit status to `rc`.
        let cmd = format!(
            "cd '{}' && sh -c 'trap \"\" HUP; echo $$ > shpid; {} {args}; echo $? > rc'",
            dir.display(),
            prrcal().display()
        );
        let ok = Command::new("tmux")
            .args(["-L", &socket, "new-session", "-d", "-s", "s", "-x", "100", "-y", "30", &cmd])
            .env("NO_COLOR", "1")
            .status()
            .expect("tmux runs");
        assert!(ok.success(), "tmux -L {socket} new-session");
        OwnServer { socket }
    }

    fn screen(&self) -> String {
        let out = Command::new("tmux").args(["-L", &self.socket, "capture-pane", "-p", "-t", "s"]).output().unwrap();
        String::from_utf8_lossy(&out.stdout).into_owned()
    }

    fn wait_for(&self, text: &str, timeout: Duration) {
        let t0 = Instant::now();
        while !self.screen().contains(text) {
            assert!(t0.elapsed() < timeout, "waited {timeout:?} for `{text}`:\n{}", self.screen());
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    fn keys(&self, k: &str) {
        assert!(Command::new("tmux").args(["-L", &self.socket, "send-keys", "-t", "s", k]).status().unwrap().success());
    }

    fn kill(&self) {
        let _ =
            Command::new("tmux").args(["-L", &self.socket, "kill-server"]).stderr(std::process::Stdio::null()).status();
    }
}

impl Drop for OwnServer {
    fn drop(&mut self) {
        self.kill();
    }
}

/// prrcal's process id: the one child of the shell whose id is in `shpid`.
fn prrcal_pid(dir: &Path) -> String {
    let t0 = Instant::now();
    loop {
        if let Ok(sh) = std::fs::read_to_string(dir.join("shpid")) {
            let sh = sh.trim();
            let children = std::fs::read_to_string(format!("/proc/{sh}/task/{sh}/children")).unwrap_or_default();
            if let Some(pid) = children.split_whitespace().next() {
                return pid.to_string();
            }
        }
        assert!(t0.elapsed() < Duration::from_secs(30), "prrcal's process was not found");
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The exit status prrcal ended with (the shell writes it), waited for a little.
fn exit_status(dir: &Path) -> String {
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(5) {
        if let Ok(rc) = std::fs::read_to_string(dir.join("rc"))
            && !rc.trim().is_empty()
        {
            return rc.trim().to_string();
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    "(none: the shell wrote no status)".into()
}

/// The process is gone: no /proc entry, or a zombie nobody has reaped yet (it has ended).
fn process_gone(pid: &str) -> bool {
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        Err(_) => true,
        Ok(stat) => stat.rsplit_once(')').is_some_and(|(_, rest)| rest.trim_start().starts_with('Z')),
    }
}

/// Wait until the process is gone; how long it took, or None after `timeout`.
fn gone_within(pid: &str, timeout: Duration) -> Option<Duration> {
    let t0 = Instant::now();
    while t0.elapsed() < timeout {
        if process_gone(pid) {
            return Some(t0.elapsed());
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    None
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
