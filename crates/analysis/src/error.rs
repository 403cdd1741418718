//! Errors of the analysis: empty regions and data that cannot be mapped.

use crate::model::KinError;
use thiserror::Error;

/// Why an analysis could not be made. Each variant says what was expected.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum AnalysisError {
    #[error("the region {what} holds no commandable pose; expected at least one reachable, well-conditioned point")]
    EmptyRegion { what: String },
    #[error("invalid region: {0}")]
    BadRegion(String),
    #[error("no grid observations{0}; expected at least one measured pose")]
    NoObservations(String),
    #[error("grid observation {index} is not finite ({what}); expected finite targets and measured poses")]
    NonFiniteObservation { index: usize, what: String },
    #[error("the parameter error {what} is not finite")]
    NonFiniteScenario { what: String },
    #[error(transparent)]
    Kin(#[from] KinError),
}

impl AnalysisError {
    /// Caused by what the user gave (a region, a scenario, a file), not by the numerics.
    pub fn is_input_fault(&self) -> bool {
        match self {
            AnalysisError::Kin(k) => matches!(k, KinError::Unreachable { .. } | KinError::NonFinite { .. }),
            _ => true,
        }
    }
}
