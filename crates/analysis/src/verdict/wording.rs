//! The verdict in words: the action, the verdict, the outcome, parameter names.

use super::terms::{Action, NoVerdict, Verdict};
use crate::model::param_label;

/// The action in a few words.
pub fn action_words(a: &Action) -> String {
    match a {
        Action::Accept => "accept".into(),
        Action::RemeasurePoses(p) => format!("re-measure {}", list(p, 4)),
        Action::AddOrientationLayers => "add orientation layers to the plan".into(),
        Action::CheckAssistPoints(p) => format!("check the assistant points {}", list(p, 13)),
        Action::Validate => "validate (step 7)".into(),
        Action::TestBothSides => "run ISO 9283 from both sides (step 7, i)".into(),
        Action::MeasureTheRest(what, m, p) => format!("measure the rest of {what} ({m} of {p} measured)"),
        Action::ApproachFromBelow => "approach every target from below (reversal)".into(),
        Action::CalibrateWhenWarm => "calibrate again once the stage is warm (drift)".into(),
    }
}

pub(super) fn list(items: &[String], at_most: usize) -> String {
    if items.len() <= at_most {
        items.join(", ")
    } else {
        format!("{} and {} more", items[..at_most].join(", "), items.len() - at_most)
    }
}

/// The verdict in words, the same on the workbench and in the report: the action, the
/// judged figure over its region beside both floors, and why.
pub fn wording(v: &Verdict) -> String {
    let a = &v.accuracy;
    if let Some(iso) = &v.iso {
        let o = &iso.overall;
        return format!(
            "{}: ISO 9283 {} ({} poses x {} readings): AP max {:.1} +- {:.1} um, {:.1} +- {:.1} arcsec (+- tracker \
             share); RP as read {:.1} um, {:.1} arcsec (one reading's tracker floor {:.1} um, {:.1} arcsec). {}",
            action_words(&v.action),
            iso.plan,
            a.poses,
            iso.poses[0].readings,
            o.ap_um,
            o.ap_tracker_um,
            o.ap_arcsec.abs(),
            o.ap_tracker_arcsec,
            o.rp_um,
            o.rp_arcsec,
            v.tracker_floor.rms_um,
            v.tracker_floor.rms_arcsec,
            v.why
        );
    }
    let plan =
        v.plan_floor.map_or(String::new(), |p| format!(", plan floor {:.1} um, {:.1} arcsec", p.rms_um, p.rms_arcsec));
    let alone = a.calibration_alone.map_or(String::new(), |c| {
        format!(
            " (one move: the calibration's RMS {:.2} um, {:.1} arcsec with the stage's repeatability added)",
            c.rms_um, c.rms_arcsec
        )
    });
    format!(
        "{}: {} over {} ({} poses) RMS {:.1} um (max {:.1}), {:.1} arcsec (max {:.1}){alone}; tracker floor {:.1} um, \
         {:.1} arcsec{plan}. {}",
        action_words(&v.action),
        a.evidence.name(),
        a.region,
        a.poses,
        a.figure.rms_um,
        a.figure.max_um,
        a.figure.rms_arcsec,
        a.figure.max_arcsec,
        v.tracker_floor.rms_um,
        v.tracker_floor.rms_arcsec,
        v.why
    )
}

/// The text for a judgement that may not exist yet (the report's and the screen's).
pub fn outcome_wording(o: &Result<Verdict, NoVerdict>) -> String {
    match o {
        Ok(v) => wording(v),
        Err(NoVerdict(why)) => format!("No verdict: {why}."),
    }
}

/// Names of the parameters behind a list of indices (for messages).
pub fn param_names(js: &[usize]) -> Vec<String> {
    js.iter().map(|&j| param_label(j)).collect()
}
