//! The bench through the controller's own protocol, as the real binary runs it: `prrcal run`
//! commanding the moves of a plan on `prrcal simulate-controller` over TCP on loopback, the
//! simulated tracker appending its readings to a file, each move paired and recorded. Each
//! fault kind at a chosen move: the session keeps every capture before it, the emulator's
//! motors are off, the exit names the fault and the move, and the same command resumes.

mod common;

use common::prrcal;
use std::io::{BufRead, BufReader, Read};

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::Duration;

/// `prrcal simulate-controller` on 127.0.0.1 (a free port), killed when dropped.
struct Controller {
    child: Child,
    addr: String,
}

impl Controller {
    fn start(tracker: &Path, extra: &[&str]) -> Controller {
        // The tracker's stable-point time, 2.5 s of the stage's time: 50 ms here.
        Controller::with_tracker(tracker, &["--tracker-stable-ms", "2500"], extra)
    }

    /// With the tracker behaving as `behaviour` says (`--tracker-stable-ms`, ...).
    fn with_tracker(tracker: &Path, behaviour: &[&str], extra: &[&str]) -> Controller {
        Controller::spawn("50", tracker, behaviour, extra)
    }

    /// Simulated time `scale` times faster than real time.
    fn spawn(scale: &str, tracker: &Path, behaviour: &[&str], extra: &[&str]) -> Controller {
        let mut child = Command::new(env!("CARGO_BIN_EXE_prrcal"))
            .args(["simulate-controller", "--listen", "127.0.0.1:0", "--scenario", "fig4", "--seed", "5"])
            .args(["--time-scale", scale, "--max-runtime-s", "300", "--tracker-out"])
            .arg(tracker)
            .args(behaviour)
            .args(extra)
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("simulate-controller starts");
        let mut line = String::new();
        BufReader::new(child.stdout.take().unwrap()).read_line(&mut line).unwrap();
        let addr =
            line.trim().strip_prefix("listening on ").unwrap_or_else(|| panic!("first line: {line}")).to_string();
        Controller { child, addr }
    }

    /// One command on a handle of its own; the reply's data.
    fn ask(&self, cmd: &str) -> String {
        common::ask_controller(&self.addr, cmd)
    }

    /// Any chain axis in motion (`TS` bit 7: command reference, TS).
    fn moving(&self) -> bool {
        ["A", "B", "C"].iter().any(|a| self.ask(&format!("TS{a}")).parse::<f64>().is_ok_and(|v| (v as u32) & 0x80 != 0))
    }

    fn motors_off(&self) -> bool {
        common::motors_off(&self.addr)
    }
}

impl Drop for Controller {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

use common::{bench_session, r10};

fn run_args(c: &Controller, plan: &Path, tracker: &Path, session: &Path) -> Vec<std::ffi::OsString> {
    vec![
        "run".into(),
        "--controller".into(),
        c.addr.clone().into(),
        "--plan".into(),
        plan.into(),
        "--tracker".into(),
        tracker.into(),
        "--session".into(),
        session.into(),
    ]
}

fn grid_captures(session: &Path) -> Vec<prrcal::session::PoseCapture> {
    prrcal::session::read_session(session).unwrap().captures.grid
}

#[test]
fn under_every_tracker_behaviour_each_capture_is_its_own_stops_reading_and_the_calibration_the_same() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (s0, plan) = bench_session(d);
    // (name, the tracker's behaviour, what the run must say)
    let cases: [(&str, Vec<&str>, Option<&str>); 6] = [
        ("stable 2.5 s", vec!["--tracker-stable-ms", "2500"], None),
        ("at once, every stop", vec!["--tracker-stable-ms", "0"], None),
        ("0.8 s late", vec!["--tracker-stable-ms", "0", "--tracker-delay-ms", "800"], None),
        (
            "2 s late, 0.5 s between points",
            vec!["--tracker-stable-ms", "0", "--tracker-delay-ms", "2000", "--tracker-spacing-ms", "500"],
            None,
        ),
        ("reading 20 dropped", vec!["--tracker-stable-ms", "2500", "--tracker-drop", "20"], Some("move 20/49")),
        ("reading 7 written twice", vec!["--tracker-stable-ms", "2500", "--tracker-twice", "7"], None),
    ];
    let mut first: Option<(f64, f64)> = None;
    for (k, (name, behaviour, says)) in cases.iter().enumerate() {
        let s = d.join(format!("s{k}.ron"));
        std::fs::copy(&s0, &s).unwrap();
        let (tracker, log) = (d.join(format!("t{k}.csv")), d.join(format!("log{k}.csv")));
        let mut b: Vec<&str> = behaviour.clone();
        let log_arg = log.display().to_string();
        b.extend(["--tracker-log", &log_arg]);
        let c = Controller::with_tracker(&tracker, &b, &[]);
        let mut args = run_args(&c, &plan, &tracker, &s);
        args.extend(["--tracker-timeout-s".into(), "3".into()]);
        let out = prrcal().args(&args).assert().success();
        let err = String::from_utf8_lossy(&out.get_output().stderr).into_owned();
        if let Some(words) = says {
            assert!(err.contains(words) && err.contains("no reading of"), "{name}: {err}");
        }
        assert_eq!(common::assert_each_capture_is_its_own_stop(&grid_captures(&s), &tracker, &log), 49, "{name}");
        // The session file alone shows it too.
        prrcal()
            .arg("replay")
            .arg(&s)
            .arg("--check")
            .assert()
            .success()
            .stdout(predicates::str::contains("the 49 paired captures are their own stops' readings"));
        let p = d.join(format!("p{k}.csv"));
        prrcal().arg("replay").arg(&s).arg("--export").arg(&p).assert().success();
        let (um, arcsec) = r10(d, &p);
        eprintln!("{name}: r10 RMS true after {um:.3} um {arcsec:.2} arcsec");
        match first {
            None => first = Some((um, arcsec)),
            Some((u0, a0)) => assert!(
                (um - u0).abs() <= 0.1 * u0 && (arcsec - a0).abs() <= 0.1 * a0,
                "{name}: {um} um {arcsec} arcsec against {u0} um {a0} arcsec"
            ),
        }
    }
}

