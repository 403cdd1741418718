//! The grid program, its array file and its log, run in the controller emulator; the
//! calibrated IK subroutine against the f64 IK; the checker's rules each seen to fail.

use prrcal_core::export::galil::check::check_program;
use prrcal_core::export::galil::ik::dmc_ik;
use prrcal_core::export::galil::log::parse_encoder_log;
use prrcal_core::export::galil::*;
use prrcal_core::measure::GridObservation;
use prrcal_core::measure::grid_plan::GridPlan;
use prrcal_core::model::params::ParamVector;
use prrcal_core::model::{Params, Pose, inverse};
use prrcal_galil_emu::emu::Emu;
use std::path::Path;

/// Every program a test writes goes through here first.
fn checked(text: &str) -> &str {
    let bad = check_program(text);
    assert!(bad.is_empty(), "rules broken:\n{}", bad.join("\n"));
    text
}

fn plans() -> Vec<(&'static str, GridPlan)> {
    vec![
        ("paper 10 mm / 2.5 mm, 60 deg", GridPlan::paper()),
        ("10 mm / 2.5 mm, 57,60,63 deg", GridPlan::new(10.0, 2.5, &[57.0, 60.0, 63.0])),
        ("10 mm / 0.5 mm, 57,60,63 deg", GridPlan::new(10.0, 0.5, &[57.0, 60.0, 63.0])),
    ]
}

/// The downloads of an array file as `QD` takes them: (name, first index, values). Reads
/// the file's form strictly: a `QD NAME[],first,last` line, then the elements separated by
/// CR LF, ended by `\`.
fn parse_qd(text: &str) -> Vec<(String, usize, Vec<i64>)> {
    let mut out = Vec::new();
    let mut rest = text;
    while !rest.is_empty() {
        let (cmd, after) = rest.split_once("\r\n").expect("a QD line ends in CR LF");
        let args = cmd.strip_prefix("QD ").expect("a QD command");
        let (name, range) = args.split_once("[],").expect("QD name[],first,last");
        let (first, last) = range.split_once(',').unwrap();
        let (data, after) = after.split_once('\\').expect("the elements end with a backslash");
        let values: Vec<i64> = data.split("\r\n").map(|v| v.parse().expect("no spaces, one count each")).collect();
        assert_eq!(values.len(), last.parse::<usize>().unwrap() - first.parse::<usize>().unwrap() + 1);
        out.push((name.to_string(), first.parse().unwrap(), values));
        rest = after.strip_prefix("\r\n").expect("CR LF after the backslash");
    }
    out
}

/// Load the array file into the emulator the way the downloads would (after `#DIMS`).
fn download(emu: &mut Emu, qd: &str) {
    for (name, first, values) in parse_qd(qd) {
        let a = emu.arrays.get_mut(&name).expect("array dimensioned by #DIMS");
        for (i, v) in values.iter().enumerate() {
            a[first + i] = v << 16;
        }
    }
}

/// A servo that settles a few counts off the command (deterministic per move and axis).
fn servo(m: usize, k: usize, c: i64) -> i64 {
    c + ((m * 7 + k * 3) % 11) as i64 - 5
}

/// Run a grid program on the emulator from homed encoders; the controller's output lines.
fn run_grid(files: &GalilFiles, axes: &str) -> (Vec<String>, prrcal_galil_emu::emu::Run, Vec<[i64; 3]>) {
    let mut reached = Vec::new();
    let out;
    let run;
    {
        let mut emu = Emu::new(&files.program, axes, |m, k, c| {
            let v = servo(m, k, c);
            if k == 0 {
                reached.push([0; 3]);
            }
            reached.last_mut().unwrap()[k] = v;
            v
        });
        emu.exec("DIMS").unwrap();
        download(&mut emu, &files.arrays_qd);
        // Homed: the encoders read the first target.
        let first: Vec<i64> = parse_qd(&files.arrays_qd).iter().map(|(_, _, v)| v[0]).collect();
        emu.pos = [first[0] << 16, first[1] << 16, first[2] << 16];
        emu.exec("GRID").unwrap();
        out = emu.run.output.clone();
        run = std::mem::take(&mut emu.run);
    }
    // Each target is two moves, the pre-position and the target: where the targets settled.
    let at_targets = reached.into_iter().skip(1).step_by(2).collect();
    (out, run, at_targets)
}

