//! Fuzzing the readers in the normal test run: arbitrary bytes and mutations of valid files
//! must never panic; a session reader either refuses with an error that names the file, or
//! returns a session that saves and loads back unchanged. Each test counts its inputs and
//! prints the number (`cargo test --test session_fuzz -- --nocapture`).

use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use prrcal::export::params_file::{params_csv, parse_params_csv, parse_stage_ron};
use prrcal::files::CsvTable;
use prrcal::measure::rounds::parse_angle_rounds;
use prrcal::measure::tracker_csv::{parse_joints_csv, parse_tracker_csv};
use prrcal::model::Params;
use prrcal::session::{parse_session, session_ron, soak};
use std::path::Path;

const CASES: u32 = 5_000;

/// A valid session with every kind of capture.
fn valid_session_text() -> String {
    let mut s = soak::start();
    for seq in 1..=24 {
        soak::record(&mut s, seq);
    }
    s.choices.method = Some("fused".into());
    s.notes = "bench 2, \"quoted\" note".into();
    session_ron(&s)
}

/// Tokens that RON and CSV readers treat specially.
const TOKENS: &[&str] = &[
    "(",
    ")",
    "[",
    "]",
    ",",
    ":",
    "\"",
    "\n",
    "NaN",
    "inf",
    "-inf",
    "-",
    "1e999",
    "0x1F",
    "version: 9",
    "version: 1",
    "None",
    "Some(",
    "#",
    "\\",
    "//",
    "/*",
    "r#\"",
    "\u{feff}",
    "\u{0}",
    "é",
    "-0.0",
    "18446744073709551616",
];

#[derive(Debug, Clone)]
enum Edit {
    Flip(usize, u8),
    Delete(usize, usize),
    Insert(usize, usize),
    Truncate(usize),
    Duplicate(usize, usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Edit::Flip(i, b)),
        (any::<usize>(), 1..40usize).prop_map(|(i, n)| Edit::Delete(i, n)),
        (any::<usize>(), 0..TOKENS.len()).prop_map(|(i, t)| Edit::Insert(i, t)),
        any::<usize>().prop_map(Edit::Truncate),
        (any::<usize>(), 1..200usize).prop_map(|(i, n)| Edit::Duplicate(i, n)),
    ]
}

fn mutate(base: &[u8], edits: &[Edit]) -> Vec<u8> {
    let mut b = base.to_vec();
    for e in edits {
        let len = b.len().max(1);
        match *e {
            Edit::Flip(i, v) if !b.is_empty() => b[i % len] = v,
            Edit::Delete(i, n) if !b.is_empty() => {
                let s = i % len;
                b.drain(s..(s + n).min(b.len()));
            }
            Edit::Insert(i, t) => {
                let s = i % (b.len() + 1);
                b.splice(s..s, TOKENS[t].bytes());
            }
            Edit::Truncate(i) => b.truncate(i % len),
            Edit::Duplicate(i, n) if !b.is_empty() => {
                let s = i % len;
                let chunk: Vec<u8> = b[s..(s + n).min(b.len())].to_vec();
                b.splice(s..s, chunk);
            }
            _ => {}
        }
    }
    b
}

/// Run `check` on `CASES` inputs from `strategy`; returns how many ran.
fn fuzz<S: Strategy>(name: &str, strategy: S, check: impl Fn(S::Value)) -> u32 {
    let mut runner = TestRunner::new(Config { cases: CASES, failure_persistence: None, ..Config::default() });
    let count = std::cell::Cell::new(0u32);
    runner
        .run(&strategy, |v| {
            count.set(count.get() + 1);
            check(v);
            Ok(())
        })
        .unwrap();
    eprintln!("fuzz {name}: {} inputs", count.get());
    count.get()
}

fn check_session(bytes: &[u8]) {
    let Ok(text) = std::str::from_utf8(bytes) else { return };
    match parse_session(Path::new("f.ron"), text) {
        Ok(s) => {
            let again = parse_session(Path::new("f.ron"), &session_ron(&s)).expect("a loaded session saves and loads");
            assert_eq!(again, s);
        }
        Err(e) => assert!(e.to_string().starts_with("f.ron"), "{e}"),
    }
}

