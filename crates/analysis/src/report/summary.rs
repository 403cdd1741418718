//! The report's summary card: the verdict, the stage in words, the action, the figures judged.

use super::doc::Doc;
use crate::session::Session;
use crate::session::replay::observations;
use crate::session::schema::ErrorSummary;

/// The verdict (analysis::verdict, the same judgement and wording as the workbench's) and
/// its sentence. The poses are numbered in capture order.
pub fn verdict(s: &Session) -> (Result<super::super::verdict::Verdict, super::super::verdict::NoVerdict>, String) {
    use super::super::verdict::{NumberedPose, VerdictInput, judge, outcome_wording};
    let l3 = s.stage.params(std::path::Path::new("")).map_or(28.0, |p| p.chains[0].l3);
    let (grid, validation) = observations(s).map(|o| (o.grid, o.validation)).unwrap_or_default();
    let (grid, validation) = (NumberedPose::numbered(&grid), NumberedPose::numbered(&validation));
    let input = VerdictInput {
        results: &s.results,
        tracker_sigma_um: s.tracker_sigma_um,
        l3_mm: l3,
        grid: &grid,
        validation: &validation,
        // The validation set: the plan interleaved (half a step off the grid, thinned by its
        // stride), commanded with the chosen parameters, as the workbench plans it.
        validation_planned: s
            .choices
            .plan
            .as_ref()
            .zip(s.results.chosen.as_ref())
            .map(|(c, p)| c.validation_plan().commands(&p.params()).accepted.len()),
    };
    let v = judge(&input);
    let text = outcome_wording(&v);
    (v, text)
}

/// The simulated stage's imperfections in words (the knobs of `sim::imperfection`).
pub fn stage_words(k: Option<&crate::model::nongeometric::Imperfections>) -> String {
    match k.filter(|k| !k.is_ideal()) {
        None => "ideal (no repeatability, reversal, encoder quantisation or drift)".into(),
        Some(k) => format!(
            "repeatability {} um per joint (1 sigma), reversal {} um, encoder {}, drift {} um/h, {} s per move",
            k.repeatability_um,
            k.reversal_um,
            if k.counts_per_mm > 0.0 { format!("{} counts/mm", k.counts_per_mm) } else { "exact".into() },
            k.drift_um_per_h,
            k.seconds_per_move
        ),
    }
}

/// What to do next: the verdict's action (the workbench's words) and how to do it.
pub(super) fn action(outcome: &Result<super::super::verdict::Verdict, super::super::verdict::NoVerdict>) -> String {
    use super::super::verdict::{Action, action_words};
    let Ok(v) = outcome else {
        return "Complete the missing step named above, then build the report again.".into();
    };
    let how = match &v.action {
        Action::Accept => {
            "use the calibrated parameters: export them (prrcal replay SESSION --export PARAMS.csv, or the TUI's \
             step 8) and command the stage with them."
        }
        Action::RemeasurePoses(_) => {
            "measure those poses again (or withdraw them if the tracker lost the target), then identify and \
             validate again."
        }
        Action::AddOrientationLayers => {
            "extend the plan (more orientations, a larger radius: prrcal advise), measure it and identify again."
        }
        Action::CheckAssistPoints(_) => {
            "measure those points again (label, unit, the point the tracker saw), then identify again."
        }
        Action::Validate => {
            "measure the validation set with the calibrated parameters (the TUI's step 7, or prrcal simulate \
             --validate-with on the simulated stage) before using them."
        }
        Action::TestBothSides => {
            "run the ISO 9283 test (the TUI's step 7, i; prrcal simulate --iso9283 5x30): its cycles approach from \
             both sides and show the reversal and the drift the one-sided validation cannot."
        }
        Action::MeasureTheRest(..) => "measure the rest of the set, then build the report again.",
        Action::ApproachFromBelow => {
            "command every target approached from below (a pre-position below it, as the grid and validation \
             were), or model the reversal; the calibration holds from that side."
        }
        Action::CalibrateWhenWarm => {
            "let the stage reach its working temperature, calibrate again and validate soon after; the parameters \
             go stale as it drifts."
        }
    };
    format!("{}: {how}", action_words(&v.action))
}

