//! Writing a run's files: `trace.csv` and `summary.json`, all or nothing.
//!
//! Each file is written under a temporary name in the output folder and renamed into place
//! only when the run has finished and the file is complete, so an interrupted or failed run
//! leaves no half-written `trace.csv` or `summary.json` behind (at most a `.tmp` file, which
//! the next run replaces). Existing outputs are kept unless `force` is given.

use crate::error::SimError;
use crate::recorder::CsvRecorder;
use crate::run::simulate;
use crate::scenario::Scenario;
use crate::summary::RunSummary;
use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Names of the files a run writes.
pub const TRACE_FILE: &str = "trace.csv";
/// Name of the summary file.
pub const SUMMARY_FILE: &str = "summary.json";

/// Why the outputs could not be written.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// An output exists and `force` was not given.
    #[error("{0} exists; pass --force to overwrite it, or choose another --out folder")]
    Exists(PathBuf),
    /// A file-system error.
    #[error("{path}: {source}")]
    Io {
        /// The path involved.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The run failed; nothing was written.
    #[error("the run failed, nothing was written: {0}")]
    Sim(#[from] SimError),
}

/// What a finished run wrote.
#[derive(Debug, Clone)]
pub struct RunFiles {
    /// The trace.
    pub trace: PathBuf,
    /// The summary.
    pub summary: PathBuf,
    /// The figures.
    pub result: RunSummary,
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> OutputError + '_ {
    move |source| OutputError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Runs `sc` and writes its trace and summary into `dir`.
pub fn run_to_dir(sc: &Scenario, dir: &Path, force: bool) -> Result<RunFiles, OutputError> {
    let trace = dir.join(TRACE_FILE);
    let summary = dir.join(SUMMARY_FILE);
    if !force {
        for p in [&trace, &summary] {
            if p.exists() {
                return Err(OutputError::Exists(p.clone()));
            }
        }
    }
    let created = !dir.exists();
    fs::create_dir_all(dir).map_err(io(dir))?;
    let trace_tmp = dir.join(".trace.csv.tmp");
    let summary_tmp = dir.join(".summary.json.tmp");
    let result = (|| {
        let f = File::create(&trace_tmp).map_err(io(&trace_tmp))?;
        let mut rec = CsvRecorder::with_shaft(BufWriter::new(f), sc.machine.is_compliant())
            .map_err(io(&trace_tmp))?;
        let result = simulate(sc, &mut rec)?;
        let mut w = rec.finish().map_err(io(&trace_tmp))?;
        w.flush().map_err(io(&trace_tmp))?;
        let json = summary_json(sc, &result);
        let mut text =
            serde_json::to_string_pretty(&json).map_err(|e| io(&summary_tmp)(e.into()))?;
        text.push('\n');
        fs::write(&summary_tmp, text).map_err(io(&summary_tmp))?;
        Ok(result)
    })();
    let result = match result {
        Ok(r) => r,
        Err(e) => {
            let _ = fs::remove_file(&trace_tmp);
            let _ = fs::remove_file(&summary_tmp);
            if created {
                // Leave no empty folder behind a failed run.
                let _ = fs::remove_dir(dir);
            }
            return Err(e);
        }
    };
    fs::rename(&trace_tmp, &trace).map_err(io(&trace))?;
    fs::rename(&summary_tmp, &summary).map_err(io(&summary))?;
    Ok(RunFiles {
        trace,
        summary,
        result,
    })
}

/// The content of `summary.json`: the resolved scenario under `"scenario"`, then the figures.
pub fn summary_json(sc: &Scenario, r: &RunSummary) -> serde_json::Value {
    let mut out = serde_json::Map::new();
    out.insert(
        "powershift_version".into(),
        env!("CARGO_PKG_VERSION").into(),
    );
    out.insert("scenario".into(), sc.to_json());
    if let serde_json::Value::Object(m) = serde_json::to_value(r).unwrap_or_default() {
        out.extend(m);
    }
    serde_json::Value::Object(out)
}
