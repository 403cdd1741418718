//! The calibration report (`prrcal report`): one self-contained HTML page (figures inlined
//! as SVG) and a markdown twin (figures as PNG files beside it), built from a session:
//! stage, bench and tracker, assistant points and their consistency, the plan, the
//! identification with its identifiability, before/after tables, maps, and a verdict.
//!
//! The files: the page and its document builder (`doc`), the report assembled (`build`), the
//! summary card and verdict (`summary`), the text sections (`sections`), the figures' sections
//! (`plots`).

mod build;
mod doc;
mod plots;
mod sections;
mod summary;

pub use build::{Report, build};
pub use doc::ReportFigure;
pub use summary::{stage_words, verdict};

#[cfg(test)]
mod tests;
