//! Error distribution maps (paper Figs. 6, 8, 15, 17) and error curves along the grid
//! order (Figs. 16, 18): dx, dy, |dp| and dtheta at the nodes of a lattice.
//! A node the stage cannot be commanded to, or that was not measured, holds `None`.

use super::error::AnalysisError;
use super::region::MapArea;
use crate::measure::GridObservation;
use crate::model::workspace::Checker;
use crate::model::{KinError, ParamVector, Params, Pose, forward_robust, inverse};
use rayon::prelude::*;

/// A pose deviation: measured (or predicted) minus target, what the paper calls the pose
/// error.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PoseDeviation {
    pub dx_mm: f64,
    pub dy_mm: f64,
    /// Orientation error (rad).
    pub dtheta: f64,
}

impl PoseDeviation {
    pub fn from_array(d: [f64; 3]) -> PoseDeviation {
        PoseDeviation { dx_mm: d[0], dy_mm: d[1], dtheta: d[2] }
    }

    /// Position error `|dp| = sqrt(dx^2 + dy^2)` (mm).
    pub fn dp_mm(&self) -> f64 {
        self.dx_mm.hypot(self.dy_mm)
    }

    pub fn is_finite(&self) -> bool {
        self.dx_mm.is_finite() && self.dy_mm.is_finite() && self.dtheta.is_finite()
    }
}

/// What a map shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MapQuantity {
    Dx,
    Dy,
    Dp,
    Dtheta,
}

impl MapQuantity {
    pub const ALL: [MapQuantity; 4] = [MapQuantity::Dx, MapQuantity::Dy, MapQuantity::Dp, MapQuantity::Dtheta];

    /// File-name stem (`dx`, `dy`, `dp`, `dtheta`).
    pub fn name(self) -> &'static str {
        match self {
            MapQuantity::Dx => "dx",
            MapQuantity::Dy => "dy",
            MapQuantity::Dp => "dp",
            MapQuantity::Dtheta => "dtheta",
        }
    }

    /// Label for a person, with the unit.
    pub fn label(self) -> &'static str {
        match self {
            MapQuantity::Dx => "dx (mm)",
            MapQuantity::Dy => "dy (mm)",
            MapQuantity::Dp => "|dp| = sqrt(dx² + dy²) (mm)",
            MapQuantity::Dtheta => "dθ (deg)",
        }
    }

    /// Unit of [`MapQuantity::value`].
    pub fn unit(self) -> &'static str {
        match self {
            MapQuantity::Dtheta => "deg",
            _ => "mm",
        }
    }

    /// The value a person reads: mm, or degrees for dtheta.
    pub fn value(self, e: &PoseDeviation) -> f64 {
        match self {
            MapQuantity::Dx => e.dx_mm,
            MapQuantity::Dy => e.dy_mm,
            MapQuantity::Dp => e.dp_mm(),
            MapQuantity::Dtheta => e.dtheta.to_degrees(),
        }
    }
}

/// Pose errors at the nodes of a rectilinear lattice at one orientation.
#[derive(Debug, Clone, PartialEq)]
pub struct ErrorMap {
    /// Column x values (mm), increasing.
    pub xs: Vec<f64>,
    /// Row y values (mm), increasing.
    pub ys: Vec<f64>,
    /// Orientation of every node (rad).
    pub theta: f64,
    /// Row-major (`iy * xs.len() + ix`); `None` outside the region or not measured.
    pub cells: Vec<Option<PoseDeviation>>,
}

impl ErrorMap {
    /// The error at column `ix`, row `iy`.
    pub fn get(&self, ix: usize, iy: usize) -> Option<PoseDeviation> {
        self.cells.get(iy * self.xs.len() + ix).copied().flatten()
    }

    /// Nodes holding a value: `(x_mm, y_mm, error)`.
    pub fn points(&self) -> Vec<(f64, f64, PoseDeviation)> {
        let nx = self.xs.len();
        self.cells.iter().enumerate().filter_map(|(i, c)| c.map(|e| (self.xs[i % nx], self.ys[i / nx], e))).collect()
    }

