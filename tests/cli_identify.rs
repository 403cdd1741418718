//! `prrcal calibrate` and `prrcal accuracy`, run as the real binary on simulated campaigns.

mod common;
use common::{campaign_args, prrcal};

use assert_cmd::Command;
use predicates::prelude::*;
use std::path::{Path, PathBuf};

fn nominal() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures").join("nominal.ron")
}

fn stdout(c: &mut Command) -> String {
    String::from_utf8(c.assert().success().get_output().stdout.clone()).unwrap()
}

/// A simulated campaign's files in a temporary directory.
fn campaign(scenario: &str, seed: &str) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    prrcal().args(["simulate", "--scenario", scenario, "--seed", seed, "--out"]).arg(dir.path()).assert().success();
    dir
}

fn calibrate(dir: &Path, method: &str, export: &str) -> Command {
    let mut c = prrcal();
    c.arg("calibrate")
        .args(campaign_args(dir, None))
        .arg("--validation")
        .arg(dir.join("validation.csv"))
        .args(["--method", method, "--export"])
        .arg(dir.join(export));
    c
}

/// rms_um of the calibrated and of the nominal parameters in region `r10 theta0`.
fn evaluate_r10(dir: &Path, params: &str) -> (f64, f64) {
    let text = stdout(
        prrcal()
            .arg("evaluate")
            .arg("--params")
            .arg(dir.join(params))
            .arg("--truth")
            .arg(dir.join("truth.csv"))
            .args(["--format", "csv", "--step", "2"]),
    );
    let rms = |who: &str| -> f64 {
        text.lines().map(|l| l.split(',').collect::<Vec<_>>()).find(|c| c[0] == "r10 theta0" && c[1] == who).unwrap()[4]
            .parse()
            .unwrap()
    };
    (rms("calibrated"), rms("nominal"))
}

#[test]
fn fused_calibration_prints_the_three_reports_and_exports_parameters_that_work() {
    let dir = campaign("fig3", "3");
    let text = stdout(&mut calibrate(dir.path(), "fused", "fused.csv"));
    for want in [
        "identification: fused",
        "alpha_1",
        "grid model residuals",
        "platform axis angle phi",
        "predicted after: the calibrated stage's true error",
        "identifiability (grid (49 poses at 1 orientation(s)) + 21 assistant priors (correlated))",
        "numerical rank 21 of 21",
        "validation (",
        "predicted",
        "written to",
    ] {
        assert!(text.contains(want), "missing `{want}` in\n{text}");
    }
    let (cal, nom) = evaluate_r10(dir.path(), "fused.csv");
    // fig3 misses by ~100+ um uncalibrated; calibrated, what is left is the world-frame floor.
    assert!(cal < nom / 5.0, "calibrated {cal} um, nominal {nom} um");
}

#[test]
fn every_method_runs_by_name_and_paper_replace_is_labelled() {
    let dir = campaign("fig4", "8");
    for m in ["decoupled", "decoupled-iterated", "nonlinear", "combined", "paper-replace"] {
        let text = stdout(&mut calibrate(dir.path(), m, &format!("{m}.ron")));
        assert!(text.contains(&format!("identification: {m} (")), "{m}:\n{text}");
        match m {
            "paper-replace" => {
                assert!(text.contains("REPRODUCTION") && text.contains("labelled reproduction"), "{text}")
            }
            "nonlinear" => {
                assert!(text.contains("numerical rank 12 of 21") && text.contains("held at nominal"), "{text}");
                assert!(text.contains("d0_1 and A_1 along guide X cannot be told apart"), "{text}");
                assert!(text.contains("beta_2 cannot be told from a shift of A_2"), "{text}");
            }
            "decoupled" => assert!(text.contains("chain 1: rank 4 of 7"), "{text}"),
            _ => {}
        }
        // the exported RON file is a stage file the other commands read
        prrcal().args(["ik", "0", "0", "60", "--params"]).arg(dir.path().join(format!("{m}.ron"))).assert().success();
    }
}

