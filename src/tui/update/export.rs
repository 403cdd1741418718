//! Step 8: save the session and write the controller's files beside it.

use super::effects::save;
use super::input::form_key;
use crate::tui::action::Action;
use crate::tui::compute;
use crate::tui::session_file::to_session;
use crate::tui::state::{App, ExportBasis, FormEvent, IdentifyView, Tone};
use prrcal::analysis::provenance::{joints_about, params_about};
use prrcal::export::galil::{GalilOptions, write_galil};
use prrcal::export::joints_table::{JointsAbout, joints_table_csv};
use prrcal::export::params_file::{ParamsAbout, save_params_about};
use prrcal::session::Timestamp;

/// The file names beside the session (`NAME.{suffix}`): the calibrated joint table is its
/// own file, never over the nominal one step 4 writes.
pub const CALIBRATED_JOINTS: &str = "joints-calibrated.csv";
pub const NOMINAL_JOINTS: &str = "joints-nominal.csv";

pub fn export_step(app: &mut App, action: Action) {
    if action == Action::Export {
        return export_all(app);
    }
    match form_key(&mut app.export.form, &action) {
        Some(FormEvent::Activated) => export_all(app),
        Some(FormEvent::Changed(_)) => app.say(Tone::Info, "encoder scale set: Down, Enter exports with it"),
        _ => {}
    }
}

/// What the parameter files say of themselves: the session as saved (analysis::provenance,
/// as `prrcal replay --export` writes them).
fn about(app: &App) -> Option<ParamsAbout> {
    let session = to_session(app);
    params_about(&session, &app.config.session_path.display().to_string(), &Timestamp::now().to_string())
}

/// What the calibrated joint table says of itself.
fn joints_about_of(app: &App, id: &IdentifyView) -> JointsAbout {
    let session = to_session(app);
    let path = app.config.session_path.display().to_string();
    let params = app.config.beside_session("params.csv");
    let params = params.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let set = format!(
        "calibrated: the chosen parameters of the {} identification ({params} beside it), by inverse kinematics",
        id.method
    );
    joints_about(&set, Some((&session, &path)), &Timestamp::now().to_string())
}

/// Save, then write the calibrated parameters (CSV and RON), the calibrated joint table and
/// the Galil program beside the session; what fails is named on the step.
fn export_all(app: &mut App) {
    app.export.written.clear();
    app.export.error = None;
    save(app);
    if app.dirty {
        app.export.error = Some("the session could not be saved".into());
        return;
    }
    let session = app.store.path().unwrap_or_else(|| app.config.session_path.clone());
    app.export.written.push(("session".into(), session));
    let Some(id) = app.identify.view.clone() else {
        app.export.error = Some("nothing identified yet (step 6): only the session was saved".into());
        return;
    };
    let Some(counts) = app.export.counts_per_mm() else {
        app.export.error = Some("the encoder scale is not a number (Up, Enter to edit it)".into());
        return;
    };
    let about = about(app);
    for (what, suffix) in [("controller parameters", "params.csv"), ("stage file (RON)", "params.ron")] {
        let path = app.config.beside_session(suffix);
        if let Err(e) = save_params_about(&path, "calibrated", &id.chosen, about.as_ref()) {
            app.export.error = Some(e.to_string());
            return;
        }
        app.export.written.push((what.into(), path));
    }
    let plan = compute::plan_view(&app.plan.grid_plan(), &id.chosen);
    let joints = app.config.beside_session(CALIBRATED_JOINTS);
    match prrcal::files::write_atomic(
        &joints,
        joints_table_csv(&plan.moves, Some(&joints_about_of(app, &id))).as_bytes(),
    ) {
        Ok(()) => app.export.written.push(("joint-command table (calibrated)".into(), joints)),
        Err(e) => app.export.error = Some(e.to_string()),
    }
    let dmc = app.config.beside_session("dmc");
    // What the program is, in its header: the session, the parameter set, the bench, the date.
    let header = match &about {
        Some(a) => vec![
            format!("session: {}", a.session),
            format!("joints of the calibrated parameters ({} method)", a.method),
            format!("bench: {}", a.bench),
            format!("written {} by prrcal {}", a.date, a.version),
        ],
        None => vec![format!("joints of the calibrated parameters ({})", id.method)],
    };
    // The session's axes (step 1), as the bench drives them: not always A, B, C.
    let axes = app.session.settings.axes.clone();
    if prrcal::bench::galil::Axes::parse(&axes).is_none() {
        app.export.error = Some(format!(
            "Galil program: the session's axes `{axes}` are not three distinct letters among A-H (step 1)"
        ));
        return;
    }
    let options = GalilOptions { counts_per_mm: counts, axes, about: header, ..GalilOptions::default() };
    match write_galil(&dmc, &plan.moves, &options) {
        Ok(written) => app.export.written.extend(written),
        Err(e) => app.export.error = Some(format!("Galil program: {e}")),
    }
    app.export.based_on = Some(ExportBasis {
        inputs: app.identify.view_inputs,
        chosen: Some(id.chosen),
        validation_seqs: compute::validation_seqs(app),
        verdict: compute::verdict_action(app),
    });
    if app.export.error.is_none() {
        app.say(Tone::Good, "saved and exported");
    }
}
