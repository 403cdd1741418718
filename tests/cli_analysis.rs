//! `prrcal gesi` and `prrcal map`, run as a user would.

mod common;
use common::prrcal;

use assert_cmd::Command;
use predicates::prelude::*;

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
    assert!(out.contains("Measured errors") && out.contains("along the grid order (49 points)"), "{out}");
    // The same from a grid measurement file.
    let grid = dir.path().join("grid.csv");
    let c = prrcal::sim::simulate(&prrcal::sim::CampaignConfig::paper(prrcal::sim::Scenario::Fig4, 3)).unwrap();
    std::fs::write(&grid, prrcal::measure::grid_csv::grid_csv(&c.grid)).unwrap();
    let from_file = stdout(prrcal().args(["map", "--image", "svg", "--grid"]).arg(&grid).arg("--out").arg(dir.path()));
    let tail = |t: &str| t.lines().skip(1).map(str::to_string).collect::<Vec<_>>();
    assert_eq!(tail(&from_file), tail(&out), "file and simulation give other maps");
    std::fs::write(&grid, "target_x_mm,target_y_mm\n1,2\n").unwrap();
    prrcal()
        .args(["map", "--grid"])
        .arg(&grid)
        .arg("--out")
        .arg(dir.path())
        .assert()
        .code(2)
        .stderr(predicate::str::contains("grid.csv"));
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

mod sessions {
    //! `prrcal report` and `prrcal diff` on sessions built from a simulated campaign.

    use super::*;
    use prrcal::export::params_file::StageFile;
    use prrcal::model::{ParamVector, Params};
    use prrcal::session::schema::{
        ErrorSummary, IdentifiabilitySummary, IdentificationSummary, ParamTable, ValidationSummary,
    };
    use prrcal::session::{Bench, Measured, Session, Timestamp, session_ron};
    use prrcal::sim::stage::assistant_labels;
    use prrcal::sim::{CampaignConfig, Scenario, simulate};
    use std::path::Path;

    fn stats(rms_dp_um: f64) -> ErrorSummary {
        ErrorSummary {
            moves: 40,
            mean_dx_um: 1.0,
            mean_dy_um: -1.0,
            rms_dx_um: rms_dp_um / 2f64.sqrt(),
            rms_dy_um: rms_dp_um / 2f64.sqrt(),
            rms_dp_um,
            max_dp_um: 2.0 * rms_dp_um,
            rms_dtheta_arcsec: 3.0,
            max_dtheta_arcsec: 6.0,
        }
    }

    /// A session of a simulated campaign: assistant points, grid moves as fitted poses, and
    /// results (the identification's numbers given here, as a finished session would hold).
    fn session(seed: u64, identified: &Params, residual_um: f64, after_um: f64) -> Session {
        let c = simulate(&CampaignConfig::paper(Scenario::Fig4, seed)).unwrap();
        let mut s = Session::new(
            StageFile::paper(),
            Bench::Simulated { scenario: "fig4".into(), seed, stage: None },
            10.0,
            "test",
            Timestamp::from_unix_ms(1_700_000_000_000),
        );
        let per_round = assistant_labels().len();
        for (i, p) in c.assistant_points.iter().enumerate() {
            s.record_assist_point((i / per_round + 1) as u32, p.clone(), Timestamp::from_unix_ms(0));
        }
        for o in &c.grid {
            s.record_grid(o.target, o.q, Measured::Pose(o.measured.into()), Timestamp::from_unix_ms(0));
        }
        let sigma = ParamVector::repeat(0.002);
        s.results.identification = Some(IdentificationSummary {
            method: prrcal::identify::Method::Fused,
            poses: c.grid.len(),
            skipped: vec![],
            params: ParamTable::new(identified, &sigma),
            held: vec![],
            residuals_before: stats(30.0),
            residuals_after: stats(residual_um),
            chi2_per_dof: 1.1,
            platform_axis_arcsec: Some(1.0),
            platform_axis_sigma_arcsec: Some(2.0),
            predicted: vec![],
            notes: vec![],
        });
        s.results.identifiability = Some(IdentifiabilitySummary {
            rank: 12,
            unknowns: 21,
            condition: 1e3,
            singular_values: vec![3.0, 1.0],
            weak: vec!["d0_1 against A_1 along its guide".into()],
            implausible: vec![],
        });
        s.results.validation = Some(ValidationSummary {
            moves: 40,
            commanded_with: "calibrated".into(),
            before: stats(30.0),
            measured_after: Some(stats(after_um)),
            model_residual: stats(after_um * 0.9),
            predicted_dp_rms_um: Some(8.0),
            predicted_dtheta_rms_arcsec: Some(20.0),
            skipped: vec![],
        });
        s
    }