#[test]
fn too_few_poses_is_bad_input_saying_how_many() {
    let dir = campaign("fig4", "1");
    let grid = std::fs::read_to_string(dir.path().join("grid.csv")).unwrap();
    let short: String = grid.lines().take(6).map(|l| format!("{l}\n")).collect();
    std::fs::write(dir.path().join("grid.csv"), short).unwrap();
    calibrate(dir.path(), "fused", "out.csv")
        .assert()
        .code(2)
        .stderr(predicate::str::contains("5 usable poses, at least 7 needed"));
}

/// The grid file with line `line` (1-based, the header is line 1) changed by `edit`.
fn edit_line(path: &Path, line: usize, edit: impl Fn(&mut Vec<String>)) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let mut cells: Vec<String> = lines[line - 1].split(',').map(str::to_string).collect();
    edit(&mut cells);
    lines[line - 1] = cells.join(",");
    std::fs::write(path, lines.join("\n") + "\n").unwrap();
}

#[test]
fn every_fault_of_a_grid_file_is_named_in_one_run() {
    let dir = campaign("fig4", "1");
    let grid = dir.path().join("grid.csv");
    let text = std::fs::read_to_string(&grid).unwrap();
    let short: String = text.lines().take(8).map(|l| format!("{l}\n")).collect(); // 7 poses
    std::fs::write(&grid, short).unwrap();
    edit_line(&grid, 4, |c| c[7] = "NaN".into()); // meas_y_mm
    edit_line(&grid, 6, |c| c[3] = "400".into()); // q1: out of the stage's reach
    let out = calibrate(dir.path(), "fused", "out.csv").assert().code(2).get_output().stderr.clone();
    let err = String::from_utf8(out).unwrap();
    for want in ["grid.csv, line 4, field `meas_y_mm`", "grid.csv, line 6: target", "5 usable poses, at least 7 needed"]
    {
        assert!(err.contains(want), "missing `{want}` in\n{err}");
    }
    assert_eq!(err.matches("line 4").count(), 1, "{err}");
    // The full grid with the same two faults: --skip-bad-rows proceeds and lists both, with why.
    let dir = campaign("fig4", "1");
    let grid = dir.path().join("grid.csv");
    edit_line(&grid, 4, |c| c[7] = "NaN".into());
    edit_line(&grid, 6, |c| c[3] = "400".into());
    calibrate(dir.path(), "fused", "out.csv").assert().code(2).stderr(predicate::str::contains("--skip-bad-rows"));
    let out = calibrate(dir.path(), "fused", "out.csv").arg("--skip-bad-rows").assert().success().get_output().clone();
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("left out ") && err.contains("grid.csv, line 4, field `meas_y_mm`"), "{err}");
    assert!(err.contains("grid.csv, line 6: target") && err.contains("forward kinematics fails"), "{err}");
}

/// |dp| rms (um) of the stats line of a report that starts with `label`.
fn dp_rms(text: &str, label: &str) -> f64 {
    let line =
        text.lines().find(|l| l.trim_start().starts_with(label)).unwrap_or_else(|| panic!("no {label} in\n{text}"));
    let after = line.split("|dp| mean").nth(1).unwrap();
    after.split_whitespace().nth(2).unwrap().parse().unwrap()
}

#[test]
fn validation_moves_driven_with_the_calibration_give_the_measured_after() {
    // The paper's Figs. 15-18: calibrate, drive the validation moves with the result on the
    // same (simulated) stage, measure. The measured after is the truth plus tracker noise.
    let dir = campaign("fig4", "7");
    let d = dir.path();
    let first = stdout(&mut calibrate(d, "fused", "fused.csv"));
    assert!(first.contains("NOMINAL") && first.contains("measured after: none"), "{first}");
    stdout(
        prrcal()
            .args(["simulate", "--scenario", "fig4", "--seed", "7", "--validate-with"])
            .arg(d.join("fused.csv"))
            .arg("--out")
            .arg(d),
    );
    let note = std::fs::read_to_string(d.join("validation_commanded_with.txt")).unwrap();
    assert!(note.contains("calibrated parameters of"), "{note}");
    let text = stdout(&mut calibrate(d, "fused", "again.csv"));
    assert!(text.contains("moves commanded with the calibrated parameters"), "{text}");
    let after = dp_rms(&text, "measured after");
    let (truth_r10, _) = evaluate_r10(d, "fused.csv");
    let noise = 50f64.sqrt(); // sqrt(2) x 5 um: a measured pose of P, C1..C3 at 10 um
    let expect = truth_r10.hypot(noise);
    assert!((after / expect - 1.0).abs() < 0.25, "measured after {after} um, truth {truth_r10} + noise = {expect} um");
    // the identification itself is the same: the grid did not change
    assert_eq!(
        std::fs::read_to_string(d.join("fused.csv")).unwrap(),
        std::fs::read_to_string(d.join("again.csv")).unwrap()
    );
}

