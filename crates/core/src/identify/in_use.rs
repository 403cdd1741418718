//! The error predicted for the stage in use, not only as the grid saw it.
//!
//! A calibration identifies the stage as its grid approached it: from below, at the grid's
//! time. In use the stage is approached from either side and runs on for hours. What that
//! adds is known where the stage's non-geometric terms are (a simulated stage's knobs):
//!
//! - reversal: approached from above, every effective joint sits one reversal higher than
//!   from below, the same as each encoder offset d0 that much larger (an equal shift of the
//!   three joints is mostly a rotation of the platform: about 7.4 arcsec per um here);
//! - drift: every linkage l2 grows by the drift rate times the hours since the grid;
//! - repeatability: a fresh settle scatter on every move, through the d0 columns of J.
//!
//! The first two are a known shift `delta` of the parameters, so a calibration error
//! e ~ N(0, Sigma) becomes e + delta: the lattice mean square is the non-central form
//! (L z + delta)^T M (L z + delta) (Sigma = L L^T, z standard normal, M the mean of J^T J),
//! plus the scatter's mean square. Its expectation is tr(M Sigma) + delta^T M delta + the
//! scatter's; its 95 % percentile comes from seeded draws of z, as the grid-time bound's does.

use super::covariance::ParamCovariance;
use super::uncertainty::{PredictedError, Region, predict_shifted, region_jacobians};
use crate::model::{N_CHAINS, N_PARAMS, PER_CHAIN, ParamKind, ParamVector, Params};
use nalgebra::SMatrix;

/// What use adds to a calibration's own error, per joint and per linkage.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct InUse {
    /// Change of every effective joint from the grid's (mm): the reversal when approached
    /// from above, 0 from below.
    pub joint_shift_mm: f64,
    /// Growth of every linkage since the grid (mm): the drift rate times the hours.
    pub linkage_shift_mm: f64,
    /// Per-joint settle scatter of one move, 1 sigma (mm): repeatability and the encoder's
    /// count.
    pub joint_sd_mm: f64,
}

impl InUse {
    /// Nothing added: the stage as the grid saw it.
    pub fn none() -> InUse {
        InUse::default()
    }

    /// Does use add nothing?
    pub fn is_none(&self) -> bool {
        self.joint_shift_mm == 0.0 && self.linkage_shift_mm == 0.0 && self.joint_sd_mm == 0.0
    }

    /// The known shift of the parameters (d0 by the joint shift, l2 by the linkage growth).
    pub fn shift(&self) -> ParamVector {
        let mut d = ParamVector::zeros();
        for i in 0..N_CHAINS {
            d[i * PER_CHAIN + ParamKind::D0.offset()] = self.joint_shift_mm;
            d[i * PER_CHAIN + ParamKind::L2.offset()] = self.linkage_shift_mm;
        }
        d
    }
}

/// Predict the error over `region` of a stage calibrated at `p` with covariance `cov`, in
/// the use `u`.
pub fn predict_in_use(p: &Params, cov: &ParamCovariance, region: &Region, u: &InUse) -> PredictedError {
    predict_in_use_with(&region_jacobians(p, region), cov, &region.name, u)
}

