//! Fuzzing the readers in the normal test run: arbitrary bytes and mutations of valid files
//! must never panic; a session reader either refuses with an error that names the file, or
//! returns a session that saves and loads back unchanged. Each test counts its inputs and
//! prints the number (`cargo test --test session_fuzz -- --nocapture`).

use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use prrcal::export::params_file::{params_csv, parse_params_csv, parse_stage_ron};
use prrcal::files::CsvTable;
use prrcal::fuzz::{Edit, Outcome, TOKENS, mutate, read_any, valid_session_text};
use prrcal::measure::rounds::parse_angle_rounds;
use prrcal::measure::tracker_csv::{parse_joints_csv, parse_tracker_csv};
use prrcal::model::Params;
use prrcal::session::{parse_session, session_ron};
use std::path::Path;

const CASES: u32 = 5_000;

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Edit::Flip(i, b)),
        (any::<usize>(), 1..40usize).prop_map(|(i, n)| Edit::Delete(i, n)),
        (any::<usize>(), 0..TOKENS.len()).prop_map(|(i, t)| Edit::Insert(i, t)),
        any::<usize>().prop_map(Edit::Truncate),
        (any::<usize>(), 1..200usize).prop_map(|(i, n)| Edit::Duplicate(i, n)),
    ]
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

/// Every reader and what follows it (`prrcal::fuzz`: the assistant derivation and its prior,
/// the unit check, the plan join, the replay), a bounded share in the test run: no panic, and
/// every reader refusal names its file and a position. The long run (a million inputs, each
/// loaded session also opened in the workbench and checked unchanged) is
/// `cargo run --release --features test-support -- soak fuzz --inputs 1000000`.
#[test]
fn every_reader_and_what_follows_it_neither_panics_nor_refuses_without_a_position() {
    let counts = prrcal::fuzz::run(24_000, 0x5eed_2022, |_, _| {});
    eprint!("{counts}");
    assert_eq!(counts.inputs, 24_000);
    assert!(counts.loaded > 1000 && counts.refused > 1000, "{counts}");
    assert!(counts.clean(), "{counts}");
}

/// Inputs the fuzzing found bugs with, named `KIND-what.EXT`: each is refused with a message
/// that names its position, without a panic.
#[test]
fn the_fuzz_regressions_are_refused_with_a_position() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/fuzz");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let path = e.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let kind = name.split('-').next().unwrap();
        let msg = match read_any(kind, &std::fs::read(&path).unwrap()) {
            Outcome::Refused(m) => m,
            other => panic!("{name} is refused by its reader: {other:?}"),
        };
        assert!([", line ", ", byte ", "field `"].iter().any(|p| msg.contains(p)), "{name}: {msg}");
        n += 1;
    }
    assert!(n >= 3, "{n} regression inputs");
}
