use super::*;
use crate::measure::approach::Approach;
use crate::model::{Params, inverse};
use std::io::Write;

fn model() -> PointModel {
    let params = Params::nominal();
    PointModel { params, world: WorldFrame::identity(), template: PlatformTemplate::from_params(&params), home: None }
}

/// The rows of the platform at joints `q` as the tracker reads them (tracker frame =
/// world frame here), each point shifted by `err_mm` in x.
fn rows(q: &Joints, near: &Pose, err_mm: f64) -> String {
    let m = model();
    let p = m.predict(q, near).unwrap();
    let mut s = String::new();
    for (k, l) in PLATFORM_LABELS.iter().enumerate() {
        let xy = p[k].unwrap();
        s += &format!("{l},{},{},0\n", xy[0] + err_mm, xy[1]);
    }
    s
}

fn stops(target: Pose) -> (StopMade, StopMade) {
    let q = inverse(&Params::nominal(), &target).unwrap();
    (StopMade { q: Approach::FromBelow.pre_position(&q), near: target }, StopMade { q, near: target })
}

fn pairer(path: &std::path::Path) -> Pairer {
    let mut p = Pairer::new(TrackerFile::new(path));
    p.model = Some(model());
    p.rule.timeout = Duration::from_millis(150);
    p.rule.poll = Duration::from_millis(5);
    p
}

#[test]
fn the_pre_positions_reading_is_never_the_targets_whatever_its_order() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.csv");
    let target = Pose::from_deg(2.5, -5.0, 60.0);
    let (pre, tgt) = stops(target);
    // The pre-position read after the target settled (a slow tracker), then the target:
    // a stage off by 40 um at every point.
    let text = format!("label,x_mm,y_mm,z_mm\n{}{}", rows(&pre.q, &target, 0.04), rows(&tgt.q, &target, 0.04));
    std::fs::write(&path, &text).unwrap();
    let mut p = pairer(&path);
    let got = p.pair(&pre, &tgt, None, &|| false).unwrap();
    assert_eq!(got.evidence.lines, [6, 7, 8, 9], "{:?}", got.evidence);
    assert!(got.evidence.dropped.iter().all(|d| d.2 == Dropped::OtherStop(StopRole::PrePosition)));
    assert_eq!(got.evidence.dropped.len(), 4);
    // Every point at 40 um from its prediction, the pre-position's at 0.2 mm or more.
    assert!(got.evidence.off_um.iter().all(|v| (v - 40.0).abs() < 1e-6), "{:?}", got.evidence);
    assert!(got.evidence.other_um.iter().all(|v| *v > 80.0), "{:?}", got.evidence);
}

#[test]
fn a_set_of_two_stops_is_never_combined_and_a_missing_label_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.csv");
    let target = Pose::from_deg(0.0, 5.0, 60.0);
    let (pre, tgt) = stops(target);
    // P, C1, C2 of the pre-position, C3 of the target, and nothing more.
    let pre_rows: Vec<String> = rows(&pre.q, &target, 0.0).lines().map(str::to_string).collect();
    let tgt_rows: Vec<String> = rows(&tgt.q, &target, 0.0).lines().map(str::to_string).collect();
    let text = format!("label,x_mm,y_mm,z_mm\n{}\n{}\n{}\n{}\n", pre_rows[0], pre_rows[1], pre_rows[2], tgt_rows[3]);
    std::fs::write(&path, &text).unwrap();
    let mut p = pairer(&path);
    let e = p.pair(&pre, &tgt, None, &|| false).unwrap_err();
    assert!(e.is_missing());
    let s = e.to_string();
    assert!(s.contains("no reading of P, C1, C2 of this stop") && s.contains("the pre-position's"), "{s}");
    // The rest of the target's reading arrives: the set is the target's alone.
    let mut f = std::fs::OpenOptions::new().append(true).open(&path).unwrap();
    write!(f, "{}", rows(&tgt.q, &target, 0.001)).unwrap();
    let got = p.pair(&pre, &tgt, None, &|| false).unwrap();
    assert_eq!(got.evidence.lines, [6, 7, 8, 9]);
}

#[test]
fn late_rows_of_the_previous_move_repeats_and_far_rows_are_not_taken() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.csv");
    let first = Pose::from_deg(0.0, 0.0, 60.0);
    let second = Pose::from_deg(2.5, 0.0, 60.0);
    let (pre1, t1) = stops(first);
    let (pre2, t2) = stops(second);
    let one = rows(&t1.q, &first, 0.0);
    std::fs::write(&path, format!("label,x_mm,y_mm,z_mm\n{one}")).unwrap();
    let mut p = pairer(&path);
    p.pair(&pre1, &t1, None, &|| false).unwrap();
    // Move 1's reading written again, a late second reading of move 1, a stray point,
    // then move 2's.
    let again = rows(&t1.q, &first, 0.003);
    let stray = "C2,50,50,0\n";
    let two = rows(&t2.q, &second, 0.0);
    let mut f = std::fs::OpenOptions::new().append(true).open(&path).unwrap();
    write!(f, "{one}{again}{stray}{two}").unwrap();
    let got = p.pair(&pre2, &t2, None, &|| false).unwrap();
    assert_eq!(got.evidence.lines, [15, 16, 17, 18]);
    let why: Vec<&Dropped> = got.evidence.dropped.iter().map(|d| &d.2).collect();
    assert_eq!(why.iter().filter(|w| ***w == Dropped::Repeat).count(), 4, "{why:?}");
    assert_eq!(why.iter().filter(|w| ***w == Dropped::OtherStop(StopRole::PreviousTarget)).count(), 4);
    assert!(why.iter().any(|w| matches!(w, Dropped::Far(mm) if *mm > 10.0)), "{why:?}");
}

