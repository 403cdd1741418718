use super::iso::judge_iso;
use super::suspects::platform_points;
use super::*;
use crate::identify::PoseSigma;
use crate::iso9283::Iso9283Summary;
use crate::measure::GridObservation;
use crate::model::{ParamKind, param_index};
use crate::model::{Params, Pose, inverse};
use crate::session::schema::{ErrorSummary, IdentificationSummary, PredictedSummary, ValidationSummary};
use crate::session::schema::{ParamTable, Results};

const TRACKER_UM: f64 = 10.0;

/// A deterministic spread in [-1, 1] (no RNG needed for a fixed test set).
fn wobble(k: usize, axis: usize) -> f64 {
    ((k * 3 + axis) as f64 * 1.618_034).sin()
}

/// Targets on a 5 x 5 grid (2.5 mm) at each orientation, joints by nominal IK, measured =
/// target + `err(k)` (dx mm, dy mm, dtheta rad).
fn poses(thetas: &[f64], err: &dyn Fn(usize) -> [f64; 3]) -> Vec<NumberedPose> {
    let p = Params::nominal();
    let mut out = Vec::new();
    for &t in thetas {
        for i in 0..5 {
            for j in 0..5 {
                let target = Pose::from_deg(-5.0 + 2.5 * i as f64, -5.0 + 2.5 * j as f64, t);
                let q = inverse(&p, &target).unwrap();
                let e = err(out.len());
                let measured = Pose { x: target.x + e[0], y: target.y + e[1], theta: target.theta + e[2] };
                out.push(GridObservation { target, q, measured });
            }
        }
    }
    NumberedPose::numbered(&out)
}

/// Noise of about `um` per axis and `arcsec` in theta.
fn noise(um: f64, arcsec: f64) -> impl Fn(usize) -> [f64; 3] {
    move |k| [wobble(k, 0) * um * 1e-3, wobble(k, 1) * um * 1e-3, (wobble(k, 2) * arcsec / 3600.0).to_radians()]
}

/// Statistics by the plain formulas (not the code under test).
fn stats(ps: &[NumberedPose]) -> ErrorSummary {
    let n = ps.len() as f64;
    let e: Vec<[f64; 3]> = ps.iter().map(|p| p.obs.error()).collect();
    let dp: Vec<f64> = e.iter().map(|e| (e[0] * e[0] + e[1] * e[1]).sqrt() * 1e3).collect();
    let th: Vec<f64> = e.iter().map(|e| e[2] * 180.0 / std::f64::consts::PI * 3600.0).collect();
    let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / n).sqrt();
    ErrorSummary {
        moves: ps.len(),
        mean_dx_um: 0.0,
        mean_dy_um: 0.0,
        rms_dx_um: rms(&e.iter().map(|e| e[0] * 1e3).collect::<Vec<_>>()),
        rms_dy_um: rms(&e.iter().map(|e| e[1] * 1e3).collect::<Vec<_>>()),
        rms_dp_um: rms(&dp),
        max_dp_um: dp.iter().cloned().fold(0.0, f64::max),
        rms_dtheta_arcsec: rms(&th),
        max_dtheta_arcsec: th.iter().map(|t| t.abs()).fold(0.0, f64::max),
    }
}

/// Results of an identification (the nominal stage, so the grid's model residual is its
/// measured - target) with a prediction over r10, and optionally a validation.
fn results(grid: &[NumberedPose], validation: Option<(&[NumberedPose], &str)>) -> Results {
    let sigma = crate::model::ParamVector::repeat(1e-4);
    let fit = stats(grid);
    let mut r = Results {
        identification: Some(IdentificationSummary {
            method: crate::identify::Method::Fused,
            poses: grid.len(),
            skipped: vec![],
            params: ParamTable::new(&Params::nominal(), &sigma),
            held: vec![],
            residuals_before: fit,
            residuals_after: fit,
            chi2_per_dof: 1.0,
            platform_axis_arcsec: None,
            platform_axis_sigma_arcsec: None,
            predicted: vec![PredictedSummary {
                region: "r10".into(),
                poses: 100,
                rms_dp_um: 1.0,
                max_dp_um: 2.5,
                rms_dtheta_arcsec: 5.0,
                max_dtheta_arcsec: 12.0,
                repeatability_dp_um: None,
                repeatability_dtheta_arcsec: None,
            }],
            notes: vec![],
        }),
        ..Results::default()
    };
    if let Some((v, with)) = validation {
        let s = stats(v);
        r.validation = Some(ValidationSummary {
            moves: v.len(),
            commanded_with: with.into(),
            before: s,
            measured_after: (with == "calibrated").then_some(s),
            model_residual: s,
            predicted_dp_rms_um: Some(7.2),
            predicted_dtheta_rms_arcsec: Some(43.0),
            skipped: vec![],
        });
    }
    r
}

