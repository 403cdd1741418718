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
