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
