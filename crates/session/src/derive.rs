//! Every derived result of a session, recomputed from its raw captures: the assistant
//! parameters (measure), the averages of directly measured angles, the identification with
//! its identifiability (identify), the validation statistics and the chosen parameters.
//! What cannot be computed yet (no grid, too few poses, no assistant points for a method that
//! needs them) is `None`, with the reason in `Results::notes`.

use super::replay::{Observations, ReplayError, observations};
use super::schema::{
    AngleRoundStat, AssistSummary, Bench, ErrorSummary, IdentifiabilitySummary, IdentificationSummary, ParamTable,
    PredictedSummary, Results, Session, ValidationSummary,
};
use crate::identify::CommandedWith;
use crate::identify::{self, Identification, IdentifyError, IdentifyInput, Method, PoseSigma};
use crate::iso9283;
use crate::measure::TrackerPoint;
use crate::measure::assist::{AssistError, AssistInput, AssistOptions, AssistReport, assist};
use crate::measure::rounds::AngleRounds;
use crate::measure::tracker_csv::is_known_label;
use crate::model::home;
use crate::model::kinematics::Prepared;
use crate::model::nongeometric::{Imperfections, UseCase};
use crate::model::{ParamKind, ParamVector, Params, param_index};

/// A replay's outcome: the results to store or compare, and what they were computed from.
#[derive(Debug, Clone)]
pub struct Recomputed {
    pub results: Results,
    pub observations: Observations,
    pub method: Method,
    pub assist: Option<AssistReport>,
    pub identification: Option<Identification>,
    /// The parameters to export (identified, with the chosen assistant values).
    pub chosen: Option<Params>,
}

/// The tracker's share of a measured pose's uncertainty: its point precision over the
/// platform points P, C1..C3 (identify's `PoseSigma::tracker_um`).
pub fn tracker_sigma(s: &Session, nominal: &Params) -> PoseSigma {
    PoseSigma::tracker_um(s.tracker_sigma_um, nominal.chains[0].l3)
}

/// The simulated stage's imperfections the session states (`None`: another bench, or the
/// ideal stage).
pub fn stage_knobs(s: &Session) -> Option<Imperfections> {
    match &s.bench {
        Bench::Simulated { stage, .. } => stage.filter(|k| !k.is_ideal()),
        _ => None,
    }
}

/// The pose covariance of one move from the stage's repeatability (at home, nominal
/// parameters), when the session states one.
pub fn stage_scatter(s: &Session, nominal: &Params) -> Option<[[f64; 3]; 3]> {
    stage_knobs(s).and_then(|k| k.pose_covariance(nominal, &home()))
}

/// How long after its grid a calibration is judged in use, where the session states the
/// stage's drift (hours).
pub const IN_USE_AFTER_H: f64 = 1.0;

/// What the calibration predicts over r10 at theta0 for the stage in use, where the session
/// states the stage's knobs (a simulated stage): approached from above, [`IN_USE_AFTER_H`]
/// after the grid, with one move's scatter (`identify::in_use`). `None` without knobs or
/// without a covariance.
pub fn predicted_in_use(
    s: &Session,
    id: &Identification,
) -> Option<(Imperfections, UseCase, identify::PredictedError)> {
    let k = stage_knobs(s)?;
    let cov = id.covariance.as_ref()?;
    let case = UseCase { from_above: true, hours_after_grid: IN_USE_AFTER_H };
    let (joint_shift_mm, linkage_shift_mm) = case.shifts_mm(&k);
    let what = identify::InUse { joint_shift_mm, linkage_shift_mm, joint_sd_mm: k.joint_variance_mm2().sqrt() };
    let region = identify::Region::disc_at_theta0(10.0);
    Some((k, case, identify::predict_in_use(&id.params, cov, &region, &what)))
}

/// The measured pose's standard uncertainty the identification weighs by: the tracker's
/// ([`tracker_sigma`], as `prrcal calibrate --tracker-um` has it) and the stage's own
/// repeatability in quadrature (`calibrate --repeatability-um`), so that both give the same
/// identification.
pub fn pose_sigma(s: &Session, nominal: &Params) -> PoseSigma {
    let t = tracker_sigma(s, nominal);
    stage_scatter(s, nominal).map_or(t, |c| t.with_scatter(&c))
}