/// Same, with the region's Jacobians already computed.
pub fn predict_in_use_with(
    js: &[SMatrix<f64, 3, N_PARAMS>],
    cov: &ParamCovariance,
    name: &str,
    u: &InUse,
) -> PredictedError {
    predict_shifted(js, cov, name, &u.shift(), u.joint_sd_mm * u.joint_sd_mm)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::uncertainty::{predict, sqrt_psd};
    use crate::model::{forward, inverse};
    use crate::rng::{normal, seeded};

    fn region() -> Region {
        Region { step_mm: 2.5, ..Region::disc_at_theta0(10.0) }
    }

    fn cov() -> ParamCovariance {
        ParamCovariance::from_diagonal_element(1e-6)
    }

    #[test]
    fn the_two_ways_to_the_bound_agree() {
        // Without a shift the bound is the chi-square percentile of the weighted sum (from the
        // eigenvalues); with a shift of a picometre it comes from draws of the 21 normals
        // themselves: two computations of nearly the same percentile.
        let p = Params::nominal();
        let (a, b) = (
            predict(&p, &cov(), &region()),
            predict_in_use(&p, &cov(), &region(), &InUse { joint_shift_mm: 1e-9, ..InUse::none() }),
        );
        assert!(
            (a.rms_upper95_um / b.rms_upper95_um - 1.0).abs() < 0.03,
            "{} vs {}",
            a.rms_upper95_um,
            b.rms_upper95_um
        );
        assert!((a.theta_rms_upper95_arcsec / b.theta_rms_upper95_arcsec - 1.0).abs() < 0.03);
        assert!(
            (a.figure.rms_um / b.figure.rms_um - 1.0).abs() < 1e-6
                && (a.figure.rms_arcsec / b.figure.rms_arcsec - 1.0).abs() < 1e-6
        );
    }

    #[test]
    fn a_known_shift_adds_its_own_error_as_the_exact_kinematics_give_it() {
        // No calibration error: the in-use figure is the shift's alone, which the exact
        // kinematics give independently: command each pose with p, move the true stage's
        // joints (d0 + 1 um) and linkages (l2 + 2 um), and see where its forward kinematics go.
        let p = Params::nominal();
        let u = InUse { joint_shift_mm: 1e-3, linkage_shift_mm: 2e-3, joint_sd_mm: 0.0 };
        let pred = predict_in_use(&p, &ParamCovariance::zeros(), &region(), &u);
        let mut shifted = p;
        for ch in &mut shifted.chains {
            ch.d0 += u.joint_shift_mm;
            ch.l2 += u.linkage_shift_mm;
        }
        let (mut s2, mut s2t, mut n) = (0.0, 0.0, 0.0);
        for pose in region().poses() {
            let Ok(q) = inverse(&p, &pose) else { continue };
            let moved = forward(&shifted, &q, &pose).expect("forward kinematics");
            s2 += (moved.x - pose.x).powi(2) + (moved.y - pose.y).powi(2);
            s2t += (moved.theta - pose.theta).powi(2);
            n += 1.0;
        }
        let (rms_um, rms_arcsec) = ((s2 / n).sqrt() * 1e3, (s2t / n).sqrt().to_degrees() * 3600.0);
        assert!((pred.figure.rms_um / rms_um - 1.0).abs() < 0.01, "{} against {rms_um}", pred.figure.rms_um);
        assert!(
            (pred.figure.rms_arcsec / rms_arcsec - 1.0).abs() < 0.01,
            "{} against {rms_arcsec}",
            pred.figure.rms_arcsec
        );
        // A shift with no spread is its own bound.
        assert!((pred.rms_upper95_um / pred.figure.rms_um - 1.0).abs() < 1e-9);
        // About 7.4 arcsec per um of equal joint shift (the module's note), most of the 1 um.
        assert!(rms_arcsec > 5.0, "{rms_arcsec}");
    }

    #[test]
    fn the_scatter_adds_in_quadrature_and_the_bound_covers_95_of_100_draws() {
        let p = Params::nominal();
        let u = InUse { joint_shift_mm: 1e-3, linkage_shift_mm: 0.0, joint_sd_mm: 0.5e-3 };
        let still = InUse { joint_sd_mm: 0.0, ..u };
        let (a, b) = (predict_in_use(&p, &cov(), &region(), &still), predict_in_use(&p, &cov(), &region(), &u));
        assert!(b.rms_of_mean_square_um > a.rms_of_mean_square_um);
        assert!(b.rms_upper95_um > a.rms_upper95_um);
        // The bound against fresh draws of the calibration error, shifted.
        let js = region_jacobians(&p, &region());
        let l = sqrt_psd(&cov());
        let mut rng = seeded(77);
        let (draws, mut under) = (1000, 0);
        for _ in 0..draws {
            let e = l * ParamVector::from_fn(|_, _| normal(&mut rng)) + still.shift();
            let s2: f64 = js.iter().map(|j| (j * e).fixed_rows::<2>(0).norm_squared()).sum::<f64>() / js.len() as f64;
            under += usize::from(s2.sqrt() * 1e3 <= a.rms_upper95_um);
        }
        assert!((930..=970).contains(&under), "{under} of {draws} under the bound");
    }
}
