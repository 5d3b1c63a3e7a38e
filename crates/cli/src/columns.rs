//! `powershift columns`: the trace's columns with their units and meanings.

use anyhow::Result;
use powershift_sim::recorder::{COLUMNS, Kind};

/// Prints the table of the trace's columns; `tsv`: tab-separated, with a header line, for
/// scripts.
pub fn run(tsv: bool) -> Result<()> {
    if tsv {
        say!("name\tunit\tkind\tdescription");
    } else {
        say!("{:<30} {:<6} {:<6} description", "column", "unit", "kind");
    }
    for c in COLUMNS {
        let kind = match c.kind {
            Kind::Real => "number",
            Kind::Count => "count",
            Kind::Text(_) => "name",
        };
        if tsv {
            say!("{}\t{}\t{kind}\t{}", c.name, c.unit, c.doc);
        } else {
            say!("{:<30} {:<6} {:<6} {}", c.name, c.unit, kind, c.doc);
        }
    }
    Ok(())
}
