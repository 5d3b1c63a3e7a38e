//! What the commands share: a scenario loaded with its path in the error, output folders that
//! are not overwritten unless asked, and files written all or nothing.

use anyhow::{Context, Result};
use powershift_sim::Scenario;
use std::path::Path;

/// Loads the scenario at `path` with the overrides `sets`; what an override did beside setting
/// its key (a switch of the controller's kind drops the file's settings of other kinds) is
/// said on standard error.
pub fn load(path: &Path, sets: &[String]) -> Result<Scenario> {
    let (sc, notes) = match Scenario::load_noted(path, sets) {
        Ok(x) => x,
        // That error names the file already.
        Err(e @ powershift_sim::ScenarioError::Io { .. }) => return Err(e.into()),
        Err(e) => return Err(e).with_context(|| format!("in scenario {}", path.display())),
    };
    for n in notes {
        eprintln!("note: {n}");
    }
    Ok(sc)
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

/// Refuses an output folder that is a file, or that holds any of `files` unless `force`.
pub fn refuse_overwrite(out: &Path, files: &[&str], force: bool) -> Result<()> {
    Ok(powershift_sim::output::check_folder(out, files, force)?)
}

/// Creates the output folder `out` (and its parents).
pub fn create_folder(out: &Path) -> Result<()> {
    std::fs::create_dir_all(out).map_err(|e| {
        anyhow::anyhow!(
            "cannot create the folder {}: {}",
            out.display(),
            powershift_sim::error::os_words(&e)
        )
    })
}

/// Writes through a temporary file and a rename, so that no half-written file is left.
pub fn write_atomic(out: &Path, name: &str, body: String) -> Result<()> {
    let tmp = out.join(format!(".{name}.tmp"));
    let words = |p: &Path, e: std::io::Error| {
        anyhow::anyhow!(
            "cannot write {}: {}",
            p.display(),
            powershift_sim::error::os_words(&e)
        )
    };
    std::fs::write(&tmp, body).map_err(|e| words(&tmp, e))?;
    std::fs::rename(&tmp, out.join(name)).map_err(|e| words(&out.join(name), e))?;
    Ok(())
}

/// The text of a shard's `shard.toml`.
pub fn toml_string(m: &powershift_sim::shard::Manifest) -> Result<String> {
    Ok(format!(
        "kind = \"{}\"\nshard = \"{}\"\npoints = {}\nfingerprint = \"{}\"\n",
        m.kind, m.shard, m.points, m.fingerprint
    ))
}