    /// Number of nodes holding a value.
    pub fn len(&self) -> usize {
        self.cells.iter().filter(|c| c.is_some()).count()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Smallest and largest value of a quantity, `None` for an empty map.
    pub fn range(&self, q: MapQuantity) -> Option<(f64, f64)> {
        self.cells.iter().flatten().map(|e| q.value(e)).fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
    }

    /// The node where a quantity is smallest: `(x_mm, y_mm, value)`.
    pub fn argmin(&self, q: MapQuantity) -> Option<(f64, f64, f64)> {
        self.points().into_iter().map(|(x, y, e)| (x, y, q.value(&e))).min_by(|a, b| a.2.total_cmp(&b.2))
    }

    /// The value at the node nearest to `(x, y)` if that node is within half a cell.
    pub fn at(&self, x_mm: f64, y_mm: f64) -> Option<PoseDeviation> {
        let near = |v: &[f64], t: f64| {
            let (i, d) = v.iter().enumerate().map(|(i, a)| (i, (a - t).abs())).min_by(|a, b| a.1.total_cmp(&b.1))?;
            let half = if v.len() > 1 { 0.5 * (v[1] - v[0]).abs() } else { 0.5 };
            (d <= half + 1e-9).then_some(i)
        };
        self.get(near(&self.xs, x_mm)?, near(&self.ys, y_mm)?)
    }

    /// One quantity as a scalar field (for heatmaps).
    pub fn field(&self, q: MapQuantity) -> ScalarField {
        ScalarField {
            xs: self.xs.clone(),
            ys: self.ys.clone(),
            values: self.cells.iter().map(|c| c.map(|e| q.value(&e))).collect(),
            label: q.label().to_string(),
        }
    }

    /// Empty lattice of a region (every cell `None`).
    fn empty(region: &MapArea) -> ErrorMap {
        let l = &region.lattice;
        ErrorMap { xs: l.xs(), ys: l.ys(), theta: l.theta, cells: vec![None; l.nx * l.ny] }
    }

    /// Predicted by the first-order model (paper Eq. 12): `dX = J(p) dq` at every node of
    /// the region (Figs. 6, 8).
    pub fn predicted(p: &Params, region: &MapArea, dq: &ParamVector) -> Result<ErrorMap, AnalysisError> {
        let mut m = ErrorMap::empty(region);
        let checker = Checker::new(p);
        // One pass per node: the region check computes the error model on its way, so it is
        // reused. Parallel over nodes; each cell is written by index, so any thread count
        // gives the same map.
        m.cells = region
            .lattice_nodes()
            .into_par_iter()
            .map(|(_, _, pose)| {
                if !region.in_circle(&pose) {
                    return None;
                }
                let (check, model) = checker.check_with_model(&pose).ok()?;
                if !check.ok(region.max_cond) {
                    return None;
                }
                Some(PoseDeviation::from_array(model.predict(dq)?)).filter(PoseDeviation::is_finite)
            })
            .collect();
        if m.is_empty() {
            return Err(AnalysisError::EmptyRegion { what: region.describe() });
        }
        Ok(m)
    }

    /// The exact errors of a stage whose true parameters are `truth` when it is driven by
    /// joints the inverse kinematics of `commanded` gives: `FK_truth(IK_commanded(X)) - X`.
    /// A node the true stage cannot reach with those joints is left `None`.
    pub fn exact(commanded: &Params, truth: &Params, region: &MapArea) -> Result<ErrorMap, AnalysisError> {
        let mut m = ErrorMap::empty(region);
        let nx = m.xs.len();
        for (ix, iy, pose) in region.nodes(commanded) {
            let q = inverse(commanded, &pose)?;
            match forward_robust(truth, &q, &pose) {
                Ok(x) => {
                    let e = PoseDeviation::from_array(x.minus(&pose));
                    if e.is_finite() {
                        m.cells[iy * nx + ix] = Some(e);
                    }
                }
                Err(KinError::NonFinite { what }) => return Err(KinError::NonFinite { what }.into()),
                Err(_) => {}
            }
        }
        if m.is_empty() {
            return Err(AnalysisError::EmptyRegion { what: region.describe() });
        }
        Ok(m)
    }

    /// A map of measured errors (Figs. 15, 17): the observations at orientation `theta`
    /// (within 1e-6 rad) placed on the rectilinear lattice their targets span.
    pub fn measured(obs: &[GridObservation], theta: f64) -> Result<ErrorMap, AnalysisError> {
        check_observations(obs)?;
        let sel: Vec<&GridObservation> = obs.iter().filter(|o| (o.target.theta - theta).abs() < 1e-6).collect();
        if sel.is_empty() {
            return Err(AnalysisError::NoObservations(format!(" at theta {:.4} deg", theta.to_degrees())));
        }
        let xs = distinct(sel.iter().map(|o| o.target.x));
        let ys = distinct(sel.iter().map(|o| o.target.y));
        let mut cells = vec![None; xs.len() * ys.len()];
        for o in sel {
            let ix = position(&xs, o.target.x);
            let iy = position(&ys, o.target.y);
            // A target measured twice: the later observation is shown (curves show both).
            cells[iy * xs.len() + ix] = Some(PoseDeviation::from_array(o.error()));
        }
        Ok(ErrorMap { xs, ys, theta, cells })
    }
}

/// Values on a rectilinear lattice (row-major, `None` where there is no value): what a
/// heatmap draws.
#[derive(Debug, Clone, PartialEq)]
pub struct ScalarField {
    pub xs: Vec<f64>,
    pub ys: Vec<f64>,
    pub values: Vec<Option<f64>>,
    /// What the values are, with the unit: `dx (mm)`.
    pub label: String,
}

impl ScalarField {
    /// Smallest and largest value, `None` when empty.
    pub fn range(&self) -> Option<(f64, f64)> {
        self.values.iter().flatten().fold(None, |acc, &v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((f64::min(lo, v), f64::max(hi, v))),
        })
    }

