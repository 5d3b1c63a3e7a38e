//! `powershift merge`: the shard folders of one sweep or Monte Carlo study joined into the
//! files one unsharded run writes.

use crate::files::{refuse_overwrite, write_atomic};
use anyhow::{Context, Result};
use std::path::{Path, PathBuf};

/// The arguments of `powershift merge`.
#[derive(clap::Args)]
pub struct Args {
    /// Shard folders written by `sweep`, `robust` or `envelope` with `--shard K/N`, every K once.
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    /// Overwrite existing outputs.
    #[arg(long)]
    pub force: bool,
}

/// Joins the shards into the files one unsharded sweep or study writes.
pub fn run(a: &Args) -> Result<()> {
    let (dirs, out, force) = (&a.dirs, a.out.as_path(), a.force);
    let mut kinds: Vec<(String, &Path)> = Vec::with_capacity(dirs.len());
    for d in dirs {
        let manifest = d.join("shard.toml");
        anyhow::ensure!(
            manifest.exists(),
            "{} has no shard.toml: merge joins folders written with --shard K/N",
            d.display()
        );
        let text = std::fs::read_to_string(&manifest)
            .with_context(|| format!("reading {}", manifest.display()))?;
        let kind = powershift_sim::shard::kind_of(&text)
            .map_err(|e| anyhow::anyhow!("{}: {e}", d.display()))?;
        if let Some((k0, d0)) = kinds.first() {
            anyhow::ensure!(
                *k0 == kind,
                "{} is a {kind} shard but {} is a {k0} shard: not the same study",
                d.display(),
                d0.display()
            );
        }
        // Writing into a shard would destroy it.
        anyhow::ensure!(
            !same_dir(d, out),
            "--out {} is one of the shard folders; choose another",
            out.display()
        );
        kinds.push((kind, d.as_path()));
    }
    let kind = kinds.first().map(|k| k.0.clone()).unwrap_or_default();
    let data = match kind.as_str() {
        "robust" => "samples.csv",
        "envelope" => "envelope.csv",
        _ => "sweep.csv",
    };
    let mut shards = Vec::with_capacity(dirs.len());
    for d in dirs {
        let read = |f: &str| {
            std::fs::read_to_string(d.join(f))
                .with_context(|| format!("reading {}", d.join(f).display()))
        };
        shards.push((d.display().to_string(), read("shard.toml")?, read(data)?));
    }
    if kind == "robust" {
        return crate::robust::merge(&shards, out, force);
    }
    if kind == "envelope" {
        return crate::envelope::merge(&shards, &dirs[0], out, force);
    }
    let m = powershift_sim::shard::merge(&shards).map_err(|e| anyhow::anyhow!(e))?;
    let files = ["sweep.csv", "pareto.csv", "pareto.svg", "pareto.png"];
    refuse_overwrite(out, &files, force)?;
    crate::files::create_folder(out)?;
    write_atomic(out, "sweep.csv", m.sweep_csv)?;
    crate::sweep::write_fronts_streamed(
        out,
        &m.keys,
        &powershift_sim::sweep::fronts(&m.objectives),
    )?;
    say!(
        "powershift merge: {} sweep shards, {} points",
        dirs.len(),
        m.objectives.len()
    );
    for f in files {
        say!("  wrote {}", out.join(f).display());
    }
    Ok(())
}

/// Whether `a` and `b` are the same existing folder.
fn same_dir(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => false,
    }
}
