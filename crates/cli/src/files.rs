//! What the commands share: a scenario loaded with its path in the error, output folders that
//! are not overwritten unless asked, and files written all or nothing.

use anyhow::{Context, Result};
use powershift_sim::Scenario;
use std::path::Path;

/// Loads the scenario at `path` with the overrides `sets`.
pub fn load(path: &Path, sets: &[String]) -> Result<Scenario> {
    Scenario::load(path, sets).with_context(|| format!("in scenario {}", path.display()))
}

/// A folder name from a scenario name: letters, digits, `-`, `_` and `.` kept, anything else
/// replaced by `_`, so that a name can never point outside `out/`.
pub fn folder_name(name: &str) -> String {
    let clean: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "-_.".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect();
    if clean.is_empty() || clean.chars().all(|c| c == '.') {
        "run".to_string()
    } else {
        clean
    }
}

/// Refuses to overwrite any of `files` in `out` unless `force`.
pub fn refuse_overwrite(out: &Path, files: &[&str], force: bool) -> Result<()> {
    if !force {
        for f in files {
            anyhow::ensure!(
                !out.join(f).exists(),
                "{} exists; pass --force to overwrite it",
                out.join(f).display()
            );
        }
    }
    Ok(())
}

/// Writes through a temporary file and a rename, so that no half-written file is left.
pub fn write_atomic(out: &Path, name: &str, body: String) -> Result<()> {
    let tmp = out.join(format!(".{name}.tmp"));
    std::fs::write(&tmp, body).with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, out.join(name))
        .with_context(|| format!("writing {}", out.join(name).display()))?;
    Ok(())
}

/// The text of a shard's `shard.toml`.
pub fn toml_string(m: &powershift_sim::shard::Manifest) -> Result<String> {
    Ok(format!(
        "kind = \"{}\"\nshard = \"{}\"\npoints = {}\nfingerprint = \"{}\"\n",
        m.kind, m.shard, m.points, m.fingerprint
    ))
}
