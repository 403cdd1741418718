//! The predicted post-calibration uncertainty over the workspace: `Cov(dX) = J C J^T` at
//! every node, from a parameter covariance `C` (the identification's, or a plan's
//! prediction), with the reach limit and the closeness to singularity to draw over it.

use super::colormap::legend_ticks;
use super::contour::contour;
use super::error::AnalysisError;
use super::figures::Overlay;
use super::maps::ScalarField;
use super::region::MapArea;
use crate::model::workspace::reach_margin_mm;
use crate::model::{ParamMatrix, Params, PoseModel};

/// Standard deviations of the pose error at one node.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseSd {
    pub dx_mm: f64,
    pub dy_mm: f64,
    pub dtheta: f64,
}

impl PoseSd {
    /// RMS of the position error, `sqrt(var dx + var dy)` (mm).
    pub fn dp_mm(&self) -> f64 {
        self.dx_mm.hypot(self.dy_mm)
    }
}

/// Predicted uncertainty on a lattice, with J1's condition number and the reach margin at
/// every node (for the overlays).
#[derive(Debug, Clone, PartialEq)]
pub struct UncertaintyMap {
    pub xs: Vec<f64>,
    pub ys: Vec<f64>,
    pub theta: f64,
    /// `None` outside the region.
    pub sd: Vec<Option<PoseSd>>,
    /// Condition number of J1 where the pose is reachable, infinite elsewhere.
    pub cond: Vec<f64>,
    /// Distance to the reach limit (mm), negative beyond it (defined everywhere).
    pub reach_margin_mm: Vec<f64>,
}

impl UncertaintyMap {
    /// Propagate `cov` to the pose error at every node of the region.
    pub fn new(p: &Params, region: &MapArea, cov: &ParamMatrix) -> Result<UncertaintyMap, AnalysisError> {
        if cov.iter().any(|v| !v.is_finite()) {
            return Err(AnalysisError::NonFiniteScenario { what: "covariance".into() });
        }
        let l = &region.lattice;
        let n = l.nx * l.ny;
        let mut m = UncertaintyMap {
            xs: l.xs(),
            ys: l.ys(),
            theta: l.theta,
            sd: vec![None; n],
            cond: vec![f64::INFINITY; n],
            reach_margin_mm: vec![0.0; n],
        };
        for iy in 0..l.ny {
            for ix in 0..l.nx {
                let pose = l.pose(ix, iy);
                let k = iy * l.nx + ix;
                m.reach_margin_mm[k] = reach_margin_mm(p, &pose);
                if let Ok(pm) = PoseModel::at(p, &pose) {
                    m.cond[k] = pm.cond();
                }
            }
        }
        for (ix, iy, pose) in region.nodes(p) {
            let Some(j) = PoseModel::at(p, &pose)?.error_jacobian() else { continue };
            let c = j * cov * j.transpose();
            // Clamp rounding below zero: a variance is never negative.
            let sd = |i: usize| c[(i, i)].max(0.0).sqrt();
            m.sd[iy * l.nx + ix] = Some(PoseSd { dx_mm: sd(0), dy_mm: sd(1), dtheta: sd(2) });
        }
        if m.sd.iter().all(Option::is_none) {
            return Err(AnalysisError::EmptyRegion { what: region.describe() });
        }
        Ok(m)
    }

    /// The RMS position uncertainty as a field in micrometres.
    pub fn dp_field_um(&self) -> ScalarField {
        ScalarField {
            xs: self.xs.clone(),
            ys: self.ys.clone(),
            values: self.sd.iter().map(|s| s.map(|s| 1000.0 * s.dp_mm())).collect(),
            label: "predicted RMS |dp| after calibration (µm)".into(),
        }
    }

    /// RMS over the region of the position uncertainty (um) and its largest value (um).
    pub fn dp_um_rms_max(&self) -> (f64, f64) {
        let v: Vec<f64> = self.sd.iter().flatten().map(|s| 1000.0 * s.dp_mm()).collect();
        let rms = (v.iter().map(|a| a * a).sum::<f64>() / v.len().max(1) as f64).sqrt();
        (rms, v.iter().fold(0.0, |m, a| m.max(*a)))
    }