#[test]
fn every_plan_is_a_short_program_whose_log_imports_as_the_joints_reached() {
    let params = Params::nominal();
    let opt = GalilOptions::default();
    for (name, plan) in plans() {
        let r = plan.commands(&params);
        let n = r.accepted.len();
        let files = galil_files(&r.accepted, &opt).unwrap();
        checked(&files.program);
        let lines = files.program.lines().count();
        // What reaches the controller: Galil's software leaves the REM lines out.
        let code = files.program.lines().filter(|l| !l.starts_with("REM")).count();
        eprintln!(
            "{name}: {n} targets, program {lines} lines, {code} downloaded (one block per target: {})",
            7 + 5 * n + 2
        );
        assert!(lines <= 130 && code <= 100, "{name}: {lines} lines, {code} of code");
        let (out, run, reached) = run_grid(&files, "ABC");
        // Two moves a target: the pre-position from below, then the target.
        assert_eq!(run.moves, 2 * n, "{name}");
        assert_eq!(run.waits_ms, n as i64 * 3000);
        assert_eq!(out.first().map(String::as_str), Some(format!("PRR BEGIN {n}").as_str()));
        assert_eq!(out.last().map(String::as_str), Some(format!("PRR END {n}").as_str()));
        // What the bench measured: the grid moves at their targets (measured poses from
        // the tracker, here the targets), with the commanded joints; the log gives the
        // joints reached.
        let moves: Vec<GridObservation> =
            r.accepted.iter().map(|m| GridObservation { target: m.target, q: m.q, measured: m.target }).collect();
        let log = parse_encoder_log(Path::new("run.log"), &out.join("\n")).unwrap();
        let (obs, notes) = log.apply(&moves, opt.counts_per_mm, 0.05, false).unwrap();
        assert!(notes.is_empty());
        assert_eq!(obs.len(), n);
        for (k, (o, c)) in obs.iter().zip(&reached).enumerate() {
            let want = c.map(|v| v as f64 / opt.counts_per_mm);
            assert_eq!(o.q.0, want, "{name}: target {}", k + 1);
            // The servo's offset is seen: not the commanded joints.
            assert_eq!(o.target, moves[k].target);
        }
        assert!(obs.iter().zip(&moves).any(|(o, m)| o.q != m.q));
    }
}

#[test]
fn array_memory_is_checked_and_a_plan_too_large_is_refused() {
    let r = GridPlan::new(10.0, 0.25, &[57.0, 60.0, 63.0]).commands(&Params::nominal());
    let e = galil_program(&r.accepted, &GalilOptions::default()).unwrap_err();
    assert!(matches!(e, GalilError::ArraysTooLarge { limit: 24_000, .. }), "{e}");
    assert!(e.to_string().contains("split the plan"), "{e}");
    // The size that just fits.
    let r = GridPlan::paper().commands(&Params::nominal());
    let fits = GalilOptions { array_elements: 3 * 50, ..Default::default() };
    checked(&galil_program(&r.accepted, &fits).unwrap());
    let short = GalilOptions { array_elements: 3 * 50 - 1, ..Default::default() };
    assert!(galil_program(&r.accepted, &short).is_err());
}

#[test]
fn waiting_for_the_tracker_by_input_or_host() {
    let r = GridPlan::paper().commands(&Params::nominal());
    let n = r.accepted.len();
    let input =
        GalilOptions { wait: TrackerWait::Input { input: 3, trigger: Some(2) }, settle_ms: 200, ..Default::default() };
    let f = galil_files(&r.accepted, &input).unwrap();
    checked(&f.program);
    // The done-signal's edge: low first (the last target's signal released), then high.
    assert!(f.program.contains("\nAI -3\nSB 2\nAI 3\nCB 2\n"), "{}", f.program);
    let (_, run, _) = run_grid(&f, "ABC");
    assert_eq!(run.inputs_waited, 2 * n);
    assert_eq!(run.outputs_set, 2 * n);
    assert_eq!(run.waits_ms, 200 * n as i64);
    let host = GalilOptions { wait: TrackerWait::Host, ..Default::default() };
    let f = galil_files(&r.accepted, &host).unwrap();
    checked(&f.program);
    let (out, _, _) = run_grid(&f, "ABC");
    assert_eq!(out.iter().filter(|l| l.starts_with("PRR WAIT ")).count(), n);
    let bad = GalilOptions { wait: TrackerWait::Input { input: 0, trigger: None }, ..Default::default() };
    assert!(matches!(galil_program(&r.accepted, &bad), Err(GalilError::BadIo { .. })));
}

