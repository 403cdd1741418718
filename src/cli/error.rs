//! Whose fault a failure is: the input's (exit code 2, a message naming what is wrong) or not.

use prrcal::files::FileError;
use prrcal::model::KinError;

/// An error caused by what the user gave us (exit code 2).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct BadInput(pub String);

/// Is this failure the input's fault?
pub fn is_bad_input(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.is::<BadInput>()
            || c.is::<FileError>()
            || c.is::<prrcal::session::SessionError>()
            || c.downcast_ref::<prrcal::analysis::AnalysisError>().is_some_and(|a| a.is_input_fault())
            || matches!(c.downcast_ref::<KinError>(), Some(KinError::Unreachable { .. } | KinError::NonFinite { .. }))
    })
}