fn check_csv(bytes: &[u8]) {
    let text = String::from_utf8_lossy(bytes);
    let p = Path::new("f.csv");
    if let Ok(t) = CsvTable::parse(p, &text, &["label", "x_mm"]) {
        for row in t.rows() {
            if let Ok(v) = row.number("x_mm") {
                assert!(v.is_finite());
            }
            let _ = row.optional_number("z_mm");
        }
    }
    if let Ok(f) = parse_tracker_csv(p, &text) {
        assert!(f.readings.iter().all(|r| r.point.x_mm.is_finite() && r.point.y_mm.is_finite() && r.line >= 1));
    }
    if let Ok(q) = parse_joints_csv(p, &text) {
        assert!(q.iter().all(|q| q.is_finite()));
    }
    if let Ok(r) = parse_angle_rounds(p, &text) {
        assert!(r.rounds.iter().all(|row| row.len() == r.names.len() && row.iter().all(|v| v.is_finite())));
        let _ = r.stats();
    }
    match parse_params_csv(p, &text, &Params::nominal()) {
        Ok(params) => assert!(params.first_non_finite().is_none()),
        Err(e) => assert!(e.to_string().contains("f.csv"), "{e}"),
    }
}

#[test]
fn session_reader_survives_arbitrary_bytes() {
    let n = fuzz("session, arbitrary bytes", proptest::collection::vec(any::<u8>(), 0..400), |b| check_session(&b));
    assert_eq!(n, CASES);
}

#[test]
fn session_reader_survives_mutations_of_a_valid_file() {
    let base = valid_session_text().into_bytes();
    check_session(&base);
    let n = fuzz("session, mutations", proptest::collection::vec(edit(), 1..6), |edits| {
        check_session(&mutate(&base, &edits));
    });
    assert_eq!(n, CASES);
}

#[test]
fn stage_file_reader_survives_mutations() {
    let base = include_bytes!("../fixtures/nominal.ron").to_vec();
    let n = fuzz("stage RON, mutations", proptest::collection::vec(edit(), 1..6), |edits| {
        let b = mutate(&base, &edits);
        if let Ok(text) = std::str::from_utf8(&b)
            && let Ok(sf) = parse_stage_ron(Path::new("f.ron"), text)
            && let Ok(p) = sf.params(Path::new("f.ron"))
        {
            assert!(p.first_non_finite().is_none());
        }
    });
    assert_eq!(n, CASES);
}

#[test]
fn csv_readers_survive_arbitrary_bytes_and_mutations() {
    let n = fuzz("CSV, arbitrary bytes", proptest::collection::vec(any::<u8>(), 0..300), |b| check_csv(&b));
    let base = params_csv(&Params::nominal()).into_bytes();
    let m = fuzz("CSV, mutations of a parameter table", proptest::collection::vec(edit(), 1..6), |edits| {
        check_csv(&mutate(&base, &edits));
    });
    let t5 = include_bytes!("../fixtures/paper/table5.csv").to_vec();
    let t = fuzz("CSV, mutations of the paper's Table 5 export", proptest::collection::vec(edit(), 1..6), |edits| {
        check_csv(&mutate(&t5, &edits));
    });
    let t7 = include_bytes!("../fixtures/paper/table7_rounds.csv").to_vec();
    let r = fuzz("CSV, mutations of the paper's Table 7 rounds", proptest::collection::vec(edit(), 1..6), |edits| {
        check_csv(&mutate(&t7, &edits));
    });
    assert_eq!(n + m + t + r, 4 * CASES);
}