#[test]
fn other_axes_and_scales_are_written_and_run() {
    let r = GridPlan::paper().commands(&Params::nominal());
    let opt = GalilOptions { axes: "EFG".into(), counts_per_mm: 1000.0, ..Default::default() };
    let f = galil_files(&r.accepted, &opt).unwrap();
    checked(&f.program);
    assert!(f.program.contains("_TPE") && f.program.contains("BG EFG"));
    let (out, _, _) = run_grid(&f, "EFG");
    let log = parse_encoder_log(Path::new("l"), &out.join("\n")).unwrap();
    assert_eq!(log.readings.len(), 49);
    // The first target, to a count at 1000 counts/mm.
    let q = log.joints(1, 1000.0).unwrap();
    for k in 0..3 {
        assert!((q.0[k] - r.accepted[0].q.0[k]).abs() <= 6.0 / 1000.0);
    }
}

#[test]
fn header_states_zero_scale_homing_and_array_memory() {
    let r = GridPlan::paper().commands(&Params::nominal());
    let p = galil_program(&r.accepted, &GalilOptions::default()).unwrap();
    for needle in ["20000 counts/mm", "q = 0 where the encoder reads 0", "d0", "HOMING REQUIRED", "24000", "30 arrays"]
    {
        assert!(p.contains(needle), "header lacks {needle}");
    }
    // An unhomed controller (encoders at 0) is refused before anything moves.
    let f = galil_files(&r.accepted, &GalilOptions::default()).unwrap();
    let mut emu = Emu::new(&f.program, "ABC", servo);
    emu.exec("DIMS").unwrap();
    download(&mut emu, &f.arrays_qd);
    emu.exec("GRID").unwrap();
    assert_eq!(emu.run.moves, 0);
    assert!(emu.run.output[0].starts_with("PRR ERR NOHOME"), "{:?}", emu.run.output);
    // No array download: refused too.
    let mut emu = Emu::new(&f.program, "ABC", servo);
    emu.exec("DIMS").unwrap();
    emu.exec("GRID").unwrap();
    assert!(emu.run.output[0].starts_with("PRR ERR NODATA"), "{:?}", emu.run.output);
}

#[test]
fn log_lines_as_a_terminal_captures_them() {
    let text = "PRR BEGIN 2\r\n:PRR T 00001 0002524400. 0002524410 -000000012\nsomething else\n \
                PRR T 2 2524400.0000 1 2\n:\nPRR END 2\n";
    let log = parse_encoder_log(Path::new("t.log"), text).unwrap();
    assert_eq!(log.readings[&1].counts, [2524400, 2524410, -12]);
    assert_eq!(log.readings[&2].line, 4);
    assert!(log.ended && log.begin == Some(2));
    let e = parse_encoder_log(Path::new("t.log"), "PRR T 1 2 3 4\nPRR T 1 2 3 4\n").unwrap_err().to_string();
    assert!(e.contains("t.log, line 2, field `target`") && e.contains("first on line 1"), "{e}");
    let e = parse_encoder_log(Path::new("t.log"), "PRR T 1 2 x 4\n").unwrap_err().to_string();
    assert!(e.contains("line 1, field `encoder 2`") && e.contains("`x`"), "{e}");
    let e = parse_encoder_log(Path::new("t.log"), "PRR T 1 2 3\n").unwrap_err().to_string();
    assert!(e.contains("expected PRR T n a b c"), "{e}");
}

