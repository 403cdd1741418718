//! The paper's error scenarios (Figs. 3-5): seeded normal errors on all 21 parameters.

use crate::model::gauge::truth_gauge;
use crate::model::{N_PARAMS, PER_CHAIN, ParamKind, ParamVector, Params};
use crate::rng::{normal, seeded};
use serde::{Deserialize, Serialize};

/// Standard deviations of the manufacturing errors.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Scenario {
    /// Fig. 3: angles 0.1 deg, lengths 0.01 mm.
    Fig3,
    /// Fig. 4: angles 0.01 deg, lengths 0.01 mm.
    Fig4,
    /// Fig. 5: angles 0.01 deg, lengths 0.1 mm.
    Fig5,
}

impl Scenario {
    pub const ALL: [Scenario; 3] = [Scenario::Fig3, Scenario::Fig4, Scenario::Fig5];

    /// Name used on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            Scenario::Fig3 => "fig3",
            Scenario::Fig4 => "fig4",
            Scenario::Fig5 => "fig5",
        }
    }

    pub fn from_name(s: &str) -> Option<Scenario> {
        Scenario::ALL.into_iter().find(|k| k.name() == s)
    }

    /// Standard deviation of alpha and beta errors (deg).
    pub fn angle_sd_deg(self) -> f64 {
        match self {
            Scenario::Fig3 => 0.1,
            Scenario::Fig4 | Scenario::Fig5 => 0.01,
        }
    }

    /// Standard deviation of d0, l3, xa, ya, l2 errors (mm).
    pub fn length_sd_mm(self) -> f64 {
        match self {
            Scenario::Fig3 | Scenario::Fig4 => 0.01,
            Scenario::Fig5 => 0.1,
        }
    }

    /// Standard deviation of each of the 21 parameters (rad, mm).
    pub fn sd(self) -> ParamVector {
        ParamVector::from_fn(|j, _| {
            if ParamKind::ALL[j % PER_CHAIN].is_angle() {
                self.angle_sd_deg().to_radians()
            } else {
                self.length_sd_mm()
            }
        })
    }

    /// Seeded errors, drawn in parameter order.
    pub fn draw_errors(self, seed: u64) -> ParamVector {
        let mut rng = seeded(seed);
        let sd = self.sd();
        let mut dq = ParamVector::zeros();
        for j in 0..N_PARAMS {
            dq[j] = sd[j] * normal(&mut rng);
        }
        dq
    }

    /// The hidden true parameters: nominal + seeded errors, expressed in the gauges of docs/model.md#gauges.
    pub fn truth(self, seed: u64) -> Params {
        truth_gauge(&Params::nominal().perturbed(&self.draw_errors(seed)))
    }
}

impl std::fmt::Display for Scenario {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} (angles {} deg, lengths {} mm sd)", self.name(), self.angle_sd_deg(), self.length_sd_mm())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::gauge::{platform_axis_angle, truth_gauge};

    #[test]
    fn truth_is_reproducible_and_in_gauge() {
        let a = Scenario::Fig3.truth(11);
        assert_eq!(a, Scenario::Fig3.truth(11));
        assert_ne!(a, Scenario::Fig3.truth(12));
        assert!(platform_axis_angle(&a).abs() < 1e-12);
        assert!((truth_gauge(&a).to_vector() - a.to_vector()).amax() < 1e-9);
    }

    #[test]
    fn errors_have_the_scenario_sizes() {
        // Over many seeds, the sample sd of angles and lengths matches each scenario.
        for s in Scenario::ALL {
            let (mut sa, mut sl, mut na, mut nl) = (0.0, 0.0, 0.0, 0.0);
            for seed in 0..200 {
                let dq = s.draw_errors(seed);
                for j in 0..N_PARAMS {
                    if ParamKind::ALL[j % PER_CHAIN].is_angle() {
                        sa += dq[j].to_degrees().powi(2);
                        na += 1.0;
                    } else {
                        sl += dq[j].powi(2);
                        nl += 1.0;
                    }
                }
            }
            let (ra, rl) = ((sa / na).sqrt() / s.angle_sd_deg(), (sl / nl).sqrt() / s.length_sd_mm());
            assert!((ra - 1.0).abs() < 0.1 && (rl - 1.0).abs() < 0.1, "{s}: {ra} {rl}");
        }
        assert_eq!(Scenario::from_name("fig5"), Some(Scenario::Fig5));
        assert_eq!(Scenario::from_name("fig6"), None);
    }
}