/// `RMS (max)` of a position and an orientation, as the card shows them.
pub(super) fn pos_orient(rms_um: f64, max_um: Option<f64>, rms_as: f64, max_as: Option<f64>) -> [String; 2] {
    let m = |v: Option<f64>, u: &str| v.map_or(String::new(), |v| format!(" (max {v:.1} {u})"));
    [format!("{rms_um:.1} um{}", m(max_um, "um")), format!("{rms_as:.1} arcsec{}", m(max_as, "arcsec"))]
}

/// The verdict first: position (um) and orientation (arcsec) of the measured after, the
/// model residuals named as such, the uncalibrated stage, the noise floor, and the action.
pub(super) fn summary_card(
    d: &mut Doc,
    s: &Session,
    outcome: &Result<super::super::verdict::Verdict, super::super::verdict::NoVerdict>,
    verdict_line: &str,
) {
    let l3 = s.stage.params(std::path::Path::new("")).map_or(28.0, |p| p.chains[0].l3);
    let super::super::verdict::Floor { rms_um: floor_um, rms_arcsec: floor_arcsec } =
        super::super::verdict::noise_floor(s.tracker_sigma_um, l3);
    let stats =
        |e: &ErrorSummary| pos_orient(e.rms_dp_um, Some(e.max_dp_um), e.rms_dtheta_arcsec, Some(e.max_dtheta_arcsec));
    let mut rows: Vec<Vec<String>> = Vec::new();
    let mut row = |what: String, v: [String; 2]| rows.push(vec![what, v[0].clone(), v[1].clone()]);
    match &s.results.validation {
        Some(v) => {
            match &v.measured_after {
                Some(a) => row(
                    format!(
                        "measured after: {} validation poses commanded with the calibrated parameters, measured - target",
                        a.moves
                    ),
                    stats(a),
                ),
                None => row(
                    format!(
                        "measured after: none (the {} validation poses were commanded with the {} parameters)",
                        v.moves, v.commanded_with
                    ),
                    ["-".into(), "-".into()],
                ),
            }
            row(
                format!("before: the uncalibrated stage at those {} poses, measured - FK(nominal, q)", v.before.moves),
                stats(&v.before),
            );
            row(
                "model residual at the validation poses, measured - FK(calibrated, q) (a cross-check, not accuracy)"
                    .into(),
                stats(&v.model_residual),
            );
        }
        None => row("measured after: no validation poses yet".into(), ["-".into(), "-".into()]),
    }
    if let Some(iso) = &s.results.iso9283 {
        let o = &iso.overall;
        row(
            format!(
                "ISO 9283 {} ({} parameters): AP, the worst pose's mean of its readings minus the command, +- its tracker share",
                iso.plan, iso.commanded_with
            ),
            [
                format!("{:.1} +- {:.1} um", o.ap_um, o.ap_tracker_um),
                format!("{:.1} +- {:.1} arcsec", o.ap_arcsec.abs(), o.ap_tracker_arcsec),
            ],
        );
        row(
            "ISO 9283 RP as read, tracker included (in brackets the stage's own, the tracker's share taken out; \
             '<' a 95 % bound where the tracker hides it)"
                .into(),
            [
                format!("{:.1} um (stage {} um)", o.rp_um, o.stage_rp_text()),
                format!("{:.1} arcsec (stage {} arcsec)", o.rp_arcsec, o.stage_rp_arcsec_text()),
            ],
        );
    }
    if let Some(id) = &s.results.identification {
        row(
            format!("model residual on the grid ({} poses), measured - FK(calibrated, q)", id.poses),
            stats(&id.residuals_after),
        );
    }
    row(
        format!("tracker noise floor of one measured pose ({} um per coordinate)", s.tracker_sigma_um),
        pos_orient(floor_um, None, floor_arcsec, None),
    );
    let lines = vec![format!("Verdict: {verdict_line}"), format!("Action: {}", action(outcome))];
    d.card("Summary", &["RMS per pose (max)", "position, dp", "orientation, dθ"], &rows, &lines);
}

/// A stage figure with its tracker share: `1.5 +- 2.6`.
pub(super) fn with_u(v: f64, u: f64) -> String {
    format!("{v:.1} +- {u:.1}")
}