#[test]
fn a_log_that_does_not_match_the_moves_is_refused() {
    let r = GridPlan::paper().commands(&Params::nominal());
    let moves: Vec<GridObservation> =
        r.accepted.iter().map(|m| GridObservation { target: m.target, q: m.q, measured: m.target }).collect();
    let line = |n: usize, m: &GridObservation| {
        let c = m.q.0.map(|q| counts(q, 20_000.0));
        format!("PRR T {n} {} {} {}", c[0], c[1], c[2])
    };
    let all: Vec<String> = moves.iter().enumerate().map(|(k, m)| line(k + 1, m)).collect();
    // Missing targets: refused, or left out and listed.
    let text = all[..40].join("\n");
    let log = parse_encoder_log(Path::new("g.log"), &text).unwrap();
    let e = log.apply(&moves, 20_000.0, 0.05, false).unwrap_err().to_string();
    assert!(e.contains("9 of 49 targets not in the log: 41, 42"), "{e}");
    let (obs, notes) = log.apply(&moves, 20_000.0, 0.05, true).unwrap();
    assert_eq!(obs.len(), 40);
    assert!(notes[0].contains("left out"), "{notes:?}");
    // Shifted by one: the readings are a step away from the commands.
    let shifted: Vec<String> = moves.iter().enumerate().map(|(k, _)| line(k + 1, &moves[(k + 1) % 49])).collect();
    let log = parse_encoder_log(Path::new("g.log"), &shifted.join("\n")).unwrap();
    let e = log.apply(&moves, 20_000.0, 0.05, false).unwrap_err().to_string();
    assert!(e.contains("g.log, line 1") && e.contains("not of the same run"), "{e}");
    // A run a handler stopped.
    let text = format!("{}\nPRR ERR POSERR 00003 1 2 3\n", all[..2].join("\n"));
    let log = parse_encoder_log(Path::new("g.log"), &text).unwrap();
    let e = log.apply(&moves[..2], 20_000.0, 0.05, false).unwrap_err().to_string();
    assert!(e.contains("line 3") && e.contains("stopped") && e.contains("POSERR"), "{e}");
    // More targets logged than moves given.
    let log = parse_encoder_log(Path::new("g.log"), &all.join("\n")).unwrap();
    assert!(log.apply(&moves[..10], 20_000.0, 0.05, false).unwrap_err().to_string().contains("target 11 logged"));
}

#[test]
fn the_checker_fails_on_each_rule() {
    let good =
        galil_program(&GridPlan::paper().commands(&Params::nominal()).accepted, &GalilOptions::default()).unwrap();
    assert!(check_program(&good).is_empty());
    let cases: Vec<(String, &str)> = vec![
        (good.replacen("REM prrcal", "NO prrcal", 1), "`NO` comment"),
        (good.replacen("REM prrcal grid", "REM prrcal; grid", 1), "`;`"),
        (good.replacen("TIDX=0", &format!("TIDX=0 {}", "X".repeat(80)), 1), "more than 80"),
        (good.replace("#LOOP", "#LOOPMOVE").replace("JP #LOOP,", "JP #LOOPMOVE,"), "label `#LOOPMOVE`"),
        (good.replace("TIDX", "TARGETIDX"), "name `TARGETIDX`"),
        (good.replacen("JP #LOOP,", "JP #LOOPX,", 1), "jump to #LOOPX"),
        (good.replacen("#LIMSWI", "#LIMSWX", 1), "no #LIMSWI handler"),
        (good.replacen("#POSERR\nST ABC\n", "#POSERR\n", 1), "#POSERR does not stop"),
        (good.replacen("WT 3000", "WT 3000.12345", 1), "4"),
        (good.replacen("BG ABC", "bg ABC", 1), "lower case"),
        (good.replacen("MG \"PRR BEGIN", "MG \"\"PRR BEGIN", 1), "not closed"),
        (good.replacen("DM QA[50]", "DM QA[24000]", 1), "a DMC-40x0 holds"),
        (good.replacen("_TPC{F10.0}\n", "TNUM{F10.0}\n", 1), "no MG of the three encoders"),
        (format!("{good}#LOOP\n"), "defined again"),
        (format!("{good}IF (TIDX>1)\n"), "IF without ENDIF"),
        // The handlers end as the command reference says, stop with ST and MO, never AB.
        (
            good.replacen("PRRSTOP=1\nRE\n#LIMSWI", "PRRSTOP=1\nEN\n#LIMSWI", 1),
            "#POSERR ends with `EN`; the command reference says RE",
        ),
        (
            good.replacen("PRRSTOP=1\nEN\n#CMDERR", "PRRSTOP=1\nRE\n#CMDERR", 1),
            "#MCTIME ends with `RE`; the command reference says EN",
        ),
        (good.replacen("#POSERR\nST ABC\nAM ABC\n", "#POSERR\nST ABC\nAM ABC\nAB\n", 1), "AB in #POSERR"),
        (
            good.replacen("#LIMSWI\nST ABC\nAM ABC\nMO ABC\n", "#LIMSWI\nST ABC\nAM ABC\n", 1),
            "#LIMSWI does not stop the axes (ST), turn the motors off (MO)",
        ),
        (good.replacen("\n#MCTIME\n", "\n#MCTIMX\n", 1), "no #MCTIME handler"),
        // A motion-complete timeout, and the stop flag heeded after every MC.
        (good.lines().filter(|l| !l.starts_with("TW")).map(|l| format!("{l}\n")).collect(), "MC without a TW timeout"),
        (good.replacen("MC ABC\nJP #HALT,PRRSTOP=1\n", "MC ABC\n", 1), "MC not followed by"),
        // Arrays freed before they are dimensioned; axis commands per axis.
        (good.replacen("DA *[0]\n", "", 1), "DM without a DA"),
        (
            good.replacen("PAA=QA[TIDX]\nPAB=QB[TIDX]\nPAC=QC[TIDX]", "PA QA[TIDX],QB[TIDX],QC[TIDX]", 1),
            "a comma list sets axes",
        ),
        // What a handler reports is assigned before anything can fail.
        (good.replacen("#GRID\nTNUM=0\n", "#GRID\n", 1), "#GRID does not assign TNUM first"),
    ];
    for (text, rule) in cases {
        assert_ne!(text, good, "the case for `{rule}` changed nothing");
        let bad = check_program(&text);
        assert!(bad.iter().any(|m| m.contains(rule)), "rule `{rule}` not caught: {bad:?}");
    }
    // A level wait for the tracker's done-signal, without waiting for it low first.
    let input = GalilOptions { wait: TrackerWait::Input { input: 3, trigger: None }, ..Default::default() };
    let with_edge = galil_program(&GridPlan::paper().commands(&Params::nominal()).accepted, &input).unwrap();
    assert!(check_program(&with_edge).is_empty());
    let level = with_edge.replacen("AI -3\n", "", 1);
    assert!(
        check_program(&level).iter().any(|m| m.contains("`AI 3` waits for a level")),
        "{:?}",
        check_program(&level)
    );
}

