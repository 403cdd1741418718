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
