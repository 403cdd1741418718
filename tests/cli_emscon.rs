//! The tracker driven over Leica's emScon TPI, as the real binary runs it: `prrcal run
//! --tracker emscon:ADDR` against `prrcal simulate-controller --emscon-listen`, the controller
//! and the tracker over TCP on loopback. Each point is measured after its stop settled, so
//! each capture is its own stop's reading by construction; the data show it (every point
//! within 0.1 mm of where the model puts it at the joints read, while the pre-position puts
//! every point 0.22 mm or more away). A broken beam is measured again once; twice in a row it
//! is a named fault, with every capture before it kept and the motors off.

mod common;

use common::prrcal;
use std::io::{BufRead, BufReader, Read};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::Duration;

/// The simulated controller with its emScon tracker, killed when dropped.
struct Bench {
    child: Child,
    controller: String,
    tracker: String,
}

impl Bench {
    fn start(extra: &[&str]) -> Bench {
        Bench::start_scaled("50", extra)
    }

    /// Simulated time `scale` times faster than real time.
    fn start_scaled(scale: &str, extra: &[&str]) -> Bench {
        let mut child = Command::new(env!("CARGO_BIN_EXE_prrcal"))
            .args(["simulate-controller", "--listen", "127.0.0.1:0", "--scenario", "fig4", "--seed", "5"])
            .args(["--time-scale", scale, "--max-runtime-s", "300", "--emscon-listen", "127.0.0.1:0"])
            .args(extra)
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("simulate-controller starts");
        let mut out = BufReader::new(child.stdout.take().unwrap());
        let mut line = String::new();
        out.read_line(&mut line).unwrap();
        let controller = line.trim().strip_prefix("listening on ").expect("controller address").to_string();
        line.clear();
        out.read_line(&mut line).unwrap();
        let tracker = line.trim().strip_prefix("emscon listening on ").expect("emscon address").to_string();
        Bench { child, controller, tracker }
    }

    fn motors_off(&self) -> bool {
        common::motors_off(&self.controller)
    }

    fn run(&self, plan: &Path, session: &Path) -> assert_cmd::Command {
        let mut c = prrcal();
        c.args(["run", "--controller", &self.controller, "--plan"])
            .arg(plan)
            .args(["--tracker", &format!("emscon:{}", self.tracker), "--session"])
            .arg(session);
        c
    }
}

