use super::*;
use crate::export::params_file::StageFile;
use crate::measure::TrackerPoint;
use crate::model::home;
use crate::model::{Joints, Params, Pose};
use crate::timestamp::Timestamp;

fn t(ms: i64) -> Timestamp {
    Timestamp::from_unix_ms(ms)
}

#[test]
fn captures_are_numbered_across_kinds_and_undo_keeps_them() {
    let mut s = Session::new(StageFile::paper(), Bench::Manual, 10.0, "op", t(0));
    let p = TrackerPoint { label: "P".into(), x_mm: 1.0, y_mm: 2.0, z_mm: 0.0 };
    assert_eq!(s.record_assist_point(1, p, t(1)), 1);
    assert_eq!(s.record_assist_joints(1, Joints([126.0; 3]), t(2)), 2);
    assert_eq!(s.record_grid(home(), Joints([126.2; 3]), Measured::Pose(home().into()), t(3)), 3);
    assert_eq!(s.record_assist_joints(2, Joints([127.0; 3]), t(4)), 4);
    let undone = s.withdraw_last(t(5)).unwrap();
    assert_eq!(undone.seq(), 4);
    assert_eq!(s.withdraw_last(t(6)).unwrap().seq(), 3);
    assert_eq!(s.capture_count(), 2);
    assert_eq!(s.captures.withdrawn.len(), 2);
    assert_eq!(s.all_captures().iter().map(Capture::seq).collect::<Vec<_>>(), [1, 2]);
    // Numbers are never reused after an undo.
    assert_eq!(s.record_assist_joints(2, Joints([127.0; 3]), t(7)), 5);
}

#[test]
fn any_capture_can_be_withdrawn_by_its_number() {
    let mut s = Session::new(StageFile::paper(), Bench::Manual, 10.0, "op", t(0));
    let p = TrackerPoint { label: "P".into(), x_mm: 1.0, y_mm: 2.0, z_mm: 0.0 };
    s.record_assist_point(1, p, t(1));
    s.record_grid(home(), Joints([126.2; 3]), Measured::Pose(home().into()), t(2));
    s.record_assist_joints(1, Joints([126.0; 3]), t(3));
    assert_eq!(s.withdraw(1, t(4)).map(|c| c.seq()), Some(1));
    assert_eq!(s.withdraw(1, t(5)), None, "withdrawn once");
    assert_eq!(s.all_captures().iter().map(Capture::seq).collect::<Vec<_>>(), [2, 3]);
    assert_eq!(s.captures.withdrawn.len(), 1);
}

#[test]
fn poses_in_degrees_keep_their_radians() {
    for deg in [60.0, 57.0, 63.0, 60.000_1, 0.1, -33.3, 359.97] {
        let rad = f64::to_radians(deg);
        assert_eq!(exact_degrees(rad), deg);
    }
    let mut r = prrcal_core::rng::seeded(3);
    for _ in 0..2000 {
        let rad = prrcal_core::rng::uniform(&mut r, -7.0, 7.0);
        // Degrees are coarser than radians near the same value: not every radian value
        // has an exact degree twin, but the nearest is within an ulp.
        let back: Pose = PoseDeg::from(Pose::new(1.0, 2.0, rad)).into();
        assert!((back.theta - rad).abs() <= 2.0 * f64::EPSILON * rad.abs(), "{rad}");
    }
}

#[test]
fn param_table_keeps_values_and_marks_undetermined_sigma() {
    let p = Params::nominal();
    let mut sigma = crate::model::ParamVector::from_element(f64::INFINITY);
    sigma[0] = 1e-4;
    let t = ParamTable::new(&p, &sigma);
    assert!((t.sigma[0].alpha_deg.unwrap() - 1e-4f64.to_degrees()).abs() < 1e-18);
    assert_eq!(t.sigma[0].d0_mm, None);
    assert!((t.params().to_vector() - p.to_vector()).amax() < 1e-12);
}
