//! Step 8's state: the encoder scale, what was written, and what failed.

use super::form::{Field, Form};
use prrcal::model::Params;
use std::path::PathBuf;

/// The labels of the export form's fields.
pub mod export_fields {
    pub const COUNTS: &str = "encoder scale";
    pub const START: &str = ">>";
}

/// Step 8: the motion program's settings and what was written.
#[derive(Debug, Clone)]
pub struct ExportStep {
    /// The motion program's encoder scale (counts per mm), edited with Enter.
    pub form: Form,
    /// (what, where) of each file written.
    pub written: Vec<(String, PathBuf)>,
    pub error: Option<String>,
    /// What the files were written from (a change since makes them stale).
    pub based_on: Option<ExportBasis>,
}

/// What an export was written from: the identification's inputs and chosen parameters,
/// and the validation captures.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportBasis {
    pub inputs: Option<u64>,
    pub chosen: Option<Params>,
    pub validation_seqs: Vec<u64>,
    /// The verdict's action the files' headers say (`None`: not known, a resumed session's
    /// files without the line).
    pub verdict: Option<String>,
}

impl ExportStep {
    /// `default_counts`: the paper's controller scale (export::galil).
    pub fn new(default_counts: f64) -> ExportStep {
        let mut form = Form::new(vec![
            Field::number(export_fields::COUNTS, default_counts, "counts/mm", 1.0, 1e9),
            Field::choice(export_fields::START, &["save and export"], 0),
        ]);
        // On "save and export": Enter exports at once with the defaults.
        form.cursor = 1;
        ExportStep { form, written: Vec::new(), error: None, based_on: None }
    }

    /// The encoder scale the motion program is written with.
    pub fn counts_per_mm(&self) -> Option<f64> {
        self.form.get(export_fields::COUNTS).value()
    }
}
