//! The verdict on an ISO 9283 test: each effect on the stage in use, sized and resolved or not.

use super::terms::{Accuracy, Action, Evidence, Floor, Limit, Verdict};
use crate::identify::AccuracyFigure;
use crate::iso9283::{Iso9283Summary, IsoRow};

/// A pose's AP is beyond what the calibration's prediction and the noise of its mean allow by
/// this factor (3: a 2-D mean beyond 3 x its radial RMS has probability exp(-9)).
pub const ISO_AP_FACTOR: f64 = 3.0;

/// One effect on the calibrated stage in use, as an ISO 9283 test shows it: its size in
/// position (um) and orientation (arcsec), whether the test resolves it, and its words.
pub(super) struct Effect {
    pub(super) limit: Limit,
    pub(super) um: f64,
    pub(super) arcsec: f64,
    pub(super) resolved: bool,
    pub(super) words: String,
}

impl Effect {
    /// Its size in units of one reading's tracker floor, the larger of position and orientation.
    pub(super) fn size(&self, t: &Floor) -> f64 {
        (self.um / t.rms_um).max(self.arcsec / t.rms_arcsec)
    }
}

/// What the test shows of each effect. Repeatability: the stage's RP where resolved, else the
/// repeatability the session states (its prediction's share, as an RP) below the tracker's
/// resolution; reversal and drift: half of each (the spread about their middle), where
/// resolved. The calibration: its predicted after.
pub(super) fn iso_effects(iso: &Iso9283Summary, pred: Floor, stated: Option<Floor>) -> Vec<Effect> {
    use crate::iso9283::rp_of_isotropic;
    let o = &iso.overall;
    let n = o.readings / iso.poses.len().max(1);
    let mut out = vec![Effect {
        limit: Limit::Calibration,
        um: pred.rms_um,
        arcsec: pred.rms_arcsec,
        resolved: true,
        words: format!("the calibration (predicted after {:.1} um, {:.1} arcsec)", pred.rms_um, pred.rms_arcsec),
    }];
    let measured_rp = o.rp_stage_resolved || o.rp_stage_arcsec_resolved;
    if measured_rp {
        let um = if o.rp_stage_resolved { o.rp_stage_um } else { 0.0 };
        let arcsec = if o.rp_stage_arcsec_resolved { o.rp_stage_arcsec } else { 0.0 };
        out.push(Effect {
            limit: Limit::Repeatability,
            um,
            arcsec,
            resolved: true,
            words: format!(
                "repeatability (the stage's RP {} um, {} arcsec)",
                o.stage_rp_text(),
                o.stage_rp_arcsec_text()
            ),
        });
    } else if let Some(st) = stated.filter(|s| s.rms_um > 0.0 || s.rms_arcsec > 0.0) {
        // RMS |dp| of an isotropic scatter is sqrt(2) sigma; its RP rp_of_isotropic(sigma).
        let um = rp_of_isotropic(st.rms_um / std::f64::consts::SQRT_2);
        let arcsec = 3.0 * st.rms_arcsec;
        out.push(Effect {
            limit: Limit::Repeatability,
            um,
            arcsec,
            resolved: false,
            words: format!(
                "repeatability (as the session states it, RP about {um:.1} um, {arcsec:.0} arcsec; the stage's RP \
                 measured {} um, {} arcsec: below what the tracker resolves in {n} readings a pose)",
                o.stage_rp_text(),
                o.stage_rp_arcsec_text()
            ),
        });
    }
    let (rev_um, rev_as) = (o.reversal_resolved_um(), o.reversal_resolved_arcsec());
    if rev_um || rev_as {
        let (u, a) = (o.reversal_um.unwrap_or(0.0), o.reversal_arcsec.unwrap_or(0.0).abs());
        out.push(Effect {
            limit: Limit::Reversal,
            um: if rev_um { 0.5 * u } else { 0.0 },
            arcsec: if rev_as { 0.5 * a } else { 0.0 },
            resolved: true,
            words: format!(
                "reversal (the two sides of approach differ by {u:.1} +- {:.1} um, {a:.0} +- {:.0} arcsec)",
                o.reversal_se_um.unwrap_or(0.0),
                o.reversal_se_arcsec.unwrap_or(0.0)
            ),
        });
    }
    if o.drift_resolved() {
        let (u, a) = (o.drift_um.unwrap_or(0.0), o.drift_arcsec.unwrap_or(0.0).abs());
        out.push(Effect {
            limit: Limit::Drift,
            um: 0.5 * u,
            arcsec: 0.5 * a,
            resolved: true,
            words: format!(
                "drift (the stage moved {u:.1} +- {:.1} um, {a:.0} +- {:.0} arcsec over the test's {n} cycles)",
                o.drift_se_um.unwrap_or(0.0),
                o.drift_se_arcsec.unwrap_or(0.0)
            ),
        });
    }
    out
}

