//! The workbench's state: plain data that only `update` changes and `derive` and the views
//! read. A leaf: nothing here imports the rest of the TUI, so each file reads alone.

pub mod app;
pub mod bench;
pub mod capture;
pub mod export;
pub mod form;
pub mod identify;
pub mod job;
pub mod moves;
pub mod plan;
pub mod points;
pub mod session;
pub mod settings;
pub mod status;
pub mod step;
pub mod store;
pub mod views;

pub use app::{App, RunConfig, Staleness, WatchState};
pub use bench::{BenchKind, BenchLink, SharedBench};
pub use capture::{Phase, Stamp};
pub use export::ExportBasis;
pub use form::{Field, FieldKind, Form, FormEvent};
pub use identify::METHODS;
pub use job::{AdviseInput, Job, JobKind, ReplayRequest, Running, Work};
pub use moves::{DeviationUm, MoveStep, MoveTarget};
pub use plan::{STRIDE_WORDS, plan_fields};
pub use points::{CheckItem, PointStep};
pub use session::session_fields;
pub use status::Tone;
pub use step::{Mode, Step, StepState};
pub use store::{MemoryStore, SaveFailure, Store};
pub use views::*;
