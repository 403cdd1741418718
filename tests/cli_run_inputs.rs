//! What `prrcal run` checks before it commands anything, as the real binary: the session's
//! lock (one prrcal per session file, the workbench's too), every row of the plan, and a
//! session without assistant points said at the start and at the end.

mod common;

use common::prrcal;
use prrcal::session::SessionLock;
use prrcal::session::lock::lock_path;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// `prrcal simulate-controller` on 127.0.0.1 (a free port), its tracker writing to
/// `tracker` when given; killed when dropped.
struct Controller {
    child: Child,
    addr: String,
}

impl Controller {
    fn start(tracker: Option<&Path>) -> Controller {
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_prrcal"));
        cmd.args(["simulate-controller", "--listen", "127.0.0.1:0", "--scenario", "fig4", "--seed", "5"]).args([
            "--time-scale",
            "50",
            "--max-runtime-s",
            "120",
        ]);
        if let Some(t) = tracker {
            cmd.arg("--tracker-out").arg(t);
        }
        let mut child =
            cmd.stdout(Stdio::piped()).stderr(Stdio::inherit()).spawn().expect("simulate-controller starts");
        let mut line = String::new();
        BufReader::new(child.stdout.take().unwrap()).read_line(&mut line).unwrap();
        let addr =
            line.trim().strip_prefix("listening on ").unwrap_or_else(|| panic!("first line: {line}")).to_string();
        Controller { child, addr }
    }
}

impl Drop for Controller {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// The `n` moves of the default plan (`prrcal plan -o`) nearest home, in the plan's order:
/// the emulator's stage starts at home, and a plan must span its encoders' readings.
fn small_plan(d: &Path, n: usize) -> PathBuf {
    let full = d.join("full.csv");
    prrcal().args(["plan", "-o"]).arg(&full).assert().success();
    let text = std::fs::read_to_string(&full).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header = lines.next().unwrap();
    let body: Vec<&str> = lines.collect();
    let off_home = |l: &str| -> f64 {
        l.split(',').skip(3).take(3).map(|v| (v.parse::<f64>().unwrap() - 126.224).abs()).fold(0.0, f64::max)
    };
    let mut near: Vec<usize> = (0..body.len()).collect();
    near.sort_by(|&a, &b| off_home(body[a]).total_cmp(&off_home(body[b])));
    near.truncate(n);
    near.sort();
    let rows: Vec<&str> = std::iter::once(header).chain(near.iter().map(|&k| body[k])).collect();
    let plan = d.join("plan.csv");
    std::fs::write(&plan, rows.join("\n") + "\n").unwrap();
    plan
}

fn run_cmd(controller: &str, plan: &Path, session: &Path) -> assert_cmd::Command {
    let mut c = prrcal();
    c.args(["run", "--controller", controller, "--plan"]).arg(plan).arg("--session").arg(session);
    c
}

fn stdout_of(a: &assert_cmd::assert::Assert) -> String {
    String::from_utf8_lossy(&a.get_output().stdout).into_owned()
}

fn stderr_of(a: &assert_cmd::assert::Assert) -> String {
    String::from_utf8_lossy(&a.get_output().stderr).into_owned()
}

#[test]
fn a_session_open_in_the_workbench_is_refused_at_once_naming_its_lock() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let plan = small_plan(d, 3);
    let s = d.join("s.ron");
    // What the workbench holds while it has the session open.
    let held = SessionLock::acquire(&s).unwrap().expect("a writable folder keeps a lock");
    // No controller at that address: a run that got past the lock would fail otherwise.
    let a = run_cmd("127.0.0.1:1", &plan, &s).timeout(Duration::from_secs(20)).assert().code(2);
    let err = stderr_of(&a);
    assert!(err.contains("open in another prrcal") && err.contains("s.ron.lock"), "{err}");
    assert!(err.contains(&std::process::id().to_string()), "names the holder: {err}");
    assert!(!err.contains("connect"), "refused before the controller is tried: {err}");
    assert!(!s.exists(), "nothing written into a session someone else has open");
    drop(held);
    assert!(!lock_path(&s).exists());
}