fn judged(r: &Results, grid: &[NumberedPose], validation: &[NumberedPose]) -> Result<Verdict, NoVerdict> {
    judge(&VerdictInput {
        results: r,
        tracker_sigma_um: TRACKER_UM,
        l3_mm: 28.0,
        grid,
        validation,
        validation_planned: None,
    })
}

// The floor of a 10 um tracker: |dp| sqrt(2) x 5 um = 7.07 um, so noise of 4 um per axis
// (RMS |dp| about 4 um) is well within it.
#[test]
fn noise_floor_of_a_pose_from_four_points() {
    // P, C1..C3 at 10 um fitted rigidly: 5 um per coordinate, |dp| sqrt(2) x 5 um;
    // dtheta 10 um / sqrt(3 x 28^2) = 42.5 arcsec (an independent formula).
    let Floor { rms_um: um, rms_arcsec: arcsec } = noise_floor(10.0, 28.0);
    assert!((um - 50f64.sqrt()).abs() < 1e-9, "{um}");
    assert!((arcsec - (0.01 / (3.0f64 * 784.0).sqrt()).to_degrees() * 3600.0).abs() < 1e-9, "{arcsec}");
}

#[test]
fn measured_after_within_the_floor_from_one_side_asks_for_both_sides_not_accept() {
    let grid = poses(&[60.0], &noise(4.0, 20.0));
    let val = poses(&[60.0], &noise(4.0, 20.0));
    let r = results(&grid, Some((&val, "calibrated")));
    let v = judged(&r, &grid, &val).unwrap();
    assert_eq!(v.action, Action::TestBothSides, "{}", wording(&v));
    assert_eq!(v.accuracy.evidence, Evidence::MeasuredAfter);
    let w = wording(&v);
    assert!(
        w.starts_with("run ISO 9283 from both sides (step 7, i): measured after over the validation set (25 poses)"),
        "{w}"
    );
    assert!(w.contains("tracker floor 7.1 um") && w.contains("plan floor 7.2 um"), "{w}");
    assert!(w.contains("the reversal (from above) and the drift are unknown"), "{w}");
    // 25 of 52 planned moves measured: the verdict waits for the rest and says so.
    let v = judge(&VerdictInput {
        results: &r,
        tracker_sigma_um: TRACKER_UM,
        l3_mm: 28.0,
        grid: &grid,
        validation: &val,
        validation_planned: Some(52),
    })
    .unwrap();
    assert_eq!(v.action, Action::MeasureTheRest("the validation set".into(), 25, 52), "{}", wording(&v));
    assert!(wording(&v).starts_with("measure the rest of the validation set (25 of 52 measured)"));
}

#[test]
fn one_pose_far_off_is_named_for_remeasuring() {
    let grid = poses(&[60.0], &noise(4.0, 20.0));
    let base = noise(4.0, 20.0);
    // Pose 8 of the validation set 60 um off in x: beyond 3 x 7.2 um.
    let val = poses(&[60.0], &|k| if k == 7 { [0.060, 0.0, 0.0] } else { base(k) });
    let r = results(&grid, Some((&val, "calibrated")));
    let v = judged(&r, &grid, &val).unwrap();
    let t = val[7].obs.target;
    let name = format!("validation #8 (x {:.2}, y {:.2} mm)", t.x, t.y);
    assert_eq!(v.action, Action::RemeasurePoses(vec![name.clone()]), "{}", wording(&v));
    assert!(wording(&v).starts_with(&format!("re-measure {name}")), "{}", wording(&v));
}

