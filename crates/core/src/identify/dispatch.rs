//! One method run: its input checked, the usable observations, the method's module.
//! Apart from `mod.rs`, so that what uses it inside identification (the accuracy study)
//! does not import the module root that re-exports it.

use super::error::IdentifyError;
use super::identification::Identification;
use super::input::{self, IdentifyInput};
use super::method::Method;
use super::{decoupled, exact, observations};

/// Run one method.
pub fn identify(input: &IdentifyInput, method: Method) -> Result<Identification, IdentifyError> {
    input::check_input(input, method)?;
    let obs = observations::usable(&input.nominal, input.grid)?;
    let mut id = match method {
        Method::Decoupled => decoupled::run(input, &obs, decoupled::Solves::Once)?,
        Method::DecoupledIterated => decoupled::run(input, &obs, decoupled::Solves::UntilConverged)?,
        Method::PaperReplace => decoupled::paper_replace(input, &obs)?,
        Method::Nonlinear | Method::Combined | Method::Fused => exact::run(input, &obs, method)?,
    };
    id.skipped = obs.skipped.clone();
    Ok(id)
}
