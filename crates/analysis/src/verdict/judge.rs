//! The judgement: the figure judged, weighed against the floors, into an action.

use super::iso::judge_iso;
use super::suspects::{assist_suspects, far_off, few, grid_residuals, orientation_layers, platform_points};
use super::terms::{
    Accuracy, Action, Evidence, FLOOR_FACTOR, Floor, NoVerdict, OUTLIER_DP, OUTLIER_DTHETA, Verdict, VerdictInput,
    noise_floor, pose_name,
};

/// What every branch of the verdict weighs: the floors, the fit and its words, the suspects.
pub(super) struct Weighed {
    pub(super) tracker: Floor,
    pub(super) layers: usize,
    pub(super) grid_res: Vec<(String, [f64; 3])>,
    pub(super) fit_rms_um: f64,
    pub(super) fit_rms_arcsec: f64,
    /// The model cannot explain its own grid: its residual is above the tracker floor.
    pub(super) model_over: bool,
    pub(super) fit_words: String,
    pub(super) suspects: Vec<String>,
    pub(super) ident_words: String,
}

impl Weighed {
    /// The model cannot explain its own grid: a few bad grid poses, or the template.
    pub(super) fn model_limited(&self, why_prefix: String) -> (Action, String) {
        let bad = far_off(&self.grid_res, &self.tracker);
        let action = if !bad.is_empty() && bad.len() <= few(self.grid_res.len()) {
            Action::RemeasurePoses(bad)
        } else if !self.suspects.is_empty() {
            Action::CheckAssistPoints(self.suspects.clone())
        } else {
            Action::CheckAssistPoints(platform_points())
        };
        let how = match &action {
            Action::RemeasurePoses(_) => "a few grid poses are far off: measure them again (redo)",
            _ => "look for bad captures or unmodelled effects; the platform template comes from these points",
        };
        (
            action,
            format!(
                "{why_prefix}Limited by the model: {}, more than {FLOOR_FACTOR} x the tracker floor; {how}.",
                self.fit_words
            ),
        )
    }
}

/// The verdict on a session's results.
pub fn judge(input: &VerdictInput) -> Result<Verdict, NoVerdict> {
    let r = input.results;
    let Some(id) = &r.identification else { return Err(NoVerdict("no identification yet".into())) };
    let tracker = noise_floor(input.tracker_sigma_um, input.l3_mm);
    let fit = &id.residuals_after;
    let w = Weighed {
        tracker,
        layers: orientation_layers(input.grid),
        grid_res: grid_residuals(&id.params.params(), input.grid),
        fit_rms_um: fit.rms_dp_um,
        fit_rms_arcsec: fit.rms_dtheta_arcsec,
        model_over: fit.rms_dp_um > FLOOR_FACTOR * tracker.rms_um
            || fit.rms_dtheta_arcsec > FLOOR_FACTOR * tracker.rms_arcsec,
        fit_words: format!(
            "the grid model residual (measured - FK(calibrated, q)) is RMS {:.1} um, {:.1} arcsec on {} poses (chi2/dof {:.2})",
            fit.rms_dp_um, fit.rms_dtheta_arcsec, id.poses, id.chi2_per_dof
        ),
        suspects: assist_suspects(r),
        ident_words: r.identifiability.as_ref().map_or(String::new(), |i| {
            format!(" Identifiability: rank {} of {}, condition {:.3e}.", i.rank, i.unknowns, i.condition)
        }),
    };
    let (accuracy, plan_floor) = judged_accuracy(input, tracker)?;
    if let Some(iso) = r.iso9283.as_ref().filter(|i| i.commanded_with == "calibrated" && !i.poses.is_empty()) {
        let first = id.predicted.first();
        let predicted = first.map(|p| Floor { rms_um: p.rms_dp_um, rms_arcsec: p.rms_dtheta_arcsec });
        let stated = first.and_then(|p| {
            Some(Floor { rms_um: p.repeatability_dp_um?, rms_arcsec: p.repeatability_dtheta_arcsec.unwrap_or(0.0) })
        });
        let v = judge_iso(iso, predicted, stated, tracker, w.model_over, &w.suspects, w.layers, || {
            w.model_limited(String::new())
        });
        return Ok(v);
    }
    let (action, why) = match accuracy.evidence {
        Evidence::ModelResidual => {
            let v = r.validation.as_ref().expect("a model residual comes from a validation");
            (
                Action::RemeasurePoses(vec![format!("the validation set ({} moves)", v.moves)]),
                format!(
                    "No verdict on accuracy from a model residual: the {} validation moves were commanded with the {} \
                     parameters, so there is no measured after; measure them again with the calibrated parameters.",
                    v.moves, v.commanded_with
                ),
            )
        }
        Evidence::PredictedAfter => on_predicted_after(&w, &accuracy),
        // An ISO 9283 test was judged above; the arm keeps the match whole.
        Evidence::MeasuredAfter | Evidence::Iso9283 => {
            let (action, why) = on_measured_after(&w, input, &accuracy, plan_floor);
            one_sided(action, why, input)
        }
    };
    Ok(Verdict { accuracy, tracker_floor: tracker, plan_floor, action, why, iso: None, limit: None })
}