#[test]
fn rows_read_while_moving_are_refused_and_close_targets_need_a_row_of_this_move_first() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.csv");
    let first = Pose::from_deg(0.0, 0.0, 60.0);
    // The next target 30 um away: its points fit both.
    let second = Pose::from_deg(0.02, 0.0, 60.0);
    let (pre1, t1) = stops(first);
    let (pre2, t2) = stops(second);
    std::fs::write(&path, format!("label,x_mm,y_mm,z_mm\n{}", rows(&t1.q, &first, 0.0))).unwrap();
    let mut p = pairer(&path);
    p.pair(&pre1, &t1, None, &|| false).unwrap();
    // A late second reading of move 1 (not a repeat: other noise): ambiguous, refused.
    let mut f = std::fs::OpenOptions::new().append(true).open(&path).unwrap();
    write!(f, "{}", rows(&t1.q, &first, 0.002)).unwrap();
    let e = p.pair(&pre2, &t2, None, &|| false).unwrap_err();
    assert!(e.to_string().contains("fits two stops"), "{e}");
    // The pre-position's reading, then the target's: after a row of this move, a row
    // near both targets is this one's.
    write!(f, "{}{}", rows(&pre2.q, &second, 0.0), rows(&t2.q, &second, 0.0)).unwrap();
    let got = p.pair(&pre2, &t2, None, &|| false).unwrap();
    assert_eq!(got.evidence.lines, [14, 15, 16, 17]);
    // Rows up to the last poll that saw motion are refused even at the target.
    let third = Pose::from_deg(2.5, 0.0, 60.0);
    let (pre3, t3) = stops(third);
    write!(f, "{}", rows(&t3.q, &third, 0.0)).unwrap();
    let moving = p.mark().unwrap();
    let e = p.pair(&pre3, &t3, Some(moving), &|| false).unwrap_err();
    assert!(e.to_string().contains("read while the stage moved"), "{e}");
}

#[test]
fn every_point_of_a_pre_position_lies_apart_from_the_targets_over_the_workspace() {
    let m = model();
    let mut least = f64::INFINITY;
    for r in [0.0, 5.0, 10.0, 15.0] {
        for a in 0..12 {
            for th in [-5.0, -2.5, 0.0, 2.5, 5.0] {
                let phi = (a as f64 * 30.0f64).to_radians();
                let target = Pose::from_deg(r * phi.cos(), r * phi.sin(), 60.0 + th);
                let q = inverse(&m.params, &target).unwrap();
                let at = m.predict(&q, &target).unwrap();
                for side in [Approach::FromBelow, Approach::FromAbove] {
                    let pre = m.predict(&side.pre_position(&q), &target).unwrap();
                    for k in 0..4 {
                        least = least.min(dist(at[k].unwrap(), pre[k].unwrap()));
                    }
                }
            }
        }
    }
    assert!(least >= PRE_POSITION_SEPARATION_MM, "{least} mm");
    assert!(least < 2.0 * PRE_POSITION_SEPARATION_MM, "the stated separation is the least one: {least} mm");
}

#[test]
fn a_stored_pairing_is_checked_again_from_its_joints_and_points_and_a_swapped_reading_fails() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.csv");
    let target = Pose::from_deg(2.5, -5.0, 60.0);
    let (pre, tgt) = stops(target);
    std::fs::write(&path, format!("label,x_mm,y_mm,z_mm\n{}", rows(&tgt.q, &target, 0.01))).unwrap();
    let mut p = pairer(&path);
    let got = p.pair(&pre, &tgt, None, &|| false).unwrap();
    let m = model();
    let stored = StoredPairing { target, q: tgt.q, points: &got.points, evidence: &got.evidence };
    let c = verify(&m, &[("grid move 1".into(), stored)]);
    assert_eq!((c.captures, c.problems.len()), (1, 0), "{c:?}");
    assert!((c.worst_off_um - 10.0).abs() < 1e-6 && c.least_other_um > 80.0, "{c:?}");
    // The pre-position's reading stored as the target's: refused, named.
    let pre_points: Vec<TrackerPoint> = {
        let at = m.predict(&pre.q, &target).unwrap();
        PLATFORM_LABELS
            .iter()
            .enumerate()
            .map(|(k, l)| TrackerPoint {
                label: l.to_string(),
                x_mm: at[k].unwrap()[0],
                y_mm: at[k].unwrap()[1],
                z_mm: 0.0,
            })
            .collect()
    };
    let wrong = StoredPairing { target, q: tgt.q, points: &pre_points, evidence: &got.evidence };
    let c = verify(&m, &[("grid move 1".into(), wrong)]);
    assert!(c.problems.iter().any(|p| p.contains("grid move 1: P lies")), "{c:?}");
}

#[test]
fn no_world_frame_no_pairing_and_the_tolerance_stays_below_half_the_separation() {
    let dir = tempfile::tempdir().unwrap();
    let mut p = Pairer::new(TrackerFile::new(&dir.path().join("t.csv")));
    let (pre, t) = stops(Pose::from_deg(0.0, 0.0, 60.0));
    assert!(matches!(p.pair(&pre, &t, None, &|| false), Err(PairingError::NoWorldFrame)));
    assert!(PairingRule::default().check().is_ok());
    let e = PairingRule { tolerance_mm: 0.12, ..PairingRule::default() }.check().unwrap_err();
    assert!(e.contains("less than 0.11 mm"), "{e}");
}