    /// Largest condition number of J1 over the region's nodes.
    pub fn max_cond(&self) -> f64 {
        self.sd.iter().zip(&self.cond).filter(|(s, _)| s.is_some()).map(|(_, c)| *c).fold(1.0, f64::max)
    }

    /// The reach limit (margin 0) and a few levels of J1's condition number between the
    /// best and the worst node of the region, as lines to draw over the map.
    pub fn overlays(&self) -> Vec<Overlay> {
        let mut out = vec![Overlay {
            label: "reach limit".into(),
            colour: (200, 30, 30),
            lines: contour(&self.xs, &self.ys, &self.reach_margin_mm, 0.0),
        }];
        let conds: Vec<f64> = self.sd.iter().zip(&self.cond).filter(|(s, _)| s.is_some()).map(|(_, c)| *c).collect();
        let lo = conds.iter().fold(f64::INFINITY, |m, c| m.min(*c));
        let hi = conds.iter().fold(0.0f64, |m, c| m.max(*c));
        if hi > lo {
            for (k, level) in legend_ticks(lo, hi, 3).into_iter().filter(|l| *l > lo && *l < hi).enumerate() {
                let lines = contour(&self.xs, &self.ys, &self.cond, level);
                if !lines.is_empty() {
                    // Orange, magenta, black: visible on every viridis colour and on the white legend.
                    let g = [(255, 140, 0), (230, 0, 230), (0, 0, 0)][k.min(2)];
                    out.push(Overlay { label: format!("J1 condition {level}"), colour: g, lines });
                }
            }
        }
        out.retain(|o| !o.lines.is_empty());
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{N_PARAMS, PER_CHAIN, ParamKind, THETA0_DEG};

    fn diag(angle_deg: f64, length_mm: f64) -> ParamMatrix {
        ParamMatrix::from_fn(|i, j| {
            if i != j {
                0.0
            } else if ParamKind::ALL[i % PER_CHAIN].is_angle() {
                angle_deg.to_radians().powi(2)
            } else {
                length_mm * length_mm
            }
        })
    }

    #[test]
    fn propagation_matches_sampling_free_formula_and_scales() {
        let p = Params::nominal();
        let r = MapArea::workspace_with_step(THETA0_DEG.to_radians(), 4.0).unwrap();
        let m1 = UncertaintyMap::new(&p, &r, &diag(0.001, 0.001)).unwrap();
        let m2 = UncertaintyMap::new(&p, &r, &diag(0.002, 0.002)).unwrap();
        let (a, b) = (m1.dp_um_rms_max(), m2.dp_um_rms_max());
        assert!((b.0 / a.0 - 2.0).abs() < 1e-9, "{a:?} {b:?}");
        // At home: var dx = sum_j J_0j^2 sigma_j^2.
        let j = PoseModel::at(&p, &crate::model::home()).unwrap().error_jacobian().unwrap();
        let c = diag(0.001, 0.001);
        let want: f64 = (0..N_PARAMS).map(|k| j[(0, k)].powi(2) * c[(k, k)]).sum::<f64>().sqrt();
        let home = m1.sd[(m1.ys.len() / 2) * m1.xs.len() + m1.xs.len() / 2].unwrap();
        assert!((home.dx_mm - want).abs() < 1e-15, "{} vs {want}", home.dx_mm);
    }

    #[test]
    fn overlays_draw_the_reach_limit_and_conditioning() {
        let p = Params::nominal();
        let r = MapArea::workspace_with_step(THETA0_DEG.to_radians(), 2.0).unwrap();
        let m = UncertaintyMap::new(&p, &r, &diag(0.001, 0.001)).unwrap();
        let o = m.overlays();
        assert_eq!(o[0].label, "reach limit");
        // The reach limit passes outside the 18 mm disc everywhere
        // (docs/model.md#reach-and-singularity) and within 36 mm.
        for line in &o[0].lines {
            for (x, y) in line {
                let r = x.hypot(*y);
                assert!((17.0..36.5).contains(&r), "({x}, {y})");
            }
        }
        assert!(o.len() >= 2, "no conditioning contour: {:?}", o.iter().map(|x| &x.label).collect::<Vec<_>>());
        assert!(m.max_cond() < 50.0);
        assert!(UncertaintyMap::new(&p, &r, &ParamMatrix::from_element(f64::NAN)).is_err());
    }
}
