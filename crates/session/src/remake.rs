//! A bench brought to where a session left it: every move and measurement its captures record
//! (withdrawn ones too) made again in their order. A simulated stage's state (its joints, its
//! pose, its clock, the position of its noise streams) is a function of the calls made on it,
//! so a resumed session measures exactly what the uninterrupted one would have, and a check
//! starts from the stage as the calibration left it.

use super::schema::{Capture, Measured, Session};
use crate::bench::Bench;
use crate::measure::approach::Approach;
use crate::model::{Joints, home};

/// Make again on `b` every call the captures of `s` record, in their order.
pub fn remake_calls(b: &mut dyn Bench, s: &Session) {
    let mut caps = s.all_captures();
    caps.extend(s.captures.withdrawn.iter().map(|w| w.capture.clone()));
    caps.sort_by_key(Capture::seq);
    let measure = |b: &mut dyn Bench, m: &Measured| {
        if let Measured::Points(pts) = m {
            for p in pts {
                let _ = b.measure(&p.label);
            }
        }
    };
    for c in caps {
        // A call that failed then fails again, changing nothing: its result is not needed.
        match c {
            // The stage parks at home (nominal IK) for the assistant points.
            Capture::AssistJoints(j) => {
                let _ = b.move_to(&Joints(j.q_mm), &home());
            }
            Capture::AssistPoint(p) => {
                let _ = b.measure(&p.point.label);
            }
            // As the capture driver moves: to the pre-position of the side of approach (from
            // below for the grid and validation), then to the joints commanded, then the points.
            Capture::Grid(m) | Capture::Validation(m) => {
                let q = Joints(m.commanded_mm.unwrap_or(m.q_mm));
                let _ = b.move_to(&Approach::FromBelow.pre_position(&q), &m.target.into());
                let _ = b.move_to(&q, &m.target.into());
                measure(b, &m.measured);
            }
            Capture::Iso9283(m) => {
                let q = Joints(m.q_mm);
                let _ = b.move_to(&m.approach.pre_position(&q), &m.target.into());
                let _ = b.move_to(&q, &m.target.into());
                measure(b, &m.measured);
            }
            Capture::AssistAngles(_) => {}
        }
    }
}
