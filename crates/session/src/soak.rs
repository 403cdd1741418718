//! A long, deterministic capture run: the workload of the test that kills the writing
//! process at random moments (`tests/session_kill.rs`, through the hidden
//! `prrcal capture-run`). Capture `seq`'s content is a function of `seq` alone, so the
//! test can check every capture the file holds, field by field.

use super::schema::{
    AssistAnglesCapture, AssistJointsCapture, AssistPointCapture, Bench, Capture, Measured, PoseCapture, PoseDeg,
    Session,
};
use super::timestamp::Timestamp;
use crate::export::params_file::StageFile;
use crate::measure::TrackerPoint;

const LABELS: [&str; 16] =
    ["W_cso", "W_csx", "W_csy", "X_L", "X_R", "Y_L", "Y_R", "Z_L", "Z_R", "B1", "B2", "B3", "C1", "C2", "C3", "P"];

/// 2026-01-01T00:00:00Z: capture `seq` is stamped `seq` seconds later.
const START_MS: i64 = 1_767_225_600_000;

/// The session a run starts from.
pub fn start() -> Session {
    Session::new(
        StageFile::paper(),
        Bench::Simulated { scenario: "fig4".into(), seed: 0, stage: None },
        10.0,
        "capture-run",
        Timestamp::from_unix_ms(START_MS),
    )
}

fn v(seq: u64, k: u64) -> f64 {
    // Irregular digits, so that any lost or altered digit shows.
    ((seq * 7 + k) as f64 * 0.618_033_988_749_894_9).sin() * 150.0
}

/// The capture numbered `seq` (1-based) of the run.
pub fn capture(seq: u64) -> Capture {
    let at = Some(Timestamp::from_unix_ms(START_MS + seq as i64 * 1000));
    let round = (seq / 64 + 1) as u32;
    let pose =
        |k| PoseDeg { x_mm: v(seq, k) / 15.0, y_mm: v(seq, k + 1) / 15.0, theta_deg: 60.0 + v(seq, k + 2) / 50.0 };
    let q = [126.0 + v(seq, 3) / 20.0, 126.0 + v(seq, 4) / 20.0, 126.0 + v(seq, 5) / 20.0];
    match seq % 5 {
        1 => Capture::AssistPoint(AssistPointCapture {
            seq,
            at,
            round,
            point: TrackerPoint {
                label: LABELS[(seq / 4 % 16) as usize].into(),
                x_mm: v(seq, 0),
                y_mm: v(seq, 1),
                z_mm: v(seq, 2) / 1e3,
            },
        }),
        2 => Capture::AssistJoints(AssistJointsCapture { seq, at, round, q_mm: q }),
        3 => Capture::AssistAngles(AssistAnglesCapture {
            seq,
            at,
            round,
            values_deg: vec![
                ("alpha_1_deg".into(), 360.0 + v(seq, 7) / 1e3),
                ("beta_int_2_deg".into(), 30.0 + v(seq, 8) / 1e3),
            ],
        }),
        4 => Capture::Grid(PoseCapture {
            seq,
            at,
            target: pose(6),
            q_mm: q,
            measured: Measured::Pose(pose(9)),
            commanded_mm: None,
            commanded_with: None,
            pairing: None,
            point_stats: Vec::new(),
        }),
        _ => {
            let pts = ["P", "C1", "C2", "C3"]
                .iter()
                .enumerate()
                .map(|(i, l)| TrackerPoint {
                    label: l.to_string(),
                    x_mm: v(seq, 10 + i as u64),
                    y_mm: v(seq, 20 + i as u64),
                    z_mm: 0.0,
                })
                .collect();
            Capture::Validation(PoseCapture {
                seq,
                at,
                target: pose(6),
                q_mm: q,
                measured: Measured::Points(pts),
                commanded_mm: None,
                commanded_with: None,
                pairing: None,
                point_stats: Vec::new(),
            })
        }
    }
}

/// Append capture `seq` to the session (it must be the session's next sequence number).
pub fn record(session: &mut Session, seq: u64) {
    let c = &mut session.captures;
    debug_assert_eq!(c.next_seq, seq);
    c.next_seq = seq + 1;
    match capture(seq) {
        Capture::AssistPoint(x) => c.assist_points.push(x),
        Capture::AssistJoints(x) => c.assist_joints.push(x),
        Capture::AssistAngles(x) => c.assist_angles.push(x),
        Capture::Grid(x) => c.grid.push(x),
        Capture::Validation(x) => c.validation.push(x),
        Capture::Iso9283(x) => c.iso9283.push(x),
    }
}

/// A digest of captures (FNV-1a over their exact text, which writes floats round-trip), the
/// same in every process.
pub fn captures_digest(captures: &[Capture]) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    for c in captures {
        for b in format!("{c:?}").bytes() {
            h = (h ^ b as u64).wrapping_mul(0x0100_0000_01b3);
        }
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_run_holds_exactly_its_captures() {
        let mut s = start();
        for seq in 1..=40 {
            record(&mut s, seq);
        }
        let all = s.all_captures();
        assert_eq!(all.len(), 40);
        assert!(all.iter().enumerate().all(|(i, c)| *c == capture(i as u64 + 1)));
        assert!(crate::codec::validate(&s).is_ok());
    }
}
