//! The pairing of a session's captures checked again from the file alone: each grid and
//! validation capture paired from a tracker's file stores its evidence (the joints of its
//! stops, the correction, the tolerance); this recomputes, with the session's stage in the
//! world frame of its W points, where every candidate stop puts each point, so that
//! `replay --check` shows each capture's reading is its own stop's (docs/galil.md, "A reading
//! belongs to one stop").

use super::schema::{Measured, Session};
use crate::bench::{PairingCheck, PointModel, StoredPairing, verify};
use crate::model::{Joints, Params, Pose};

/// The joints the assistant points were read at (the first round's), when recorded.
pub fn assist_joints(s: &Session) -> Option<Joints> {
    s.captures.assist_joints.first().map(|j| Joints(j.q_mm))
}

/// The check of every paired capture; `None` when none was paired from a file.
pub fn check_pairing(s: &Session, path: &std::path::Path) -> Option<PairingCheck> {
    let caps: Vec<(String, &super::schema::PoseCapture)> = s
        .captures
        .grid
        .iter()
        .enumerate()
        .map(|(k, c)| (format!("grid move {}", k + 1), c))
        .chain(s.captures.validation.iter().enumerate().map(|(k, c)| (format!("validation move {}", k + 1), c)))
        .filter(|(_, c)| c.pairing.is_some())
        .collect();
    if caps.is_empty() {
        return None;
    }
    let params = s.stage.params(path).unwrap_or_else(|_| Params::nominal());
    let assist: Vec<_> = s.captures.assist_points.iter().map(|c| c.point.clone()).collect();
    let Some(model) = PointModel::from_assist(params, &assist, assist_joints(s)) else {
        return Some(PairingCheck {
            captures: caps.len(),
            problems: vec!["the session has no W points: the readings cannot be located".into()],
            ..PairingCheck::default()
        });
    };
    let stored: Vec<(String, StoredPairing)> = caps
        .iter()
        .filter_map(|(what, c)| {
            let Measured::Points(points) = &c.measured else { return None };
            Some((
                what.clone(),
                StoredPairing {
                    target: Pose::from(c.target),
                    q: Joints(c.q_mm),
                    points,
                    evidence: c.pairing.as_ref()?,
                },
            ))
        })
        .collect();
    Some(verify(&model, &stored))
}
