//! A check of a session, before it measures: what it checks (the session's chosen
//! parameters), in which frame (the mean W and platform points of its assistant rounds),
//! against what (its measured after), where (the ISO 9283 poses of its validated region), at
//! what cost, and on the simulated bench, the same stage later.

use super::judge::band_of;
use super::schema::{Band, CHECK_VERSION, CheckFile};
use crate::bench::BenchError;
use crate::measure::TrackerPoint;
use crate::measure::grid_plan::GridPlan;
use crate::measure::iso9283::IsoPlan;
use crate::measure::labels::{PLATFORM_LABELS, WORLD_LABELS, mean_point};
use crate::model::Pose;
use crate::model::nongeometric::Imperfections;
use crate::session::derive::{Recomputed, pose_sigma};
use crate::session::schema::{Bench, Capture, ParamTable, Session};
use crate::session::timestamp::Timestamp;
use crate::sim::campaign::iso_region;
use crate::sim::later::Knock;
use crate::sim::{Scenario, SimStage, stream_seed};
use thiserror::Error;

/// The bench time a default check is sized to (s): ten minutes.
pub const DEFAULT_BUDGET_S: f64 = 600.0;

/// The most cycles a default check takes (a third of the standard's full report).
pub const DEFAULT_CYCLES: usize = 10;

/// Why a session cannot be checked.
#[derive(Debug, Error)]
pub enum PrepareError {
    #[error("{0}")]
    NotCheckable(String),
    #[error("the simulated stage: {0}")]
    Stage(#[from] BenchError),
}

/// The stage a session is of, for the history: the simulated stage by its scenario and seed
/// (the same hidden stage), any other by its stage file's name.
pub fn stage_id(s: &Session) -> String {
    match &s.bench {
        Bench::Simulated { scenario, seed, .. } => format!("simulated {scenario} seed {seed}"),
        _ if s.stage.name.trim().is_empty() => "unnamed stage".to_string(),
        _ => s.stage.name.trim().to_string(),
    }
}

/// FNV-1a of a file's bytes: `f` and 16 hex digits.
pub fn digest(bytes: &[u8]) -> String {
    let h = bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, b| (h ^ *b as u64).wrapping_mul(0x0100_0000_01b3));
    format!("f{h:016x}")
}

/// The seconds per move the session's bench states: the simulated stage's knob, else the
/// documented default (the Galil program's move, settle and reading).
pub fn seconds_per_move(s: &Session) -> f64 {
    match &s.bench {
        Bench::Simulated { stage: Some(k), .. } => k.seconds_per_move,
        _ => crate::model::nongeometric::DEFAULT_SECONDS_PER_MOVE,
    }
}

/// The check's plan: `poses` (default 5) by `cycles` (default as many as fit in ten minutes
/// at `seconds_per_move`, at most [`DEFAULT_CYCLES`], at least 2).
pub fn plan(poses: Option<usize>, cycles: Option<usize>, seconds_per_move: f64) -> Result<IsoPlan, String> {
    let poses = poses.unwrap_or(5);
    let per_cycle = 2.0 * poses as f64 * seconds_per_move;
    let fit = if per_cycle > 0.0 { (DEFAULT_BUDGET_S / per_cycle).floor() as usize } else { DEFAULT_CYCLES };
    let cycles = cycles.unwrap_or_else(|| fit.clamp(2, DEFAULT_CYCLES));
    let p = IsoPlan { poses, cycles, readings: 1 };
    p.check()?;
    Ok(p)
}

/// The validated region's test poses: the session's plan (or the default one) interleaved,
/// its first layer's disc and orientation, as step 7's ISO 9283 test takes them.
pub fn test_poses(s: &Session, plan: &IsoPlan) -> Vec<Pose> {
    let grid = match &s.choices.plan {
        Some(p) => GridPlan::new(p.radius_mm, p.step_mm, &p.orientations_deg),
        None => GridPlan::paper(),
    };
    let (radius, theta) = iso_region(&grid.interleaved());
    plan.test_poses(radius, theta)
}

