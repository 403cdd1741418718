//! The identification methods, by name (`--method`, the session's choice).

use std::fmt;
use std::str::FromStr;

/// An identification method, selectable by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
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
