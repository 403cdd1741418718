//! Step 3's results: the assistant derivation (measure::assist) on every point so far, live.

use crate::tui::action::Action;
use crate::tui::compute;
use crate::tui::keys::key_name;
use crate::tui::state::BenchKind;
use crate::tui::state::{App, AssistView};
use prrcal::measure::assist::{AssistInput, AssistOptions, NO_JOINTS, assist};
use prrcal::model::{Joints, Pose, home, inverse};

/// Where the stage parks for the assistant points, once: at home, commanded by nominal IK
/// (the joint readings there give d0).
pub fn park_pose(app: &App) -> Option<(Joints, Pose)> {
    if app.assist_joints.is_some() {
        return None;
    }
    inverse(&app.nominal, &home()).ok().map(|q| (q, home()))
}

/// The assistant derivation on every point so far.
pub fn refresh_assist(app: &mut App) {
    if app.assist.captured() == 0 {
        app.assist_view = None;
        app.assist_params = None;
        return;
    }
    // As the session's replay does: readings with labels prrcal does not know are kept, not used.
    let mut points = app.world.points();
    points.extend(app.assist.points());
    points.retain(|p| prrcal::measure::tracker_csv::is_known_label(&p.label));
    let options =
        AssistOptions { nominal: app.nominal, tracker_sd_um: app.session.tracker_um(), ..AssistOptions::default() };
    match assist(&AssistInput::from_points(&points, app.assist_joints.into_iter().collect()), &options) {
        Ok(r) => {
            let mut view = compute::assist_view(&r);
            // The derivation's note names the command line's flag: the workbench says what
            // reads the joints on this bench instead.
            if let Some(n) = view.notes.iter_mut().find(|n| n.starts_with(NO_JOINTS)) {
                *n = no_joints_words(app);
            }
            app.assist_view = Some(view);
            app.assist_params = Some(r.assist);
        }
        Err(e) => {
            app.assist_params = None;
            app.assist_view = Some(AssistView {
                rows: Vec::new(),
                internal_beta_deg: [None; 3],
                warnings: Vec::new(),
                failures: Vec::new(),
                notes: vec![format!("not derivable yet: {e}")],
            });
        }
    }
}

/// What gives d0 its joints on this bench, when none were read at the assistant pose.
fn no_joints_words(app: &App) -> String {
    let enter = key_name(&Action::Confirm);
    match app.bench_kind() {
        BenchKind::Galil | BenchKind::Simulated => {
            format!("{NO_JOINTS}: {enter} moves the stage to the assistant pose (home) and reads its joints there")
        }
        BenchKind::Manual | BenchKind::Watched => {
            format!("{NO_JOINTS}: this bench reads no joints (the simulated stage and a Galil controller do)")
        }
    }
}