/// The mean readings of the W and platform points over the session's rounds.
pub fn frame_points(s: &Session) -> Result<Vec<TrackerPoint>, PrepareError> {
    let points: Vec<TrackerPoint> = s.captures.assist_points.iter().map(|c| c.point.clone()).collect();
    WORLD_LABELS
        .iter()
        .chain(PLATFORM_LABELS.iter())
        .map(|l| {
            let m = mean_point(&points, l).ok_or_else(|| {
                PrepareError::NotCheckable(format!(
                    "captures.assist_points: no reading of {l}; a check measures in the session's world frame and \
                     platform template (W_cso, W_csx, W_csy, P, C1, C2, C3)"
                ))
            })?;
            Ok(TrackerPoint { label: l.to_string(), x_mm: m[0], y_mm: m[1], z_mm: m[2] })
        })
        .collect()
}

/// The band from the session's recomputed results: its validation's measured after (and
/// its ISO 9283 test's RP when it had one).
pub fn band(s: &Session, r: &Recomputed) -> Result<Band, PrepareError> {
    let v = r.results.validation.as_ref().ok_or_else(|| {
        PrepareError::NotCheckable(format!(
            "the session has no validation ({}): a check is judged against the calibration's measured after; \
             validate it first (the workbench's step 7)",
            r.results.notes.join("; ")
        ))
    })?;
    let after = v.measured_after.as_ref().ok_or_else(|| {
        PrepareError::NotCheckable(format!(
            "the session's validation moves are commanded with the {} parameters: there is no measured after to \
             check against; validate with the chosen parameters first (step 7)",
            v.commanded_with
        ))
    })?;
    let predicted = r
        .results
        .identification
        .as_ref()
        .and_then(|i| i.predicted.first())
        .map_or((0.0, 0.0), |p| (p.rms_dp_um, p.rms_dtheta_arcsec));
    let sigma = pose_sigma(s, &r.observations.nominal);
    let reading = (sigma.xy_mm * 1e3, (sigma.theta_rad.to_degrees()) * 3600.0);
    let mut b = band_of(
        format!("the identification's predicted after and the validation's measured after, {} moves", after.moves),
        after.moves,
        predicted,
        (after.rms_dp_um, after.rms_dtheta_arcsec),
        reading,
    );
    if let Some(iso) = r.results.iso9283.as_ref().filter(|i| i.commanded_with == "calibrated") {
        b.rp_um = Some(iso.overall.rp_um);
        b.rp_arcsec = Some(iso.overall.rp_arcsec);
    }
    Ok(b)
}

/// The time of the session's last capture (its creation when none has a time).
pub fn last_capture_at(s: &Session) -> Timestamp {
    let at = |c: &Capture| match c {
        Capture::AssistPoint(x) => x.at,
        Capture::AssistJoints(x) => x.at,
        Capture::AssistAngles(x) => x.at,
        Capture::Grid(x) | Capture::Validation(x) => x.at,
        Capture::Iso9283(x) => x.at,
    };
    s.all_captures().iter().filter_map(at).max().unwrap_or(s.created).max(s.created)
}

/// A check file for session `s` (recomputed as `r`), before its captures.
#[allow(clippy::too_many_arguments)]
pub fn new_check(
    s: &Session,
    r: &Recomputed,
    session_name: &str,
    session_bytes: &[u8],
    plan: IsoPlan,
    created: Timestamp,
    elapsed_h: Option<f64>,
    knock: Option<Knock>,
) -> Result<CheckFile, PrepareError> {
    let chosen = r.chosen.ok_or_else(|| {
        PrepareError::NotCheckable(format!("the session has no calibration yet ({})", r.results.notes.join("; ")))
    })?;
    let table: ParamTable = r
        .results
        .chosen
        .clone()
        .unwrap_or_else(|| ParamTable::new(&chosen, &crate::model::ParamVector::from_element(f64::INFINITY)));
    Ok(CheckFile {
        version: CHECK_VERSION,
        created,
        session: session_name.to_string(),
        session_digest: digest(session_bytes),
        session_created: s.created,
        stage_id: stage_id(s),
        bench: s.bench.clone(),
        elapsed_h,
        knock,
        stage: s.stage.clone(),
        tracker_sigma_um: s.tracker_sigma_um,
        params: table,
        params_id: chosen.set_id(),
        frame: frame_points(s)?,
        band: band(s, r)?,
        plan,
        seconds_per_move: seconds_per_move(s),
        captures: Vec::new(),
        result: None,
    })
}

