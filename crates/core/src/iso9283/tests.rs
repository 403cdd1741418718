use super::statistics::*;
use super::summary::*;
use super::types::*;
use crate::identify::PoseSigma;
use crate::measure::GridObservation;
use crate::measure::approach::Approach;
use crate::model::{Joints, Pose};

fn reading(pose: usize, approach: Approach, dx_um: f64, dy_um: f64, dtheta_arcsec: f64) -> IsoReading {
    let target = Pose::from_deg(1.0, 2.0, 60.0);
    let measured = Pose::new(
        target.x + dx_um * 1e-3,
        target.y + dy_um * 1e-3,
        target.theta + (dtheta_arcsec / 3600.0).to_radians(),
    );
    IsoReading { pose, approach, obs: GridObservation { target, q: Joints([126.0; 3]), measured }, tracker_readings: 1 }
}

#[test]
fn ap_rp_and_reversal_by_the_definitions_on_hand_made_readings() {
    // Four readings from below at (1,0), (-1,0), (0,1), (0,-1) um around (3, 4) um, and four
    // from above around (5, 4): barycentres 3,4 and 5,4, AP of all |(4, 4)| = 5.657 um;
    // each reading 1 um from its side's barycentre: l_bar 1, S_l 0, RP 1 um; reversal -2 um
    // in x: 2 um. Theta: +10 / -10 arcsec about +30 from below, about 10 from above.
    let mut r = Vec::new();
    for (a, cx, ct) in [(Approach::FromBelow, 3.0, 30.0), (Approach::FromAbove, 5.0, 10.0)] {
        for (k, (dx, dy)) in [(1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)].into_iter().enumerate() {
            let dt = if k % 2 == 0 { 10.0 } else { -10.0 };
            r.push(reading(0, a, cx + dx, 4.0 + dy, ct + dt));
        }
    }
    let quiet = PoseSigma { xy_mm: 1e-9, theta_rad: 1e-12 };
    let s = summarize("1x8", "calibrated", &r, &quiet).unwrap();
    let p = &s.poses[0];
    assert_eq!(p.label, "P1");
    assert!((p.ap_um - 32f64.sqrt()).abs() < 1e-9, "{}", p.ap_um);
    assert!((p.ap_arcsec - 20.0).abs() < 1e-9, "{}", p.ap_arcsec);
    assert!((p.rp_um - 1.0).abs() < 1e-9, "{}", p.rp_um);
    // theta about each side's barycentre: +-10, sum of squares 8 x 100 over 8 - 2 dof.
    assert!((p.rp_arcsec - 3.0 * (800.0f64 / 6.0).sqrt()).abs() < 1e-6, "{}", p.rp_arcsec);
    assert!((p.reversal_um.unwrap() - 2.0).abs() < 1e-9);
    assert!((p.reversal_arcsec.unwrap() - 20.0).abs() < 1e-9);
    assert_eq!(s.overall.readings, 8);
    // One side only: no reversal.
    let s1 = summarize("1x4", "calibrated", &r[..4], &quiet).unwrap();
    assert_eq!(s1.poses[0].reversal_um, None);
}

#[test]
fn rp_of_a_gaussian_matches_the_rayleigh_formula_and_a_monte_carlo() {
    // Isotropic: E l = s sqrt(pi/2), sd = s sqrt(2 - pi/2).
    let s = 2.0;
    assert!((rp_of_covariance([[s * s, 0.0], [0.0, s * s]]) - rp_of_isotropic(s)).abs() < 1e-12);
    assert!((rp_of_isotropic(1.0) - 3.218_73).abs() < 1e-5, "{}", rp_of_isotropic(1.0));
    // Anisotropic and correlated, against a seeded Monte Carlo of the ISO formula.
    let c = [[4.0, 1.5], [1.5, 1.0]];
    let l = nalgebra::Matrix2::new(c[0][0], c[0][1], c[1][0], c[1][1]).cholesky().unwrap().l();
    let mut rng = crate::rng::seeded(9);
    let d: Vec<f64> = (0..200_000)
        .map(|_| {
            let z = nalgebra::Vector2::new(crate::rng::normal(&mut rng), crate::rng::normal(&mut rng));
            (l * z).norm()
        })
        .collect();
    let mean = d.iter().sum::<f64>() / d.len() as f64;
    let sd = (d.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (d.len() - 1) as f64).sqrt();
    let want = mean + 3.0 * sd;
    assert!((rp_of_covariance(c) / want - 1.0).abs() < 0.01, "{} vs {want}", rp_of_covariance(c));
}

