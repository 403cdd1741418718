//! What the CLI tests share: the binary as a command, paths in the repository, and the
//! files of a simulated campaign as `calibrate` and `import` take them.

#![allow(dead_code)] // each test file uses its part

use assert_cmd::Command;
use std::ffi::OsString;
use std::path::{Path, PathBuf};

/// The `prrcal` binary, without colours.
pub fn prrcal() -> Command {
    let mut c = Command::cargo_bin("prrcal").unwrap();
    c.env("NO_COLOR", "1");
    c
}

/// A path in the repository.
pub fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

/// `--nominal` (the paper's stage) and the assistant points, joints and grid of the campaign
/// `prrcal simulate --out DIR` wrote, with `points` instead of its assistant points if given.
pub fn campaign_args(dir: &Path, points: Option<&Path>) -> Vec<OsString> {
    let points = points.map_or_else(|| dir.join("assistant_points.csv"), Path::to_path_buf);
    [
        "--nominal".into(),
        repo("fixtures/nominal.ron").into_os_string(),
        "--assist".into(),
        points.into_os_string(),
        "--assist-joints".into(),
        dir.join("assistant_joints.csv").into_os_string(),
        "--grid".into(),
        dir.join("grid.csv").into_os_string(),
    ]
    .into()
}

/// Every capture's four points are the emulator's reading of that very stop: each point is
/// the tracker file's row on the line its pairing names (the same coordinates), the
/// emulator's log says which stop that row is of, and all four are of one stop whose
/// encoders are the capture's joints (at 20,000 counts/mm). Returns how many captures were
/// checked.
pub fn assert_each_capture_is_its_own_stop(grid: &[prrcal::session::PoseCapture], tracker: &Path, log: &Path) -> usize {
    let rows: Vec<String> = std::fs::read_to_string(tracker).unwrap().lines().map(str::to_string).collect();
    let stops: std::collections::HashMap<usize, (usize, [i64; 3])> = std::fs::read_to_string(log)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let n = |i: usize| f[i].parse::<i64>().unwrap();
            (n(0) as usize, (n(3) as usize, [n(4), n(5), n(6)]))
        })
        .collect();
    for (k, g) in grid.iter().enumerate() {
        let prrcal::session::Measured::Points(points) = &g.measured else { panic!("capture {k}: no points") };
        let pairing = g.pairing.as_ref().unwrap_or_else(|| panic!("capture {k}: no pairing evidence"));
        let mut of: Vec<(usize, [i64; 3])> = Vec::new();
        for (p, line) in points.iter().zip(pairing.lines) {
            let row: Vec<&str> = rows[line - 1].split(',').collect();
            assert_eq!(row[0], p.label, "capture {k}, line {line}");
            let xyz: Vec<f64> = row[1..4].iter().map(|v| v.parse().unwrap()).collect();
            assert_eq!(xyz, [p.x_mm, p.y_mm, p.z_mm], "capture {k}: the point is the row of line {line}");
            of.push(*stops.get(&line).unwrap_or_else(|| panic!("capture {k}: line {line} is not in the log")));
        }
        assert!(of.iter().all(|o| o.0 == of[0].0), "capture {k} combines stops {of:?}");
        let counts = g.q_mm.map(|v| (v * 20_000.0).round() as i64);
        assert_eq!(of[0].1, counts, "capture {k}: the stop's encoders are the capture's joints");
    }
    grid.len()
}

/// A session started from the assistant points of `prrcal simulate --scenario fig4 --seed 5`'s
/// campaign (written to `d/c`): the W points and the as-built platform, what a bench session
/// starts from.
pub fn assisted_session(d: &Path, session: &Path) {
    prrcal().args(["simulate", "--scenario", "fig4", "--seed", "5", "--out"]).arg(d.join("c")).assert().success();
    prrcal()
        .arg("import")
        .arg("--nominal")
        .arg(repo("fixtures/nominal.ron"))
        .arg("--assist")
        .arg(d.join("c/assistant_points.csv"))
        .arg("--assist-joints")
        .arg(d.join("c/assistant_joints.csv"))
        .arg("-o")
        .arg(session)
        .assert()
        .success();
}

/// A session with the campaign's assistant points (`assisted_session`) and the paper's grid
/// plan as a joint table: what a bench session starts from.
pub fn bench_session(d: &Path) -> (PathBuf, PathBuf) {
    let s = d.join("s.ron");
    assisted_session(d, &s);
    let plan = d.join("plan.csv");
    prrcal().args(["plan", "-o"]).arg(&plan).assert().success();
    (s, plan)
}

/// True RMS over r10 (um, arcsec) of a parameter file against the campaign's truth in `d/c`.
pub fn r10(d: &Path, params: &Path) -> (f64, f64) {
    let out = prrcal()
        .args(["evaluate", "--format", "csv", "--params"])
        .arg(params)
        .arg("--truth")
        .arg(d.join("c/truth.csv"))
        .assert()
        .success();
    let t = String::from_utf8_lossy(&out.get_output().stdout).into_owned();
    let row: Vec<String> = t
        .lines()
        .map(|l| l.split(',').map(str::to_string).collect::<Vec<_>>())
        .find(|c| c.len() > 6 && c[0].starts_with("r10") && c[1] == "calibrated")
        .unwrap_or_else(|| panic!("no r10 row:\n{t}"));
    (row[4].parse().unwrap(), row[6].parse().unwrap())
}

/// One command to the Galil controller at `addr` on a handle of its own; the reply's data.
pub fn ask_controller(addr: &str, cmd: &str) -> String {
    use std::io::{Read, Write};
    let mut s = std::net::TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(std::time::Duration::from_secs(5))).unwrap();
    s.write_all(format!("{cmd}\r").as_bytes()).unwrap();
    let mut buf = Vec::new();
    let mut b = [0u8; 1];
    while s.read(&mut b).unwrap() == 1 {
        buf.push(b[0]);
        if buf == b":" || buf == b"?" || buf.ends_with(b"\r\n:") {
            break;
        }
    }
    String::from_utf8_lossy(&buf).trim_end_matches(':').trim().to_string()
}

/// Every chain's motor off (`_MOm` is 1 for a motor off: command reference, MO).
pub fn motors_off(addr: &str) -> bool {
    ["A", "B", "C"].iter().all(|a| ask_controller(addr, &format!("MG _MO{a}")).parse::<f64>() == Ok(1.0))
}

/// True RMS over r10 (um, arcsec) of the in-process calibration of the campaign in `d/c`
/// (`prrcal calibrate` of its files, exported to `d/inproc.csv`).
pub fn in_process_r10(d: &Path) -> (f64, f64) {
    let out = d.join("inproc.csv");
    prrcal().arg("calibrate").args(campaign_args(&d.join("c"), None)).arg("--export").arg(&out).assert().success();
    r10(d, &out)
}
