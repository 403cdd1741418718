//! Where an analysis looks: a square lattice of positions at one orientation, cut to a
//! circle if asked, and to the poses the stage can be commanded to (reach, assembly mode,
//! J1 conditioning). Lattice nodes outside the region carry no value (`None`), never NaN.

use super::error::AnalysisError;
use crate::model::workspace::{Checker, DEFAULT_MAX_COND};
use crate::model::{Params, Pose, THETA0_DEG};
use rayon::prelude::*;

/// A square lattice of positions (mm) at one orientation `theta` (rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lattice {
    pub x_min_mm: f64,
    pub y_min_mm: f64,
    pub step_mm: f64,
    pub nx: usize,
    pub ny: usize,
    pub theta: f64,
}

impl Lattice {
    /// The lattice centred on the origin with nodes at multiples of `step_mm` out to
    /// `half_width_mm` in x and y.
    pub fn centred(half_width_mm: f64, step_mm: f64, theta: f64) -> Result<Lattice, AnalysisError> {
        if !(step_mm.is_finite() && step_mm > 0.0) {
            return Err(AnalysisError::BadRegion(format!("step {step_mm} mm; expected a positive step")));
        }
        if !(half_width_mm.is_finite() && half_width_mm >= 0.0) {
            return Err(AnalysisError::BadRegion(format!(
                "half width {half_width_mm} mm; expected a non-negative width"
            )));
        }
        if !theta.is_finite() {
            return Err(AnalysisError::BadRegion(format!("orientation {theta} rad; expected a finite angle")));
        }
        // Tolerance so that 10 / 2.5 gives 4 steps, not 3.9999.
        let k = (half_width_mm / step_mm + 1e-9).floor() as usize;
        let n = 2 * k + 1;
        if n > 2001 {
            return Err(AnalysisError::BadRegion(format!("{n} x {n} nodes; expected at most 2001 per side")));
        }
        let min = -(k as f64) * step_mm;
        Ok(Lattice { x_min_mm: min, y_min_mm: min, step_mm, nx: n, ny: n, theta })
    }

    /// x of column `ix` (mm).
    pub fn x(&self, ix: usize) -> f64 {
        self.x_min_mm + ix as f64 * self.step_mm
    }

    /// y of row `iy` (mm).
    pub fn y(&self, iy: usize) -> f64 {
        self.y_min_mm + iy as f64 * self.step_mm
    }

    /// Column x values.
    pub fn xs(&self) -> Vec<f64> {
        (0..self.nx).map(|i| self.x(i)).collect()
    }

    /// Row y values.
    pub fn ys(&self) -> Vec<f64> {
        (0..self.ny).map(|i| self.y(i)).collect()
    }

    /// Pose at a node.
    pub fn pose(&self, ix: usize, iy: usize) -> Pose {
        Pose::new(self.x(ix), self.y(iy), self.theta)
    }
}

/// The area a map covers: a lattice cut to what the analysis should look at (the accuracy
/// regions of an identification are `identify::Region`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapArea {
    pub lattice: Lattice,
    /// Keep only nodes with `x^2 + y^2 <= r^2` (the paper's Fig. 7 circle), if set.
    pub radius_mm: Option<f64>,
    /// Largest J1 condition number a node may have.
    pub max_cond: f64,
}

impl MapArea {
    /// The paper's Fig. 7 mapping: circle of radius 10 mm, step 2.5 mm, at theta0 (49 points).
    pub fn paper_grid() -> MapArea {
        MapArea::circle(10.0, 2.5, THETA0_DEG.to_radians()).expect("constant lattice is valid")
    }

    /// A circle of positions on a square lattice at orientation `theta`.
    pub fn circle(radius_mm: f64, step_mm: f64, theta: f64) -> Result<MapArea, AnalysisError> {
        Ok(MapArea {
            lattice: Lattice::centred(radius_mm, step_mm, theta)?,
            radius_mm: Some(radius_mm),
            max_cond: DEFAULT_MAX_COND,
        })
    }

