//! The operator's choices: method, plan, validation set.

use crate::identify::Method;
use serde::{Deserialize, Serialize};

/// The operator's choices.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Choices {
    /// Identification method, stored by name (`None`: the default method).
    #[serde(default)]
    pub method: Option<Method>,
    /// Parameters that take their assistant-measured value, by label (`alpha_1`, `beta_3`, ...).
    #[serde(default)]
    pub assist_params: Vec<String>,
    /// The grid plan's settings, so that a resumed session offers the same moves
    /// (`None`: written by a tool without a plan step; the TUI then starts from its defaults).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plan: Option<PlanChoice>,
    /// Measurement rounds of the W and assistant points the operator chose (the TUI's
    /// session step), saved when the session starts so that a resumed session offers them
    /// (`None`: written without a session step; the captured rounds then decide).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rounds: Option<u32>,
}

/// The settings of the grid plan (the TUI's plan step): a square lattice of `step_mm` inside
/// the circle of `radius_mm`, at each of `orientations_deg`; the validation set is the grid
/// interleaved with every `validation_stride`-th point kept in x and y.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanChoice {
    pub radius_mm: f64,
    pub step_mm: f64,
    pub orientations_deg: Vec<f64>,
    /// 1 (every point of the interleaved lattice) in files written before the field.
    #[serde(default = "every_point", skip_serializing_if = "is_every_point")]
    pub validation_stride: u32,
}

fn every_point() -> u32 {
    1
}

fn is_every_point(stride: &u32) -> bool {
    *stride == 1
}

impl PlanChoice {
    /// The grid plan these settings describe.
    pub fn grid_plan(&self) -> crate::measure::grid_plan::GridPlan {
        crate::measure::grid_plan::GridPlan::new(self.radius_mm, self.step_mm, &self.orientations_deg)
    }

    /// The validation set's plan: the grid interleaved, thinned by the stride.
    pub fn validation_plan(&self) -> crate::measure::grid_plan::GridPlan {
        self.grid_plan().validation(self.validation_stride.max(1) as usize)
    }
}
