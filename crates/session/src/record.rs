//! Sessions from whole data sets: a simulated campaign (`prrcal simulate --session`) and
//! tracker exports (`prrcal import`). Every reading goes in as it was taken.

use super::schema::{Measured, Session};
use super::timestamp::Timestamp;
use crate::measure::{GridObservation, TrackerPoint};
use crate::model::Joints;
use std::collections::HashMap;

/// Round of each reading: the n-th reading of a label is round n (a label measured
/// several times is a repeated measurement, docs/model.md#assistant-measurements).
pub fn rounds_by_occurrence(points: &[TrackerPoint]) -> Vec<u32> {
    let mut seen: HashMap<&str, u32> = HashMap::new();
    points
        .iter()
        .map(|p| {
            let n = seen.entry(p.label.as_str()).or_insert(0);
            *n += 1;
            *n
        })
        .collect()
}

/// Record assistant readings (rounds by occurrence) and the joint readings of each round.
pub fn record_assist(
    s: &mut Session,
    points: &[TrackerPoint],
    joints: &[Joints],
    clock: &mut impl FnMut() -> Option<Timestamp>,
) {
    for (p, round) in points.iter().zip(rounds_by_occurrence(points)) {
        s.record_assist_point(round, p.clone(), clock());
    }
    for (k, q) in joints.iter().enumerate() {
        s.record_assist_joints(k as u32 + 1, *q, clock());
    }
}

/// Record grid (or validation) moves measured as poses.
pub fn record_poses(
    s: &mut Session,
    moves: &[GridObservation],
    validation: bool,
    clock: &mut impl FnMut() -> Option<Timestamp>,
) {
    for o in moves {
        let m = Measured::Pose(o.measured.into());
        if validation {
            s.record_validation(o.target, o.q, m, clock());
        } else {
            s.record_grid(o.target, o.q, m, clock());
        }
    }
}

/// The session as it stood after its first `n` captures (by sequence number): a
/// calibration interrupted there. Results are cleared (they belong to the whole).
pub fn first_captures(s: &Session, n: u64) -> Session {
    let mut t = s.clone();
    let c = &mut t.captures;
    c.assist_points.retain(|x| x.seq <= n);
    c.assist_joints.retain(|x| x.seq <= n);
    c.assist_angles.retain(|x| x.seq <= n);
    c.grid.retain(|x| x.seq <= n);
    c.validation.retain(|x| x.seq <= n);
    c.iso9283.retain(|x| x.seq <= n);
    c.withdrawn.retain(|w| w.capture.seq() <= n);
    c.next_seq = c.next_seq.min(n + 1);
    t.results = Default::default();
    t
}