/// The judged figure of an ISO 9283 test: the poses' AP, its RMS over the poses and the largest.
fn iso_accuracy(iso: &Iso9283Summary) -> Accuracy {
    let o = &iso.overall;
    let n = iso.poses.len();
    let rms =
        |f: &dyn Fn(&IsoRow) -> f64| (iso.poses.iter().map(|r| f(r).powi(2)).sum::<f64>() / n.max(1) as f64).sqrt();
    Accuracy {
        evidence: Evidence::Iso9283,
        region: format!("the {n} ISO 9283 poses ({} readings each)", iso.poses[0].readings),
        poses: n,
        figure: AccuracyFigure {
            rms_um: rms(&|r| r.ap_um),
            max_um: o.ap_um,
            rms_arcsec: rms(&|r| r.ap_arcsec),
            max_arcsec: o.ap_arcsec.abs(),
        },
        calibration_alone: None,
    }
}

/// A pose's AP is within what the calibration's prediction `pred` and the scatter of its mean
/// allow ([`ISO_AP_FACTOR`] x), with half its reversal on top when `half_rev`.
fn within(r: &IsoRow, pred: Floor, half_rev: bool) -> bool {
    let (hu, ha) = if half_rev {
        (0.5 * r.reversal_um.unwrap_or(0.0), 0.5 * r.reversal_arcsec.unwrap_or(0.0).abs())
    } else {
        (0.0, 0.0)
    };
    let allow = ISO_AP_FACTOR * r.ap_se_um.max(r.ap_tracker_um).hypot(pred.rms_um) + hu;
    let allow_t = ISO_AP_FACTOR * r.ap_se_arcsec.max(r.ap_tracker_arcsec).hypot(pred.rms_arcsec) + ha;
    r.ap_um <= allow && r.ap_arcsec.abs() <= allow_t
}

/// What the pieces of an ISO 9283 verdict share: the test, the calibration's prediction, one
/// reading's tracker floor, the effects the test shows and the largest of them, in words.
struct IsoCase<'a> {
    iso: &'a Iso9283Summary,
    pred: Floor,
    tracker: Floor,
    effects: &'a [Effect],
    top: &'a Effect,
    /// "Limit: (the largest effect)."
    limit_words: String,
    /// " Also: (the other effects resolved)." or nothing.
    also: String,
    /// The stage's repeatability as the test reads it.
    rp: String,
    /// The poses whose AP is beyond what the prediction allows, named.
    off: Vec<String>,
}

