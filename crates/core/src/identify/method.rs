//! The identification methods, by name (`--method`, the session's choice).
//!
//! One type from the command line to the solver: the binary's `--method` parses into it (by
//! the names of [`Method::name`]; the core knows no command line), sessions store it as its
//! name in a string (`method: Some("fused")`, the form files have always had), and the TUI
//! carries it as chosen.

use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;
use std::str::FromStr;

/// An identification method, selectable by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Method {
    /// The paper's Eq. 14: per chain, first-order, SVD pseudo-inverse.
    Decoupled,
    /// Eq. 14 re-linearised at the estimate until it converges.
    DecoupledIterated,
    /// Output-error least squares on the exact forward kinematics, identifiable parameters only.
    Nonlinear,
    /// alpha, beta from the assistant measurements; the rest re-identified with them fixed.
    Combined,
    /// The paper's literal procedure: alpha, beta of a decoupled result replaced (reproduction).
    PaperReplace,
    /// Exact model over all 21 with the assistant values as priors.
    #[default]
    Fused,
}

impl Method {
    /// Every method, in the order reports list them.
    pub const ALL: [Method; 6] = [
        Method::Decoupled,
        Method::DecoupledIterated,
        Method::Nonlinear,
        Method::Combined,
        Method::PaperReplace,
        Method::Fused,
    ];

    /// The name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Method::Decoupled => "decoupled",
            Method::DecoupledIterated => "decoupled-iterated",
            Method::Nonlinear => "nonlinear",
            Method::Combined => "combined",
            Method::PaperReplace => "paper-replace",
            Method::Fused => "fused",
        }
    }

    /// One line saying what the method does.
    pub fn description(self) -> &'static str {
        match self {
            Method::Decoupled => "paper Eq. 14: per-chain first-order model, SVD pseudo-inverse",
            Method::DecoupledIterated => "Eq. 14 re-linearised at the estimate until it converges",
            Method::Nonlinear => "output-error least squares on the exact FK over the identifiable parameters",
            Method::Combined => "alpha, beta from the assistant; the other parameters re-identified with them fixed",
            Method::PaperReplace => {
                "REPRODUCTION of the paper's literal procedure: alpha, beta of the decoupled result replaced by the assistant's"
            }
            Method::Fused => "exact model over all 21 parameters, assistant values as priors weighted by their sigma",
        }
    }

    /// Does the method need the assistant measurements?
    pub fn needs_assist(self) -> bool {
        matches!(self, Method::Combined | Method::PaperReplace | Method::Fused)
    }

    /// The method `step` places after this one (before, for a negative step) in `order`,
    /// cyclically; a method not in `order` counts as its first.
    pub fn cycled(self, order: &[Method], step: isize) -> Method {
        let n = order.len() as isize;
        let i = order.iter().position(|&m| m == self).unwrap_or(0) as isize;
        order[(i + step).rem_euclid(n) as usize]
    }
}

/// Written as its name in a string, as sessions always stored it (a derived enum would be a
/// bare identifier in RON and change every file written).
impl Serialize for Method {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl<'de> Deserialize<'de> for Method {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Method, D::Error> {
        let name = String::deserialize(d)?;
        name.parse().map_err(serde::de::Error::custom)
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> Result<Method, String> {
        Method::ALL.into_iter().find(|m| m.name() == s).ok_or_else(|| {
            format!("unknown method `{s}`; expected one of {}", Method::ALL.map(Method::name).join(", "))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_serde_agree() {
        for m in Method::ALL {
            assert_eq!(m.name().parse::<Method>(), Ok(m));
            assert_eq!(ron::to_string(&m).unwrap(), format!("\"{}\"", m.name()));
            assert_eq!(ron::from_str::<Method>(&format!("\"{}\"", m.name())).unwrap(), m);
        }
        let e = ron::from_str::<Method>("\"pseudo\"").unwrap_err().to_string();
        assert!(e.contains("unknown method `pseudo`") && e.contains("fused"), "{e}");
    }

    #[test]
    fn cycling_wraps_both_ways() {
        let order = [Method::Fused, Method::Combined, Method::Nonlinear];
        assert_eq!(Method::Fused.cycled(&order, 1), Method::Combined);
        assert_eq!(Method::Fused.cycled(&order, -1), Method::Nonlinear);
        assert_eq!(Method::Nonlinear.cycled(&order, 1), Method::Fused);
        assert_eq!(Method::Decoupled.cycled(&order, 1), Method::Combined);
    }
}