/// The air over the captures a tracker reported it for (emScon), in words: the temperature's
/// range, pressure and humidity; a change of more than 1 K is worth the operator's attention
/// (the stage's geometry and the tracker's distance meter both drift with it).
pub fn air_note(s: &Session) -> Option<String> {
    let stats: Vec<&crate::bench::emscon::PointStats> =
        s.captures.grid.iter().chain(&s.captures.validation).flat_map(|c| &c.point_stats).collect();
    let range = |f: &dyn Fn(&crate::bench::emscon::PointStats) -> f64| {
        stats
            .iter()
            .map(|p| f(p))
            .filter(|v| v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)))
    };
    let (t0, t1) = range(&|p| p.temperature_c);
    if !(t0.is_finite() && t1.is_finite()) {
        return None;
    }
    let (p0, p1) = range(&|p| p.pressure_mbar);
    let (h0, h1) = range(&|p| p.humidity_pct);
    let warn = if t1 - t0 > 1.0 {
        format!(
            "; it changed by {:.2} K during the captures, more than 1 K: the stage's geometry and the tracker's \
             distance meter drift with it (calibrate again at a steady temperature, or check it: prrcal check)",
            t1 - t0
        )
    } else {
        String::new()
    };
    Some(format!(
        "air at the tracker over {} points: {t0:.2} .. {t1:.2} C, {p0:.1} .. {p1:.1} mbar, {h0:.0} .. {h1:.0} %RH{warn}",
        stats.len()
    ))
}

/// The method: `method` if given, else the session's choice, else the default (fused).
pub fn chosen_method(s: &Session, method: Option<Method>) -> Result<Method, ReplayError> {
    Ok(method.or(s.choices.method).unwrap_or_default())
}

/// Parse `alpha_1`-style labels of `choices.assist_params` to parameter indices.
pub fn assist_param_indices(s: &Session) -> Result<Vec<usize>, ReplayError> {
    s.choices
        .assist_params
        .iter()
        .enumerate()
        .map(|(k, label)| {
            let bad = || ReplayError::Derive {
                what: format!(
                    "choices.assist_params[{k}]: `{label}`; expected a parameter label such as alpha_1 \
                     (alpha, d0, beta, l3, xa, ya, l2; chain 1 to 3)"
                ),
            };
            let (name, chain) = label.rsplit_once('_').ok_or_else(bad)?;
            let kind = ParamKind::from_name(name).ok_or_else(bad)?;
            match chain.parse::<usize>() {
                Ok(c @ 1..=3) => Ok(param_index(c - 1, kind)),
                _ => Err(bad()),
            }
        })
        .collect()
}

/// Averages of the directly measured angles, name by name in first-seen order.
fn angle_rounds(s: &Session) -> Vec<AngleRoundStat> {
    let mut names: Vec<&str> = Vec::new();
    for c in &s.captures.assist_angles {
        for (n, _) in &c.values_deg {
            if !names.contains(&n.as_str()) {
                names.push(n);
            }
        }
    }
    let mut caps: Vec<_> = s.captures.assist_angles.iter().collect();
    caps.sort_by_key(|c| (c.round, c.seq));
    names
        .into_iter()
        .map(|n| {
            let rounds: Vec<Vec<f64>> =
                caps.iter().flat_map(|c| c.values_deg.iter().filter(|(m, _)| m == n).map(|(_, v)| vec![*v])).collect();
            let count = rounds.len();
            let st = AngleRounds { names: vec![n.to_string()], rounds }.stats()[0];
            AngleRoundStat {
                name: n.to_string(),
                rounds: count,
                mean_deg: st.mean_deg,
                sd_deg: st.sd_deg,
                sem_deg: st.sem_deg,
            }
        })
        .collect()
}

