//! Analysis: which parameter errors matter (GESI, paper Eq. 8), what they do over the
//! workspace (error maps, paper Figs. 6, 8, 15-18), and pictures of both.
//!
//! Everything here is pure: results are plain data, figures are returned as bytes or text
//! and written by the caller. The colour scale ([`colormap`]) is shared with the TUI.

#![forbid(unsafe_code)]

// The layers below, by the names the code has always used (`crate::model::Params`).
use prrcal_bench as bench;
use prrcal_core::{export, files, identify, iso9283, measure, model, rng};
use prrcal_session as session;
use prrcal_sim as sim;

pub mod advisor;
pub mod campaign_session;
pub mod check;
pub mod colormap;
pub mod contour;
pub mod design;
pub mod diff;
pub mod error;
pub mod figures;
pub mod gesi;
pub mod maps;
pub mod montecarlo;
pub mod param_errors;
pub mod provenance;
pub mod region;
pub mod report;
pub mod shortest;
pub mod uncertainty;
pub mod verdict;

pub use error::AnalysisError;
pub use gesi::{Gesi, Output, gesi};
pub use maps::{ErrorCurves, ErrorMap, MapQuantity, PoseDeviation, ScalarField};
pub use param_errors::{ParamErrors, UniformErrors};
pub use region::{Lattice, MapArea};
