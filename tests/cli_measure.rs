//! The measurement-side subcommands (`assist`, `plan`, `simulate`, `evaluate`), run as the
//! real binary on the paper fixtures and on simulated data.

mod common;
use common::prrcal;

use assert_cmd::Command;
use predicates::prelude::*;
use std::path::{Path, PathBuf};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures").join(name)
}

fn stdout(c: &mut Command) -> String {
    String::from_utf8(c.assert().success().get_output().stdout.clone()).unwrap()
}

/// Value of one parameter row of `assist --format csv`.
fn csv_value(text: &str, chain: &str, name: &str) -> f64 {
    text.lines()
        .map(|l| l.split(',').collect::<Vec<_>>())
        .find(|c| c[0] == chain && c[1] == name)
        .unwrap_or_else(|| panic!("no {name} of chain {chain} in\n{text}"))[2]
        .parse()
        .unwrap()
}

#[test]
fn assist_on_table5_prints_table6_and_no_warning() {
    let text = stdout(prrcal().arg("assist").arg(fixture("paper/table5.csv")).args(["--format", "csv"]));
    assert!(text.starts_with("chain,parameter,value,unit,sigma,sigma_world_frame\n"), "{text}");
    assert!((csv_value(&text, "2", "alpha") - 120.0).abs() < 0.005);
    assert!((csv_value(&text, "1", "l2") - 95.0).abs() < 0.015);
    assert!((csv_value(&text, "3", "l3") - 28.0).abs() < 0.01);
    assert!((csv_value(&text, "1", "internal_beta") - 30.0).abs() < 0.03);
    prrcal()
        .arg("assist")
        .arg(fixture("paper/table5.csv"))
        .assert()
        .success()
        .stdout(predicate::str::contains("already in the world frame").and(predicate::str::contains("all passed")))
        .stderr(predicate::str::contains("warning").not());
}

/// Table 5's points without its comment lines, `drop` left out.
fn table5_without(d: &Path, drop: &str) -> PathBuf {
    let text = std::fs::read_to_string(fixture("paper/table5.csv")).unwrap();
    let kept: Vec<&str> = text.lines().filter(|l| !l.starts_with('#') && !l.starts_with(&format!("{drop},"))).collect();
    let p = d.join(format!("no_{drop}.csv"));
    std::fs::write(&p, kept.join("\n") + "\n").unwrap();
    p
}

#[test]
fn a_missing_label_is_named_with_the_parameters_it_leaves_not_derived() {
    let dir = tempfile::tempdir().unwrap();
    let points = table5_without(dir.path(), "B2");
    let said = "B2 is not among the assistant points: d0_2, l2_2 not derived";
    let out = prrcal().arg("assist").arg(&points).assert().success();
    let (text, err) = (
        String::from_utf8_lossy(&out.get_output().stdout).into_owned(),
        String::from_utf8_lossy(&out.get_output().stderr).into_owned(),
    );
    assert!(err.contains(said), "{err}");
    assert!(text.contains("not derived: d0_2, l2_2 (missing B2"), "{text}");
    assert!(text.lines().any(|l| l.contains("l2") && l.contains("not derived")), "{text}");
    assert!(!text.contains("consistency checks: all passed\n"), "not all passed with a label missing:\n{text}");
    // The CSV's stdout stays data; the label and the notes are said on stderr.
    let out = prrcal().arg("assist").arg(&points).args(["--format", "csv"]).assert().success();
    let err = String::from_utf8_lossy(&out.get_output().stderr).into_owned();
    assert!(err.contains(said) && err.contains("note: no W points"), "{err}");
    let csv = String::from_utf8_lossy(&out.get_output().stdout).into_owned();
    assert!(csv.lines().skip(1).all(|l| l.split(',').nth(2).is_some_and(|v| v.parse::<f64>().is_ok())), "{csv}");
}

#[test]
fn a_missing_reading_is_named_as_its_round_in_every_format() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(fixture("paper/table5.csv")).unwrap();
    let rows: Vec<&str> = text.lines().filter(|l| !l.starts_with('#') && !l.starts_with("label")).collect();
    // Four rounds, one after the other, each a few microns apart; P not read in round 2.
    let mut out = String::from("label,x_mm,y_mm\n");
    for round in 0..4 {
        for r in &rows {
            let c: Vec<&str> = r.split(',').collect();
            if round == 1 && c[0] == "P" {
                continue;
            }
            let x: f64 = c[1].parse().unwrap();
            out += &format!("{},{},{}\n", c[0], x + 0.002 * round as f64, c[2]);
        }
    }
    let p = dir.path().join("rounds.csv");
    std::fs::write(&p, out).unwrap();
    let table = prrcal().arg("assist").arg(&p).assert().success();
    let text = String::from_utf8_lossy(&table.get_output().stdout).into_owned();
    assert!(text.contains("round 2 of P missing") && !text.contains("round 4 of P"), "{text}");
    let csv = prrcal().arg("assist").arg(&p).args(["--format", "csv"]).assert().success();
    let err = String::from_utf8_lossy(&csv.get_output().stderr).into_owned();
    assert!(
        err.contains("note: no per-round derivation: P is read 3 time(s)") && err.contains("round 2 of P missing"),
        "{err}"
    );
}