#[test]
fn run_captures_every_move_over_tcp_and_the_session_calibrates_against_the_truth() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (s, plan) = bench_session(d);
    let tracker = d.join("track.csv");
    let c = Controller::start(&tracker, &[]);
    let out = prrcal().args(run_args(&c, &plan, &tracker, &s)).assert().success();
    let text = String::from_utf8_lossy(&out.get_output().stdout).into_owned();
    assert!(text.contains("prrcal simulated controller") && text.contains("move 49/49"), "{text}");
    assert!(text.contains("joints read (q1 ") && !text.contains("mm) mm"), "joints printed with one unit: {text}");
    let grid = grid_captures(&s);
    assert_eq!(grid.len(), 49);
    for g in &grid {
        // The joints as read, beside the command: a few counts apart, never equal throughout.
        let cmd = g.commanded_mm.expect("the command is kept");
        assert!((0..3).all(|k| (g.q_mm[k] - cmd[k]).abs() < 0.001), "{g:?}");
        assert!(matches!(&g.measured, prrcal::session::Measured::Points(p) if p.len() == 4));
    }
    assert!(grid.iter().any(|g| g.q_mm != g.commanded_mm.unwrap()));
    // Run again: nothing left to do.
    prrcal()
        .args(run_args(&c, &plan, &tracker, &s))
        .assert()
        .success()
        .stdout(predicates::str::contains("captured in"));
    prrcal().arg("replay").arg(&s).arg("--check").assert().success();
    prrcal().arg("replay").arg(&s).arg("--export").arg(d.join("p.csv")).assert().success();
    // Against the hidden truth of the same stage (its measured world frame is the
    // campaign's: the same W points): as good as the in-process campaign's calibration.
    let (tcp_um, tcp_as) = r10(d, &d.join("p.csv"));
    let (in_um, in_as) = common::in_process_r10(d);
    eprintln!("r10 RMS over TCP {tcp_um:.2} um {tcp_as:.1} arcsec; in process {in_um:.2} um {in_as:.1} arcsec");
    assert!(tcp_um < 2.0 * in_um + 1.0 && tcp_as < 2.0 * in_as + 10.0, "{tcp_um} {tcp_as} vs {in_um} {in_as}");
}

