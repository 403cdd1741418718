//! `prrcal check` and `prrcal history`, run as a user would, on the simulated stage: the
//! check leaves the session byte for byte, is its own file that `replay --check` judges
//! again, says "still calibrated" on the unchanged stage and "recalibrate" on a knocked or
//! drifted one (naming the knock's chain); the history of three calibrations and four checks.

mod common;
use common::prrcal;

use predicates::prelude::*;
use std::path::{Path, PathBuf};

/// A simulated calibration of stage `seed` (fig4) with `drift` um/h, as `name` in `dir`.
fn calibrated(dir: &Path, name: &str, seed: u64, drift: f64, extra: &[&str]) -> PathBuf {
    let s = dir.join(name);
    prrcal()
        .args(["simulate", "--scenario", "fig4", "--seed", &seed.to_string()])
        .args(["--drift-um-per-h", &drift.to_string()])
        .args(extra)
        .arg("--session")
        .arg(&s)
        .assert()
        .success();
    s
}

fn check(session: &Path, args: &[&str]) -> String {
    let out = prrcal().arg("check").arg(session).args(args).assert().success().get_output().stdout.clone();
    String::from_utf8(out).unwrap()
}

/// The answer line of a check's output.
fn answer(out: &str) -> &str {
    out.lines()
        .find(|l| l.starts_with("still calibrated") || l.starts_with("recalibrate") || l.starts_with("cannot tell"))
        .unwrap_or("")
}

#[test]
fn a_check_leaves_the_session_byte_for_byte_and_replay_judges_it_again() {
    let dir = tempfile::tempdir().unwrap();
    let s = calibrated(dir.path(), "stage.ron", 1, 0.0, &[]);
    let before = std::fs::read(&s).unwrap();
    let out = check(&s, &[]);
    // The cost is said before the check, at the bench's stated time per move.
    assert!(out.contains("100 moves (a pre-position and the pose) x 5 s = 8 min 20 s at the bench"), "{out}");
    assert!(answer(&out).starts_with("still calibrated"), "{out}");
    assert_eq!(std::fs::read(&s).unwrap(), before, "the checked session changed");
    assert!(out.contains("stage.ron is unchanged"), "{out}");
    let c = dir.path().join("stage.check-1.ron");
    prrcal().arg("replay").arg(&c).arg("--check").assert().success().stdout(
        predicate::str::contains("the stored answer matches").and(predicate::str::contains("is as it was checked")),
    );
    // A second check is a second file; the session still untouched.
    check(&s, &["--cycles", "4"]);
    assert!(dir.path().join("stage.check-2.ron").exists());
    assert_eq!(std::fs::read(&s).unwrap(), before);
    // A stored answer that is not the captures' is found.
    let text = std::fs::read_to_string(&c).unwrap();
    let forged = dir.path().join("forged.ron");
    std::fs::write(&forged, text.replacen("verdict: StillCalibrated", "verdict: Recalibrate", 1)).unwrap();
    prrcal()
        .arg("replay")
        .arg(&forged)
        .arg("--check")
        .assert()
        .code(1)
        .stderr(predicate::str::contains("result.verdict"));
}

#[test]
fn a_knocked_joint_offset_says_recalibrate_and_names_its_chain() {
    let dir = tempfile::tempdir().unwrap();
    for seed in 1..=3u64 {
        let s = calibrated(dir.path(), &format!("s{seed}.ron"), seed, 0.0, &[]);
        let out = check(&s, &[]);
        assert!(answer(&out).starts_with("still calibrated"), "seed {seed}: {out}");
        let chain = (seed % 3 + 1) as usize;
        let out = check(&s, &["--knock", &format!("joint-offset:{chain}:20um")]);
        let a = answer(&out);
        assert!(a.starts_with("recalibrate"), "seed {seed}: {out}");
        assert!(a.contains(&format!("chain {chain}'s")), "seed {seed}, knocked chain {chain}: {a}");
    }
}

#[test]
fn two_days_of_drift_say_recalibrate_and_point_at_the_linkages() {
    let dir = tempfile::tempdir().unwrap();
    let s = calibrated(dir.path(), "warm.ron", 4, 5.0, &[]);
    let out = check(&s, &["--elapsed-h", "48"]);
    let a = answer(&out);
    assert!(a.starts_with("recalibrate") && a.contains("every chain's linkage length"), "{out}");
    assert!(out.contains("the simulated stage 2 days") || out.contains("48 h"), "{out}");
}

#[test]
fn what_cannot_be_checked_is_refused_naming_why() {
    let dir = tempfile::tempdir().unwrap();
    let s = calibrated(dir.path(), "part.ron", 2, 0.0, &["--stop-after", "130"]);
    prrcal()
        .arg("check")
        .arg(&s)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("no calibration yet").or(predicate::str::contains("no validation")));
    let s = calibrated(dir.path(), "whole.ron", 2, 0.0, &[]);
    prrcal()
        .arg("check")
        .arg(&s)
        .args(["--knock", "twist:1:3"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("expected KIND:CHAIN:AMOUNT"));
    prrcal().arg("check").arg(&s).args(["--poses", "7"]).assert().code(2).stderr(predicate::str::contains("1 to 5"));
    check(&s, &[]);
    prrcal()
        .arg("check")
        .arg(dir.path().join("whole.check-1.ron"))
        .assert()
        .code(2)
        .stderr(predicate::str::contains("is a check file, not a session"));
}

#[test]
fn the_history_of_three_calibrations_and_four_checks() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    calibrated(d, "a.ron", 3, 1.0, &[]);
    calibrated(d, "b.ron", 3, 1.0, &["--plan", "fig7x3"]);
    let c = calibrated(d, "c.ron", 3, 1.0, &["--rounds", "3"]);
    for h in ["1", "4", "8", "16"] {
        check(&c, &["--elapsed-h", h]);
    }
    let page = d.join("history.html");
    let out = prrcal().arg("history").arg(d).arg("--html").arg(&page).assert().success().get_output().stdout.clone();
    let out = String::from_utf8(out).unwrap();
    assert!(out.contains("history of simulated fig4 seed 3") && out.contains("3 calibrations, 4 checks"), "{out}");
    assert_eq!(out.lines().filter(|l| l.contains("  calibration  ")).count(), 3, "{out}");
    assert_eq!(out.lines().filter(|l| l.contains("  check  ")).count(), 4, "{out}");
    assert!(
        out.contains("a.ron -> b.ron") && out.contains("b.ron -> c.ron") && out.contains("combined sigma"),
        "{out}"
    );
    // The linkages grow 1 um/h: the orientation shift grows, with a rate and its uncertainty.
    assert!(out.contains("arcsec/h +-") && out.contains("over 5 points"), "{out}");
    assert!(out.contains("next check:"), "{out}");
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(html.contains("<svg") && html.contains("History of simulated fig4 seed 3") && html.contains("outer edge"));
    // A stage by its identifier, from inside the folder; another is refused, naming those there.
    prrcal().current_dir(d).arg("history").arg("simulated fig4 seed 3").assert().success();
    prrcal()
        .current_dir(d)
        .arg("history")
        .arg("simulated fig4 seed 9")
        .assert()
        .code(2)
        .stderr(predicate::str::contains("its stages: simulated fig4 seed 3"));
}
