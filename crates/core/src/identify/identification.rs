//! The result of one identification: parameters, covariance, residuals, identifiability, the
//! predicted error and the solver's facts.

use super::covariance::ParamCovariance;
use super::identifiability::Identifiability;
use super::method::Method;
use super::uncertainty::PredictedError;
use super::validation::ErrorStats;
use crate::model::{ParamVector, Params, gauge, param_label};

/// A parameter a method did not estimate from the grid, with its value and why.
#[derive(Debug, Clone, PartialEq)]
pub struct HeldParam {
    /// Index in the 21-vector.
    pub index: usize,
    /// Value it was held at (rad, mm).
    pub value: f64,
    /// Where the value comes from and why it was held.
    pub why: String,
}

impl HeldParam {
    pub fn label(&self) -> String {
        param_label(self.index)
    }
}

/// Per-pose residuals before (nominal) and after (identified), measured minus model
/// `FK(params, q)`: (dx mm, dy mm, dtheta rad).
#[derive(Debug, Clone, PartialEq)]
pub struct Residuals {
    pub before: Vec<[f64; 3]>,
    pub after: Vec<[f64; 3]>,
    pub before_stats: ErrorStats,
    pub after_stats: ErrorStats,
    /// Weighted sum of squares after (grid, and the prior rows of a fused fit), divided by
    /// its degrees of freedom (about 1 when the model explains the data down to the noise).
    pub chi2_per_dof: f64,
    /// Those degrees of freedom: 3 per pose, plus prior rows, less the parameters estimated.
    pub dof: usize,
}

/// Solver facts.
#[derive(Debug, Clone, PartialEq)]
pub struct SolverReport {
    pub iterations: usize,
    pub converged: bool,
    /// What stopped it.
    pub stop: SolverStop,
}

/// What stopped a solver: Levenberg-Marquardt's own reason, or the Eq. 14 iteration's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SolverStop {
    Lm(super::lm::LmStop),
    /// The paper's decoupled method: one linear solve, no iteration.
    OneLinearSolve,
    /// decoupled-iterated: the step fell below 1e-10 mm after this many solves.
    StepBelowTolerance(usize),
    /// decoupled-iterated: this many solves without the step falling below 1e-10 mm.
    IterationLimit(usize),
    /// decoupled-iterated: a step left the reach of the poses.
    LeftReach,
}

impl std::fmt::Display for SolverStop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SolverStop::Lm(s) => write!(f, "{s}"),
            SolverStop::OneLinearSolve => write!(f, "one linear solve"),
            SolverStop::StepBelowTolerance(n) => write!(f, "step below 1e-10 mm after {n} iterations"),
            SolverStop::IterationLimit(n) => write!(f, "iteration limit ({n}) reached"),
            SolverStop::LeftReach => write!(f, "a step left the reach of the poses; stopped at the previous estimate"),
        }
    }
}

/// The result of one identification.
#[derive(Debug, Clone)]
pub struct Identification {
    pub method: Method,
    /// Identified parameters in the guide gauge (A_i on guide intersections); beta as fitted.
    pub params: Params,
    /// The identified platform's C1 -> C2 axis angle with its uncertainty (zero for the truth).
    pub platform_axis: PlatformAxis,
    /// The same stage as the fit produced it, before the gauges were applied.
    pub fitted: Params,
    /// Covariance of `params` (gauge coordinates): measurement noise propagated through the
    /// estimator plus, for what the method leaves unidentified, the tolerance.
    pub covariance: Option<ParamCovariance>,
    /// Parameters estimated from the data.
    pub free: Vec<usize>,
    /// Parameters held (at nominal or at the assistant's value), each with why.
    pub held: Vec<HeldParam>,
    pub residuals: Residuals,
    pub identifiability: Identifiability,
    /// Predicted error over each region.
    pub predicted: Vec<PredictedError>,
    pub solver: SolverReport,
    /// Per-chain rank and singular values of Eq. 14 (decoupled methods).
    pub decoupled: Option<DecoupledReport>,
    /// Poses left out, with why.
    pub skipped: Vec<String>,
    /// Anything else the operator should read.
    pub notes: Vec<String>,
}

/// Rank and singular values of one chain's Eq. 14 matrix.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainSolve {
    /// 1-based chain number.
    pub chain: usize,
    pub rank: usize,
    /// Singular values, descending (units of the paper's Eq. 14: mixed mm and mm/rad).
    pub singular_values: Vec<f64>,
}

/// What Eq. 14 saw.
#[derive(Debug, Clone, PartialEq)]
pub struct DecoupledReport {
    pub rank_tol: f64,
    /// At the last linearisation.
    pub chains: Vec<ChainSolve>,
    pub iterations: usize,
}

/// The angle of the identified platform's C1 -> C2 axis in its own frame
/// (docs/model.md#gauges): zero for the true stage, so a consistency figure for the fit. Near zero with
/// a small sigma where the data determine beta and l3; where they do not (one orientation),
/// its sigma is large and its value says nothing about the stage.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlatformAxis {
    pub phi_rad: f64,
    /// Standard uncertainty of phi from the parameter covariance (`None` without one).
    pub sigma_rad: Option<f64>,
}

impl PlatformAxis {
    pub fn of(p: &Params, cov: Option<&ParamCovariance>) -> PlatformAxis {
        let phi_rad = gauge::platform_axis_angle(p);
        let sigma_rad = cov.map(|c| {
            let v = p.to_vector();
            let grad = ParamVector::from_fn(|k, _| {
                let h = 1e-7;
                let (mut vp, mut vm) = (v, v);
                vp[k] += h;
                vm[k] -= h;
                let d =
                    gauge::platform_axis_angle(&p.with_vector(&vp)) - gauge::platform_axis_angle(&p.with_vector(&vm));
                crate::model::params::wrap_pi(d) / (2.0 * h)
            });
            (grad.transpose() * c * grad)[(0, 0)].max(0.0).sqrt()
        });
        PlatformAxis { phi_rad, sigma_rad }
    }

    /// Is phi within `k` of its sigma of zero (true without a sigma only when phi is ~0)?
    pub fn consistent(&self, k: f64) -> bool {
        match self.sigma_rad {
            Some(s) => self.phi_rad.abs() <= k * s.max(1e-12),
            None => self.phi_rad.abs() < 1e-9,
        }
    }

    /// One line for reports: "platform axis angle phi = 1.2 +- 3.4 arcsec (consistent with 0)".
    pub fn describe(&self) -> String {
        let arcsec = |r: f64| r.to_degrees() * 3600.0;
        let value = match self.sigma_rad {
            Some(s) => format!("{:.1} +- {:.1} arcsec", arcsec(self.phi_rad), arcsec(s)),
            None => format!("{:.1} arcsec", arcsec(self.phi_rad)),
        };
        let verdict = if self.consistent(3.0) {
            "consistent with 0, as the definition of theta (C1 -> C2) requires"
        } else {
            "NOT consistent with 0: the identified beta, l3 disagree with theta = angle of C1C2; check the platform points C1, C2"
        };
        format!("platform axis angle phi (C1 -> C2 in the platform frame) = {value}: {verdict}")
    }
}
