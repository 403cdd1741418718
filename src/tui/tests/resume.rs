//! Sessions the TUI wrote, read back by `replay` and by the TUI's resume.

use std::path::{Path, PathBuf};
use std::time::Duration;

/// What `prrcal replay FILE` prints, from the same functions.
fn replay_text(path: &Path) -> String {
    let s = prrcal::session::read_session(path).expect("the session loads");
    let r = crate::cli::replay::recompute_session(&s, None, path).expect("it replays");
    crate::cli::replay::report(path, &s, &r)
}

/// A session the TUI saved after one or two W points (W_cso given, W_csx and W_csy not yet):
/// the TUI resumes it, and `replay` reads it too, with a note (docs/session.md).
#[test]
fn a_session_killed_between_the_w_points_replays_with_a_note() {
    use crate::tui::action::Action;
    use crate::tui::session_file::SessionFile;
    use crate::tui::state::{App, RunConfig};
    use crate::tui::update::{resume, update};
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.ron");
    let config = RunConfig { session_path: path.clone(), move_delay: Duration::ZERO, seed: 7 };
    let mut app = App::new(config.clone(), Box::new(SessionFile::create(&path).unwrap()));
    // Manual bench: type the W points.
    let act = |app: &mut App, actions: &[Action]| actions.iter().for_each(|a| update(app, a.clone()));
    act(&mut app, &vec![Action::Up; super::BENCH_UP]);
    act(&mut app, &[Action::Right]);
    act(&mut app, &vec![Action::Down; super::BENCH_UP]);
    act(&mut app, &[Action::Confirm]);
    for (k, xyz) in [[0.0, 0.0, 0.0], [20.0, 0.0, 0.0]].iter().enumerate() {
        for v in xyz {
            act(&mut app, &[Action::Confirm]);
            act(&mut app, &v.to_string().chars().map(Action::Input).collect::<Vec<_>>());
            act(&mut app, &[Action::Confirm]);
        }
        assert_eq!(app.world.captured(), k + 1);
        let copy = dir.path().join(format!("after-{}.ron", k + 1));
        std::fs::copy(&path, &copy).unwrap();
        let missing = if k == 0 { "W_cso given but W_csx, W_csy missing" } else { "W_csx given but W_csy missing" };
        for f in [copy.clone(), PathBuf::from(format!("{}.bak", path.display()))] {
            if !f.exists() {
                continue;
            }
            assert!(replay_text(&f).contains("note:"), "{}", replay_text(&f));
        }
        assert!(replay_text(&copy).contains(missing), "{}", replay_text(&copy));
        resume(&copy, config.clone()).expect("the TUI resumes it");
    }
}

/// A session file of the simulated stage with settings away from every default.
fn unusual_session(dir: &Path) -> (prrcal::session::Session, PathBuf) {
    use crate::tui::state::{App, RunConfig};
    let path = dir.join("unusual.ron");
    let config = RunConfig { session_path: path.clone(), move_delay: Duration::ZERO, seed: 7 };
    let app = App::new(config, Box::new(crate::tui::session_file::SessionFile::create(&path).unwrap()));
    let mut s = crate::tui::session_file::settings_session(&app);
    s.tracker_sigma_um = 2.5;
    s.operator = "ann".into();
    s.choices.rounds = Some(6);
    s.bench = prrcal::session::Bench::Simulated {
        scenario: "fig5".into(),
        seed: 11,
        stage: Some(prrcal::model::nongeometric::Imperfections {
            repeatability_um: 0.3,
            reversal_um: 1.25,
            drift_um_per_h: 0.1,
            counts_per_mm: 40_000.0,
            seconds_per_move: 7.5,
        }),
    };
    (s, path)
}

#[test]
fn a_resumed_session_takes_the_files_settings_as_values() {
    use crate::tui::state::RunConfig;
    use crate::tui::update::resume;
    use prrcal::sim::Scenario;
    let dir = tempfile::tempdir().unwrap();
    let (s, path) = unusual_session(dir.path());
    std::fs::write(&path, prrcal::session::session_ron(&s)).unwrap();
    let config = RunConfig { session_path: path.clone(), move_delay: Duration::ZERO, seed: 1 };
    let back = resume(&path, config).unwrap();
    let got = &back.session.settings;
    assert_eq!((got.scenario, got.tracker_um, got.rounds, got.operator.as_str()), (Scenario::Fig5, 2.5, 6, "ann"));
    assert_eq!(back.config.seed, 11, "the simulated stage's seed is the file's");
    // What the save would write of these settings is what the file says.
    let again = crate::tui::session_file::settings_session(&back);
    assert_eq!(again.bench, s.bench);
    assert_eq!((again.tracker_sigma_um, again.operator.as_str(), again.choices.rounds), (2.5, "ann", Some(6)));
    // The form shows them.
    let shown = |label| back.session.form.get(label).text.clone();
    use crate::tui::state::session_fields::{REVERSAL, SCENARIO, TRACKER};
    assert_eq!((shown(SCENARIO), shown(TRACKER), shown(REVERSAL)), ("fig5".into(), "2.5".into(), "1.25".into()));
}

#[test]
fn a_resumed_file_with_a_setting_the_form_refuses_names_the_field() {
    use crate::tui::state::RunConfig;
    use crate::tui::update::resume;
    let dir = tempfile::tempdir().unwrap();
    let (s, path) = unusual_session(dir.path());
    let config = RunConfig { session_path: path.clone(), move_delay: Duration::ZERO, seed: 1 };
    type Spoil = fn(&mut prrcal::session::Session);
    let cases: [(&str, Spoil); 3] = [
        // An unknown scenario was once resumed on the first one, another stage.
        ("bench.scenario: `fig9`; expected one of fig3, fig4, fig5", |s| {
            if let prrcal::session::Bench::Simulated { scenario, .. } = &mut s.bench {
                *scenario = "fig9".into();
            }
        }),
        ("tracker_sigma_um: 5000 is outside 0.1 .. 1000 um", |s| s.tracker_sigma_um = 5000.0),
        ("choices.rounds: 40 is outside 1 .. 10 rounds", |s| s.choices.rounds = Some(40)),
    ];
    for (expected, spoil) in cases {
        let mut bad = s.clone();
        spoil(&mut bad);
        std::fs::write(&path, prrcal::session::session_ron(&bad)).unwrap();
        let err = format!("{:#}", resume(&path, config.clone()).err().expect("refused"));
        assert!(err.contains(expected), "{err}");
    }
}