impl<'a> IsoCase<'a> {
    fn new(iso: &'a Iso9283Summary, pred: Floor, tracker: Floor, effects: &'a [Effect]) -> IsoCase<'a> {
        let o = &iso.overall;
        let top = effects.iter().max_by(|a, b| a.size(&tracker).total_cmp(&b.size(&tracker))).expect("the calibration");
        let others: Vec<&str> = effects
            .iter()
            .filter(|e| e.limit != top.limit && e.limit != Limit::Calibration && e.resolved)
            .map(|e| e.words.as_str())
            .collect();
        let name = |r: &IsoRow| format!("{} (x {:.2}, y {:.2} mm)", r.label, r.target_x_mm, r.target_y_mm);
        IsoCase {
            iso,
            pred,
            tracker,
            effects,
            top,
            limit_words: format!("Limit: {}.", top.words),
            also: if others.is_empty() { String::new() } else { format!(" Also: {}.", others.join("; ")) },
            rp: format!("repeatability RP {} um, {} arcsec", o.stage_rp_text(), o.stage_rp_arcsec_text()),
            off: iso.poses.iter().filter(|r| !within(r, pred, false)).map(name).collect(),
        }
    }

    /// A test measured in part, or from one side only: not judged yet, what to do instead.
    fn not_yet(&self) -> Option<(Action, String)> {
        let (o, limit_words) = (&self.iso.overall, &self.limit_words);
        let planned = crate::measure::iso9283::IsoPlan::parse(self.iso.plan.split_whitespace().next().unwrap_or(""))
            .ok()
            .map(|p| p.poses * p.cycles);
        if let Some(planned) = planned.filter(|&p| o.readings < p) {
            Some((
                Action::MeasureTheRest("the ISO 9283 test".into(), o.readings, planned),
                format!(
                    "Measured on {} of the test's {planned} stops only: AP {:.1} um, {:.1} arcsec so far; measure the \
                     rest (i) before judging. {limit_words}",
                    o.readings,
                    o.ap_um,
                    o.ap_arcsec.abs()
                ),
            ))
        } else if o.reversal_um.is_none() {
            Some((
                Action::TestBothSides,
                format!(
                    "Every reading approached from one side: the reversal is unknown; run the test from both sides. \
                     {limit_words}"
                ),
            ))
        } else {
            None
        }
    }

    /// Every pose within, and what limits is neither the drift nor a reversal beyond a reading's floor.
    fn accepts(&self) -> bool {
        let limit = self.top.limit;
        self.off.is_empty()
            && limit != Limit::Drift
            && !(limit == Limit::Reversal && self.top.size(&self.tracker) > 1.0)
    }

    /// The accepted test in words: what limits it and how far the test sees.
    fn accepted(&self) -> (Action, String) {
        let (iso, o) = (self.iso, &self.iso.overall);
        let how = match self.top.limit {
            Limit::Repeatability if self.top.resolved => {
                "calibration cannot do better than the repeatability".to_string()
            }
            Limit::Reversal => "approached from above the stage is off by the reversal: approach from below, as \
                                 calibrated, where it matters"
                .to_string(),
            _ => format!(
                "the stage's repeatability is below what the tracker resolves in {} readings a pose; AP is known to \
                 +-{:.1} um, {} see further",
                iso.poses[0].readings,
                o.ap_tracker_um,
                if iso.poses[0].readings < crate::measure::iso9283::FULL_REPORT_CYCLES {
                    "the standard's 30 cycles (c) or more readings a stop"
                } else {
                    "more readings a stop (--iso9283 5x30x4)"
                }
            ),
        };
        (
            Action::Accept,
            format!(
                "The calibrated stage is within AP {:.1} um, {:.1} arcsec of its targets at the {} poses, {}; \
                 {how}. {}{}",
                o.ap_um,
                o.ap_arcsec.abs(),
                iso.poses.len(),
                self.rp,
                self.limit_words,
                self.also
            ),
        )
    }

    /// AP beyond the prediction at some pose: what explains it (the drift, the reversal, the
    /// model, the assistant points, else the plan) and the limit it names.
    fn beyond(
        &self,
        model_over: bool,
        suspects: &[String],
        layers: usize,
        model_limited: impl Fn() -> (Action, String),
    ) -> (Action, String, Limit) {
        let (pred, effects, top, limit) = (self.pred, self.effects, self.top, self.top.limit);
        let poses = if self.off.is_empty() { "the test poses".to_string() } else { self.off.join(", ") };
        let beyond = format!(
            "AP at {poses} is beyond what the calibration's prediction ({:.1} um, {:.1} arcsec) and the scatter of \
             the mean allow ({ISO_AP_FACTOR} x); their spread is the stage's {} and the tracker's, so measuring \
             them again changes nothing",
            pred.rms_um, pred.rms_arcsec, self.rp
        );
        let explained_by_reversal = self.iso.poses.iter().all(|r| within(r, pred, true));
        let drift_seen = effects.iter().any(|e| e.limit == Limit::Drift);
        let reversal_seen = effects.iter().any(|e| e.limit == Limit::Reversal);
        let also_of = |l: Limit| {
            let others: Vec<&str> = effects.iter().filter(|e| e.limit == l).map(|e| e.words.as_str()).collect();
            if others.is_empty() { String::new() } else { format!(" Also: {}.", others.join("; ")) }
        };
        if limit == Limit::Drift || (drift_seen && !explained_by_reversal) {
            let d = effects.iter().find(|e| e.limit == Limit::Drift).expect("a drift");
            let why = format!(
                "{beyond}: the stage drifts. Limit: {}. Let it warm up, calibrate again and validate soon after.{}",
                d.words,
                also_of(Limit::Reversal)
            );
            (Action::CalibrateWhenWarm, why, Limit::Drift)
        } else if limit == Limit::Reversal || (reversal_seen && explained_by_reversal) {
            let r = effects.iter().find(|e| e.limit == Limit::Reversal).expect("a reversal");
            let also = if limit == Limit::Reversal { self.also.clone() } else { format!(" Also: {}.", top.words) };
            let how = if explained_by_reversal {
                "half the reversal explains it"
            } else {
                "the reversal is the largest effect"
            };
            let why = format!(
                "{beyond}: {how}. Limit: {}. The calibration holds approached from below (as the grid was): \
                 approach every target from below.{also}",
                r.words
            );
            (Action::ApproachFromBelow, why, Limit::Reversal)
        } else if model_over {
            let (a, why) = model_limited();
            (a, format!("{beyond}. {why} {}", self.limit_words), limit)
        } else if !suspects.is_empty() {
            let why =
                format!("{beyond}; the identification disagrees with the assistant measurement (or its points warn).");
            (Action::CheckAssistPoints(suspects.to_vec()), why, limit)
        } else {
            let why = format!(
                "{beyond}: limited by the plan with {layers} orientation layer(s); add orientations or a larger \
                 radius (prrcal advise).{}",
                self.also
            );
            (Action::AddOrientationLayers, why, limit)
        }
    }
}

