//! Parameter errors: a vector of errors dq (rad, mm) with a name, and the paper's uniform
//! error cases (Figs. 3-6, 8).

use super::error::AnalysisError;
use crate::model::params::wrap_pi;
use crate::model::{N_PARAMS, PER_CHAIN, ParamKind, ParamVector, Params};
use std::fmt;
use std::str::FromStr;

/// A named vector of parameter errors `dq` (rad for alpha and beta, mm otherwise).
#[derive(Debug, Clone, PartialEq)]
pub struct ParamErrors {
    pub name: String,
    pub dq: ParamVector,
}

impl ParamErrors {
    /// "All the angle errors are the same, and so does the length errors" (paper, Sec. 2.2):
    /// every alpha and beta error is `angle_deg`, every d0, l3, xa, ya, l2 error `length_mm`.
    pub fn uniform(angle_deg: f64, length_mm: f64) -> Result<ParamErrors, AnalysisError> {
        if !angle_deg.is_finite() || !length_mm.is_finite() {
            return Err(AnalysisError::NonFiniteScenario {
                what: format!("angle {angle_deg} deg, length {length_mm} mm"),
            });
        }
        let dq = ParamVector::from_fn(|j, _| {
            if ParamKind::ALL[j % PER_CHAIN].is_angle() { angle_deg.to_radians() } else { length_mm }
        });
        Ok(ParamErrors { name: format!("angles {angle_deg} deg, lengths {length_mm} mm"), dq })
    }

    /// Only the guideway angles: every alpha error is `angle_deg` (paper Fig. 6).
    pub fn alpha_only(angle_deg: f64) -> Result<ParamErrors, AnalysisError> {
        if !angle_deg.is_finite() {
            return Err(AnalysisError::NonFiniteScenario { what: format!("alpha {angle_deg} deg") });
        }
        let dq = ParamVector::from_fn(|j, _| {
            if ParamKind::ALL[j % PER_CHAIN] == ParamKind::Alpha { angle_deg.to_radians() } else { 0.0 }
        });
        Ok(ParamErrors { name: format!("alpha errors {angle_deg} deg only"), dq })
    }

    /// The errors of a true stage against the parameters the controller commands with:
    /// `dq = truth - commanded` (angle differences wrapped to (-pi, pi]).
    pub fn between(commanded: &Params, truth: &Params) -> Result<ParamErrors, AnalysisError> {
        let (c, t) = (commanded.to_vector(), truth.to_vector());
        let dq = ParamVector::from_fn(|j, _| {
            let d = t[j] - c[j];
            if ParamKind::ALL[j % PER_CHAIN].is_angle() { wrap_pi(d) } else { d }
        });
        if let Some(j) = (0..N_PARAMS).find(|&j| !dq[j].is_finite()) {
            return Err(AnalysisError::NonFiniteScenario { what: crate::model::param_label(j) });
        }
        Ok(ParamErrors { name: "true stage against commanded parameters".into(), dq })
    }
}

/// The paper's uniform error cases (Sec. 2.2: "all the angle errors are the same, and so does
/// the length errors"), each a fixed error vector for GESI and error maps. Not the simulated
/// stage's `sim::Scenario`, whose errors are drawn at random with these sizes as their
/// standard deviations; the command line names both by the paper's figure (`fig3`, ...).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UniformErrors {
    /// Fig. 3: angle errors 0.1 deg, length errors 0.01 mm.
    LargeAngles,
    /// Fig. 4: angle errors 0.01 deg, length errors 0.01 mm.
    Small,
    /// Fig. 5: angle errors 0.01 deg, length errors 0.1 mm.
    LargeLengths,
    /// Fig. 6: alpha errors 0.01 deg only.
    AlphaOnly,
    /// Fig. 8: angle errors 0.01 deg, length errors 0.01 mm (Fig. 4's errors, mapped).
    SmallMapped,
}

impl UniformErrors {
    pub const ALL: [UniformErrors; 5] = [
        UniformErrors::LargeAngles,
        UniformErrors::Small,
        UniformErrors::LargeLengths,
        UniformErrors::AlphaOnly,
        UniformErrors::SmallMapped,
    ];

    /// Command-line name (`fig3`, ...).
    pub fn name(self) -> &'static str {
        match self {
            UniformErrors::LargeAngles => "fig3",
            UniformErrors::Small => "fig4",
            UniformErrors::LargeLengths => "fig5",
            UniformErrors::AlphaOnly => "fig6",
            UniformErrors::SmallMapped => "fig8",
        }
    }

    /// The parameter errors.
    pub fn errors(self) -> ParamErrors {
        let (name, s) = match self {
            UniformErrors::LargeAngles => ("Fig. 3", ParamErrors::uniform(0.1, 0.01)),
            UniformErrors::Small => ("Fig. 4", ParamErrors::uniform(0.01, 0.01)),
            UniformErrors::LargeLengths => ("Fig. 5", ParamErrors::uniform(0.01, 0.1)),
            UniformErrors::AlphaOnly => ("Fig. 6", ParamErrors::alpha_only(0.01)),
            UniformErrors::SmallMapped => ("Fig. 8", ParamErrors::uniform(0.01, 0.01)),
        };
        let s = s.expect("constant errors are finite");
        ParamErrors { name: format!("{name}: {}", s.name), dq: s.dq }
    }
}

impl fmt::Display for UniformErrors {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for UniformErrors {
    type Err = String;
    fn from_str(s: &str) -> Result<UniformErrors, String> {
        UniformErrors::ALL.into_iter().find(|k| k.name() == s.trim().to_ascii_lowercase()).ok_or_else(|| {
            let names: Vec<&str> = UniformErrors::ALL.iter().map(|k| k.name()).collect();
            format!("unknown scenario `{s}`; expected one of {}", names.join(", "))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::param_index;

    #[test]
    fn uniform_sets_every_angle_and_length() {
        let s = UniformErrors::LargeAngles.errors();
        for i in 0..3 {
            assert_eq!(s.dq[param_index(i, ParamKind::Alpha)], 0.1f64.to_radians());
            assert_eq!(s.dq[param_index(i, ParamKind::Beta)], 0.1f64.to_radians());
            for k in [ParamKind::D0, ParamKind::L3, ParamKind::Xa, ParamKind::Ya, ParamKind::L2] {
                assert_eq!(s.dq[param_index(i, k)], 0.01);
            }
        }
        let s6 = UniformErrors::AlphaOnly.errors();
        assert_eq!(s6.dq.iter().filter(|v| **v != 0.0).count(), 3);
    }

    #[test]
    fn between_wraps_angles() {
        let c = Params::nominal();
        let mut t = c;
        t.chains[0].alpha = c.chains[0].alpha + 2.0 * std::f64::consts::PI - 1e-4;
        t.chains[1].l2 += 0.02;
        let s = ParamErrors::between(&c, &t).unwrap();
        assert!((s.dq[0] + 1e-4).abs() < 1e-12);
        assert!((s.dq[param_index(1, ParamKind::L2)] - 0.02).abs() < 1e-12);
    }

    #[test]
    fn names_parse() {
        for k in UniformErrors::ALL {
            assert_eq!(k.name().parse::<UniformErrors>(), Ok(k));
        }
        assert!("fig9".parse::<UniformErrors>().unwrap_err().contains("fig3, fig4"));
        assert!(ParamErrors::uniform(f64::NAN, 0.1).is_err());
    }
}
