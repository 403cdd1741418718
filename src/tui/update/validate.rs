//! Step 7: the validation set, commanded with the identified parameters, and how the
//! calibrated stage compares with the uncalibrated one.

use super::effects::save;
use crate::tui::compute;
use crate::tui::state::{App, BenchKind, MoveStep, MoveTarget, Tone, ValidateView};
use prrcal::iso9283::{IsoReading, clouds};
use prrcal::measure::iso9283::{FULL_REPORT_CYCLES, IsoPlan};

/// Enter on a stale validation: its moves were commanded with another parameter set, so
/// they are withdrawn (kept in the session, never deleted) and the set is commanded again
/// with the chosen parameters. False (with why) when the identification must run first.
pub fn restart_validation(app: &mut App) -> bool {
    if app.stale.identify.is_some() {
        app.say(Tone::Warn, "identify again first (step 6): the validation is commanded with its result");
        return false;
    }
    let stamps: Vec<_> = app.validate.targets.iter().map(|t| t.stamp).filter(|s| s.seq != 0).collect();
    let n = stamps.len();
    for stamp in stamps {
        app.withdraw(stamp);
    }
    app.validate = MoveStep::default();
    prepare_validation(app);
    refresh_validation(app);
    save(app);
    app.say(Tone::Info, format!("withdrew the {n} validation moves of the earlier set; measuring them again"));
    true
}

/// The validation targets: the plan interleaved, commanded with the identification's
/// chosen parameters (kept once any is measured).
pub fn prepare_validation(app: &mut App) {
    if app.validate.measured() > 0 {
        return;
    }
    let Some(id) = &app.identify.view else {
        app.validate.targets.clear();
        return app.say(Tone::Warn, "identify first (step 6): the validation set is commanded with the result");
    };
    let plan = compute::plan_view(&app.plan.validation_plan(), &id.chosen);
    let manual_entry = app.bench_kind() == BenchKind::Manual;
    app.validate = MoveStep::commanded(&plan.commands(), id.method.name(), manual_entry);
    app.validate.commanded_params = Some(id.chosen);
    // Recorded with each move: a bench that reads its encoders settles a few counts off the
    // command, so the set cannot be told from the joints read.
    let set = id.chosen.set_id();
    for t in &mut app.validate.targets {
        t.commanded_with = Some(set.clone());
    }
    app.validate.map = Some(compute::move_map("|dp| after", &app.validate));
}

/// Recompute the before/after statistics, maps and curves.
pub fn refresh_validation(app: &mut App) {
    let after_obs = app.validate.observations();
    let Some(after) = compute::err_stats(&after_obs) else {
        app.validate_results.view = None;
        return;
    };
    let before_obs = app.moves.observations();
    let maps = compute::before_after_maps(&app.moves, &app.validate);
    let (curve_before_bars, curve_after_bars) = (compute::bars(&before_obs), compute::bars(&after_obs));
    let curve_max = curve_before_bars.iter().chain(&curve_after_bars).copied().max().unwrap_or(1).max(1);
    app.validate_results.view = Some(ValidateView {
        before: compute::err_stats(&before_obs),
        after,
        predicted_rms_um: app.identify.view.as_ref().and_then(|v| v.predicted_rms_um),
        predicted_rms_arcsec: app.identify.view.as_ref().and_then(|v| v.predicted_rms_arcsec),
        predicted_measured_rms_um: app.results.validation.as_ref().and_then(|v| v.predicted_dp_rms_um),
        predicted_measured_rms_arcsec: app.results.validation.as_ref().and_then(|v| v.predicted_dtheta_rms_arcsec),
        map_before: Some(maps.0),
        map_after: maps.1,
        curve_before_bars,
        curve_after_bars,
        curve_max,
    });
}