/// What the derived results of `s` are computed from, as a digest: the stage, the tracker
/// precision, the live captures, the method (`method`, else the session's choice, else the
/// default) and the assistant choices. Equal digests: the same results. The workbench stores
/// its results only under the digest they were computed for (else marks them pending).
pub fn results_key(s: &Session, method: Option<Method>) -> u64 {
    let method = chosen_method(s, method).map(|m| m.name().to_string()).unwrap_or_else(|e| e.to_string());
    let text = format!(
        "{:?}|{:?}|{:?}|{}|{:?}",
        s.stage,
        s.tracker_sigma_um,
        s.all_captures(),
        method,
        s.choices.assist_params
    );
    // FNV-1a: the same in every process and build.
    text.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| (h ^ b as u64).wrapping_mul(0x0100_0000_01b3))
}

/// Recompute every derived result of `s` (with `method` instead of the session's choice
/// when given). Deterministic: the same session gives the same results, bit for bit.
pub fn recompute(s: &Session, method: Option<Method>) -> Result<Recomputed, ReplayError> {
    let obs = observations(s)?;
    let method = chosen_method(s, method)?;
    let take_assist = assist_param_indices(s)?;
    let mut results = Results { angle_rounds: angle_rounds(s), ..Results::default() };
    results.notes.extend(obs.skipped.iter().map(|w| format!("left out: {w}")));
    results.notes.extend(air_note(s));
    let assist_report = derive_assist(s, &obs, &mut results)?;
    let precision = pose_sigma(s, &obs.nominal);
    let identification = derive_identification(s, &obs, method, assist_report.as_ref(), &precision, &mut results)?;
    let mut chosen = None;
    if let Some(id) = &identification {
        let sigma = id
            .covariance
            .as_ref()
            .map(identify::marginal_sigma)
            .unwrap_or_else(|| ParamVector::from_element(f64::INFINITY));
        summarize_identification(s, &obs, id, method, &sigma, &mut results);
        let p = choose(id, sigma, &take_assist, assist_report.as_ref(), &mut results);
        chosen = Some(p);
        // The chosen parameters are what the validation moves are commanded with.
        let ids: Vec<Option<&str>> = s.captures.validation.iter().map(|c| c.commanded_with.as_deref()).collect();
        derive_validation(&obs, &p, id, &precision, &ids, &mut results);
        derive_iso9283(s, &obs, &p, &mut results);
    } else if obs.iso_plan.is_some() {
        results.notes.push("ISO 9283: no identification to judge the test's commands by".into());
    }
    Ok(Recomputed { results, observations: obs, method, assist: assist_report, identification, chosen })
}

/// The assistant derivation from the assistant points (`None`, with a note, when there are
/// none or the world frame is not complete yet).
fn derive_assist(s: &Session, obs: &Observations, results: &mut Results) -> Result<Option<AssistReport>, ReplayError> {
    if obs.assist_points.is_empty() {
        results.notes.push("assistant: no assistant points captured".into());
        return Ok(None);
    }
    let opt = AssistOptions { nominal: obs.nominal, tracker_sd_um: s.tracker_sigma_um, ..AssistOptions::default() };
    // Readings with labels prrcal does not know are kept in the session, not used.
    let (known, unknown): (Vec<TrackerPoint>, Vec<TrackerPoint>) =
        obs.assist_points.iter().cloned().partition(|p| is_known_label(&p.label));
    if !unknown.is_empty() {
        let mut labels: Vec<&str> = unknown.iter().map(|p| p.label.as_str()).collect();
        labels.dedup();
        results.notes.push(format!(
            "assistant: {} reading(s) with unknown labels not used: {}",
            unknown.len(),
            labels.join(", ")
        ));
    }
    let input = AssistInput::from_points(&known, obs.assist_joints.clone());
    match assist(&input, &opt) {
        Ok(r) => {
            results.assist = Some(AssistSummary {
                params: ParamTable::new(&r.assist.params, &r.assist.sigma),
                warnings: r.warnings.clone(),
            });
            Ok(Some(r))
        }
        // A session stopped between the W points (the TUI saves after each one): a note,
        // not a refusal; the assistant points wait for the rest of the world frame.
        Err(e @ (AssistError::PartialWorld { .. } | AssistError::NoWorldFrame { .. })) => {
            results.notes.push(format!("assistant points not used yet: {e}"));
            Ok(None)
        }
        Err(e) => Err(ReplayError::Derive { what: format!("assistant points: {e}") }),
    }
}