    /// Value at column `ix`, row `iy`.
    pub fn get(&self, ix: usize, iy: usize) -> Option<f64> {
        self.values.get(iy * self.xs.len() + ix).copied().flatten()
    }
}

/// The distinct orientations of a set of observations (rad, within 1e-6), in first-seen order.
pub fn orientations(obs: &[GridObservation]) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::new();
    for o in obs {
        if !out.iter().any(|t| (t - o.target.theta).abs() < 1e-6) {
            out.push(o.target.theta);
        }
    }
    out
}

fn check_observations(obs: &[GridObservation]) -> Result<(), AnalysisError> {
    if obs.is_empty() {
        return Err(AnalysisError::NoObservations(String::new()));
    }
    for (i, o) in obs.iter().enumerate() {
        for (what, p) in [("target", &o.target), ("measured pose", &o.measured)] {
            if !p.is_finite() {
                return Err(AnalysisError::NonFiniteObservation { index: i + 1, what: format!("{what} {p}") });
            }
        }
    }
    Ok(())
}

/// Distinct values within 1e-6 mm, sorted.
fn distinct(v: impl Iterator<Item = f64>) -> Vec<f64> {
    let mut all: Vec<f64> = v.collect();
    all.sort_by(f64::total_cmp);
    let mut out: Vec<f64> = Vec::new();
    for a in all {
        if out.last().is_none_or(|l| (a - l).abs() > 1e-6) {
            out.push(a);
        }
    }
    out
}

fn position(v: &[f64], t: f64) -> usize {
    v.iter().position(|a| (a - t).abs() <= 1e-6).unwrap_or(0)
}

/// Errors along the grid order (Figs. 16, 18): one entry per observation, as measured.
#[derive(Debug, Clone, PartialEq)]
pub struct ErrorCurves {
    /// Target of each point, in the order they were measured.
    pub targets: Vec<Pose>,
    pub errors: Vec<PoseDeviation>,
}

impl ErrorCurves {
    pub fn from_observations(obs: &[GridObservation]) -> Result<ErrorCurves, AnalysisError> {
        check_observations(obs)?;
        Ok(ErrorCurves {
            targets: obs.iter().map(|o| o.target).collect(),
            errors: obs.iter().map(|o| PoseDeviation::from_array(o.error())).collect(),
        })
    }

    /// Values of one quantity along the order.
    pub fn values(&self, q: MapQuantity) -> Vec<f64> {
        self.errors.iter().map(|e| q.value(e)).collect()
    }

