//! Step 4: the grid plan's settings, the checked plan, its joint table and the advisor.

use super::effects::{push_job, save};
use super::input::form_key;
use crate::tui::action::Action;
use crate::tui::compute;
use crate::tui::session_file::to_session;
use crate::tui::state::{AdviseInput, App, FormEvent, JobKind, Tone, Work};
use prrcal::analysis::provenance::joints_about;
use prrcal::export::joints_table::joints_table_csv;
use prrcal::session::Timestamp;

/// Where the operator goes after a key on the plan step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum After {
    Stay,
    /// The plan was accepted as it stands: on to the next step.
    NextStep,
}

pub fn plan_step(app: &mut App, action: Action) -> After {
    match action {
        Action::Export => export_joint_table(app),
        Action::Advise => start_advisor(app),
        other => {
            let event = form_key(&mut app.plan.form, &other);
            app.plan.read_form();
            if event == Some(FormEvent::Activated) {
                app.plan.accepted = true;
                return After::NextStep;
            }
            if let Some(FormEvent::Changed(_)) = event {
                refresh_plan(app);
                // A choice is in the file from the moment it is made (once there is a file).
                if app.session.confirmed {
                    save(app);
                }
            }
        }
    }
    After::Stay
}

/// Recheck the plan from its settings (the advisor's figures were for the old ones).
pub fn refresh_plan(app: &mut App) {
    app.plan.view = Some(compute::plan_view(&app.plan.grid_plan(), &app.nominal));
    app.plan.advice = None;
    app.plan.bench = Some(bench_words(app));
}

/// What the whole calibration costs at the bench with these settings: the grid, the
/// validation set and the ISO 9283 test, two moves a stop (`advise --shortest`'s count).
fn bench_words(app: &App) -> String {
    use prrcal::analysis::shortest::{BenchTime, Candidate, validation_poses_needed};
    let seconds_per_move = app.session.imperfections().seconds_per_move;
    let bench = BenchTime { seconds_per_move, tracker_seconds_per_stop: 0.0 };
    let iso = app.validate_results.iso_plan;
    let c = Candidate::new(&app.plan.grid_plan(), app.plan.choice().validation_stride as usize, iso, &bench);
    let few = if c.validation_targets < validation_poses_needed() {
        format!(
            " (fewer than {} validation poses: the verdict may not tell the stage from the tracker floor)",
            validation_poses_needed()
        )
    } else {
        String::new()
    };
    format!(
        "bench: grid {} + validation {}{few} + ISO 9283 {} ({} stops) = {} moves, {} at {} s a move",
        c.grid_targets,
        c.validation_targets,
        iso.label(),
        iso.poses * iso.cycles,
        c.moves,
        prrcal::measure::iso9283::duration_words(c.seconds),
        seconds_per_move
    )
}

fn start_advisor(app: &mut App) {
    if app.running.is_some() {
        return app.say(Tone::Warn, "wait for the running job (or pause it)");
    }
    let input = AdviseInput {
        plan: app.plan.grid_plan(),
        nominal: app.nominal,
        scenario: app.session.scenario(),
        tracker_um: app.session.tracker_um(),
        seed: app.config.seed,
        methods: app.plan.advice_methods.clone(),
    };
    push_job(app, JobKind::Advise, 1, Work::Advise(Box::new(input)));
}

fn export_joint_table(app: &mut App) {
    let Some(v) = &app.plan.view else { return };
    let path = app.config.beside_session(super::export::NOMINAL_JOINTS);
    let session = to_session(app);
    let name = app.config.session_path.display().to_string();
    let set = "nominal: the stage file's parameters, by inverse kinematics (uncalibrated)";
    let about = joints_about(set, Some((&session, &name)), &Timestamp::now().to_string());
    match prrcal::files::write_atomic(&path, joints_table_csv(&v.moves, Some(&about)).as_bytes()) {
        Ok(()) => {
            app.say(Tone::Good, format!("joint-command table written to {}", path.display()));
            app.plan.exported = Some(path);
        }
        Err(e) => app.say(Tone::Bad, e.to_string()),
    }
}
