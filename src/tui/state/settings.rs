//! Step 1's settings as values: what the session form is read into, what a resumed file
//! gives, and what the bench, the plan, the identification and the save read. The form is
//! only their editor (`session`): a resume puts the file's values here and shows them in
//! the form, it does not pass them through the form as text.

use super::bench::BenchKind;
use prrcal::model::nongeometric::Imperfections;
use prrcal::sim::Scenario;
use std::path::PathBuf;

/// A controller's encoder scale when the form says 0 (the simulated stage's exact encoder,
/// which is no scale for a controller).
const CONTROLLER_COUNTS_PER_MM: f64 = 20_000.0;

/// The session's settings.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// The nominal stage's parameter file; None: the paper's stage (or a resumed file's own).
    pub stage_file: Option<PathBuf>,
    pub bench: BenchKind,
    /// The paper scenario the simulated stage follows.
    pub scenario: Scenario,
    /// The tracker's export file (the watched file, the controller bench's readings).
    pub tracker_file: PathBuf,
    /// The controller's address as typed (`HOST[:PORT]`).
    pub controller: String,
    /// The tracker's emScon server (`HOST[:PORT]`); empty: none.
    pub emscon: String,
    /// The axis letters of chains 1, 2, 3 (upper case).
    pub axes: String,
    pub tracker_um: f64,
    /// The simulated stage's imperfections (its `counts_per_mm` is the form's encoder scale,
    /// which a controller bench reads as its scale).
    pub imperfections: Imperfections,
    /// The measurement rounds of the W and assistant points (at least 1).
    pub rounds: usize,
    pub operator: String,
}

impl Settings {
    /// The encoders' counts per mm a controller bench uses (0, the simulated stage's exact
    /// encoder, is no scale for one).
    pub fn controller_counts_per_mm(&self) -> f64 {
        Some(self.imperfections.counts_per_mm).filter(|v| *v > 0.0).unwrap_or(CONTROLLER_COUNTS_PER_MM)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_controller_bench_reads_an_exact_encoder_as_its_default_scale() {
        let mut s = crate::tui::state::session::SessionStep::new().settings;
        s.imperfections.counts_per_mm = 0.0;
        assert_eq!(s.controller_counts_per_mm(), CONTROLLER_COUNTS_PER_MM);
        s.imperfections.counts_per_mm = 1000.0;
        assert_eq!(s.controller_counts_per_mm(), 1000.0);
    }
}