    /// Largest absolute value of a quantity.
    pub fn max_abs(&self, q: MapQuantity) -> f64 {
        self.values(q).iter().fold(0.0, |m, v| m.max(v.abs()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::THETA0_DEG;
    use crate::param_errors::UniformErrors;

    fn predicted(s: UniformErrors, region: &MapArea) -> ErrorMap {
        ErrorMap::predicted(&Params::nominal(), region, &s.errors().dq).unwrap()
    }

    #[test]
    fn outside_the_region_is_none_not_nan() {
        let r = MapArea::workspace_with_step(THETA0_DEG.to_radians(), 3.0).unwrap();
        let m = predicted(UniformErrors::SmallMapped, &r);
        assert!(m.get(0, 0).is_none());
        assert!(m.len() < m.cells.len());
        assert!(m.cells.iter().flatten().all(|e| e.is_finite()));
    }

    #[test]
    fn exact_map_agrees_with_first_order_for_small_errors() {
        let p = Params::nominal();
        let s = UniformErrors::SmallMapped.errors();
        let truth = p.perturbed(&s.dq);
        let r = MapArea::paper_grid();
        let lin = ErrorMap::predicted(&p, &r, &s.dq).unwrap();
        let ex = ErrorMap::exact(&p, &truth, &r).unwrap();
        assert_eq!(lin.len(), ex.len());
        for (a, b) in lin.cells.iter().zip(&ex.cells) {
            if let (Some(a), Some(b)) = (a, b) {
                // Second-order terms of 1e-4 rad and 1e-2 mm errors: well below a micrometre.
                assert!((a.dx_mm - b.dx_mm).abs() < 2e-4 && (a.dy_mm - b.dy_mm).abs() < 2e-4, "{a:?} {b:?}");
            }
        }
    }

    #[test]
    fn measured_map_and_curves_from_observations() {
        let p = Params::nominal();
        let t = THETA0_DEG.to_radians();
        let obs: Vec<GridObservation> = [(0.0, 0.0), (2.5, 0.0), (0.0, 2.5)]
            .iter()
            .map(|&(x, y)| {
                let target = Pose::new(x, y, t);
                GridObservation {
                    target,
                    q: inverse(&p, &target).unwrap(),
                    measured: Pose::new(x + 0.01, y - 0.02, t + 1e-4),
                }
            })
            .collect();
        let m = ErrorMap::measured(&obs, t).unwrap();
        assert_eq!((m.xs.len(), m.ys.len(), m.len()), (2, 2, 3));
        assert!(m.at(2.5, 2.5).is_none());
        let e = m.at(2.5, 0.0).unwrap();
        assert!((e.dx_mm - 0.01).abs() < 1e-12 && (e.dy_mm + 0.02).abs() < 1e-12);
        let c = ErrorCurves::from_observations(&obs).unwrap();
        assert_eq!(c.errors.len(), 3);
        assert!((c.max_abs(MapQuantity::Dtheta) - 1e-4f64.to_degrees()).abs() < 1e-9);
        assert!(ErrorMap::measured(&obs, 0.0).is_err());
        let mut bad = obs.clone();
        bad[1].measured.x = f64::NAN;
        let err = ErrorMap::measured(&bad, t).unwrap_err().to_string();
        assert!(err.contains("observation 2"), "{err}");
        assert!(ErrorCurves::from_observations(&[]).is_err());
    }
}

/// What the paper says of its Figs. 6 and 8 (Sec. 3.2), checked on the Fig. 7 grid and on
/// a finer lattice of the same circle.
#[cfg(test)]
mod paper_figures {
    use super::*;
    use crate::model::THETA0_DEG;
    use crate::param_errors::UniformErrors;

    fn map(s: UniformErrors, region: &MapArea) -> ErrorMap {
        ErrorMap::predicted(&Params::nominal(), region, &s.errors().dq).unwrap()
    }

    fn regions() -> [MapArea; 2] {
        [MapArea::paper_grid(), MapArea::circle(10.0, 1.0, THETA0_DEG.to_radians()).unwrap()]
    }

    /// Rotating the pose by 120 deg about the origin maps the stage onto itself (chain i
    /// onto i+1); with equal errors on every chain the error field turns with it.
    fn rotated_error(s: UniformErrors, x: f64, y: f64) -> (PoseDeviation, PoseDeviation) {
        let p = Params::nominal();
        let dq = s.errors().dq;
        let t = THETA0_DEG.to_radians();
        let (sn, cs) = (120f64).to_radians().sin_cos();
        let at = |pose: Pose| {
            PoseDeviation::from_array(crate::model::PoseModel::at(&p, &pose).unwrap().predict(&dq).unwrap())
        };
        (at(Pose::new(x, y, t)), at(Pose::new(cs * x - sn * y, sn * x + cs * y, t)))
    }

    #[test]
    fn fig6_dp_is_a_pyramid_with_its_minimum_at_the_origin() {
        for r in regions() {
            let m = map(UniformErrors::AlphaOnly, &r);
            let (x, y, v) = m.argmin(MapQuantity::Dp).unwrap();
            assert_eq!((x, y), (0.0, 0.0));
            // Equal alpha errors on three chains related by a 120 deg turn cancel at the
            // centre: the position error there is zero to rounding.
            assert!(v < 1e-12, "{v}");
            // Pyramid: the mean |dp| over rings of growing radius grows.
            let ring_mean = |lo: f64, hi: f64| {
                let v: Vec<f64> = m
                    .points()
                    .into_iter()
                    .filter(|(x, y, _)| (lo..hi).contains(&x.hypot(*y)))
                    .map(|(_, _, e)| e.dp_mm())
                    .collect();
                v.iter().sum::<f64>() / v.len() as f64
            };
            let rings: Vec<f64> =
                [(0.1, 3.0), (3.0, 5.5), (5.5, 8.0), (8.0, 10.01)].iter().map(|&(a, b)| ring_mean(a, b)).collect();
            assert!(rings.windows(2).all(|w| w[1] > w[0]), "{rings:?}");
        }
    }

    #[test]
    fn fig6_dtheta_is_symmetric_with_its_minimum_at_the_origin() {
        for r in regions() {
            let m = map(UniformErrors::AlphaOnly, &r);
            let (x, y, _) = m.argmin(MapQuantity::Dtheta).unwrap();
            assert_eq!((x, y), (0.0, 0.0));
        }
        for (x, y) in [(3.0, 1.0), (-7.0, 4.5), (0.0, 9.0)] {
            let (a, b) = rotated_error(UniformErrors::AlphaOnly, x, y);
            assert!((a.dtheta - b.dtheta).abs() < 1e-12 * (1.0 + a.dtheta.abs()));
            assert!((a.dp_mm() - b.dp_mm()).abs() < 1e-12);
        }
    }

    /// "the range of dx and dy in Fig. 6 becomes -0.01 mm to 0.01 mm": we find dx from
    /// -0.0096 to 0.0079 mm and dy from -0.0093 to 0.0085 mm on the Fig. 7 grid; each end
    /// within 0.0025 mm (a quarter of the paper's 0.01) of the paper's, none beyond it.
    #[test]
    fn fig6_dx_dy_range_is_about_plus_minus_0_01_mm() {
        let m = map(UniformErrors::AlphaOnly, &MapArea::paper_grid());
        for q in [MapQuantity::Dx, MapQuantity::Dy] {
            let (lo, hi) = m.range(q).unwrap();
            assert!((-0.0100..=-0.0075).contains(&lo), "{q:?} min {lo}");
            assert!((0.0075..=0.0100).contains(&hi), "{q:?} max {hi}");
        }
    }

    /// "At the original point, there are about 0.01 mm positioning error in both dx and dy":
    /// exactly the common 0.01 mm shift of every A_i (the rest cancels by symmetry).
    #[test]
    fn fig8_origin_error_is_0_01_mm_in_dx_and_dy() {
        let e = map(UniformErrors::SmallMapped, &MapArea::paper_grid()).at(0.0, 0.0).unwrap();
        assert!((e.dx_mm - 0.01).abs() < 1e-9 && (e.dy_mm - 0.01).abs() < 1e-9, "{e:?}");
    }

    /// "the range of dx and dy in Fig. 8 is about -0.01 mm to 0.03 mm". The paper reads it off
    /// a colour bar ticked every 0.01 mm; we find -0.0052 to 0.0235 mm on the Fig. 7 grid and
    /// accept each end within one tick (0.01 mm) of the paper's. The paper is only roughly
    /// right: both of our ends lie inside its range.
    #[test]
    fn fig8_dx_dy_range_is_about_minus_0_01_to_0_03_mm() {
        let m = map(UniformErrors::SmallMapped, &MapArea::paper_grid());
        for q in [MapQuantity::Dx, MapQuantity::Dy] {
            let (lo, hi) = m.range(q).unwrap();
            assert!((-0.02..=0.0).contains(&lo), "{q:?} min {lo}");
            assert!((0.02..=0.04).contains(&hi), "{q:?} max {hi}");
            assert!(lo > -0.01 && hi < 0.03, "{q:?} {lo}..{hi} not inside the paper's range");
        }
    }

    /// Fig. 8: dtheta symmetric with its minimum at the origin; the |dp| minimum "translates
    /// for a distance" away from it.
    #[test]
    fn fig8_dtheta_minimum_at_origin_dp_minimum_moved() {
        for r in regions() {
            let m = map(UniformErrors::SmallMapped, &r);
            let (x, y, _) = m.argmin(MapQuantity::Dtheta).unwrap();
            assert_eq!((x, y), (0.0, 0.0));
            let (x, y, _) = m.argmin(MapQuantity::Dp).unwrap();
            assert!(x.hypot(y) >= 2.5, "|dp| minimum at ({x}, {y})");
        }
        let (a, b) = rotated_error(UniformErrors::SmallMapped, 4.0, -6.0);
        assert!((a.dtheta - b.dtheta).abs() < 1e-12);
        // Fig. 8 > Fig. 6 everywhere: more errors are introduced.
        let (m6, m8) = (
            map(UniformErrors::AlphaOnly, &MapArea::paper_grid()),
            map(UniformErrors::SmallMapped, &MapArea::paper_grid()),
        );
        assert!(m8.range(MapQuantity::Dtheta).unwrap().0 > m6.range(MapQuantity::Dtheta).unwrap().1);
    }
}
