//! `prrcal gesi` and `prrcal map`, run as a user would.

use assert_cmd::Command;
use predicates::prelude::*;

fn prrcal() -> Command {
    let mut c = Command::cargo_bin("prrcal").unwrap();
    c.env("NO_COLOR", "1");
    c
}

fn stdout(c: &mut Command) -> String {
    String::from_utf8(c.assert().success().get_output().stdout.clone()).unwrap()
}

#[test]
fn gesi_names_table_2s_main_sources() {
    // Coarser lattice than the default to keep the test quick.
    let text = stdout(prrcal().args(["gesi", "--step-mm", "2"]));
    let mains: Vec<&str> = text.lines().filter(|l| l.starts_with("main error source:")).collect();
    assert_eq!(mains.len(), 3, "{text}");
    assert!(mains[0].contains("alpha (guideway angle"), "{}", mains[0]);
    assert!(mains[1].contains("alpha (guideway angle"), "{}", mains[1]);
    assert!(mains[2].contains("l2 (linkage length"), "{}", mains[2]);
}

#[test]
fn gesi_csv_rows_sum_to_one_and_signed_is_labelled() {
    let text = stdout(prrcal().args(["gesi", "--scenario", "fig4", "--region", "grid", "--format", "csv", "--signed"]));
    let mut lines = text.lines();
    let head = lines.next().unwrap();
    assert!(head.starts_with("scenario,param,dq,unit,share_dx,share_dy,share_dtheta,signed_dx"), "{head}");
    let rows: Vec<Vec<String>> = lines.map(|l| l.split(',').map(str::to_string).collect()).collect();
    assert_eq!(rows.len(), 21);
    assert_eq!(rows[0][1], "alpha_1");
    assert_eq!(rows[0][3], "deg");
    for col in 4..=6 {
        let s: f64 = rows.iter().map(|r| r[col].parse::<f64>().unwrap()).sum();
        assert!((s - 1.0).abs() < 1e-9, "column {col} sums to {s}");
    }
    let table = stdout(prrcal().args(["gesi", "--scenario", "fig4", "--region", "grid", "--signed"]));
    assert!(table.contains("paper's ratio") && table.contains("skipped"), "{table}");
}

#[test]
fn gesi_custom_scenario_and_bad_input() {
    let text = stdout(prrcal().args(["gesi", "--angle-deg", "0.001", "--length-mm", "0.5", "--region", "grid"]));
    assert!(text.contains("angles 0.001 deg, lengths 0.5 mm"), "{text}");
    prrcal()
        .args(["gesi", "--scenario", "fig9"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("unknown scenario `fig9`"));
    prrcal().args(["gesi", "--step-mm", "0"]).assert().code(2).stderr(predicate::str::contains("--step-mm"));
    prrcal()
        .args(["gesi", "--params", "no/such/file.ron"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("no/such/file.ron"));
}

#[test]
fn gesi_writes_bar_charts() {
    let dir = tempfile::tempdir().unwrap();
    prrcal()
        .args(["gesi", "--scenario", "fig5", "--region", "grid", "--signed", "--image", "svg", "--out"])
        .arg(dir.path())
        .assert()
        .success();
    let svg = std::fs::read_to_string(dir.path().join("gesi_fig5.svg")).unwrap();
    assert!(svg.contains("GESI") && svg.contains("L2-1"));
    assert!(dir.path().join("gesi_fig5_signed.svg").exists());
}

#[test]
fn map_fig8_writes_figures_and_values() {
    let dir = tempfile::tempdir().unwrap();
    let text = stdout(prrcal().args(["map", "--out"]).arg(dir.path()));
    assert!(text.contains("Fig. 8") && text.contains("(49 points)"), "{text}");
    for q in ["dx", "dy", "dp", "dtheta", "panels"] {
        for ext in ["png", "svg"] {
            let f = dir.path().join(format!("fig8_{q}.{ext}"));
            assert!(std::fs::metadata(&f).unwrap().len() > 1000, "{}", f.display());
        }
    }
    let png = std::fs::read(dir.path().join("fig8_dp.png")).unwrap();
    assert_eq!(&png[..4], b"\x89PNG");
    let csv = std::fs::read_to_string(dir.path().join("fig8.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("x_mm,y_mm,theta_deg,dx_mm,dy_mm,dp_mm,dtheta_deg"));
    let origin: Vec<f64> = lines
        .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect::<Vec<f64>>())
        .find(|r| r[0] == 0.0 && r[1] == 0.0)
        .unwrap();
    // Paper: about 0.01 mm in both dx and dy at the origin.
    assert!((origin[3] - 0.01).abs() < 1e-6 && (origin[4] - 0.01).abs() < 1e-6, "{origin:?}");
    assert_eq!(csv.lines().count(), 50);
}

#[test]
fn map_from_truth_and_simulation() {
    let dir = tempfile::tempdir().unwrap();
    let truth = dir.path().join("truth.csv");
    // A truth file: the paper's stage with linkage 1 longer by 0.02 mm.
    let out = stdout(prrcal().args(["map", "--scenario", "fig6", "--image", "svg", "--out"]).arg(dir.path()));
    assert!(out.contains("Fig. 6"));
    let mut csv = String::from("chain,parameter,value,unit\n");
    for c in 1..=3 {
        let a = 120.0 * (c - 1) as f64;
        let ang = (210.0f64 + a).to_radians();
        let l2 = if c == 1 { 95.02 } else { 95.0 };
        for (n, v, u) in [
            ("alpha", a, "deg"),
            ("d0", 0.0, "mm"),
            ("beta", 30.0 + a, "deg"),
            ("l3", 28.0, "mm"),
            ("xa", 210.0 * ang.cos(), "mm"),
            ("ya", 210.0 * ang.sin(), "mm"),
            ("l2", l2, "mm"),
        ] {
            csv.push_str(&format!("{c},{n},{v:?},{u}\n"));
        }
    }
    std::fs::write(&truth, csv).unwrap();
    let out = stdout(prrcal().args(["map", "--image", "svg", "--truth"]).arg(&truth).arg("--out").arg(dir.path()));
    assert!(out.contains("Exact errors") && out.contains("First-order prediction"), "{out}");
    assert!(dir.path().join("exact.csv").exists() && dir.path().join("predicted_dp.svg").exists());

    let out = stdout(prrcal().args(["map", "--simulate", "3", "--image", "png", "--out"]).arg(dir.path()));
    assert!(out.contains("Measured errors") && out.contains("along the grid order"), "{out}");
    assert!(dir.path().join("measured_curves.png").exists());
    prrcal()
        .args(["map", "--simulate", "3", "--sim-scenario", "fig7", "--out"])
        .arg(dir.path())
        .assert()
        .code(2)
        .stderr(predicate::str::contains("--sim-scenario"));
}

#[test]
fn map_refuses_an_unwritable_folder() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("a_file");
    std::fs::write(&file, "x").unwrap();
    prrcal()
        .args(["map", "--image", "svg", "--out"])
        .arg(file.join("sub"))
        .assert()
        .failure()
        .stderr(predicate::str::contains("creating the output folder"));
}