#[test]
fn the_tracker_share_is_sigma_over_root_n_and_noise_alone_is_not_called_the_stage() {
    // Readings of a perfect stage with tracker noise only: the stage's RP is not resolved,
    // AP sits within its uncertainty, RP near the tracker's own.
    let sigma = PoseSigma::tracker_um(10.0, 28.0);
    let mut rng = crate::rng::seeded(4);
    let mut r = Vec::new();
    for k in 0..60 {
        let a = Approach::of_cycle(k);
        let n = |rng: &mut crate::rng::Rng| crate::rng::normal(rng);
        let (dx, dy) = (5.0 * n(&mut rng), 5.0 * n(&mut rng));
        let dt = sigma.theta_rad.to_degrees() * 3600.0 * n(&mut rng);
        r.push(reading(0, a, dx, dy, dt));
    }
    let s = summarize("1x60", "calibrated", &r, &sigma).unwrap();
    let p = &s.poses[0];
    assert!((p.ap_tracker_um - 50f64.sqrt() / 60f64.sqrt()).abs() < 1e-9, "{}", p.ap_tracker_um);
    assert!(p.ap_um < p.ap_agreement_um(), "{} vs {}", p.ap_um, p.ap_agreement_um());
    assert!(!p.rp_stage_resolved && !p.rp_stage_arcsec_resolved, "{p:?}");
    assert!((p.rp_um / p.rp_tracker_um - 1.0).abs() < 0.25, "{} vs {}", p.rp_um, p.rp_tracker_um);
    assert!(summarize("0x0", "calibrated", &[], &sigma).is_none());
}

#[test]
fn chi_square_quantiles_match_the_tables() {
    // Tables (Abramowitz and Stegun 26.4; NIST/SEMATECH e-Handbook 1.3.6.7.4).
    assert!((normal_quantile(0.975) - 1.959_964).abs() < 1e-6);
    assert!((normal_quantile(0.01) + 2.326_348).abs() < 1e-6);
    for (p, nu, want) in
        [(0.05, 10.0, 3.940), (0.95, 10.0, 18.307), (0.05, 30.0, 18.493), (0.95, 30.0, 43.773), (0.05, 56.0, 39.801)]
    {
        let got = chi2_quantile(p, nu);
        assert!((got / want - 1.0).abs() < 0.005, "chi2({p}, {nu}) = {got}, table {want}");
    }
}

/// A pose of `cycles` readings from alternating sides: a stage scattering `stage_um` per axis
/// and `stage_arcsec`, a tracker of `sigma` on top, `trend_um` of drift in x over the test.
fn noisy_pose(
    rng: &mut crate::rng::Rng,
    pose: usize,
    cycles: usize,
    sigma: &PoseSigma,
    stage_um: f64,
    stage_arcsec: f64,
    trend_um: f64,
) -> Vec<IsoReading> {
    let (t_um, t_as) = (sigma.xy_mm * 1e3, sigma.theta_rad.to_degrees() * 3600.0);
    (0..cycles)
        .map(|k| {
            let mut n = || crate::rng::normal(rng);
            let dx = stage_um * n() + t_um * n() + trend_um * k as f64 / (cycles - 1) as f64;
            let dy = stage_um * n() + t_um * n();
            let dt = stage_arcsec * n() + t_as * n();
            reading(pose, Approach::of_cycle(k), dx, dy, dt)
        })
        .collect()
}

