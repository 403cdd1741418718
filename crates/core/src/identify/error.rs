//! Why an identification could not be done.

use super::method::Method;
use crate::model::KinError;
use thiserror::Error;

#[derive(Debug, Error)]
pub enum IdentifyError {
    #[error(
        "too few usable poses: {usable} usable, {needed} needed ({why}){}",
        if skipped.is_empty() { String::new() } else { format!("; left out: {}", skipped.join("; ")) }
    )]
    TooFewPoses { usable: usize, needed: usize, why: String, skipped: Vec<String> },
    #[error("method `{method}` needs the assistant measurements (paper Tables 3-5); none were given")]
    NeedsAssist { method: Method },
    #[error("bad input: {what}")]
    BadInput { what: String },
    #[error("{during}: {source}")]
    Kinematics {
        during: String,
        #[source]
        source: KinError,
    },
    #[error("method `{method}` failed: {why}")]
    Failed { method: Method, why: String },
}

impl IdentifyError {
    /// `map_err` adapter: a kinematic failure while doing `during`.
    pub fn kinematics(during: &str) -> impl Fn(KinError) -> IdentifyError + '_ {
        move |source| IdentifyError::Kinematics { during: during.to_string(), source }
    }
}