    /// The whole reachable workspace at orientation `theta`: every node of a 1 mm lattice
    /// over +-40 mm (the reach at theta0 ends at 35 mm) that can be commanded.
    pub fn workspace(theta: f64) -> Result<MapArea, AnalysisError> {
        MapArea::workspace_with_step(theta, 1.0)
    }

    /// [`MapArea::workspace`] on a lattice of another step.
    pub fn workspace_with_step(theta: f64, step_mm: f64) -> Result<MapArea, AnalysisError> {
        Ok(MapArea { lattice: Lattice::centred(40.0, step_mm, theta)?, radius_mm: None, max_cond: DEFAULT_MAX_COND })
    }

    /// Does the region hold this node (inside the circle and commandable with `p`)?
    pub fn contains(&self, p: &Params, pose: &Pose) -> bool {
        self.contains_checked(&Checker::new(p), pose)
    }

    /// Inside the circle (if any)?
    pub fn in_circle(&self, pose: &Pose) -> bool {
        self.radius_mm.is_none_or(|r| pose.x * pose.x + pose.y * pose.y <= r * r + 1e-9)
    }

    /// [`MapArea::contains`] with the stage's checker built once.
    pub fn contains_checked(&self, checker: &Checker, pose: &Pose) -> bool {
        self.in_circle(pose) && checker.commandable(pose, self.max_cond)
    }

    /// Every lattice node `(ix, iy, pose)`, row by row, inside or outside the region.
    pub fn lattice_nodes(&self) -> Vec<(usize, usize, Pose)> {
        let l = &self.lattice;
        (0..l.ny).flat_map(|iy| (0..l.nx).map(move |ix| (ix, iy, l.pose(ix, iy)))).collect()
    }

    /// The nodes of the region, `(ix, iy, pose)`, row by row (checked in parallel; the
    /// order is the lattice's whatever the thread count).
    pub fn nodes(&self, p: &Params) -> Vec<(usize, usize, Pose)> {
        let checker = Checker::new(p);
        self.lattice_nodes().into_par_iter().filter(|(_, _, pose)| self.contains_checked(&checker, pose)).collect()
    }

    /// A short description for messages and titles.
    pub fn describe(&self) -> String {
        let l = &self.lattice;
        let shape = match self.radius_mm {
            Some(r) => format!("circle r {r} mm"),
            None => format!("reachable workspace within +-{:.0} mm", -l.x_min_mm),
        };
        format!("{shape}, step {} mm, theta {:.2} deg", l.step_mm, l.theta.to_degrees())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_grid_has_49_commandable_points() {
        let r = MapArea::paper_grid();
        assert_eq!(r.lattice.nx, 9);
        assert_eq!(r.nodes(&Params::nominal()).len(), 49);
    }

    #[test]
    fn workspace_is_bounded_by_reach() {
        // The 18 mm disc is reachable at theta0 (docs/model.md#reach-and-singularity), so every node inside it is kept;
        // the lattice corners are not, and nothing is beyond 36 mm (the reach ends at 35 mm).
        let p = Params::nominal();
        let r = MapArea::workspace_with_step(THETA0_DEG.to_radians(), 2.0).unwrap();
        let nodes = r.nodes(&p);
        let inside = nodes.iter().filter(|(_, _, q)| q.x.hypot(q.y) <= 17.9).count();
        let expect = (-8..=8).flat_map(|i| (-8..=8).map(move |j| (i, j))).filter(|&(i, j)| {
            let (x, y) = (2.0 * i as f64, 2.0 * j as f64);
            x.hypot(y) <= 17.9
        });
        assert_eq!(inside, expect.count());
        assert!(!r.contains(&p, &r.lattice.pose(0, 0)));
        assert!(nodes.iter().all(|(_, _, q)| q.x.hypot(q.y) < 36.0));
    }

    #[test]
    fn bad_lattices_are_refused() {
        assert!(Lattice::centred(10.0, 0.0, 1.0).is_err());
        assert!(Lattice::centred(f64::NAN, 1.0, 1.0).is_err());
        assert!(Lattice::centred(10.0, 1.0, f64::INFINITY).is_err());
        assert!(Lattice::centred(1e6, 1e-3, 1.0).is_err());
    }
}