/// The identification from the grid moves (`None`, with a note, when there are none usable
/// or too few, or the method needs assistant points there are not).
fn derive_identification(
    s: &Session,
    obs: &Observations,
    method: Method,
    assist_report: Option<&AssistReport>,
    precision: &PoseSigma,
    results: &mut Results,
) -> Result<Option<Identification>, ReplayError> {
    if obs.grid.is_empty() && s.captures.grid.is_empty() {
        results.notes.push("identification: no grid moves captured".into());
        return Ok(None);
    }
    if obs.grid.is_empty() {
        // Captured, but none can be used: say why (the first move's reason; each is a
        // `left out` note), not that there are none.
        let why = obs.skipped.iter().find(|w| w.list == "grid").map_or("", |w| w.why.as_str());
        results.notes.push(format!(
            "identification: none of the {} grid moves captured can be used: {why} (each is named in a `left out` note)",
            s.captures.grid.len()
        ));
        return Ok(None);
    }
    let input = IdentifyInput::new(obs.nominal, &obs.grid, assist_report.map(|r| &r.assist), *precision);
    match identify::identify(&input, method) {
        Ok(id) => Ok(Some(id)),
        Err(e @ (IdentifyError::TooFewPoses { .. } | IdentifyError::NeedsAssist { .. })) => {
            results.notes.push(format!("identification ({method}): {e}"));
            Ok(None)
        }
        Err(e) => Err(ReplayError::Derive { what: format!("identification ({method}): {e}") }),
    }
}

/// The identification's and identifiability's summaries into `results`.
fn summarize_identification(
    s: &Session,
    obs: &Observations,
    id: &Identification,
    method: Method,
    sigma: &ParamVector,
    results: &mut Results,
) {
    let scatter = stage_scatter(s, &obs.nominal);
    results.identification = Some(IdentificationSummary {
        method,
        poses: id.residuals.after.len(),
        skipped: id.skipped.clone(),
        params: ParamTable::new(&id.params, sigma),
        held: id.held.iter().map(|h| format!("{}: {}", h.label(), h.why)).collect(),
        residuals_before: ErrorSummary::from(&id.residuals.before_stats),
        residuals_after: ErrorSummary::from(&id.residuals.after_stats),
        chi2_per_dof: id.residuals.chi2_per_dof,
        platform_axis_arcsec: Some(crate::model::arcsec(id.platform_axis.phi_rad)),
        platform_axis_sigma_arcsec: id.platform_axis.sigma_rad.map(crate::model::arcsec),
        predicted: id.predicted.iter().map(|p| PredictedSummary::new(p, scatter)).collect(),
        notes: id.notes.clone(),
    });
    results.identifiability = Some(IdentifiabilitySummary::from(&id.identifiability));
}

/// The chosen parameters: the identified ones with the assistant values the session chose
/// (`choices.assist_params`) where the assistant points determine them.
fn choose(
    id: &Identification,
    sigma: ParamVector,
    take_assist: &[usize],
    assist_report: Option<&AssistReport>,
    results: &mut Results,
) -> Params {
    let mut p = id.params;
    let mut sig = sigma;
    for &j in take_assist {
        match assist_report {
            Some(r) if r.assist.sigma[j].is_finite() => {
                let (c, k) = (j / 7, ParamKind::ALL[j % 7]);
                *p.chains[c].get_mut(k) = r.assist.params.chains[c].get(k);
                sig[j] = r.assist.sigma[j];
            }
            _ => results.notes.push(format!(
                "chosen: {} keeps its identified value (the assistant points do not determine it)",
                crate::model::param_label(j)
            )),
        }
    }
    results.chosen = Some(ParamTable::new(&p, &sig));
    p
}