/// The session's simulated stage `elapsed_h` hours after its last capture, knocked when
/// asked: the same hidden stage and tracker, every move and measurement the captures record
/// made again in their order (as the workbench resumes it), the clock run on, the knock
/// given, and the readings' noise drawn afresh for this check.
pub fn later_stage(s: &Session, elapsed_h: f64, knock: Option<&Knock>) -> Result<SimStage, PrepareError> {
    let Bench::Simulated { scenario, seed, stage } = &s.bench else {
        return Err(PrepareError::NotCheckable("--elapsed-h and --knock are for the simulated bench".into()));
    };
    let sc = Scenario::from_name(scenario).ok_or_else(|| {
        PrepareError::NotCheckable(format!("bench: Simulated(scenario: `{scenario}`): expected fig3, fig4 or fig5"))
    })?;
    if !(elapsed_h.is_finite() && elapsed_h >= 0.0) {
        return Err(PrepareError::NotCheckable(format!("--elapsed-h is {elapsed_h}; expected hours >= 0")));
    }
    let knobs = stage.unwrap_or_else(Imperfections::ideal);
    knobs.check().map_err(|e| PrepareError::NotCheckable(format!("bench: Simulated(stage): {e}")))?;
    let mut b = SimStage::of_scenario(sc, *seed, s.tracker_sigma_um)?.with_imperfections(knobs);
    crate::session::remake::remake_calls(&mut b, s);
    b.advance_s(elapsed_h * 3600.0);
    if let Some(k) = knock {
        b.knock(k);
    }
    let fresh = stream_seed(*seed ^ elapsed_h.to_bits(), 300 + knock.map_or(0, |k| k.amount.to_bits() % 1000));
    b.set_noise_seed(fresh);
    Ok(b)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::campaign_session::from_campaign;
    use crate::sim::CampaignConfig;
    use crate::sim::later::KnockKind;

    #[test]
    fn the_default_check_fits_in_ten_minutes_at_the_stated_time_per_move() {
        for spm in [1.0, 5.0, 6.0, 8.0, 20.0] {
            let p = plan(None, None, spm).unwrap();
            let seconds = p.moves() as f64 * spm;
            assert!(seconds <= DEFAULT_BUDGET_S, "{spm} s a move: {} = {seconds} s", p.label());
            assert!(p.cycles <= DEFAULT_CYCLES && p.poses == 5);
        }
        assert_eq!(plan(None, None, 5.0).unwrap().label(), "5x10");
        assert_eq!(plan(None, None, 8.0).unwrap().label(), "5x7");
        // A bench too slow for two cycles in ten minutes still gets the two it needs.
        assert_eq!(plan(None, None, 60.0).unwrap().cycles, 2);
        assert!(plan(Some(6), None, 5.0).is_err() && plan(None, Some(1), 5.0).is_err());
    }

    #[test]
    fn the_stage_later_is_the_sessions_stage_knocked_and_drifted() {
        let cfg = CampaignConfig {
            stage: Imperfections { drift_um_per_h: 2.0, ..Imperfections::default() },
            ..CampaignConfig::paper(Scenario::Fig4, 3)
        };
        let c = crate::sim::simulate(&cfg).unwrap();
        let s = from_campaign(&c, "test", Timestamp::from_unix_ms(0), || None);
        assert_eq!(stage_id(&s), "simulated fig4 seed 3");
        let k = Knock { kind: KnockKind::JointOffset, chain: 2, amount: 20.0 };
        let later = later_stage(&s, 10.0, Some(&k)).unwrap();
        assert_eq!(later.truth().chains[0], c.truth.chains[0]);
        assert!(((later.truth().chains[1].d0 - c.truth.chains[1].d0) * 1e3 - 20.0).abs() < 1e-9);
        // The clock ran on by ten hours past the session's moves: the linkages grew 20 um more.
        let grown = (later.truth_now().chains[0].l2 - c.truth.chains[0].l2) * 1e3;
        assert!(grown > 20.0 && grown < 22.0, "{grown} um");
        let plain = later_stage(&s, 0.0, None).unwrap();
        assert_eq!(plain.truth(), &c.truth);
        assert!(later_stage(&s, -1.0, None).is_err());
    }
}