#[test]
fn each_fault_stops_safe_keeps_the_captures_before_it_and_the_same_command_resumes() {
    for (kind, words) in [
        ("stall", "stall: axis A"),
        ("limit", "limit switch: the"),
        ("poserr", "position error: axis B"),
        ("drop", "connection to the controller was lost"),
        ("slow", "no reply to"),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let (s, plan) = bench_session(d);
        let tracker = d.join("track.csv");
        // The controller's 10th move is target 5's (each target is approached from below:
        // its pre-position, then the target).
        let c = Controller::start(&tracker, &["--fault", &format!("{kind}@10")]);
        let out = prrcal().args(run_args(&c, &plan, &tracker, &s)).assert().code(3);
        let err = String::from_utf8_lossy(&out.get_output().stderr).into_owned();
        assert!(err.contains("move 5 of 49") && err.contains(words), "{kind}: {err}");
        assert!(err.contains("motors off") && err.contains("resume at move 5"), "{kind}: {err}");
        assert_eq!(grid_captures(&s).len(), 4, "{kind}: the captures before the fault");
        assert!(c.motors_off(), "{kind}: the emulator's motors are off");
        // The same command resumes and completes the plan.
        prrcal()
            .args(run_args(&c, &plan, &tracker, &s))
            .assert()
            .success()
            .stdout(predicates::str::contains("resuming"));
        assert_eq!(grid_captures(&s).len(), 49, "{kind}");
    }
}

#[test]
fn ctrl_c_mid_move_stops_every_axis_and_turns_the_motors_off_keeping_the_captures() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (s, plan) = bench_session(d);
    let tracker = d.join("track.csv");
    // Real time: a move lasts about a second.
    let c = Controller::spawn("1", &tracker, &["--tracker-stable-ms", "100"], &[]);
    let mut run = std::process::Command::new(env!("CARGO_BIN_EXE_prrcal"))
        .args(run_args(&c, &plan, &tracker, &s))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until two moves are captured and the next is under way, then Ctrl-C while an
    // axis moves.
    let start = std::time::Instant::now();
    let captured = || prrcal::session::read_session(&s).map_or(0, |x| x.captures.grid.len());
    loop {
        assert!(start.elapsed() < Duration::from_secs(120), "the run never captured two moves");
        if captured() >= 2 && c.moving() {
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let pid = run.id().to_string();
    assert!(Command::new("kill").args(["-INT", &pid]).status().unwrap().success());
    let status = run.wait().unwrap();
    let mut err = String::new();
    run.stderr.take().unwrap().read_to_string(&mut err).unwrap();
    assert_eq!(status.code(), Some(3), "{err}");
    assert!(err.contains("interrupted") && err.contains("motors off"), "{err}");
    assert!(!c.moving(), "no axis moves after prrcal ended");
    assert!(c.motors_off(), "every motor is off");
    let kept = grid_captures(&s).len();
    assert!((2..49).contains(&kept), "{kept} captures kept");
    prrcal().arg("replay").arg(&s).arg("--check").assert().success();
}

#[test]
fn program_mode_runs_the_grid_program_and_a_handler_stops_it_safe() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (s, plan) = bench_session(d);
    let tracker = d.join("track.csv");
    let c = Controller::start(&tracker, &["--fault", "limit@14"]);
    let mut args = run_args(&c, &plan, &tracker, &s);
    args.push("--program".into());
    let out = prrcal().args(&args).assert().code(3);
    let err = String::from_utf8_lossy(&out.get_output().stderr).into_owned();
    assert!(err.contains("LIMSWI") && err.contains("move 7 of 49"), "{err}");
    assert_eq!(grid_captures(&s).len(), 6);
    assert!(c.motors_off());
    prrcal().args(&args).assert().success();
    assert_eq!(grid_captures(&s).len(), 49);
    prrcal().arg("replay").arg(&s).arg("--check").assert().success();
}

#[test]
fn run_refuses_bad_input_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("plan.csv"), "target_x_mm,target_y_mm,target_theta_deg,q1_mm,q2_mm,q3_mm\n0,0,60,1,2,x\n")
        .unwrap();
    prrcal()
        .args(["run", "--controller", "127.0.0.1:1", "--plan"])
        .arg(d.join("plan.csv"))
        .arg("--session")
        .arg(d.join("s.ron"))
        .assert()
        .code(2)
        .stderr(predicates::str::contains("plan.csv, line 2"));
    prrcal()
        .args(["run", "--controller", "127.0.0.1:1", "--axes", "AAB", "--plan"])
        .arg(d.join("plan.csv"))
        .arg("--session")
        .arg(d.join("s.ron"))
        .assert()
        .code(2)
        .stderr(predicates::str::contains("--axes `AAB`"));
    assert!(!d.join("s.ron").exists(), "nothing started on a refusal");
}