#[test]
fn run_holds_the_lock_while_it_runs_and_releases_it_on_error() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let plan = small_plan(d, 2);
    let s = d.join("s.ron");
    // A session with its assistant points (the world frame a reading is checked in).
    common::assisted_session(d, &s);
    // A tracker file the controller never writes: the run waits for the first reading (and
    // once more after approaching again), then stops (exit 3), the lock held all the while.
    let c = Controller::start(None);
    let child = Command::new(env!("CARGO_BIN_EXE_prrcal"))
        .args(["run", "--controller", &c.addr, "--plan"])
        .arg(&plan)
        .arg("--session")
        .arg(&s)
        .arg("--tracker")
        .arg(d.join("silent.csv"))
        .args(["--tracker-timeout-s", "4"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(30);
    while !lock_path(&s).exists() && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(lock_path(&s).exists(), "the run took the session's lock");
    let e = SessionLock::acquire(&s).expect_err("the run holds the session's lock");
    assert!(e.to_string().contains("open in another prrcal"), "{e}");
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(3), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(!lock_path(&s).exists(), "the lock file goes with the run");
    assert!(SessionLock::acquire(&s).unwrap().is_some(), "and the lock with it");
}

#[test]
fn a_slipped_digit_in_the_plan_is_refused_before_anything_is_sent() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let plan = small_plan(d, 4);
    let text = std::fs::read_to_string(&plan).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    // Row 3's q1 with its decimal point slipped: 119.6 -> 1196.
    let mut cells: Vec<String> = lines[3].split(',').map(str::to_string).collect();
    let q1: f64 = cells[3].parse().unwrap();
    cells[3] = format!("{}", (q1 * 10.0).round());
    lines[3] = cells.join(",");
    let bad = d.join("slipped.csv");
    std::fs::write(&bad, lines.join("\n") + "\n").unwrap();
    let s = d.join("s.ron");
    // A controller that answers: the refusal is the plan's, before a connection is made.
    let c = Controller::start(None);
    for program in [false, true] {
        let mut cmd = run_cmd(&c.addr, &bad, &s);
        if program {
            cmd.arg("--program");
        }
        let a = cmd.timeout(Duration::from_secs(30)).assert().code(2);
        let err = stderr_of(&a);
        assert!(
            err.contains("slipped.csv, line 4, field `q1_mm`") && err.contains("row 3"),
            "program {program}: {err}"
        );
        assert!(err.contains("outside the slider's travel") && err.contains("before the first move"), "{err}");
        assert!(!stdout_of(&a).contains("controller at"), "never connected: {}", stdout_of(&a));
        assert!(!s.exists(), "nothing started on a refusal");
    }
    // A target the nominal stage cannot reach, its row named too.
    let mut cells: Vec<String> = text.lines().nth(2).unwrap().split(',').map(str::to_string).collect();
    cells[0] = "60".into();
    let mut far = text.lines().map(str::to_string).collect::<Vec<_>>();
    far[2] = cells.join(",");
    std::fs::write(d.join("far.csv"), far.join("\n") + "\n").unwrap();
    let a = run_cmd(&c.addr, &d.join("far.csv"), &s).assert().code(2);
    let err = stderr_of(&a);
    assert!(err.contains("far.csv, line 3") && err.contains("row 2") && err.contains("nominal model's reach"), "{err}");
}

#[test]
fn a_session_without_assistant_points_is_told_at_the_start_and_not_called_done() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let plan = small_plan(d, 3);
    let s = d.join("s.ron");
    let c = Controller::start(None);
    let a = run_cmd(&c.addr, &plan, &s).timeout(Duration::from_secs(60)).assert().success();
    let out = stdout_of(&a);
    let note = out.find("has no assistant points").unwrap_or_else(|| panic!("no note at the start:\n{out}"));
    let first_move = out.find("move 1/3").unwrap_or_else(|| panic!("{out}"));
    assert!(note < first_move, "said before the first move:\n{out}");
    assert!(out.contains("prrcal import --nominal N.ron --assist POINTS"), "{out}");
    assert!(!out.contains("done:"), "{out}");
    let end = out.lines().last().unwrap_or_default();
    assert!(end.contains("cannot be calibrated yet") && end.contains("W_cso, W_csx, W_csy"), "{end}");
    assert!(end.contains("P, C1, C2, C3") && end.contains("readings of 3 grid moves"), "{end}");
}
