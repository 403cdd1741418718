//! Identification: from grid observations (and optionally the assistant measurements) to
//! the 21 parameters, with the paper's methods, the exact ones and a fusion of both
//! (docs/model.md#identification).
//!
//! Every method returns an [`Identification`]: the parameters in the gauges of docs/model.md#gauges, the
//! parameter covariance, the residuals before and after, an identifiability report, and
//! the error it predicts over the workspace (its covariance propagated through J on a
//! lattice).
//!
//! - [`Method::Decoupled`]: the paper's Eq. 14, per chain, SVD pseudo-inverse.
//! - [`Method::DecoupledIterated`]: Eq. 14 re-linearised at the estimate until it converges.
//! - [`Method::Nonlinear`]: output-error least squares on the exact forward kinematics
//!   (Levenberg-Marquardt) over the identifiable parameters; the rest stays nominal.
//! - [`Method::Combined`]: alpha, beta from the assistant, the others re-identified with
//!   them fixed (the paper's method done right).
//! - [`Method::PaperReplace`]: the paper's literal procedure (replace alpha, beta in a
//!   decoupled result), a labelled reproduction.
//! - [`Method::Fused`] (default): the exact model over all 21 with the assistant values as
//!   priors weighted by their uncertainty.

// The modules are private: what outside code uses is re-exported below, one path each.
mod accuracy;
mod covariance;
mod decoupled;
mod dispatch;
mod error;
mod exact;
mod identifiability;
mod identification;
mod in_use;
mod input;
mod lm;
mod method;
mod observations;
mod prior;
mod report;
mod uncertainty;
mod validation;

pub use accuracy::AccuracyFigure;
pub use covariance::{ParamCovariance, gauge_with_covariance};
pub use dispatch::identify;
pub use error::IdentifyError;
pub use exact::marginal_sigma;
pub use identifiability::{Direction, DirectionKind, Identifiability, Implausible};
pub use identification::{
    ChainSolve, DecoupledReport, HeldParam, Identification, PlatformAxis, Residuals, SolverReport, SolverStop,
};
pub use in_use::{InUse, predict_in_use, predict_in_use_with};
pub use input::{IdentifyInput, MIN_POSES, PoseSigma, tolerance};
pub use method::Method;
pub use observations::{pose_problem, reached_prepared};
pub use prior::{AssistPrior, Correlations};
pub use report::{identifiability_text, identification_text, validation_text};
pub use uncertainty::{PredictedError, Region};
pub use validation::{COMMAND_TOL_MM, CommandedWith, ErrorStats, Stat, Validation, validate};

/// The stages of an identification on their own, for the timing harness (`prrcal perf` times
/// the Eq. 14 solve and the exact fit against the numpy references of the same steps).
pub mod stages {
    pub use super::decoupled::{LinearStep, eq14};
    pub use super::exact::{ExactFit, fit};
    pub use super::lm::{LmOutcome, LmStop};
    pub use super::observations::{Usable, usable};
}

#[cfg(test)]
pub(crate) mod testdata;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Params;

    #[test]
    fn methods_parse_by_name_and_fused_is_default() {
        for m in Method::ALL {
            assert_eq!(m.name().parse::<Method>().unwrap(), m);
        }
        assert_eq!(Method::default(), Method::Fused);
        let e = "pseudo".parse::<Method>().unwrap_err();
        assert!(e.contains("decoupled-iterated") && e.contains("fused"), "{e}");
    }

    #[test]
    fn pose_sigma_of_the_paper_tracker() {
        let s = PoseSigma::tracker_um(10.0, 28.0);
        assert!((s.xy_mm - 0.005).abs() < 1e-12);
        // 10 um / sqrt(3 * 28^2) rad
        let want = 0.01 / (3.0f64 * 28.0 * 28.0).sqrt();
        assert!((s.theta_rad - want).abs() < 1e-12, "{}", s.theta_rad);
        assert!((s.theta_rad.to_degrees() * 3600.0 - 42.5).abs() < 0.1);
    }

    #[test]
    fn fused_without_assist_is_refused_by_name() {
        let obs = testdata::Campaign::new(1, 0.01, 0.01).grid_obs();
        let input = IdentifyInput::new(Params::nominal(), &obs, None, PoseSigma::tracker_um(10.0, 28.0));
        let e = identify(&input, Method::Fused).unwrap_err();
        assert!(matches!(e, IdentifyError::NeedsAssist { .. }) && e.to_string().contains("fused"), "{e}");
    }

    #[test]
    fn too_few_poses_says_how_many_and_why() {
        let obs = testdata::Campaign::new(1, 0.01, 0.01).grid_obs();
        let input = IdentifyInput::new(Params::nominal(), &obs[..5], None, PoseSigma::tracker_um(10.0, 28.0));
        let e = identify(&input, Method::Decoupled).unwrap_err().to_string();
        assert!(e.contains("5 usable") && e.contains("7 needed") && e.contains("seven"), "{e}");
    }

    #[test]
    fn bad_precision_is_named() {
        let obs = testdata::Campaign::new(1, 0.01, 0.01).grid_obs();
        let input = IdentifyInput::new(Params::nominal(), &obs, None, PoseSigma { xy_mm: 0.0, theta_rad: 1e-4 });
        let e = identify(&input, Method::Nonlinear).unwrap_err().to_string();
        assert!(e.contains("tracker precision"), "{e}");
    }
}