    fn write(dir: &Path, name: &str, s: &Session) -> std::path::PathBuf {
        let p = dir.join(name);
        std::fs::write(&p, session_ron(s)).unwrap();
        p
    }

    #[test]
    fn report_writes_html_markdown_and_figures_with_a_verdict() {
        let dir = tempfile::tempdir().unwrap();
        let truth = Scenario::Fig4.truth(1);
        let path = write(dir.path(), "s.ron", &session(1, &truth, 4.0, 9.0));
        let out = dir.path().join("rep");
        let text = stdout(prrcal().arg("report").arg(&path).arg("-o").arg(&out));
        // Measured after 9 um <= 1.5 x sqrt(2) x 5 um and 3 arcsec <= 1.5 x 42.5: at the floor.
        assert!(text.contains("At the tracker's noise floor in position and orientation"), "{text}");
        assert!(text.contains("measured after") && text.contains("model residual"), "{text}");
        let html = std::fs::read_to_string(out.join("report.html")).unwrap();
        for section in [
            "Stage",
            "Bench and tracker",
            "Assistant points",
            "The plan",
            "Identification",
            "Before and after",
            "Maps",
            "Verdict",
        ] {
            assert!(html.contains(&format!(">{section}</h2>")), "{section} missing");
        }
        // Self-contained: the figures are inline SVG, nothing is linked.
        assert!(html.contains("<svg") && !html.contains("src=\""), "figures not inline");
        assert!(html.contains("rank 12 of 21"));
        let md = std::fs::read_to_string(out.join("report.md")).unwrap();
        assert!(md.contains("![") && md.contains("grid.png"), "{md}");
        // Pipes in cells are escaped so the table keeps its columns.
        assert!(md.contains("| RMS \\|dp\\| | 30.0 | 9.0 | um |"), "{md}");
        assert!(md.contains("| statistic | before | measured after | unit |"), "{md}");
        for f in ["grid.png", "grid.svg", "grid_curves.png", "identified_workspace.svg"] {
            assert!(out.join(f).exists(), "{f}");
        }
    }

    #[test]
    fn report_verdicts_model_and_plan_limited() {
        let dir = tempfile::tempdir().unwrap();
        let truth = Scenario::Fig4.truth(2);
        let model = write(dir.path(), "m.ron", &session(2, &truth, 40.0, 45.0));
        let text = stdout(prrcal().arg("report").arg(&model).arg("-o").arg(dir.path().join("m")));
        assert!(text.contains("Limited by the model"), "{text}");
        let plan = write(dir.path(), "p.ron", &session(2, &truth, 5.0, 45.0));
        let text = stdout(prrcal().arg("report").arg(&plan).arg("-o").arg(dir.path().join("p")));
        assert!(text.contains("Limited by the plan") && text.contains("rank 12 of 21"), "{text}");
        // Validation moves commanded with the nominal parameters: never a verdict from them.
        let mut nominal_moves = session(2, &truth, 5.0, 9.0);
        let v = nominal_moves.results.validation.as_mut().unwrap();
        v.commanded_with = "nominal".into();
        v.measured_after = None;
        let path = write(dir.path(), "n.ron", &nominal_moves);
        let text = stdout(prrcal().arg("report").arg(&path).arg("-o").arg(dir.path().join("n")));
        assert!(text.contains("No verdict") && text.contains("no measured after"), "{text}");
    }

