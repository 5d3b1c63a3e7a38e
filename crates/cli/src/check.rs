//! `powershift check`: a scenario checked, and every value it resolves to printed as JSON.

use crate::files::load;
use anyhow::Result;
use std::path::PathBuf;

/// The arguments of `powershift check`.
#[derive(clap::Args)]
pub struct Args {
    /// Scenario file (TOML).
    pub scenario: PathBuf,
    /// Override a scenario key (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
}

/// Loads the scenario and prints it resolved.
pub fn run(a: &Args) -> Result<()> {
    let sc = load(&a.scenario, &a.sets)?;
    say!("{}", serde_json::to_string_pretty(&sc.to_json())?);
    Ok(())
}
