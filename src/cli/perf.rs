//! `prrcal perf`: timings of the work people wait for (the timing harness in `src/perf/`).

use super::error::BadInput;
use crate::perf::{self, cases};
use anyhow::Result;
use clap::{Args, ValueEnum};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub enum PerfFormat {
    #[default]
    Table,
    Json,
}

#[derive(Debug, Args)]
pub struct PerfArgs {
    /// Smaller problems and fewer repeats (a smoke run, not the figures to quote)
    #[arg(long)]
    pub quick: bool,
    #[arg(long, value_enum, default_value_t)]
    pub format: PerfFormat,
    /// Run only these groups (comma-separated): ik, fk, error_map, identify, montecarlo, shortest, replay, frame
    #[arg(long, value_delimiter = ',')]
    pub only: Vec<String>,
}

pub fn run(a: &PerfArgs) -> Result<()> {
    let effort = if a.quick { cases::Effort::QUICK } else { cases::Effort::FULL };
    if cfg!(debug_assertions) {
        eprintln!("note: this is a debug build; quote figures from `cargo run --release -- perf`");
    }
    if let Some(bad) = a.only.iter().find(|g| !cases::GROUPS.contains(&g.as_str())) {
        return Err(
            BadInput(format!("--only: unknown group `{bad}`; expected one of {}", cases::GROUPS.join(", "))).into()
        );
    }
    let results = cases::all(effort, &a.only);
    match a.format {
        PerfFormat::Table => print!("{}", perf::table(&results)),
        PerfFormat::Json => print!("{}", perf::json(&results)),
    }
    Ok(())
}