impl Drop for Bench {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

use common::{bench_session, r10};

/// Every capture's points against where the model puts them at the capture's own joints and
/// at its pre-position's: the largest distance from its own stop, the smallest from the
/// pre-position (mm).
fn own_and_other(session: &Path) -> (usize, f64, f64) {
    use prrcal::measure::approach::Approach;
    use prrcal::model::Joints;
    let s = prrcal::session::read_session(session).unwrap();
    let params = s.stage.params(session).unwrap();
    let assist: Vec<_> = s.captures.assist_points.iter().map(|c| c.point.clone()).collect();
    let model =
        prrcal::bench::PointModel::from_assist(params, &assist, prrcal::session::pairing_check::assist_joints(&s))
            .unwrap();
    let (mut own, mut other) = (0.0f64, f64::INFINITY);
    for g in &s.captures.grid {
        let prrcal::session::Measured::Points(pts) = &g.measured else { panic!("{g:?}") };
        assert_eq!(pts.len(), 4);
        assert_eq!(g.point_stats.len(), 4, "each point with its standard deviations and the air");
        assert!(g.pairing.is_none(), "nothing was paired: the tracker measured on request");
        let target = g.target.into();
        let q = Joints(g.q_mm);
        let at = model.predict(&q, &target).unwrap();
        let pre = model.predict(&Approach::FromBelow.pre_position(&q), &target).unwrap();
        for (k, p) in pts.iter().enumerate() {
            let w = model.world_xy(p);
            let d = |m: [f64; 2]| ((w[0] - m[0]).powi(2) + (w[1] - m[1]).powi(2)).sqrt();
            own = own.max(d(at[k].unwrap()));
            other = other.min(d(pre[k].unwrap()));
        }
        for st in &g.point_stats {
            assert!(st.std_um.iter().all(|v| *v > 0.0 && *v < 50.0) && st.temperature_c > 15.0, "{st:?}");
        }
    }
    (s.captures.grid.len(), own, other)
}

#[test]
fn a_calibration_over_both_links_measures_each_stop_itself_and_calibrates_against_the_truth() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (s, plan) = bench_session(d);
    let b = Bench::start(&[]);
    let out = b.run(&plan, &s).assert().success();
    let text = String::from_utf8_lossy(&out.get_output().stdout).into_owned();
    assert!(text.contains("tracker on emScon at") && text.contains("prrcal simulated AT901"), "{text}");
    assert!(text.contains("move 49/49") && text.contains("measured by the tracker (emScon)"), "{text}");
    let (n, own, other) = own_and_other(&s);
    eprintln!(
        "49 stops: each point within {:.1} um of its own stop, {:.0} um or more from its pre-position",
        own * 1e3,
        other * 1e3
    );
    assert_eq!(n, 49);
    assert!(own < 0.1 && other > 0.15, "own {own} mm, pre-position {other} mm");
    // What the server said of itself, kept with the session (its bench was the import's: in
    // its notes).
    assert!(text.contains("tracker serial 390117"), "{text}");
    let notes = prrcal::session::read_session(&s).unwrap().notes;
    assert!(
        notes.contains("grid moves measured by the tracker on emScon at") && notes.contains("serial 390117"),
        "{notes}"
    );
    prrcal().arg("replay").arg(&s).arg("--check").assert().success();
    prrcal().arg("replay").arg(&s).arg("--export").arg(d.join("p.csv")).assert().success();
    let (um, arcsec) = r10(d, &d.join("p.csv"));
    let (in_um, in_as) = common::in_process_r10(d);
    // The same stage read through the tracker's export file instead (its noise is the stop's,
    // whichever link reads it): the same readings, the same calibration.
    let file_session = d.join("file.ron");
    common::assisted_session(d, &file_session);
    let tracker = d.join("t.csv");
    let mut file_bench = Command::new(env!("CARGO_BIN_EXE_prrcal"))
        .args(["simulate-controller", "--listen", "127.0.0.1:0", "--scenario", "fig4", "--seed", "5"])
        .args(["--time-scale", "50", "--max-runtime-s", "300", "--tracker-stable-ms", "2500", "--tracker-out"])
        .arg(&tracker)
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(file_bench.stdout.take().unwrap()).read_line(&mut line).unwrap();
    let addr = line.trim().strip_prefix("listening on ").unwrap().to_string();
    prrcal()
        .args(["run", "--controller", &addr, "--plan"])
        .arg(&plan)
        .arg("--tracker")
        .arg(&tracker)
        .arg("--session")
        .arg(&file_session)
        .assert()
        .success();
    let _ = file_bench.kill();
    let _ = file_bench.wait();
    prrcal().arg("replay").arg(&file_session).arg("--export").arg(d.join("pf.csv")).assert().success();
    let (f_um, f_as) = r10(d, &d.join("pf.csv"));
    eprintln!(
        "r10 RMS true after: emScon over TCP {um:.3} um {arcsec:.2} arcsec; the tracker file over TCP {f_um:.3} um \
         {f_as:.2} arcsec; in process {in_um:.3} um {in_as:.2} arcsec"
    );
    assert!((um - f_um).abs() < 1e-9 && (arcsec - f_as).abs() < 1e-9, "{um} {arcsec} vs the file's {f_um} {f_as}");
    assert!(um < 2.0 * in_um + 0.5 && arcsec < 2.0 * in_as + 5.0, "{um} {arcsec} vs {in_um} {in_as}");
}

#[test]
fn a_broken_beam_is_measured_again_once_and_twice_in_a_row_stops_the_run_safe() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (s0, plan) = bench_session(d);
    // Measurement 40 is stop 10's C3: measured again (41), the run completes.
    let s = d.join("once.ron");
    std::fs::copy(&s0, &s).unwrap();
    let b = Bench::start(&["--emscon-fault", "beam@40"]);
    let out = b.run(&plan, &s).assert().success();
    let text = String::from_utf8_lossy(&out.get_output().stdout).into_owned();
    assert!(text.contains("1 measured again"), "{text}");
    assert_eq!(own_and_other(&s).0, 49);
    drop(b);
    // Measurements 41 and 42 (stop 11's P and its measuring again): a named fault at move 11,
    // the 10 captures before it kept, the motors off; the same command resumes.
    let s = d.join("twice.ron");
    std::fs::copy(&s0, &s).unwrap();
    let b = Bench::start(&["--emscon-fault", "beam@41", "--emscon-fault", "beam@42"]);
    let out = b.run(&plan, &s).assert().code(3);
    let err = String::from_utf8_lossy(&out.get_output().stderr).into_owned();
    assert!(err.contains("move 11 of 49") && err.contains("tracker: P: ES_C_StartMeasurement failed"), "{err}");
    assert!(err.contains("ES_RS_NoStationaryResult") && err.contains("motors off"), "{err}");
    assert_eq!(prrcal::session::read_session(&s).unwrap().captures.grid.len(), 10);
    assert!(b.motors_off());
    b.run(&plan, &s).assert().success().stdout(predicates::str::contains("resuming"));
    assert_eq!(own_and_other(&s).0, 49);
}