    #[test]
    fn diff_flags_differences_beyond_their_uncertainty() {
        let dir = tempfile::tempdir().unwrap();
        let truth = Scenario::Fig4.truth(3);
        let mut other = truth;
        other.chains[1].l2 += 0.02; // 0.02 mm against sqrt(2) x 0.002 mm: z about 7
        let a = write(dir.path(), "a.ron", &session(3, &truth, 4.0, 9.0));
        let b = write(dir.path(), "b.ron", &session(3, &other, 4.0, 9.0));
        let text = stdout(prrcal().arg("diff").arg(&a).arg(&b));
        assert!(text.contains("1 differ by more than 3 combined standard uncertainties: l2_2 (z 7.1)"), "{text}");
        let csv = stdout(prrcal().arg("diff").arg(&a).arg(&b).args(["--format", "csv"]));
        let row = csv.lines().find(|l| l.starts_with("l2_2,")).unwrap();
        let z: f64 = row.rsplit(',').next().unwrap().parse().unwrap();
        assert!((z - 0.02 / (2f64.sqrt() * 0.002)).abs() < 1e-6, "{row}");
        let text = stdout(prrcal().arg("diff").arg(&a).arg(&a));
        assert!(text.contains("no parameter differs"), "{text}");
        // A calibration whose beta moved along the one-orientation null direction (every beta
        // turned, A_i following its vertex): the same stage at theta0, a different phi. diff
        // says phi of each; with --align-platform-axis the beta agree again.
        let mut turned = truth;
        let theta0 = 60f64.to_radians();
        for ch in &mut turned.chains {
            let (before, after) = (
                prrcal::model::kinematics::u(ch.beta + theta0),
                prrcal::model::kinematics::u(ch.beta + 0.002 + theta0),
            );
            ch.xa += ch.l3 * (before[0] - after[0]);
            ch.ya += ch.l3 * (before[1] - after[1]);
            ch.beta += 0.002;
        }
        let c = write(dir.path(), "c.ron", &session(3, &turned, 4.0, 9.0));
        let text = stdout(prrcal().arg("diff").arg(&a).arg(&c));
        assert!(text.contains("platform axis angle phi") && text.contains("B 412.5 arcsec"), "{text}");
        assert!(text.contains("beta_1"), "{text}");
        let text = stdout(prrcal().arg("diff").arg(&a).arg(&c).arg("--align-platform-axis"));
        assert!(text.contains("both brought to 0"), "{text}");
        let csv = stdout(prrcal().arg("diff").arg(&a).arg(&c).args(["--align-platform-axis", "--format", "csv"]));
        for name in ["beta_1,", "beta_2,", "beta_3,"] {
            let row = csv.lines().find(|l| l.starts_with(name)).unwrap();
            let z: f64 = row.rsplit(',').next().unwrap().parse().unwrap();
            assert!(z.abs() < 1e-3, "{row}");
        }
    }

    #[test]
    fn diff_and_report_refuse_bad_sessions() {
        let dir = tempfile::tempdir().unwrap();
        let mut s = session(4, &Params::nominal(), 4.0, 9.0);
        s.results.identification = None;
        let p = write(dir.path(), "noid.ron", &s);
        prrcal()
            .arg("diff")
            .arg(&p)
            .arg(&p)
            .assert()
            .code(2)
            .stderr(predicate::str::contains("noid.ron: no identification result"));
        let broken = dir.path().join("broken.ron");
        std::fs::write(&broken, "(version: 2, nonsense").unwrap();
        prrcal()
            .arg("report")
            .arg(&broken)
            .arg("-o")
            .arg(dir.path())
            .assert()
            .code(2)
            .stderr(predicate::str::contains("broken.ron"));
        // Without results the report still renders, with no verdict.
        let text = stdout(prrcal().arg("report").arg(&p).arg("-o").arg(dir.path().join("r")));
        assert!(text.contains("No verdict: no identification yet"), "{text}");
    }
}

mod advise {
    use super::*;

    fn number_after(text: &str, line_start: &str, col: usize) -> f64 {
        let line = text.lines().find(|l| l.trim_start().starts_with(line_start)).unwrap_or_else(|| panic!("{text}"));
        line.split_whitespace().rev().nth(col).unwrap().parse().unwrap()
    }

