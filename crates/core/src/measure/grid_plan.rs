//! Grid plans (paper Fig. 7 and extensions): which poses to command, in which order, and
//! the joint commands that reach them. Every target is checked for reach and conditioning
//! (model::workspace::check_pose) before anything is commanded.

use crate::model::kinematics::Prepared;
use crate::model::workspace::{Checker, DEFAULT_MAX_COND, PoseCheck};
use crate::model::{Joints, Params, Pose, THETA0_DEG};
use serde::{Deserialize, Serialize};

/// One layer of a plan: a square lattice clipped to a circle, at one orientation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlanLayer {
    /// Radius of the circle centred on the origin (mm); lattice points with
    /// `x^2 + y^2 <= r^2` are kept.
    pub radius_mm: f64,
    /// Lattice step (mm).
    pub step_mm: f64,
    /// Platform orientation of every target of the layer (deg).
    pub theta_deg: f64,
    /// Shift of the lattice from the origin (mm): `(0, 0)` for the paper's plan; a half
    /// step gives an interleaved validation set.
    pub offset_mm: [f64; 2],
}

impl PlanLayer {
    /// Lattice points inside the circle, in serpentine order: rows by increasing y, x
    /// increasing on even rows and decreasing on odd ones (moves stay one step long).
    pub fn targets(&self) -> Vec<Pose> {
        let mut out = Vec::new();
        if !(self.step_mm > 0.0 && self.radius_mm >= 0.0) {
            return out;
        }
        let r2 = self.radius_mm * self.radius_mm * (1.0 + 1e-12) + 1e-12;
        let n = (self.radius_mm / self.step_mm).ceil() as i64 + 1;
        let mut row = 0usize;
        for j in -n..=n {
            let y = self.offset_mm[1] + j as f64 * self.step_mm;
            let mut xs: Vec<f64> =
                (-n..=n).map(|i| self.offset_mm[0] + i as f64 * self.step_mm).filter(|x| x * x + y * y <= r2).collect();
            if xs.is_empty() {
                continue;
            }
            if row % 2 == 1 {
                xs.reverse();
            }
            row += 1;
            out.extend(xs.into_iter().map(|x| Pose::from_deg(x, y, self.theta_deg)));
        }
        out
    }
}

/// A grid plan: layers visited in order; every other layer is walked backwards so that
/// the move from one layer to the next starts where the last one ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GridPlan {
    pub layers: Vec<PlanLayer>,
    /// Largest J1 condition number accepted for a target.
    pub max_cond: f64,
}

impl GridPlan {
    /// The paper's Fig. 7 plan: 10 mm circle, 2.5 mm step, theta0 = 60 deg (49 targets).
    pub fn paper() -> GridPlan {
        GridPlan::new(10.0, 2.5, &[THETA0_DEG])
    }

    /// One circle and step at several absolute orientations (deg).
    pub fn new(radius_mm: f64, step_mm: f64, thetas_deg: &[f64]) -> GridPlan {
        GridPlan {
            layers: thetas_deg
                .iter()
                .map(|&theta_deg| PlanLayer { radius_mm, step_mm, theta_deg, offset_mm: [0.0, 0.0] })
                .collect(),
            max_cond: DEFAULT_MAX_COND,
        }
    }

    /// The same circle at theta0 + each offset (deg): `&[0.0, -3.0, 3.0]` makes beta and l3
    /// observable (docs/model.md#grid-plan).
    pub fn with_theta_offsets(radius_mm: f64, step_mm: f64, offsets_deg: &[f64]) -> GridPlan {
        let thetas: Vec<f64> = offsets_deg.iter().map(|o| THETA0_DEG + o).collect();
        GridPlan::new(radius_mm, step_mm, &thetas)
    }

    /// The paper's plan plus theta0 +- 3 deg (147 targets).
    pub fn paper_three_orientations() -> GridPlan {
        GridPlan::with_theta_offsets(10.0, 2.5, &[0.0, -3.0, 3.0])
    }

    /// A validation plan interleaved with `self`: every layer shifted by half a step in x and y.
    pub fn interleaved(&self) -> GridPlan {
        let mut p = self.clone();
        for l in &mut p.layers {
            l.offset_mm = [l.offset_mm[0] + 0.5 * l.step_mm, l.offset_mm[1] + 0.5 * l.step_mm];
        }
        p
    }