/// The ISO 9283 test's stops as targets: the plan's poses in the validated region, commanded
/// with the identification's chosen parameters, each cycle from alternating sides. Stops
/// already measured (a resumed session) keep their captures.
pub fn prepare_iso(app: &mut App) -> bool {
    let Some(id) = &app.identify.view else {
        app.say(Tone::Warn, "identify first (step 6): the ISO 9283 test is commanded with the result");
        return false;
    };
    let chosen = id.chosen;
    let plan = app.validate_results.iso_plan;
    let (radius, theta) = prrcal::sim::campaign::iso_region(&app.plan.grid_plan().interleaved());
    let poses = plan.test_poses(radius, theta);
    let kernel = prrcal::model::kinematics::Prepared::new(&chosen);
    let mut q = Vec::with_capacity(poses.len());
    for p in &poses {
        match kernel.inverse(p) {
            Ok(v) => q.push(v),
            Err(e) => {
                app.say(Tone::Bad, format!("ISO 9283 pose {p}: {e}"));
                return false;
            }
        }
    }
    let captured: Vec<MoveTarget> = app.iso.targets.iter().filter(|t| t.obs.is_some()).cloned().collect();
    // Recorded with each stop, as with the validation's moves: a controller's encoders settle a
    // few counts off the command, so the set cannot be told from the joints read.
    let set = chosen.set_id();
    let mut targets = Vec::with_capacity(plan.poses * plan.cycles);
    for stop in plan.stops() {
        let key = Some((stop.pose, stop.cycle));
        let t = captured.iter().find(|t| t.iso == key).cloned().unwrap_or_else(|| {
            let mut t = MoveTarget::new(poses[stop.pose], q[stop.pose]);
            t.approach = stop.approach;
            t.iso = key;
            t.commanded_with = Some(set.clone());
            t
        });
        targets.push(t);
    }
    let order: Vec<usize> = (0..targets.len()).filter(|&i| targets[i].obs.is_some()).collect();
    app.iso = MoveStep {
        targets,
        order,
        commanded_with: id.method.name().to_string(),
        commanded_params: Some(chosen),
        ..MoveStep::default()
    };
    app.iso.cursor = app.iso.outstanding().first().copied().unwrap_or(0);
    true
}

/// `c` on step 7: the ISO 9283 test's cycles, 10 (a quick look) or the standard's 30. Once a
/// stop is measured, 10 cycles go on to 30 (the stops measured kept: the cycles are the same
/// poses from the same sides) and 30 stay 30.
pub fn toggle_iso_cycles(app: &mut App) {
    if app.iso.measured() > 0 {
        if app.validate_results.iso_plan.cycles >= FULL_REPORT_CYCLES {
            return app
                .say(Tone::Info, "the ISO 9283 test has started with the standard's 30 cycles: its plan is fixed");
        }
        let kept = app.iso.measured();
        app.validate_results.iso_plan.cycles = FULL_REPORT_CYCLES;
        if prepare_iso(app) {
            let cost = app.validate_results.iso_plan.cost_words(app.session.imperfections().seconds_per_move);
            app.say(Tone::Info, format!("{cost}: the {kept} stops measured kept; i runs the rest"));
        }
        return;
    }
    let p = &mut app.validate_results.iso_plan;
    p.cycles = if p.cycles == FULL_REPORT_CYCLES { IsoPlan::default().cycles } else { FULL_REPORT_CYCLES };
    let (cost, stops) = (p.cost_words(app.session.imperfections().seconds_per_move), p.poses * p.cycles);
    let tracker = app.tracker_cost(stops).map_or(String::new(), |w| format!(", and {w}"));
    app.iso.targets.clear();
    app.say(Tone::Info, format!("{cost}{tracker}"));
}

/// The ISO pose clouds for the picture (the figures come from the session's results).
pub fn refresh_iso(app: &mut App) {
    let readings: Vec<IsoReading> = app
        .iso
        .order
        .iter()
        .filter_map(|&i| {
            let t = &app.iso.targets[i];
            Some(IsoReading { pose: t.iso?.0, approach: t.approach, obs: t.obs?, tracker_readings: 1 })
        })
        .collect();
    let c = clouds(&readings);
    app.validate_results.iso_picture = compute::iso_picture(&app.iso, &c);
    app.validate_results.iso_clouds = c;
}