#[test]
fn the_calibrated_ik_loads_with_the_grid_program_as_one_program() {
    let moves = GridPlan::paper().commands(&Params::nominal()).accepted;
    let p = calibrated_like();
    let routines = ik::ik_routines(&p, 60.0, 20_000.0, "ABC").unwrap();
    let opt = GalilOptions { ik: Some(routines), ..Default::default() };
    let both = checked(&galil_program(&moves, &opt).unwrap()).to_string();
    for label in ["#GRID", "#IKQ", "#CALMOVE", "#POSERR", "#LIMSWI", "#MCTIME", "#CMDERR", "#HALT"] {
        assert_eq!(both.lines().filter(|l| *l == label).count(), 1, "{label} once");
    }
    // The IK written as a program of its own carries its handlers, so the two cannot be
    // joined: the checker says which labels come twice.
    let alone = checked(&dmc_ik(&p, 60.0, 20_000.0, "ABC").unwrap()).to_string();
    let grid = galil_program(&moves, &GalilOptions::default()).unwrap();
    let joined = check_program(&format!("{grid}{alone}"));
    assert!(joined.iter().any(|m| m.contains("label #POSERR defined again")), "{joined:?}");
}

#[test]
fn the_emulator_evaluates_left_to_right_in_fixed_point() {
    let mut e = Emu::new("#T\nA=2+3*4\nB=1/3\nC=(2+3)*4\nD=0-2.5*2\nEN\n", "ABC", servo);
    e.exec("T").unwrap();
    assert_eq!(e.get("A"), Some(20.0), "no precedence");
    assert_eq!(e.get("B"), Some((65536 / 3) as f64 / 65536.0), "1/65536 truncated");
    assert_eq!(e.get("C"), Some(20.0));
    assert_eq!(e.get("D"), Some(-5.0));
    let mut e = Emu::new("#T\nA=40000*60000\nEN\n", "ABC", servo);
    assert!(e.exec("T").unwrap_err().contains("range"));
}

/// The workspace an exported program must serve: P within 15 mm of the origin, theta0 +- `dt` deg.
fn workspace(dt: f64) -> Vec<Pose> {
    let mut v = Vec::new();
    for it in -2..=2 {
        let theta = 60.0 + dt / 2.0 * it as f64;
        for iy in -15..=15 {
            for ix in -15..=15 {
                let (x, y) = (ix as f64 + 0.123, iy as f64 - 0.377);
                if x.hypot(y) <= 15.0 {
                    v.push(Pose::from_deg(x, y, theta));
                }
            }
        }
    }
    v
}

fn calibrated_like() -> Params {
    // A stage 0.1 deg / 0.1 mm away from nominal on every parameter, d0 non-zero.
    let dq = ParamVector::from_fn(|j, _| ((j as f64) * 0.7311).sin() * 2e-3);
    let mut p = Params::nominal().perturbed(&dq);
    for (i, c) in p.chains.iter_mut().enumerate() {
        c.d0 = 0.4 * i as f64 - 0.3;
    }
    p
}

