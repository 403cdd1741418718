use super::*;

#[test]
fn parallel_study_is_bit_identical_to_serial_and_fused_beats_uncalibrated() {
    let opts = StudyOptions { first_seed: 3, eval_step_mm: 2.5, predict_step_mm: 2.5, ..StudyOptions::default() };
    let methods = [Method::Nonlinear, Method::Fused];
    let par = accuracy_study(Scenario::Fig4, 2, &methods, &opts);
    let serial = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| accuracy_study(Scenario::Fig4, 2, &methods, &opts));
    assert_eq!(par, serial);
    assert_eq!(par.rows.len(), 3);
    let (uncal, fused) = (&par.rows[0], &par.rows[2]);
    assert_eq!(fused.failures, 0, "{:?}", fused.first_failure);
    assert!(fused.measured_frame.r10.figure.rms_um < uncal.measured_frame.r10.figure.rms_um / 5.0, "{par}");
    assert!(fused.measured_frame.r10.figure.rms_arcsec < uncal.measured_frame.r10.figure.rms_arcsec, "{par}");
    let text = par.to_string();
    assert!(text.contains("fused") && text.contains("uncalibrated") && text.contains("frame floor"), "{text}");
}