#[test]
fn a_tracker_that_is_not_there_or_held_by_another_client_is_said_plainly() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (s, plan) = bench_session(d);
    let b = Bench::start(&[]);
    // Another client holds the tracker.
    let _holder = prrcal::bench::emscon::EmsconLink::connect(
        b.tracker.parse().unwrap(),
        prrcal::bench::emscon::EmsconSettings::default(),
    )
    .unwrap();
    let out = b.run(&plan, &s).assert().failure();
    let err = String::from_utf8_lossy(&out.get_output().stderr).into_owned();
    assert!(err.contains("another program holds the tracker"), "{err}");
    let before = std::fs::read(&s).unwrap();
    // Nothing listens there.
    prrcal()
        .args(["run", "--controller", &b.controller, "--plan"])
        .arg(&plan)
        .args(["--tracker", "emscon:127.0.0.1:1", "--session"])
        .arg(&s)
        .assert()
        .failure()
        .stderr(predicates::str::contains("cannot connect to the emScon server at 127.0.0.1:1"));
    assert_eq!(std::fs::read(&s).unwrap(), before, "the session is left as it was");
}

#[test]
fn ctrl_c_while_the_tracker_measures_stops_the_axes_and_turns_the_motors_off() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (s, plan) = bench_session(d);
    // Simulated time 5x real: a point takes 0.3 s (1.5 s simulated), a stop's four 1.2 s.
    let b = Bench::start_scaled("5", &[]);
    let mut child = Command::new(env!("CARGO_BIN_EXE_prrcal"))
        .args(["run", "--controller", &b.controller, "--plan"])
        .arg(&plan)
        .args(["--tracker", &format!("emscon:{}", b.tracker), "--session"])
        .arg(&s)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    let captured = || prrcal::session::read_session(&s).map_or(0, |x| x.captures.grid.len());
    while captured() < 2 {
        assert!(start.elapsed() < Duration::from_secs(120), "the run never captured two moves");
        std::thread::sleep(Duration::from_millis(20));
    }
    // Into the third stop's measuring: its move takes about 0.2 s here, its points 1.2 s.
    std::thread::sleep(Duration::from_millis(700));
    assert!(Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap().success());
    let status = child.wait().unwrap();
    let mut err = String::new();
    child.stderr.take().unwrap().read_to_string(&mut err).unwrap();
    assert_eq!(status.code(), Some(3), "{err}");
    assert!(err.contains("interrupted") && err.contains("motors off"), "{err}");
    assert!(b.motors_off(), "every motor is off");
    let kept = prrcal::session::read_session(&s).unwrap().captures.grid.len();
    assert!((2..49).contains(&kept), "{kept} captures kept");
    prrcal().arg("replay").arg(&s).arg("--check").assert().success();
}

#[test]
fn a_check_on_the_bench_measures_over_emscon_and_leaves_the_session_as_it_was() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (s, plan) = bench_session(d);
    let b = Bench::start(&[]);
    b.run(&plan, &s).assert().success();
    // Validation commanded with the calibration: a measured after to check against.
    let p = d.join("p.csv");
    prrcal().arg("replay").arg(&s).arg("--export").arg(&p).assert().success();
    let v = d.join("v.csv");
    prrcal().args(["plan", "--radius", "10", "--step", "5", "--params"]).arg(&p).arg("-o").arg(&v).assert().success();
    b.run(&v, &s).args(["--phase", "validation"]).assert().success();
    let session = prrcal::session::read_session(&s).unwrap();
    assert!(
        session.captures.validation.iter().all(|c| c.commanded_with.is_some()),
        "the set each move was commanded with"
    );
    assert_eq!(session.results.validation.as_ref().unwrap().commanded_with, "calibrated");
    let before = std::fs::read(&s).unwrap();
    let out = prrcal()
        .arg("check")
        .arg(&s)
        .args(["--controller", &b.controller, "--tracker", &format!("emscon:{}", b.tracker)])
        .assert()
        .success();
    let text = String::from_utf8_lossy(&out.get_output().stdout).into_owned();
    // Sized to ten minutes with the tracker's four points a stop counted.
    assert!(text.contains("5x7: 5 poses x 7 cycles = 35 stops") && text.contains("9 min 20 s"), "{text}");
    assert!(text.contains("still calibrated"), "{text}");
    assert_eq!(std::fs::read(&s).unwrap(), before, "the checked session is byte for byte as it was");
    let check = d.join("s.check-1.ron");
    prrcal().arg("replay").arg(&check).arg("--check").assert().success();
}