    /// A sparser validation plan: the interleaved lattice (half a grid step off the grid) with
    /// every `stride`-th point kept in x and in y, so every target stays half a step from the
    /// grid's; `stride` 1 is [`GridPlan::interleaved`].
    pub fn validation(&self, stride: usize) -> GridPlan {
        let mut p = self.interleaved();
        for l in &mut p.layers {
            l.step_mm *= stride.max(1) as f64;
        }
        p
    }

    /// Add a layer (an extra radius or orientation).
    pub fn push_layer(&mut self, layer: PlanLayer) {
        self.layers.push(layer);
    }

    /// All targets in visiting order (unchecked).
    pub fn targets(&self) -> Vec<Pose> {
        let mut out = Vec::new();
        for (k, layer) in self.layers.iter().enumerate() {
            let mut t = layer.targets();
            if k % 2 == 1 {
                t.reverse();
            }
            out.extend(t);
        }
        out
    }

    /// Check every target with `params` and compute its joint command by IK with `params`.
    /// Nothing is dropped silently: each rejected target is in the report with its reason.
    pub fn commands(&self, params: &Params) -> PlanReport {
        let mut accepted = Vec::new();
        let mut rejected = Vec::new();
        // One checker and one IK kernel for the whole plan (the stage's trigonometry once).
        let (checker, kernel) = (Checker::new(params), Prepared::new(params));
        for (index, target) in self.targets().into_iter().enumerate() {
            match command_target(&checker, &kernel, &target, self.max_cond) {
                Ok((q, check)) => accepted.push(PlannedMove { index, target, q, check }),
                Err(reason) => rejected.push(RejectedTarget { index, target, reason }),
            }
        }
        PlanReport { accepted, rejected, max_cond: self.max_cond }
    }
}

/// Check one target and command it, or say why not.
fn command_target(
    checker: &Checker,
    kernel: &Prepared,
    target: &Pose,
    max_cond: f64,
) -> Result<(Joints, PoseCheck), String> {
    let check = checker.check(target).map_err(|e| e.to_string())?;
    if !check.same_mode_as_home {
        return Err("on the far side of a parallel singularity (det J1 has the other sign than at home)".into());
    }
    if check.reach_margin_mm <= 0.0 {
        return Err(format!("out of reach by {:.4} mm", -check.reach_margin_mm));
    }
    if check.cond > max_cond {
        return Err(format!("J1 condition number {:.1} exceeds the limit {max_cond:.1}", check.cond));
    }
    let q = kernel.inverse(target).map_err(|e| e.to_string())?;
    Ok((q, check))
}

/// A target that passed the checks, with its joint command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannedMove {
    /// Position in the plan's visiting order (counting rejected targets too).
    pub index: usize,
    pub target: Pose,
    /// Joint command (mm), by IK with the plan's parameter set.
    pub q: Joints,
    pub check: PoseCheck,
}

/// A target that will not be commanded, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct RejectedTarget {
    pub index: usize,
    pub target: Pose,
    pub reason: String,
}

/// The checked plan.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanReport {
    pub accepted: Vec<PlannedMove>,
    pub rejected: Vec<RejectedTarget>,
    pub max_cond: f64,
}

impl PlanReport {
    /// Longest single joint move between consecutive accepted targets (mm).
    pub fn longest_move_mm(&self) -> f64 {
        self.accepted
            .windows(2)
            .map(|w| (0..3).map(|k| (w[1].q.0[k] - w[0].q.0[k]).abs()).fold(0.0, f64::max))
            .fold(0.0, f64::max)
    }