#[test]
fn bad_inputs_exit_2_naming_the_fault() {
    let dir = campaign("fig4", "2");
    let d = dir.path();
    // unknown method: clap names it and lists the methods
    calibrate(d, "pseudo", "out.csv").assert().code(2).stderr(
        predicate::str::contains("invalid value 'pseudo' for '--method")
            .and(predicate::str::contains("decoupled-iterated"))
            .and(predicate::str::contains("paper-replace")),
    );
    // fused needs the assistant points
    prrcal()
        .arg("calibrate")
        .arg("--nominal")
        .arg(nominal())
        .arg("--grid")
        .arg(d.join("grid.csv"))
        .arg("--export")
        .arg(d.join("out.csv"))
        .assert()
        .code(2)
        .stderr(predicate::str::contains("needs the assistant measurements").and(predicate::str::contains("--assist")));
    // an export name that is neither .csv nor .ron
    calibrate(d, "fused", "out.txt").assert().code(2).stderr(predicate::str::contains("expected a .csv or .ron"));
    // a missing grid file is named
    prrcal()
        .arg("calibrate")
        .arg("--nominal")
        .arg(nominal())
        .arg("--grid")
        .arg(d.join("nope.csv"))
        .args(["--method", "nonlinear", "--export"])
        .arg(d.join("out.csv"))
        .assert()
        .code(2)
        .stderr(predicate::str::contains("nope.csv"));
    // a bad cell is named by file, line and field
    let grid = std::fs::read_to_string(d.join("grid.csv")).unwrap();
    let mut lines: Vec<String> = grid.lines().map(str::to_string).collect();
    let cells: Vec<&str> = lines[3].split(',').collect();
    let mut cells: Vec<String> = cells.iter().map(|s| s.to_string()).collect();
    cells[6] = "abc".into();
    lines[3] = cells.join(",");
    std::fs::write(d.join("grid.csv"), lines.join("\n") + "\n").unwrap();
    calibrate(d, "fused", "out.csv").assert().code(2).stderr(
        predicate::str::contains("grid.csv, line 4, field `meas_x_mm`")
            .and(predicate::str::contains("--skip-bad-rows")),
    );
    // with --skip-bad-rows it proceeds on the other 48 poses
    calibrate(d, "fused", "out.csv").arg("--skip-bad-rows").assert().success();
    assert!(!d.join("out.txt").exists());
}

#[test]
fn accuracy_study_prints_the_table() {
    let text = stdout(prrcal().args([
        "accuracy",
        "--campaigns",
        "1",
        "--scenario",
        "fig4",
        "--methods",
        "nonlinear,fused",
        "--step",
        "5",
        "--predict-step",
        "5",
    ]));
    for want in ["accuracy study: fig4", "uncalibrated", "nonlinear", "fused", "frame floor"] {
        assert!(text.contains(want), "missing `{want}` in\n{text}");
    }
    prrcal().args(["accuracy", "--scenario", "fig9"]).assert().code(2).stderr(predicate::str::contains("fig9"));
    prrcal().args(["accuracy", "--methods", "fused,magic"]).assert().code(2).stderr(
        predicate::str::contains("invalid value 'magic' for '--methods").and(predicate::str::contains("fused")),
    );
}