/// The validation statistics of the validation moves, judged with the chosen parameters `p`.
fn derive_validation(
    obs: &Observations,
    p: &Params,
    id: &Identification,
    precision: &PoseSigma,
    commanded_ids: &[Option<&str>],
    results: &mut Results,
) {
    if obs.validation.is_empty() {
        results.notes.push("validation: no validation moves captured".into());
        return;
    }
    match identify::validate(p, id.covariance.as_ref(), &obs.nominal, &obs.validation, precision) {
        Ok(mut v) => {
            // A bench that reads its encoders settles a few counts off the command: the set
            // the moves were commanded with is the one recorded with them, when it is.
            if let Some(with) = CommandedWith::of_ids(commanded_ids, p, &obs.nominal) {
                v.commanded_with = with;
            }
            results.validation = Some(ValidationSummary {
                moves: v.model_residual.n,
                commanded_with: v.commanded_with.name().to_string(),
                before: ErrorSummary::from(&v.before),
                measured_after: v.measured_after().map(ErrorSummary::from),
                model_residual: ErrorSummary::from(&v.model_residual),
                predicted_dp_rms_um: v.predicted_dp_rms_um,
                predicted_dtheta_rms_arcsec: v.predicted_dtheta_rms_arcsec,
                skipped: v.skipped.clone(),
            })
        }
        Err(e) => results.notes.push(format!("validation: {e}")),
    }
}

/// The ISO 9283 summary of the session's test, with what its commands were computed from.
fn derive_iso9283(s: &Session, obs: &Observations, p: &Params, results: &mut Results) {
    let Some((poses, cycles)) = obs.iso_plan else { return };
    let set: Vec<crate::measure::GridObservation> = obs.iso.iter().map(|r| r.obs).collect();
    // The set recorded with each stop, when it is (a controller reads the joints a few
    // counts off the command); else told from the joints.
    let ids: Vec<Option<&str>> = s.captures.iso9283.iter().map(|c| c.commanded_with.as_deref()).collect();
    let with = CommandedWith::of_ids(&ids, p, &obs.nominal)
        .unwrap_or_else(|| CommandedWith::of(&Prepared::new(p), &Prepared::new(&obs.nominal), &set));
    let readings = obs.iso.iter().map(|r| r.tracker_readings).min().unwrap_or(1);
    let plan = crate::measure::iso9283::IsoPlan { poses, cycles, readings }.label();
    results.iso9283 = iso9283::summarize(&plan, with.name(), &obs.iso, &tracker_sigma(s, &obs.nominal));
    if results.iso9283.is_none() {
        results.notes.push("ISO 9283: no usable stop".into());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bench::emscon::PointStats;
    use crate::export::params_file::StageFile;
    use crate::model::{Joints, home};
    use crate::{Measured, Timestamp};

    fn with_temperatures(temps: &[f64]) -> Session {
        let mut s = Session::new(StageFile::paper(), Bench::Manual, 10.0, "", Timestamp::from_unix_ms(0));
        for (k, t) in temps.iter().enumerate() {
            s.record_grid(home(), Joints([126.2; 3]), Measured::Pose(home().into()), Timestamp::from_unix_ms(k as i64));
            let stats = PointStats {
                label: "P".into(),
                std_um: [5.0; 3],
                temperature_c: *t,
                pressure_mbar: 1013.0,
                humidity_pct: 40.0,
                unix_ms: k as i64,
            };
            s.captures.grid.last_mut().unwrap().point_stats = vec![stats];
        }
        s
    }

    #[test]
    fn the_air_over_the_captures_is_noted_and_a_change_over_1_k_named() {
        assert_eq!(air_note(&with_temperatures(&[])), None, "no tracker said anything of the air");
        let steady = air_note(&with_temperatures(&[20.40, 20.55, 20.48])).unwrap();
        assert!(steady.contains("20.40 .. 20.55 C") && !steady.contains("more than 1 K"), "{steady}");
        let warm = air_note(&with_temperatures(&[20.0, 20.6, 21.3])).unwrap();
        assert!(warm.contains("changed by 1.30 K") && warm.contains("more than 1 K"), "{warm}");
    }
}