/// The figure judged (measured after or model residual of the validation set; else the
/// identification's predicted after) and the plan's floor.
pub(super) fn judged_accuracy(input: &VerdictInput, tracker: Floor) -> Result<(Accuracy, Option<Floor>), NoVerdict> {
    let r = input.results;
    let Some(id) = &r.identification else { return Err(NoVerdict("no identification yet".into())) };
    if let Some(v) = &r.validation {
        let (evidence, s) = match &v.measured_after {
            Some(a) => (Evidence::MeasuredAfter, a),
            None => (Evidence::ModelResidual, &v.model_residual),
        };
        let plan =
            v.predicted_dp_rms_um.zip(v.predicted_dtheta_rms_arcsec).map(|(u, a)| Floor { rms_um: u, rms_arcsec: a });
        let acc = Accuracy {
            evidence,
            region: "the validation set".into(),
            poses: v.moves,
            figure: s.figure(),
            calibration_alone: None,
        };
        return Ok((acc, plan));
    }
    let Some(p) = id.predicted.first() else {
        return Err(NoVerdict(format!(
            "the {} identification gives no covariance to predict from; measure the validation set (step 7)",
            id.method
        )));
    };
    // A single move of the calibrated stage adds the stage's own scatter (its
    // repeatability) to the calibration's error.
    let (rep_um, rep_as) = (p.repeatability_dp_um.unwrap_or(0.0), p.repeatability_dtheta_arcsec.unwrap_or(0.0));
    let acc = Accuracy {
        evidence: Evidence::PredictedAfter,
        region: p.region.clone(),
        poses: p.poses,
        figure: p.figure().with_scatter(rep_um, rep_as),
        calibration_alone: (rep_um > 0.0 || rep_as > 0.0)
            .then_some(Floor { rms_um: p.rms_dp_um, rms_arcsec: p.rms_dtheta_arcsec }),
    };
    let f = acc.figure;
    let plan = Floor { rms_um: f.rms_um.hypot(tracker.rms_um), rms_arcsec: f.rms_arcsec.hypot(tracker.rms_arcsec) };
    Ok((acc, Some(plan)))
}

/// Before any validation: the identification's predicted after against the floors.
pub(super) fn on_predicted_after(w: &Weighed, accuracy: &Accuracy) -> (Action, String) {
    if w.model_over {
        return w.model_limited(String::new());
    }
    if !w.suspects.is_empty() {
        return (
            Action::CheckAssistPoints(w.suspects.clone()),
            format!(
                "The identification and the assistant measurement disagree (or the assistant points warn); \
                 {}.",
                w.fit_words
            ),
        );
    }
    // The prediction is of the true error: it should stay below what the tracker sees.
    let (pos_weak, theta_weak) =
        (accuracy.figure.rms_um > w.tracker.rms_um, accuracy.figure.rms_arcsec > w.tracker.rms_arcsec);
    if pos_weak || theta_weak {
        let what = match (pos_weak, theta_weak) {
            (true, true) => "position and orientation",
            (true, false) => "position",
            _ => "orientation",
        };
        return (
            Action::AddOrientationLayers,
            format!(
                "Limited by the plan: the predicted after in {what} is above the tracker floor with {} \
                 orientation layer(s); add orientations (or a larger radius: prrcal advise).{}",
                w.layers, w.ident_words
            ),
        );
    }
    (
        Action::Validate,
        "A prediction from the fit's uncertainty, below the tracker floor: measure the validation set to \
         confirm it."
            .to_string(),
    )
}