#[test]
fn orientation_off_with_one_layer_adds_layers_with_three_checks_the_template() {
    // Position at 4 um, orientation about 0.7 x 200 arcsec RMS: beyond 1.5 x 43 arcsec.
    let grid = poses(&[60.0], &noise(4.0, 20.0));
    let val = poses(&[60.0], &noise(4.0, 200.0));
    let r = results(&grid, Some((&val, "calibrated")));
    let v = judged(&r, &grid, &val).unwrap();
    assert_eq!(v.action, Action::AddOrientationLayers, "{}", wording(&v));
    assert!(v.accuracy.figure.rms_um <= FLOOR_FACTOR * 7.2, "position is fine: {}", v.accuracy.figure.rms_um);
    let grid3 = poses(&[57.0, 60.0, 63.0], &noise(4.0, 20.0));
    let r = results(&grid3, Some((&val, "calibrated")));
    let v = judged(&r, &grid3, &val).unwrap();
    assert_eq!(v.action, Action::CheckAssistPoints(platform_points()), "{}", wording(&v));
}

#[test]
fn a_grid_the_fit_cannot_explain_names_its_bad_pose() {
    let base = noise(4.0, 20.0);
    // Grid pose 3 is 80 um off: the fit residual is above 1.5 x the floor.
    let grid = poses(&[60.0], &|k| if k == 2 { [0.0, 0.080, 0.0] } else { base(k) });
    let r = results(&grid, None);
    let v = judged(&r, &grid, &[]).unwrap();
    assert_eq!(v.accuracy.evidence, Evidence::PredictedAfter);
    let t = grid[2].obs.target;
    assert_eq!(v.action, Action::RemeasurePoses(vec![format!("grid #3 (x {:.2}, y {:.2} mm)", t.x, t.y)]));
    assert!(v.why.contains("Limited by the model"), "{}", v.why);
}

#[test]
fn predicted_after_and_model_residual_are_named_as_such() {
    let grid = poses(&[60.0], &noise(4.0, 20.0));
    let r = results(&grid, None);
    let v = judged(&r, &grid, &[]).unwrap();
    let w = wording(&v);
    assert_eq!(v.action, Action::Validate, "{w}");
    assert!(w.starts_with("validate (step 7): predicted after"), "{w}");
    assert!(w.contains("predicted after over r10 (100 poses) RMS 1.0 um (max 2.5)"), "{w}");
    assert!(!w.contains("measured after"), "{w}");
    // Plan floor: the prediction and the tracker floor together.
    let p = v.plan_floor.unwrap();
    assert!((p.rms_um - (1.0f64 + 50.0).sqrt()).abs() < 1e-9, "{p:?}");
    // Validation moves commanded with the nominal parameters: a model residual, never an "after".
    let val = poses(&[60.0], &noise(4.0, 20.0));
    let r = results(&grid, Some((&val, "nominal")));
    let v = judged(&r, &grid, &val).unwrap();
    let w = wording(&v);
    assert_eq!(v.accuracy.evidence, Evidence::ModelResidual);
    assert!(w.contains("model residual over the validation set") && w.contains("no measured after"), "{w}");
    assert!(matches!(v.action, Action::RemeasurePoses(ref p) if p[0].starts_with("the validation set")));
    assert_eq!(judged(&Results::default(), &grid, &[]), Err(NoVerdict("no identification yet".into())));
}