    #[test]
    fn advise_predicts_suggests_and_confirms() {
        let dir = tempfile::tempdir().unwrap();
        let text = stdout(
            prrcal()
                .args(["advise", "--add", "3", "--methods", "none", "--monte-carlo", "100", "--image", "svg", "--out"])
                .arg(dir.path()),
        );
        assert!(text.contains("49 targets commandable, 0 rejected"), "{text}");
        assert!(text.contains("5.0 um in x and y, 42.5 arcsec in theta"), "{text}");
        let inside = number_after(&text, "at the plan's targets", 1);
        let ws = number_after(&text, "reachable workspace at theta0", 1);
        // Extrapolation beyond the 10 mm plan costs accuracy.
        assert!(ws > inside, "{inside} {ws}");
        // The alternatives with three orientations and a larger radius predict better.
        let alt = text.lines().find(|l| l.contains("radius 15 mm, theta -/+ 3 deg")).unwrap();
        let alt_ws: f64 = alt.split("targets,").nth(1).unwrap().split_whitespace().next().unwrap().parse().unwrap();
        assert!(alt_ws < ws, "{alt}");
        // D-optimal steps: three rows after the start row, the RMS falling.
        let rows: Vec<f64> = text
            .lines()
            .skip_while(|l| !l.contains("logdet gain"))
            .skip(1)
            .take(4)
            .map(|l| l.split_whitespace().rev().nth(1).unwrap().parse().unwrap())
            .collect();
        assert!(rows.windows(2).all(|w| w[1] < w[0]), "{rows:?}");
        // Monte Carlo within 15 % of the prediction (100 trials: relative sd at most 7 %).
        let mc = text.lines().find(|l| l.starts_with("linearised check")).unwrap();
        let pct: f64 = mc.rsplit('(').next().unwrap().trim_end_matches(" %)").parse().unwrap();
        assert!(pct.abs() < 15.0, "{mc}");
        let svg = std::fs::read_to_string(dir.path().join("advise_uncertainty.svg")).unwrap();
        assert!(svg.contains("reach limit") && svg.contains("J1 condition") && svg.contains("(µm)"));
    }

    #[test]
    fn advise_per_method_predictions_name_what_is_held() {
        let dir = tempfile::tempdir().unwrap();
        let text = stdout(
            prrcal()
                .args(["advise", "--add", "0", "--methods", "decoupled,combined,fused", "--image", "png", "--out"])
                .arg(dir.path()),
        );
        for m in ["decoupled", "combined", "fused"] {
            assert!(dir.path().join(format!("advise_uncertainty_{m}.png")).exists(), "{m}");
        }
        let rms = |m: &str| -> f64 {
            let l = text.lines().find(|l| l.trim_start().starts_with(m)).unwrap_or_else(|| panic!("{text}"));
            l.split_whitespace().nth(3).unwrap().parse().unwrap()
        };
        // Over the whole workspace, the assistant priors of fused beat the grid-only decoupled.
        assert!(rms("fused") < rms("decoupled"), "{text}");
        assert!(text.contains("held (not from the grid): alpha_1"), "{text}");
        assert!(text.contains("l3_1 unobservable") || text.contains("d0_1 unobservable"), "{text}");
    }

    #[test]
    fn advise_same_seed_same_monte_carlo_and_bad_input() {
        let run = || {
            let t = stdout(prrcal().args([
                "advise",
                "--add",
                "0",
                "--methods",
                "none",
                "--monte-carlo",
                "40",
                "--seed",
                "9",
            ]));
            t.lines().find(|l| l.starts_with("linearised check")).unwrap().to_string()
        };
        assert_eq!(run(), run());
        prrcal()
            .args(["advise", "--tracker-um", "0"])
            .assert()
            .code(2)
            .stderr(predicate::str::contains("--tracker-um"));
        prrcal()
            .args(["advise", "--methods", "fused,nonsense"])
            .assert()
            .code(2)
            .stderr(predicate::str::contains("unknown method `nonsense`"));
        prrcal()
            .args(["advise", "--radius", "40", "--add", "0", "--methods", "none"])
            .assert()
            .success()
            .stdout(predicate::str::contains("rejected"));
        prrcal()
            .args(["advise", "--step=-1", "--methods", "none"])
            .assert()
            .code(2)
            .stderr(predicate::str::contains("--step"));
    }
    /// The first number after `key` on `line`.
    fn after(line: &str, key: &str) -> f64 {
        let rest = line.split(key).nth(1).unwrap_or_else(|| panic!("no `{key}` in {line}"));
        rest.trim_start().split(|c: char| !(c.is_ascii_digit() || c == '.')).next().unwrap().parse().unwrap()
    }

