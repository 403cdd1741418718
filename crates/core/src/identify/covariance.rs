//! The parameter covariance and how it follows a change of gauge.

use crate::model::{N_PARAMS, ParamKind, Params, gauge};
use nalgebra::SMatrix;

/// 21 x 21 parameter covariance (rad, mm).
pub type ParamCovariance = SMatrix<f64, N_PARAMS, N_PARAMS>;

/// Put a fitted stage into the guide gauge (A_i on the guide intersections, d0_i moved with
/// them: the joints-to-pose map is unchanged) and carry a covariance along (first order, the
/// gauge map differentiated numerically). The platform axis is NOT rotated: the measured
/// theta is the angle of C1C2, so the fit's beta already predict theta in that sense, and
/// rotating them would shift every predicted theta (docs/model.md#gauges).
pub fn gauge_with_covariance(p: &Params, cov: Option<&ParamCovariance>) -> (Params, Option<ParamCovariance>) {
    (gauge::guide_gauge(p), cov.map(|c| carry_covariance(p, c, gauge::guide_gauge)))
}

/// `G C G^T` with G the numerical derivative of `map` at `p`.
pub(crate) fn carry_covariance(p: &Params, c: &ParamCovariance, map: fn(&Params) -> Params) -> ParamCovariance {
    let v = p.to_vector();
    let mut jac = ParamCovariance::zeros();
    for k in 0..N_PARAMS {
        let h = if ParamKind::ALL[k % 7].is_angle() { 1e-7 } else { 1e-6 };
        let (mut vp, mut vm) = (v, v);
        vp[k] += h;
        vm[k] -= h;
        let d = (map(&p.with_vector(&vp)).to_vector() - map(&p.with_vector(&vm)).to_vector()) / (2.0 * h);
        jac.set_column(k, &d);
    }
    jac * c * jac.transpose()
}