#[test]
fn a_disagreeing_angle_names_its_assistant_points() {
    use crate::session::schema::AssistSummary;
    let grid = poses(&[60.0], &noise(4.0, 20.0));
    let val = poses(&[60.0], &noise(12.0, 20.0));
    let mut r = results(&grid, Some((&val, "calibrated")));
    // The assistant's alpha_2 0.05 deg off, both known to 1e-4 rad (0.0057 deg).
    let mut a = Params::nominal();
    a.chains[1].alpha += 0.05f64.to_radians();
    let sigma = crate::model::ParamVector::repeat(1e-4);
    r.assist = Some(AssistSummary { params: ParamTable::new(&a, &sigma), warnings: vec![] });
    let v = judged(&r, &grid, &val).unwrap();
    assert_eq!(v.action, Action::CheckAssistPoints(vec!["Y_L".into(), "Y_R".into()]), "{}", wording(&v));
    // A consistency warning names its labels (whole words: the `P` in `Pose` is not P).
    assert_eq!(labels_in("Pose: |B3 C3| is 95.4 mm, P far"), vec!["B3", "C3", "P"]);
    assert_eq!(assist_labels_of(param_index(0, ParamKind::Beta)), vec!["C1", "C2", "P"]);
}

/// An ISO test of 5 poses by `cycles` on a 10 um tracker: tracker noise (seeded), plus a
/// side offset of `rev_arcsec` (from above) and a drift of `drift_arcsec` over the test.
fn iso(cycles: usize, rev_arcsec: f64, drift_arcsec: f64) -> Iso9283Summary {
    use crate::iso9283::{IsoReading, summarize};
    use crate::measure::approach::Approach;
    let sigma = PoseSigma::tracker_um(TRACKER_UM, 28.0);
    let mut rng = crate::rng::seeded(3);
    let mut r = Vec::new();
    for c in 0..cycles {
        for p in 0..5 {
            let target = Pose::from_deg(p as f64, 0.0, 60.0);
            let a = Approach::of_cycle(c);
            let mut n = || crate::rng::normal(&mut rng);
            let rev = if a == Approach::FromAbove { rev_arcsec } else { 0.0 };
            let dt =
                sigma.theta_rad * n() + ((rev + drift_arcsec * c as f64 / (cycles - 1) as f64) / 3600.0).to_radians();
            let measured = Pose::new(target.x + sigma.xy_mm * n(), target.y + sigma.xy_mm * n(), target.theta + dt);
            let q = inverse(&Params::nominal(), &target).unwrap();
            r.push(IsoReading {
                pose: p,
                approach: a,
                obs: GridObservation { target, q, measured },
                tracker_readings: 1,
            });
        }
    }
    summarize(&format!("5x{cycles}"), "calibrated", &r, &sigma).unwrap()
}

fn iso_verdict(iso: &Iso9283Summary) -> Verdict {
    let pred = Some(Floor { rms_um: 1.1, rms_arcsec: 7.4 });
    judge_iso(iso, pred, None, noise_floor(TRACKER_UM, 28.0), false, &[], 1, || unreachable!())
}

#[test]
fn the_iso_verdict_names_the_limit_that_holds() {
    // Tracker noise only: accept, the calibration the limit, the repeatability unresolved.
    let v = iso_verdict(&iso(30, 0.0, 0.0));
    assert_eq!((v.action.clone(), v.limit), (Action::Accept, Some(Limit::Calibration)), "{}", wording(&v));
    assert!(v.why.contains("below what the tracker resolves") && !v.why.contains("< 0.0"), "{}", v.why);
    // A reversal of 150 arcsec (20 um on every joint): not accepted, the reversal named.
    let v = iso_verdict(&iso(30, 150.0, 0.0));
    assert_eq!((v.action.clone(), v.limit), (Action::ApproachFromBelow, Some(Limit::Reversal)), "{}", wording(&v));
    assert!(v.why.contains("Limit: reversal"), "{}", v.why);
    // A drift of 200 arcsec over the test: calibrate again when warm.
    let v = iso_verdict(&iso(30, 0.0, 200.0));
    assert_eq!((v.action.clone(), v.limit), (Action::CalibrateWhenWarm, Some(Limit::Drift)), "{}", wording(&v));
    // A test measured in part waits for the rest.
    let mut part = iso(10, 0.0, 0.0);
    part.plan = "5x30".into();
    let v = iso_verdict(&part);
    assert_eq!(v.action, Action::MeasureTheRest("the ISO 9283 test".into(), 50, 150), "{}", wording(&v));
}
