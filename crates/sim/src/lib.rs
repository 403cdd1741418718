//! The simulated stage (the default bench, behind [`crate::bench::Bench`]) and what runs on
//! it: the paper's error scenarios, whole simulated campaigns and the true residual error of a
//! calibration, the same stage later (`later`: drift on its clock, a knock); `controller`, the same stage served over TCP as a Galil controller.

#![forbid(unsafe_code)]

// The layers below, by the names the code has always used (`crate::model::Params`).
use prrcal_bench as bench;
use prrcal_core::{files, identify, measure, model, rng};

pub mod campaign;
pub mod evaluate;
pub mod imperfection;
pub mod later;
pub mod scenario;
pub mod stage;

pub use crate::rng::stream_seed;
pub use campaign::{Campaign, CampaignConfig, simulate};
pub use evaluate::{Comparison, EvalSet, Evaluation, RegionAccuracy, evaluate, evaluate_against_nominal};
pub use scenario::Scenario;
pub use stage::SimStage;
