//! Step 8: save the session and write the controller's files beside it.

use super::effects::save;
use crate::tui::action::Action;
use crate::tui::derive;
use crate::tui::state::{App, Tone};
use prrcal::export::galil::{GalilOptions, write_galil};
use prrcal::export::joints_table::joints_table_csv;
use prrcal::export::params_file::save_params;

pub fn export_step(app: &mut App, action: Action) {
    match action {
        Action::Up => app.export.cursor = app.export.cursor.saturating_sub(1),
        Action::Down => app.export.cursor = (app.export.cursor + 1).min(2),
        Action::Confirm | Action::Export => export_all(app),
        _ => {}
    }
}

/// Save, then write the calibrated parameters (CSV and RON), the joint table and the Galil
/// program beside the session; what fails is named on the step.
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
    for (what, suffix) in [("controller parameters", "params.csv"), ("stage file (RON)", "params.ron")] {
        let path = app.config.beside_session(suffix);
        if let Err(e) = save_params(&path, "calibrated", &id.chosen) {
            app.export.error = Some(e.to_string());
            return;
        }
        app.export.written.push((what.into(), path));
    }
    let plan = derive::plan_view(&app.plan.grid_plan(), &id.chosen);
    let joints = app.config.beside_session("joints.csv");
    match std::fs::write(&joints, joints_table_csv(&plan.moves)) {
        Ok(()) => app.export.written.push(("joint-command table (calibrated)".into(), joints)),
        Err(e) => app.export.error = Some(format!("{}: {e}", joints.display())),
    }
    let dmc = app.config.beside_session("dmc");
    match write_galil(&dmc, &plan.moves, &GalilOptions::default()) {
        Ok(written) => app.export.written.extend(written),
        Err(e) => app.export.error = Some(format!("Galil program: {e}")),
    }
    app.say(Tone::Good, "saved and exported");
}