/// The long soak of every reader (issue 18), not in CI: `PRRCAL_FUZZ_INPUTS` inputs
/// (default 1,000,000) of mutated valid files and random bytes over the session, stage,
/// parameter-CSV, tracker-CSV (3D and planar), joint, angle-round and grid readers. Counts
/// panics (caught) and refusals whose message names no position (line, byte, column or
/// field); both must be zero. Run with
/// `cargo test --release --test session_fuzz -- --ignored --nocapture`.
#[test]
#[ignore]
fn every_reader_soak_counts_panics_and_messages_without_a_position() {
    let inputs: u64 = std::env::var("PRRCAL_FUZZ_INPUTS").ok().and_then(|v| v.parse().ok()).unwrap_or(1_000_000);
    let planar = "label,x_mm,y_mm\nW_cso,0,0\nW_csx,20,0.001\nW_csy,0.002,20\nP,1,2\n";
    let joints = "q1_mm,q2_mm,q3_mm\n126.224,126.224,126.224\n126.3,126.1,126.2\n";
    let grid = "target_x_mm,target_y_mm,target_theta_deg,q1_mm,q2_mm,q3_mm,meas_x_mm,meas_y_mm,meas_theta_deg\n\
                0,0,60,126.224,126.224,126.224,0.001,-0.002,60.0001\n2.5,0,60,124.1,128.3,126.2,2.501,0.001,59.9999\n";
    let bases: Vec<(&str, Vec<u8>)> = vec![
        ("session", valid_session_text().into_bytes()),
        ("stage", include_bytes!("../fixtures/nominal.ron").to_vec()),
        ("params", params_csv(&Params::nominal()).into_bytes()),
        ("tracker", include_bytes!("../fixtures/paper/table5.csv").to_vec()),
        ("tracker", planar.as_bytes().to_vec()),
        ("joints", joints.as_bytes().to_vec()),
        ("rounds", include_bytes!("../fixtures/paper/table7_rounds.csv").to_vec()),
        ("grid", grid.as_bytes().to_vec()),
    ];
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let (mut panics, mut refused, mut loaded, mut unpositioned) = (0u64, 0u64, 0u64, 0u64);
    // Refusals without a position, by the shape of the message (digits dropped).
    let mut examples: std::collections::BTreeMap<String, (u64, String)> = Default::default();
    let mut note = |msg: String| {
        let shape: String = msg.chars().filter(|c| !c.is_ascii_digit()).take(90).collect();
        examples.entry(shape).or_insert((0, msg)).0 += 1;
    };
    let positioned =
        |m: &str| [", line ", ", byte ", "column", "field `", "schema version"].iter().any(|p| m.contains(p));
    std::panic::set_hook(Box::new(|_| {}));
    for i in 0..inputs {
        let (kind, base) = &bases[(i % bases.len() as u64) as usize];
        let bytes = if next() % 10 == 0 {
            (0..next() % 300).map(|_| next() as u8).collect::<Vec<u8>>()
        } else {
            let edits: Vec<Edit> = (0..1 + next() % 5)
                .map(|_| match next() % 5 {
                    0 => Edit::Flip(next() as usize, next() as u8),
                    1 => Edit::Delete(next() as usize, 1 + (next() % 40) as usize),
                    2 => Edit::Insert(next() as usize, (next() % TOKENS.len() as u64) as usize),
                    3 => Edit::Truncate(next() as usize),
                    _ => Edit::Duplicate(next() as usize, 1 + (next() % 200) as usize),
                })
                .collect();
            mutate(base, &edits)
        };
        let outcome = std::panic::catch_unwind(|| read_any(kind, &bytes));
        match outcome {
            Err(_) => {
                panics += 1;
                note(format!("PANIC in {kind}: {:?}", String::from_utf8_lossy(&bytes)));
            }
            Ok(None) => loaded += 1,
            Ok(Some(msg)) => {
                refused += 1;
                if !positioned(&msg) {
                    unpositioned += 1;
                    note(format!("{kind}: {msg}"));
                }
            }
        }
    }
    let _ = std::panic::take_hook();
    eprintln!(
        "reader soak: {inputs} inputs, {loaded} loaded, {refused} refused, {panics} panics, {unpositioned} \
         refusals without a position"
    );
    for (n, e) in examples.values() {
        eprintln!("  {n} x {e}");
    }
    assert_eq!((panics, unpositioned), (0, 0), "{examples:#?}");
}

/// Inputs that found bugs (issue 18), named `KIND-what.EXT`: each is refused with a message
/// that names its position, without a panic.
#[test]
fn the_fuzz_regressions_are_refused_with_a_position() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/fuzz");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let path = e.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let kind = name.split('-').next().unwrap();
        let msg = read_any(kind, &std::fs::read(&path).unwrap()).unwrap_or_else(|| panic!("{name} is refused"));
        assert!([", line ", ", byte ", "field `"].iter().any(|p| msg.contains(p)), "{name}: {msg}");
        n += 1;
    }
    assert!(n >= 3, "{n} regression inputs");
}

/// Read `bytes` as a file of `kind` the way the commands do (bytes checked as UTF-8 with
/// the position of a bad byte): `None` when it loads, the error message when refused.
fn read_any(kind: &str, bytes: &[u8]) -> Option<String> {
    use prrcal::files::FileError;
    use prrcal::measure::grid_csv::parse_grid_csv;
    let p = Path::new(if kind == "session" || kind == "stage" { "f.ron" } else { "f.csv" });
    let text = match std::str::from_utf8(bytes) {
        Ok(t) => t,
        Err(e) => return Some(FileError::not_utf8(p, bytes, e).to_string()),
    };
    let err: Option<String> = match kind {
        "session" => parse_session(p, text).err().map(|e| e.to_string()),
        "stage" => match parse_stage_ron(p, text) {
            Ok(sf) => sf.params(p).err().map(|e| e.to_string()),
            Err(e) => Some(e.to_string()),
        },
        "params" => parse_params_csv(p, text, &Params::nominal()).err().map(|e| e.to_string()),
        "tracker" => parse_tracker_csv(p, text).err().map(|e| e.to_string()),
        "joints" => parse_joints_csv(p, text).err().map(|e| e.to_string()),
        "rounds" => parse_angle_rounds(p, text).err().map(|e| e.to_string()),
        "grid" => parse_grid_csv(p, text, false).err().map(|e| e.to_string()),
        _ => unreachable!(),
    };
    if let Some(m) = &err {
        assert!(m.starts_with("f."), "a refusal names the file: {m}");
    }
    err
}