/// The rows of `evaluate`'s in-use table for region `r10 theta0`: (approached, rms_um, rms_arcsec).
fn in_use_r10(text: &str) -> Vec<(String, f64, f64)> {
    text.lines()
        .filter_map(|l| l.strip_prefix("  r10 theta0"))
        .map(|rest| {
            let words: Vec<&str> = rest.split_whitespace().collect();
            let n = words.len();
            (words[..n - 4].join(" "), words[n - 4].parse().unwrap(), words[n - 2].parse().unwrap())
        })
        .collect()
}

#[test]
fn evaluate_reports_the_stage_in_use_from_its_knobs() {
    let dir = campaign("fig4", "5");
    let d = dir.path();
    calibrate(d, "fused", "f.csv").assert().success();
    // `evaluate` of the fused calibration against the truth, with a stage file.
    let evaluate = |stage: &Path| {
        let mut c = prrcal();
        c.arg("evaluate").arg("--params").arg(d.join("f.csv")).arg("--truth").arg(d.join("truth.csv"));
        c.arg("--stage").arg(stage);
        c
    };
    let run = |stage: &Path, after: &str| stdout(evaluate(stage).args(["--step", "2", "--after-h", after]));
    let text = run(&d.join("stage.ron"), "2");
    let grid: Vec<&str> = text.lines().find(|l| l.starts_with("r10 theta0")).unwrap().split_whitespace().collect();
    let (grid_um, grid_arcsec): (f64, f64) = (grid[3].parse().unwrap(), grid[5].parse().unwrap());
    let rows = in_use_r10(&text);
    let names: Vec<&str> = rows.iter().map(|r| r.0.as_str()).collect();
    assert_eq!(
        names,
        [
            "from below, at the grid's time",
            "from above, at the grid's time",
            "from below, 2 h after the grid",
            "from above, 2 h after the grid"
        ],
        "{text}"
    );
    // From below at the grid's time is the stage truth.csv describes.
    assert_eq!((rows[0].1, rows[0].2), (grid_um, grid_arcsec), "{text}");
    // The default stage's 1 um reversal is mostly a rotation (about 7.4 arcsec per um) and its
    // 1 um/h drift turns the platform further: the stage in use is off in orientation.
    assert!((rows[1].2 - rows[0].2).abs() <= 8.0, "{text}");
    assert!(rows[3].2 > rows[0].2 + 5.0, "{text}");
    assert!(text.contains("each move also scatters about these"), "{text}");
    // An ideal stage is the stage the grid saw, whichever way and whenever it is used.
    let ideal = d.join("ideal.ron");
    std::fs::write(
        &ideal,
        "(repeatability_um: 0.0, reversal_um: 0.0, counts_per_mm: 0.0, drift_um_per_h: 0.0, seconds_per_move: 5.0)",
    )
    .unwrap();
    let same = in_use_r10(&run(&ideal, "2"));
    assert!(same.iter().all(|r| (r.1, r.2) == (grid_um, grid_arcsec)), "{same:?}");
    // A stage file of the wrong form is named, with its line.
    let bad = d.join("bad.ron");
    std::fs::write(&bad, "(\n  reversal_um: \"one\",\n)").unwrap();
    evaluate(&bad)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("bad.ron, line 2").and(predicate::str::contains("stage.ron")));
}

#[test]
fn accuracy_study_on_an_imperfect_stage_scores_it_in_use() {
    let text = stdout(prrcal().args([
        "accuracy",
        "--campaigns",
        "2",
        "--scenario",
        "fig4",
        "--methods",
        "fused",
        "--step",
        "5",
        "--predict-step",
        "5",
        "--imperfect",
    ]));
    let line = text.lines().skip_while(|l| !l.starts_with("in use (from above, 1 h after the grid")).nth(1);
    let line = line.unwrap_or_else(|| panic!("no in-use table in\n{text}"));
    assert!(line.starts_with("fused") && line.matches("/2").count() == 8, "{line}");
    prrcal().args(["accuracy", "--after-h", "2"]).assert().code(2).stderr(predicate::str::contains("--imperfect"));
}