#[test]
fn assist_flags_the_printed_c3() {
    prrcal()
        .arg("assist")
        .arg(fixture("paper/table5_printed_c3.csv"))
        .assert()
        .code(2)
        .stderr(predicate::str::contains("linkage B3-C3 = 125.0").and(predicate::str::contains("not equilateral")));
}

#[test]
fn assist_bad_input_exits_2_naming_file_line_field() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bad.csv");
    std::fs::write(&p, "label,x_mm,y_mm\nP,1,2\nC1,oops,3\n").unwrap();
    prrcal().arg("assist").arg(&p).assert().code(2).stderr(predicate::str::contains("bad.csv, line 3, field `x_mm`"));
    prrcal().args(["assist", "/no/such/file.csv"]).assert().code(2).stderr(predicate::str::contains("cannot read"));
}

#[test]
fn plan_writes_49_commands_and_a_galil_program() {
    let dir = tempfile::tempdir().unwrap();
    let (j, g) = (dir.path().join("j.csv"), dir.path().join("grid.dmc"));
    prrcal()
        .args(["plan", "-o"])
        .arg(&j)
        .arg("--galil")
        .arg(&g)
        .assert()
        .success()
        .stdout(predicate::str::contains("49 targets commandable, 0 rejected"));
    let table = std::fs::read_to_string(&j).unwrap();
    // Headed by what it is (the parameter set: the paper's nominal stage), then the columns.
    assert!(table.starts_with("# prrcal joint-command table") && table.contains("# parameter set: nominal"), "{table}");
    let data: Vec<&str> = table.lines().filter(|l| !l.starts_with('#')).collect();
    assert_eq!(data[0], "target_x_mm,target_y_mm,target_theta_deg,q1_mm,q2_mm,q3_mm");
    assert_eq!(data.len(), 50);
    let prog = std::fs::read_to_string(&g).unwrap();
    // One loop over the targets, which are in the array file beside the program: one PA per
    // axis in the axis form for the pre-position, one for the target.
    assert_eq!(prog.lines().filter(|l| l.starts_with("PAA=") || l.starts_with("PA ")).count(), 2);
    assert!(prog.lines().count() < 130 && prog.lines().all(|l| l.len() <= 80 && !l.contains(';')));
    // The arrays as the controller's QD downloads them: one array each, the 49 targets and
    // their count, ended by a backslash.
    let arrays = std::fs::read_to_string(dir.path().join("grid.arrays.qd")).unwrap();
    assert!(arrays.starts_with("QD QA[],0,49\r\n"), "{}", &arrays[..40]);
    assert_eq!(arrays.matches("QD Q").count(), 3);
    assert_eq!(arrays.matches('\\').count(), 3);
    assert!(!arrays.contains(' ') || arrays.lines().all(|l| l.starts_with("QD ") || !l.contains(' ')));
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let plain = dir.path().join("plain");
        std::fs::write(&plain, "").unwrap();
        let mode = |p: &std::path::Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
        for p in [&j, &g] {
            assert_eq!(mode(p), mode(&plain), "{} is not created like a plain file", p.display());
        }
    }
}

#[test]
fn plan_refuses_a_program_beyond_the_controller_memory_and_writes_the_ik() {
    let dir = tempfile::tempdir().unwrap();
    let (j, g, ik) = (dir.path().join("j.csv"), dir.path().join("g.dmc"), dir.path().join("ik.dmc"));
    prrcal()
        .args(["plan", "--step", "0.25", "--orientations", "57,60,63", "-o"])
        .arg(&j)
        .arg("--galil")
        .arg(&g)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("24000").and(predicate::str::contains("split the plan")));
    // A refusal writes nothing: not the program, and not the joint table either.
    assert!(!g.exists() && !j.exists() && !dir.path().join("g.arrays.qd").exists());
    prrcal()
        .args(["plan", "-o"])
        .arg(&j)
        .args(["--galil"])
        .arg(&g)
        .args(["--wait-input", "4", "--trigger-output", "2", "--galil-ik"])
        .arg(&ik)
        .assert()
        .success()
        .stdout(predicate::str::contains("#IKQ"));
    let prog = std::fs::read_to_string(&g).unwrap();
    assert!(prog.contains("\nAI -4\nSB 2\nAI 4\nCB 2\n"), "the done-signal's edge");
    // One loadable program: the grid program carries the IK, each label once.
    for label in ["#IKQ", "#CALMOVE", "#POSERR"] {
        assert_eq!(prog.lines().filter(|l| *l == label).count(), 1, "{label}");
    }
    let ik = std::fs::read_to_string(&ik).unwrap();
    assert!(ik.contains("#IKQ") && ik.lines().all(|l| l.len() <= 80 && !l.contains(';')));
}

