//! `powershift report`: one self-contained HTML report comparing run folders.

use anyhow::Result;
use std::path::PathBuf;

/// The arguments of `powershift report`.
#[derive(clap::Args)]
pub struct Args {
    /// Run folders (each with trace.csv and summary.json).
    #[arg(required = true)]
    pub runs: Vec<PathBuf>,
    /// The HTML file to write.
    #[arg(long)]
    pub out: PathBuf,
    /// Overwrite an existing report.
    #[arg(long)]
    pub force: bool,
}

/// Writes the report.
pub fn run(a: &Args) -> Result<()> {
    powershift_report::report::write(&a.runs, &a.out, a.force)?;
    say!("wrote {} ({} runs)", a.out.display(), a.runs.len());
    Ok(())
}