/// The verdict on an ISO 9283 test: accept when every pose's AP is within what the
/// calibration predicts and its mean's scatter allow, naming the limit that holds (the
/// largest of the calibration, the repeatability, the reversal and the drift the test shows);
/// else name the poses and what limits the stage or the calibration. Never "re-measure": the
/// spread of a pose's readings is the stage's repeatability and the tracker's. A test measured
/// in part, or from one side, is not accepted.
#[allow(clippy::too_many_arguments)]
pub(super) fn judge_iso(
    iso: &Iso9283Summary,
    predicted: Option<Floor>,
    stated: Option<Floor>,
    tracker: Floor,
    model_over: bool,
    suspects: &[String],
    layers: usize,
    model_limited: impl Fn() -> (Action, String),
) -> Verdict {
    let pred = predicted.unwrap_or(Floor { rms_um: 0.0, rms_arcsec: 0.0 });
    let effects = iso_effects(iso, pred, stated);
    let case = IsoCase::new(iso, pred, tracker, &effects);
    let (action, why, limit) = if let Some((action, why)) = case.not_yet() {
        (action, why, case.top.limit)
    } else if case.accepts() {
        let (action, why) = case.accepted();
        (action, why, case.top.limit)
    } else {
        case.beyond(model_over, suspects, layers, model_limited)
    };
    let limit = match action {
        Action::AddOrientationLayers | Action::CheckAssistPoints(_) | Action::RemeasurePoses(_) => None,
        _ => Some(limit),
    };
    Verdict {
        accuracy: iso_accuracy(iso),
        tracker_floor: tracker,
        plan_floor: None,
        action,
        why,
        iso: Some(iso.clone()),
        limit,
    }
}