    #[test]
    fn advise_shortest_finds_a_shorter_plan_that_meets_the_target_and_runs_to_accept() {
        let (target_um, target_arcsec) = (2.25, 15.0);
        let text = stdout(prrcal().args([
            "advise",
            "--shortest",
            "--target-um",
            &target_um.to_string(),
            "--target-arcsec",
            &target_arcsec.to_string(),
            "--region",
            "r15",
            "--truth-campaigns",
            "3",
        ]));
        let line = |start: &str| {
            text.lines().find(|l| l.trim_start().starts_with(start)).unwrap_or_else(|| panic!("{start}: {text}"))
        };
        let block = |start: &str| -> Vec<&str> { text.lines().skip_while(|l| !l.starts_with(start)).take(5).collect() };
        let (chosen, default) = (block("chosen:"), block("default:"));
        let moves = |b: &[&str]| after(b[0], ":") as usize;
        assert!(2 * moves(&chosen) <= moves(&default), "{text}");
        // Its predicted after meets the target with its 95 % bound; the default's line is the
        // default's, and every cheaper plan listed misses.
        let pred = chosen.iter().find(|l| l.contains("predicted after")).unwrap();
        // (printed to 0.01 um and 0.1 arcsec)
        assert!(after(pred, "arcsec (95 % upper bound") <= target_arcsec + 0.05, "{pred}");
        assert!(after(pred, "um (95 % upper bound") <= target_um + 0.005, "{pred}");
        assert!(!pred.contains("misses"), "{pred}");
        let misses = text.lines().skip_while(|l| !l.starts_with("the cheaper plans miss")).skip(1).take(4);
        for l in misses.filter(|l| !l.contains("no prediction")) {
            let (um, arcsec) = (after(l, "upper bound"), after(l, "um,"));
            assert!(um > target_um || arcsec > target_arcsec, "{l}");
        }
        // The ISO test sees below one reading's floor, from both sides (an even count of cycles).
        let iso = line("ISO 9283 ");
        let (share, floor) = (after(iso, ") ="), after(iso, "tracker floor ("));
        assert!(share < floor, "{iso}");
        let cycles = after(chosen[3], "x") as usize;
        assert!(cycles.is_multiple_of(2) && cycles >= 2, "{}", chosen[3]);
        // The validation set holds as many poses as the floor test needs.
        let needed = after(line("validation: at least"), "at least") as usize;
        assert!(after(chosen[2], "(") as usize >= needed, "{}", chosen[2]);
        assert!(line("truth on 3 simulated campaigns").contains("r15"), "{text}");
        // The plan runs as said, to a verdict that accepts on the ISO test from both sides.
        let run = line("run it:").split("prrcal ").nth(1).unwrap().replace(" N ", " 1 ");
        let dir = tempfile::tempdir().unwrap();
        let args: Vec<String> = run
            .split_whitespace()
            .map(|a| if a == "S.ron" { dir.path().join("s.ron").display().to_string() } else { a.to_string() })
            .collect();
        let out = stdout(prrcal().args(&args));
        let verdict = out.lines().find(|l| l.starts_with("verdict:")).unwrap_or_else(|| panic!("{out}"));
        assert!(verdict.starts_with("verdict: accept"), "{verdict}");
    }

    #[test]
    fn advise_shortest_refuses_what_it_cannot_search() {
        prrcal().args(["advise", "--shortest"]).assert().code(2).stderr(predicate::str::contains("--target-um"));
        prrcal()
            .args(["advise", "--shortest", "--target-um", "1.5", "--region", "x15"])
            .assert()
            .code(2)
            .stderr(predicate::str::contains("--region `x15`"));
        prrcal()
            .args(["advise", "--shortest", "--target-um=-1"])
            .assert()
            .code(2)
            .stderr(predicate::str::contains("-1 um"));
        prrcal()
            .args(["simulate", "--scenario", "fig4", "--seed", "1", "--validation-stride", "0", "--out", "x"])
            .assert()
            .code(2)
            .stderr(predicate::str::contains("--validation-stride"));
    }
}