#[test]
fn plan_reports_rejected_targets_and_refuses_an_empty_plan() {
    let dir = tempfile::tempdir().unwrap();
    let j = dir.path().join("j.csv");
    prrcal()
        .args(["plan", "--radius", "20", "-o"])
        .arg(&j)
        .assert()
        .success()
        .stderr(predicate::str::contains("rejected target").and(predicate::str::contains("out of reach")));
    prrcal()
        .args(["plan", "--orientations", "-60", "-o"])
        .arg(&j)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("none of the"));
    prrcal().args(["plan", "--step", "0", "-o"]).arg(&j).assert().code(2).stderr(predicate::str::contains("--step"));
}

#[test]
fn simulate_then_assist_and_evaluate() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("camp");
    prrcal().args(["simulate", "--scenario", "fig4", "--seed", "5", "--out"]).arg(&out).assert().success();
    for f in ["assistant_points.csv", "assistant_joints.csv", "grid.csv", "validation.csv", "truth.csv"] {
        assert!(out.join(f).exists(), "{f}");
    }
    // Reproducible: the same seed writes the same files.
    let out2 = dir.path().join("camp2");
    prrcal().args(["simulate", "--scenario", "fig4", "--seed", "5", "--out"]).arg(&out2).assert().success();
    for f in ["assistant_points.csv", "grid.csv", "truth.csv"] {
        assert_eq!(std::fs::read(out.join(f)).unwrap(), std::fs::read(out2.join(f)).unwrap(), "{f}");
    }
    let text = stdout(
        prrcal()
            .arg("assist")
            .arg(out.join("assistant_points.csv"))
            .arg("--joints")
            .arg(out.join("assistant_joints.csv"))
            .args(["--format", "csv"]),
    );
    assert!(text.lines().any(|l| l.starts_with("1,d0,")), "d0 derived with joints:\n{text}");
    // The truth evaluated against itself has no error; nominal parameters beside it do.
    let text = stdout(
        prrcal()
            .arg("evaluate")
            .arg("--params")
            .arg(out.join("truth.csv"))
            .arg("--truth")
            .arg(out.join("truth.csv"))
            .args(["--format", "csv", "--step", "2"]),
    );
    let rows: Vec<Vec<&str>> = text.lines().skip(1).map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 8);
    for r in &rows {
        let rms: f64 = r[4].parse().unwrap();
        if r[1] == "calibrated" {
            assert!(rms < 1e-6, "{r:?}");
        } else {
            assert!(rms > 1.0, "{r:?}");
        }
    }
}

#[test]
fn simulate_and_evaluate_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    prrcal()
        .args(["simulate", "--scenario", "fig9", "--seed", "1", "--out"])
        .arg(dir.path())
        .assert()
        .code(2)
        .stderr(predicate::str::contains("fig9"));
    let p = dir.path().join("p.csv");
    std::fs::write(&p, "chain,parameter,value,unit\n1,alpha,zero,deg\n").unwrap();
    prrcal()
        .arg("evaluate")
        .arg("--params")
        .arg(&p)
        .arg("--truth")
        .arg(fixture("nominal.ron"))
        .assert()
        .code(2)
        .stderr(predicate::str::contains("p.csv, line 2, field `value`"));
}

#[test]
fn calibrate_says_on_stderr_which_assistant_parameters_a_missing_label_leaves_not_derived() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    prrcal().args(["simulate", "--scenario", "fig4", "--seed", "3", "--out"]).arg(d).assert().success();
    let text = std::fs::read_to_string(d.join("assistant_points.csv")).unwrap();
    let kept: Vec<&str> = text.lines().filter(|l| !l.starts_with("B2,")).collect();
    assert!(kept.len() < text.lines().count(), "the campaign's file has B2 rows:\n{text}");
    let points = d.join("no_b2.csv");
    std::fs::write(&points, kept.join("\n") + "\n").unwrap();
    prrcal()
        .arg("calibrate")
        .args(common::campaign_args(d, Some(&points)))
        .arg("--export")
        .arg(d.join("p.csv"))
        .assert()
        .success()
        .stderr(predicate::str::contains(
            "warning: assistant points: B2 is not among the assistant points: d0_2, l2_2 not derived",
        ));
}