    /// Sum over consecutive accepted targets of the largest joint move (mm): the time the
    /// plan spends moving, for sliders that move together.
    pub fn total_move_mm(&self) -> f64 {
        self.accepted.windows(2).map(|w| (0..3).map(|k| (w[1].q.0[k] - w[0].q.0[k]).abs()).fold(0.0, f64::max)).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_plan_has_exactly_49_targets_all_commandable() {
        let plan = GridPlan::paper();
        assert_eq!(plan.targets().len(), 49);
        let r = plan.commands(&Params::nominal());
        assert_eq!(r.accepted.len(), 49, "{:?}", r.rejected);
        assert!(r.accepted.iter().all(|m| (m.target.theta_deg() - 60.0).abs() < 1e-12));
    }

    #[test]
    fn serpentine_order_keeps_moves_one_step_long() {
        let t = GridPlan::paper().targets();
        for w in t.windows(2) {
            let d = ((w[1].x - w[0].x).powi(2) + (w[1].y - w[0].y).powi(2)).sqrt();
            // Within a row: one step; between rows: up one row, at most to the next row's end.
            assert!(d <= 2.5 * 2.0f64.sqrt() * 1.0001 + 2.5, "jump of {d} mm from {} to {}", w[0], w[1]);
        }
        let within_row = t.windows(2).filter(|w| (w[1].y - w[0].y).abs() < 1e-12).count();
        assert_eq!(within_row, 49 - 9, "9 rows");
    }

    #[test]
    fn three_orientations_and_layer_turnaround() {
        let plan = GridPlan::paper_three_orientations();
        let t = plan.targets();
        assert_eq!(t.len(), 147);
        // The second layer starts where the first ended (same x, y; theta changes by 3 deg).
        assert!((t[48].x - t[49].x).abs() < 1e-12 && (t[48].y - t[49].y).abs() < 1e-12);
        let r = plan.commands(&Params::nominal());
        assert_eq!(r.accepted.len(), 147);
        // Serpentine beats a raster walk of the same targets (every row left to right,
        // every layer from the bottom row).
        let mut raster = r.clone();
        raster.accepted.sort_by(|a, b| {
            let key = |m: &PlannedMove| (m.target.theta, m.target.y, m.target.x);
            key(a).partial_cmp(&key(b)).unwrap()
        });
        assert!(
            r.total_move_mm() < 0.8 * raster.total_move_mm(),
            "{} vs {}",
            r.total_move_mm(),
            raster.total_move_mm()
        );
    }

    #[test]
    fn unreachable_targets_are_reported_not_dropped() {
        // At theta = 0 only 13 of the 49 targets are reachable (docs/model.md#reach-and-singularity); the rest are in
        // home's assembly mode's far side or out of reach, each with its reason.
        let plan = GridPlan::new(10.0, 2.5, &[0.0]);
        let r = plan.commands(&Params::nominal());
        assert_eq!(r.accepted.len() + r.rejected.len(), 49);
        assert!(r.rejected.len() >= 36, "{}", r.rejected.len());
        assert!(r.rejected.iter().all(|x| !x.reason.is_empty()));
        // And a plan beyond the 18 mm reach at theta0 rejects its outer ring as out of reach.
        let r = GridPlan::new(20.0, 2.5, &[60.0]).commands(&Params::nominal());
        assert!(r.rejected.iter().any(|x| x.reason.contains("out of reach")), "{:?}", r.rejected.first());
    }

    #[test]
    fn a_strided_validation_keeps_its_targets_half_a_step_off_the_grid() {
        let plan = GridPlan::paper();
        assert_eq!(plan.validation(1), plan.interleaved());
        let (all, sparse) = (plan.interleaved().targets(), plan.validation(2).targets());
        assert!(sparse.len() < all.len() / 2 && sparse.len() >= 10, "{} of {}", sparse.len(), all.len());
        for t in &sparse {
            assert!(
                all.iter().any(|a| a.minus(t).iter().all(|d| d.abs() < 1e-9)),
                "{t} not on the interleaved lattice"
            );
        }
    }

    #[test]
    fn interleaved_plan_avoids_the_grid_points() {
        let plan = GridPlan::paper();
        let v = plan.interleaved().targets();
        assert!(!v.is_empty());
        for p in &v {
            assert!(plan.targets().iter().all(|g| (g.x - p.x).abs() > 1.0 || (g.y - p.y).abs() > 1.0));
        }
    }

    #[test]
    fn conditioning_limit_rejects() {
        let mut plan = GridPlan::paper();
        plan.max_cond = 1.0;
        let r = plan.commands(&Params::nominal());
        assert!(r.accepted.is_empty());
        assert!(r.rejected[0].reason.contains("condition number"), "{}", r.rejected[0].reason);
    }
}