#[test]
fn the_stage_bound_is_never_impossible_and_covers_the_stage_in_95_of_100() {
    // 400 poses of 10 and 30 cycles on a stage of 0 (tracker alone) or 2 um per axis:
    // every bound finite and above zero, and above the stage's true RP in at least 93 %.
    let sigma = PoseSigma::tracker_um(10.0, 28.0);
    let mut rng = crate::rng::seeded(21);
    for (stage_um, stage_as) in [(0.0, 0.0), (2.0, 12.0)] {
        let (want, want_t) = (rp_of_isotropic(stage_um), 3.0 * stage_as);
        for cycles in [10, 30] {
            let (mut covered, mut covered_t, trials) = (0, 0, 200);
            for _ in 0..trials {
                let r = noisy_pose(&mut rng, 0, cycles, &sigma, stage_um, stage_as, 0.0);
                let p = summarize("1xC", "calibrated", &r, &sigma).unwrap().poses.remove(0);
                for v in [p.rp_stage_bound_um, p.rp_stage_bound_arcsec, p.rp_stage_um, p.rp_stage_arcsec] {
                    assert!(v.is_finite() && v >= 0.0, "{p:?}");
                }
                assert!(p.rp_stage_bound_um > 0.0 && p.rp_stage_bound_arcsec > 0.0, "{p:?}");
                assert!(p.stage_rp_text() != "< 0.0", "{}", p.stage_rp_text());
                covered += usize::from(p.rp_stage_bound_um >= want);
                covered_t += usize::from(p.rp_stage_bound_arcsec >= want_t);
                if stage_um == 0.0 {
                    // The tracker alone is called resolved in about 5 % of samples at most.
                    assert!(p.rp_stage_bound_um >= p.rp_stage_um);
                }
            }
            assert!(covered * 100 >= 93 * trials && covered_t * 100 >= 93 * trials, "{covered} {covered_t}");
        }
    }
}

#[test]
fn the_all_row_is_no_tighter_than_its_poses_and_drift_and_reversal_are_resolved() {
    let sigma = PoseSigma::tracker_um(2.0, 28.0);
    let mut rng = crate::rng::seeded(5);
    // P1 quiet, P2 scattering 3 um per axis and drifting 20 um in x over 30 cycles.
    let mut r = noisy_pose(&mut rng, 0, 30, &sigma, 0.0, 0.0, 0.0);
    r.extend(noisy_pose(&mut rng, 1, 30, &sigma, 3.0, 0.0, 20.0));
    let s = summarize("2x30", "calibrated", &r, &sigma).unwrap();
    let (p1, p2, o) = (&s.poses[0], &s.poses[1], &s.overall);
    assert!(p2.rp_stage_resolved && o.rp_stage_resolved, "{p2:?}");
    assert!(o.rp_stage_um >= p2.rp_stage_um && o.rp_stage_bound_um >= p1.rp_stage_bound_um.max(p2.rp_stage_bound_um));
    assert!(p2.drift_resolved() && !p1.drift_resolved(), "{p1:?} {p2:?}");
    let (d, u) = (p2.drift_um.unwrap(), p2.drift_se_um.unwrap());
    assert!((d - 20.0).abs() < 3.0 * u, "drift {d} +- {u}");
    assert!(o.drift_resolved());
    // A side offset in orientation of 60 arcsec on a 1 um, 8 arcsec tracker: resolved in
    // orientation, not in position.
    let mut r = noisy_pose(&mut rng, 0, 30, &sigma, 0.0, 0.0, 0.0);
    for x in r.iter_mut().filter(|x| x.approach == Approach::FromAbove) {
        x.obs.measured.theta -= (60.0f64 / 3600.0).to_radians();
    }
    let p = summarize("1x30", "calibrated", &r, &sigma).unwrap().poses.remove(0);
    assert!(p.reversal_resolved_arcsec() && !p.reversal_resolved_um(), "{p:?}");
    assert!((p.reversal_arcsec.unwrap() - 60.0).abs() < 3.0 * p.reversal_se_arcsec.unwrap());
    // One reading a side: nothing known of the repeatability.
    let p = summarize("1x2", "calibrated", &r[..2], &sigma).unwrap().poses.remove(0);
    assert_eq!(p.stage_rp_text(), "unknown");
}