/// A measured after at the floor is of a set measured from one side, all of it or in part:
/// never "accept" on it. Measured in part, the verdict waits for the rest; measured whole, the
/// reversal and the drift are still unknown until the ISO 9283 test has approached from both sides.
pub(super) fn one_sided(action: Action, why: String, input: &VerdictInput) -> (Action, String) {
    if action != Action::Accept {
        return (action, why);
    }
    let measured = input.validation.len();
    if let Some(planned) = input.validation_planned.filter(|&p| measured < p) {
        return (
            Action::MeasureTheRest("the validation set".into(), measured, planned),
            format!(
                "{why} Measured on {measured} of the {planned} validation moves only: measure the rest before \
                 accepting."
            ),
        );
    }
    (
        Action::TestBothSides,
        format!(
            "{why} Measured from below only: the reversal (from above) and the drift are unknown until ISO 9283 \
             approaches from both sides."
        ),
    )
}

/// The validation set measured with the calibrated parameters: the measured after against
/// the floors, far-off poses first.
pub(super) fn on_measured_after(
    w: &Weighed,
    input: &VerdictInput,
    accuracy: &Accuracy,
    plan_floor: Option<Floor>,
) -> (Action, String) {
    let tracker = w.tracker;
    let floor = plan_floor.map_or(tracker, |p| Floor {
        rms_um: p.rms_um.max(tracker.rms_um),
        rms_arcsec: p.rms_arcsec.max(tracker.rms_arcsec),
    });
    let val_errors: Vec<(String, [f64; 3])> =
        input.validation.iter().map(|p| (pose_name("validation", p), p.obs.error())).collect();
    let bad = far_off(&val_errors, &floor);
    let pos_ok = accuracy.figure.rms_um <= FLOOR_FACTOR * floor.rms_um;
    let theta_ok = accuracy.figure.rms_arcsec <= FLOOR_FACTOR * floor.rms_arcsec;
    let times = format!(
        "{:.1}x the floor in position, {:.1}x in orientation",
        accuracy.figure.rms_um / floor.rms_um,
        accuracy.figure.rms_arcsec / floor.rms_arcsec
    );
    let layers = w.layers;
    if !bad.is_empty() && bad.len() <= few(val_errors.len()) {
        let n = bad.len();
        return (
            Action::RemeasurePoses(bad),
            format!(
                "{n} validation pose(s) far off (beyond {OUTLIER_DP} x the floor in |dp| or {OUTLIER_DTHETA} \
                 x in dtheta) while the rest is {}: measure them again (r: redo).",
                if pos_ok && theta_ok { "at the floor" } else { "not either" }
            ),
        );
    }
    if pos_ok && theta_ok {
        return (
            Action::Accept,
            format!(
                "At the tracker's noise floor in position and orientation: the measured after is within \
                 {FLOOR_FACTOR} x the floors (grid model residual RMS {:.1} um, {:.1} arcsec).",
                w.fit_rms_um, w.fit_rms_arcsec
            ),
        );
    }
    if w.model_over {
        return w.model_limited(format!("The measured after is {times}. "));
    }
    if !w.suspects.is_empty() {
        return (
            Action::CheckAssistPoints(w.suspects.clone()),
            format!(
                "The measured after is {times} while the fit explains its grid, and the identification \
                 disagrees with the assistant measurement (or its points warn)."
            ),
        );
    }
    if pos_ok && layers > 1 {
        // Orientation alone, with several layers: theta is measured through the platform template.
        return (
            Action::CheckAssistPoints(platform_points()),
            format!(
                "The measured after is {times}: orientation alone is off with {layers} orientation layers; \
                 the orientation is measured through the platform template (C1, C2, C3, P)."
            ),
        );
    }
    (
        Action::AddOrientationLayers,
        format!(
            "Limited by the plan: the fit explains the grid but the measured after is {times} with {layers} \
             orientation layer(s); add orientations (or a larger radius: prrcal advise).{}",
            w.ident_words
        ),
    )
}