#[test]
fn controller_ik_matches_the_f64_ik_over_r15_and_3_deg() {
    let cpm = 20_000.0;
    for (name, p, dt) in [
        ("nominal", Params::nominal(), 3.0),
        ("calibrated-like", calibrated_like(), 3.0),
        ("calibrated-like, +-6 deg", calibrated_like(), 6.0),
    ] {
        let text = dmc_ik(&p, 60.0, cpm, "ABC").unwrap();
        checked(&text);
        let mut emu = Emu::new(&text, "ABC", servo);
        let (mut max_um, mut sum2, mut n, mut unreachable) = (0.0f64, 0.0, 0usize, 0usize);
        for pose in workspace(dt) {
            emu.set("IKX", pose.x);
            emu.set("IKY", pose.y);
            emu.set("IKT", pose.theta_deg());
            emu.exec("IKQ").unwrap();
            let err = emu.get("IKERR").unwrap();
            match inverse(&p, &pose) {
                Ok(q) => {
                    assert_eq!(err, 0.0, "{name} {pose}");
                    for k in 0..3 {
                        let dmc_mm = emu.get(&format!("IKQ{}", k + 1)).unwrap() / cpm;
                        let e_um = (dmc_mm - q.0[k]).abs() * 1e3;
                        max_um = max_um.max(e_um);
                        sum2 += e_um * e_um;
                        n += 1;
                    }
                }
                Err(_) => {
                    assert_eq!(err, 2.0, "{name} {pose}");
                    unreachable += 1;
                }
            }
        }
        let rms = (sum2 / n as f64).sqrt();
        eprintln!(
            "DMC IK ({name}): {} joint values over r15 +-{dt} deg, max {max_um:.4} um, RMS {rms:.4} um ({unreachable} poses out of reach)",
            n
        );
        assert!(n > 3000);
        assert!(max_um <= 0.1, "{name}: max {max_um} um");
    }
    // The comparison sees a slip in the emitted text (a sign in the sine series).
    let p = Params::nominal();
    let text = dmc_ik(&p, 60.0, cpm, "ABC").unwrap().replace("IKSN=IKR-IKT3+IKT5", "IKSN=IKR+IKT3+IKT5");
    let mut emu = Emu::new(&text, "ABC", servo);
    let pose = Pose::from_deg(3.0, 2.0, 62.5);
    emu.set("IKX", pose.x);
    emu.set("IKY", pose.y);
    emu.set("IKT", pose.theta_deg());
    emu.exec("IKQ").unwrap();
    let q = inverse(&p, &pose).unwrap();
    let worst = (0..3).map(|k| (emu.get(&format!("IKQ{}", k + 1)).unwrap() / cpm - q.0[k]).abs()).fold(0.0, f64::max);
    assert!(worst * 1e3 > 0.1, "a wrong series gives {} um", worst * 1e3);
    // Out of the series' range: refused, not a wrong number.
    let text = dmc_ik(&Params::nominal(), 60.0, cpm, "ABC").unwrap();
    let mut emu = Emu::new(&text, "ABC", servo);
    emu.set("IKX", 0.0);
    emu.set("IKY", 0.0);
    emu.set("IKT", 67.0);
    emu.exec("IKQ").unwrap();
    assert_eq!(emu.get("IKERR"), Some(1.0));
}

#[test]
fn controller_ik_moves_the_stage_there() {
    let p = calibrated_like();
    let text = dmc_ik(&p, 60.0, 20_000.0, "ABC").unwrap();
    let mut emu = Emu::new(&text, "ABC", |_, _, c| c);
    let pose = Pose::from_deg(4.5, -7.25, 61.5);
    emu.set("IKX", pose.x);
    emu.set("IKY", pose.y);
    emu.set("IKT", pose.theta_deg());
    emu.exec("CALMOVE").unwrap();
    let q = inverse(&p, &pose).unwrap();
    assert_eq!(emu.run.output.len(), 1, "{:?}", emu.run.output);
    let line = emu.run.output[0].clone();
    let c: Vec<f64> = line.split_whitespace().skip(2).map(|v| v.parse().unwrap()).collect();
    let want: Vec<f64> = q.0.iter().map(|v| (v * 20_000.0).round()).collect();
    assert_eq!(c, want, "{line}");
}
