//! Two calibrations of one stage side by side, parameter by parameter, with the difference
//! in units of their combined uncertainty (`prrcal diff`): are two calibrations the same stage?
//!
//! Both parameter sets are first put into the gauges of docs/model.md#gauges (A_i on the guide-line
//! intersections, platform x axis C1 -> C2) so that equal stages give equal numbers.

use crate::model::gauge::guide_gauge;
use crate::model::params::wrap_pi;
use crate::model::{N_PARAMS, PER_CHAIN, ParamKind, ParamVector, Params, param_label};

/// One parameter of two calibrations, in display units (deg, mm).
#[derive(Debug, Clone, PartialEq)]
pub struct ParamDiff {
    /// Parameter index (paper order, chain-major).
    pub index: usize,
    pub a: f64,
    pub b: f64,
    /// Standard uncertainties; `None` where a calibration did not determine the parameter.
    pub sigma_a: Option<f64>,
    pub sigma_b: Option<f64>,
}

impl ParamDiff {
    pub fn label(&self) -> String {
        param_label(self.index)
    }

    pub fn unit(&self) -> &'static str {
        ParamKind::ALL[self.index % PER_CHAIN].display_unit()
    }

    /// `b - a` (angles wrapped to (-180, 180] deg).
    pub fn diff(&self) -> f64 {
        let d = self.b - self.a;
        if ParamKind::ALL[self.index % PER_CHAIN].is_angle() { wrap_pi(d.to_radians()).to_degrees() } else { d }
    }

    /// Combined uncertainty `sqrt(sigma_a^2 + sigma_b^2)`, when both are known.
    pub fn sigma(&self) -> Option<f64> {
        Some(self.sigma_a?.hypot(self.sigma_b?))
    }

    /// The difference in units of the combined uncertainty; `None` when it is unknown or zero.
    pub fn z(&self) -> Option<f64> {
        self.sigma().filter(|s| *s > 0.0).map(|s| self.diff() / s)
    }
}

/// Compare two calibrations (parameters in internal units, sigma in internal units with
/// non-finite meaning "not determined").
pub fn compare(a: &Params, sigma_a: &ParamVector, b: &Params, sigma_b: &ParamVector) -> Vec<ParamDiff> {
    let (va, vb) = (guide_gauge(a).to_vector(), guide_gauge(b).to_vector());
    let known = |s: f64, k: ParamKind| (s.is_finite() && s >= 0.0).then(|| k.to_display(s));
    (0..N_PARAMS)
        .map(|j| {
            let k = ParamKind::ALL[j % PER_CHAIN];
            ParamDiff {
                index: j,
                a: k.to_display(va[j]),
                b: k.to_display(vb[j]),
                sigma_a: known(sigma_a[j], k),
                sigma_b: known(sigma_b[j], k),
            }
        })
        .collect()
}

/// The parameters whose difference exceeds `k` combined standard uncertainties.
pub fn significant(d: &[ParamDiff], k: f64) -> Vec<&ParamDiff> {
    d.iter().filter(|p| p.z().is_some_and(|z| z.abs() > k)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::param_index;

    #[test]
    fn equal_stages_differ_by_zero_and_gauge_is_applied() {
        let p = Params::nominal();
        // Move A_1 along its own guide and d0_1 by the same amount: the same stage.
        let mut q = p;
        let u = [q.chains[0].alpha.cos(), q.chains[0].alpha.sin()];
        q.chains[0].xa += 0.3 * u[0];
        q.chains[0].ya += 0.3 * u[1];
        q.chains[0].d0 -= 0.3;
        let s = ParamVector::repeat(0.001);
        let d = compare(&p, &s, &q, &s);
        assert!(d.iter().all(|x| x.diff().abs() < 1e-9), "{d:?}");
        assert!(significant(&d, 3.0).is_empty());
    }

    #[test]
    fn z_is_difference_over_combined_sigma() {
        let p = Params::nominal();
        let mut q = p;
        q.chains[1].l2 += 0.05;
        let mut sa = ParamVector::repeat(f64::INFINITY);
        let mut sb = sa;
        let j = param_index(1, ParamKind::L2);
        sa[j] = 0.003;
        sb[j] = 0.004;
        let d = compare(&p, &sa, &q, &sb);
        assert!((d[j].diff() - 0.05).abs() < 1e-12);
        assert!((d[j].z().unwrap() - 10.0).abs() < 1e-9);
        assert_eq!(d[0].z(), None);
        assert_eq!(significant(&d, 3.0).len(), 1);
        assert_eq!(d[j].label(), "l2_2");
    }

    #[test]
    fn angle_differences_wrap() {
        // A full turn of every beta is the same stage.
        let p = Params::nominal();
        let mut q = p;
        for c in &mut q.chains {
            c.beta += 2.0 * std::f64::consts::PI;
        }
        let s = ParamVector::repeat(1e-5);
        assert!(compare(&p, &s, &q, &s).iter().all(|d| d.diff().abs() < 1e-9));
        let d = ParamDiff { index: 0, a: 359.99, b: 0.01, sigma_a: Some(0.01), sigma_b: None };
        assert!((d.diff() - 0.02).abs() < 1e-9, "{}", d.diff());
        assert_eq!(d.z(), None);
    }
}
