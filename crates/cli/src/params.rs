//! `powershift params`: the machine parameters with their units, ranges and descriptions.

use anyhow::Result;
use powershift_plant::FIELDS;

/// Prints the table of parameters.
pub fn run() -> Result<()> {
    say!(
        "{:<24} {:<8} {:<16} description",
        "key (under [machine])",
        "unit",
        "allowed"
    );
    for f in FIELDS {
        say!(
            "{:<24} {:<8} {:<16} {}",
            f.name,
            f.unit,
            f.range.to_string(),
            f.doc
        );
    }
    Ok(())
}
