//! What the run writes: each capture recorded, the results refreshed, the words of its end.

use anyhow::{Context, Result};
use prrcal::bench::{PairingEvidence, StopCapture};
use prrcal::model::{Joints, Params, Pose};
use prrcal::session::{Measured, Session, Store, Timestamp};

/// A capture's pairing in a few words: the file's lines and the largest distance from the
/// model's prediction.
pub(super) fn evidence_words(e: &PairingEvidence) -> String {
    let off = e.off_um.iter().copied().fold(0.0, f64::max);
    let other = e.other_um.iter().copied().fold(f64::INFINITY, f64::min);
    let dropped =
        if e.dropped.is_empty() { String::new() } else { format!(", {} rows of other stops", e.dropped.len()) };
    format!(
        ", tracker lines {:?} (within {off:.0} um of this stop, {other:.0} um or more from any other{dropped})",
        e.lines
    )
}

/// An emScon capture in a few words: the points' largest standard deviation and the air.
pub(super) fn stats_words(s: &[prrcal::bench::emscon::PointStats]) -> String {
    let sd = s.iter().flat_map(|p| p.std_um).fold(0.0, f64::max);
    let t = s.iter().map(|p| p.temperature_c).sum::<f64>() / s.len().max(1) as f64;
    format!(
        ", measured by the tracker (emScon) after the stop settled: {} points, std up to {sd:.1} um, {t:.2} C",
        s.len()
    )
}

/// The assistant points a session lacks for its calibration (the W points give the world
/// frame the readings are located in, P, C1, C2, C3 the platform they are fitted to), in
/// words; `None` when it has them all.
pub(super) fn missing_assist(s: &Session) -> Option<String> {
    use prrcal::measure::labels::{PLATFORM_LABELS, WORLD_LABELS};
    let has = |l: &&str| s.captures.assist_points.iter().any(|c| c.point.label == *l);
    let world: Vec<&str> = WORLD_LABELS.iter().filter(|l| !has(l)).copied().collect();
    let platform: Vec<&str> = PLATFORM_LABELS.iter().filter(|l| !has(l)).copied().collect();
    let mut parts = Vec::new();
    if !world.is_empty() {
        parts.push(format!("{} (the world frame)", world.join(", ")));
    }
    if !platform.is_empty() {
        parts.push(format!("{} (the as-built platform)", platform.join(", ")));
    }
    if parts.is_empty() {
        return None;
    }
    Some(format!("assistant points {}", parts.join(" and ")))
}

/// The end of a run: "done" only when the session calibrates; else that it cannot be
/// calibrated yet, and what is missing.
pub(super) fn finished(s: &Session, path: &std::path::Path, made: &str) {
    if s.results.identification.is_some() {
        println!("done: {made}; `prrcal replay {} --check` recomputes its results", path.display());
        return;
    }
    let mut missing = Vec::new();
    if let Some(m) = missing_assist(s) {
        missing.push(m);
    }
    let pending = s.captures.grid.iter().filter(|c| matches!(c.measured, Measured::Pending)).count();
    if pending > 0 {
        missing.push(format!("the tracker's readings of {pending} grid moves (recorded without --tracker)"));
    }
    if missing.is_empty() {
        // Nothing this run can name: the derivation's own reasons.
        missing.extend(s.results.notes.iter().cloned());
    }
    println!(
        "recorded: {made}. {} cannot be calibrated yet: missing {}",
        path.display(),
        if missing.is_empty() { "an identification (see `prrcal replay`)".to_string() } else { missing.join("; ") }
    );
}

/// Record one move into the session and save it.
pub(super) fn record(
    store: &mut Store,
    session: &mut Session,
    sets: &CommandSets,
    target: Pose,
    commanded: Joints,
    cap: &StopCapture,
    path: &std::path::Path,
) -> Result<()> {
    let validation = sets.validation;
    let measured = if cap.points.is_empty() { Measured::Pending } else { Measured::Points(cap.points.clone()) };
    let at = Timestamp::now();
    if validation {
        session.record_validation(target, cap.q_read, measured, at);
    } else {
        session.record_grid(target, cap.q_read, measured, at);
    }
    let list = if validation { &mut session.captures.validation } else { &mut session.captures.grid };
    if let Some(c) = list.last_mut() {
        c.commanded_mm = Some(commanded.0);
        c.pairing = cap.evidence.clone();
        c.point_stats = cap.stats.clone();
        if validation {
            c.commanded_with = sets.of(&target, &commanded);
        }
    }
    refresh_results(session);
    store.save(session).with_context(|| format!("saving into {}", path.display()))?;
    Ok(())
}

/// What a run's moves are (validation or grid) and, for validation, the parameter sets its
/// commands may have been computed with: the session's chosen (calibrated) set and the
/// nominal one.
pub(super) struct CommandSets {
    pub(super) validation: bool,
    pub(super) sets: Vec<Params>,
}

impl CommandSets {
    pub(super) fn of_session(validation: bool, s: &Session, path: &std::path::Path) -> CommandSets {
        let mut sets = Vec::new();
        if validation {
            if let Some(chosen) = prrcal::session::derive::recompute(s, None).ok().and_then(|r| r.chosen) {
                sets.push(chosen);
            }
            sets.push(s.stage.params(path).unwrap_or_else(|_| Params::nominal()));
        }
        CommandSets { validation, sets }
    }

    /// The identifier of the set whose inverse kinematics gives `q` at `target` (within the
    /// command tolerance of identify's validation): the validation's measured after belongs to
    /// it.
    pub(super) fn of(&self, target: &Pose, q: &Joints) -> Option<String> {
        let tol = prrcal::identify::COMMAND_TOL_MM;
        self.sets.iter().find_map(|p| {
            let ik = prrcal::model::inverse(p, target).ok()?;
            (0..3).all(|i| (ik.0[i] - q.0[i]).abs() <= tol).then(|| p.set_id())
        })
    }
}

/// The session's results for the captures it holds now, as `replay` computes them (a
/// session file's results are never older than its captures).
pub(super) fn refresh_results(session: &mut Session) {
    session.results = match prrcal::session::derive::recompute(session, None) {
        Ok(r) => r.results,
        Err(e) => prrcal::session::Results { notes: vec![e.to_string()], ..Default::default() },
    };
}
