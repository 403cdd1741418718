//! Synthetic campaigns for the unit tests, made directly with the core: true parameters =
//! nominal + errors, joints by nominal IK at the targets, measured pose = FK with the true
//! parameters + tracker noise, assistant values = truth + noise of a known sigma.

use crate::measure::{AssistParams, GridObservation};
use crate::model::{PER_CHAIN, ParamKind, ParamVector, Params, Pose, THETA0_DEG, forward_robust, gauge, inverse};
use crate::rng::{Rng, normal, seeded};

use super::input::PoseSigma;

pub struct Campaign {
    pub truth: Params,
    pub rng: Rng,
    pub sigma: PoseSigma,
}

/// The 49-point plan of the paper's Fig. 7 (circle 10 mm, step 2.5 mm) at each orientation.
pub fn grid_plan(theta_deg: &[f64]) -> Vec<Pose> {
    let mut out = Vec::new();
    for &t in theta_deg {
        for i in -4..=4 {
            for j in -4..=4 {
                let (x, y) = (i as f64 * 2.5, j as f64 * 2.5);
                if x * x + y * y <= 100.0 + 1e-9 {
                    out.push(Pose::from_deg(x, y, t));
                }
            }
        }
    }
    out
}

/// Assistant sigma of the paper's set-up (about what 4 rounds of a 10 um tracker give).
pub fn assist_sigma() -> ParamVector {
    ParamVector::from_fn(|j, _| match ParamKind::ALL[j % PER_CHAIN] {
        ParamKind::Alpha => 0.0014f64.to_radians(),
        ParamKind::Beta => 0.01f64.to_radians(),
        ParamKind::D0 => 0.01,
        ParamKind::L3 | ParamKind::L2 => 0.005,
        ParamKind::Xa | ParamKind::Ya => 0.02,
    })
}

impl Campaign {
    /// Errors uniform in +- angle_deg / length_mm on every parameter; truth put in gauge.
    pub fn new(seed: u64, angle_deg: f64, length_mm: f64) -> Campaign {
        let mut rng = seeded(seed);
        let dq = ParamVector::from_fn(|j, _| {
            let u = crate::rng::uniform(&mut rng, -1.0, 1.0);
            if ParamKind::ALL[j % PER_CHAIN].is_angle() { u * angle_deg.to_radians() } else { u * length_mm }
        });
        let truth = gauge::truth_gauge(&Params::nominal().perturbed(&dq));
        Campaign { truth, rng, sigma: PoseSigma::tracker_um(10.0, 28.0) }
    }

    /// Noise-free campaign (for exactness tests).
    pub fn noiseless(mut self) -> Campaign {
        self.sigma = PoseSigma { xy_mm: 0.0, theta_rad: 0.0 };
        self
    }

    /// Moves to every target commanded by the nominal IK, measured.
    pub fn observe(&mut self, plan: &[Pose]) -> Vec<GridObservation> {
        self.observe_commanded(&Params::nominal(), plan)
    }

    /// Moves to every target commanded by the IK of `commanded` (a calibration), measured.
    pub fn observe_commanded(&mut self, commanded: &Params, plan: &[Pose]) -> Vec<GridObservation> {
        plan.iter()
            .map(|t| {
                let q = inverse(commanded, t).unwrap();
                let x = forward_robust(&self.truth, &q, t).unwrap();
                let s = self.sigma;
                let measured = Pose::new(
                    x.x + s.xy_mm * normal(&mut self.rng),
                    x.y + s.xy_mm * normal(&mut self.rng),
                    x.theta + s.theta_rad * normal(&mut self.rng),
                );
                GridObservation { target: *t, q, measured }
            })
            .collect()
    }

    /// The 49-point plan at theta0.
    pub fn grid_obs(&mut self) -> Vec<GridObservation> {
        self.observe(&grid_plan(&[THETA0_DEG]))
    }

    /// 49 points at each of theta0 - 3, theta0, theta0 + 3 deg.
    pub fn grid_obs3(&mut self) -> Vec<GridObservation> {
        self.observe(&grid_plan(&[THETA0_DEG - 3.0, THETA0_DEG, THETA0_DEG + 3.0]))
    }

    pub fn assist(&mut self) -> AssistParams {
        let sigma = assist_sigma();
        let v = self.truth.to_vector();
        let noisy = ParamVector::from_fn(|j, _| v[j] + sigma[j] * normal(&mut self.rng));
        AssistParams::independent(self.truth.with_vector(&noisy), sigma)
    }

    /// Largest position error over a lattice (mm) when commanding with `p`.
    pub fn true_max_error_mm(&self, p: &Params, radius_mm: f64, theta_deg: &[f64]) -> f64 {
        self.true_max_errors(p, radius_mm, theta_deg).0
    }

    /// Largest position (mm) and orientation (rad) error over a 1 mm lattice when
    /// commanding with `p` a stage whose truth is `self.truth`.
    pub fn true_max_errors(&self, p: &Params, radius_mm: f64, theta_deg: &[f64]) -> (f64, f64) {
        let (mut worst, mut worst_theta): (f64, f64) = (0.0, 0.0);
        for &t in theta_deg {
            let steps = radius_mm.ceil() as i32;
            for i in -steps..=steps {
                for j in -steps..=steps {
                    let (x, y) = (i as f64, j as f64);
                    if x * x + y * y > radius_mm * radius_mm {
                        continue;
                    }
                    let target = Pose::from_deg(x, y, t);
                    let q = inverse(p, &target).unwrap();
                    let reached = forward_robust(&self.truth, &q, &target).unwrap();
                    let d = reached.minus(&target);
                    worst = worst.max(d[0].hypot(d[1]));
                    worst_theta = worst_theta.max(d[2].abs());
                }
            }
        }
        (worst, worst_theta)
    }
}
