use anyhow::Result;
use clap::Args;
#[derive(Debug, Args)]
pub struct HistoryArgs {
    pub place: Option<std::path::PathBuf>,
}
pub fn run(_a: &HistoryArgs) -> Result<()> {
    Ok(())
}
