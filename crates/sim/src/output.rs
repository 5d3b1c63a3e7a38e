//! Writing a run's files: `trace.csv`, `summary.json` and, if asked, `trace.mf4`, all or
//! nothing.
//!
//! The trace streams to disk as the run goes, and memory stays flat however long the run: the
//! rows of a long run go in batches to a writer thread that formats and writes them (so the
//! simulation and the formatting share the work of two cores); a short run (at most
//! [`INLINE_ROWS`] rows, where a thread would cost more than it saves) writes them as they
//! come. Each file is written under a temporary
//! name in the output folder and renamed into place only when the run has finished and the
//! file is complete, so an interrupted or failed run leaves no half-written file behind (at
//! most a `.tmp` file, which the next run replaces). Existing outputs are kept unless `force`
//! is given.

use crate::error::{SimError, os_words};
use crate::mdf::MdfRecorder;
use crate::recorder::{CsvRecorder, EveryNth, NullRecorder, Recorder, Tee, TraceRow};
use crate::run::simulate;
use crate::scenario::Scenario;
use crate::summary::RunSummary;
use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::mpsc;

/// Name of the trace file.
pub const TRACE_FILE: &str = "trace.csv";
/// Name of the summary file.
pub const SUMMARY_FILE: &str = "summary.json";
/// Name of the MDF4 trace ([`crate::mdf`]).
pub const MDF_FILE: &str = "trace.mf4";

/// Why the outputs could not be written.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// Outputs exist and `force` was not given.
    #[error(
        "{} already holds {}; pass --force to overwrite, or choose another --out folder",
        .dir.display(),
        .files.join(", ")
    )]
    Exists {
        /// The folder.
        dir: PathBuf,
        /// The files found there.
        files: Vec<String>,
    },
    /// The output folder is a file.
    #[error("{} is a file, not a folder; choose another --out folder", .0.display())]
    NotAFolder(PathBuf),
    /// The output folder could not be made.
    #[error("cannot create the folder {}: {}", .path.display(), os_words(.source))]
    CreateFolder {
        /// The folder.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A file-system error.
    #[error("{}: {}", .path.display(), os_words(.source))]
    Io {
        /// The path involved.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The run failed; nothing was written.
    #[error("the run failed, nothing was written: {0}")]
    Sim(#[from] SimError),
    /// The run could not be made (a drawn machine that is not valid); nothing was written.
    #[error("the run failed, nothing was written: {0}")]
    Failed(String),
}

/// What a finished run wrote.
#[derive(Debug, Clone)]
pub struct RunFiles {
    /// The trace.
    pub trace: PathBuf,
    /// Rows in the trace.
    pub trace_rows: u64,
    /// The MDF4 trace, if asked for.
    pub mdf: Option<PathBuf>,
    /// The summary.
    pub summary: PathBuf,
    /// The figures.
    pub result: RunSummary,
}

/// How to write a run's files.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Overwrite existing outputs.
    pub force: bool,
    /// Write every `trace_every`-th sample to the traces (0 or 1: every sample).
    pub trace_every: u64,
    /// Also write `trace.mf4`.
    pub mdf: bool,
    /// Files the caller will write into the folder after the run (its figures): they are
    /// refused when they exist, as the run's own are.
    pub also_files: Vec<&'static str>,
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> OutputError + '_ {
    move |source| OutputError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Runs `sc` and writes its trace and summary into `dir`.
pub fn run_to_dir(sc: &Scenario, dir: &Path, force: bool) -> Result<RunFiles, OutputError> {
    let opts = RunOptions {
        force,
        ..RunOptions::default()
    };
    run_to_dir_with(sc, dir, &opts, &mut NullRecorder)
}

/// Refuses a folder that is a file, or that holds any of `files` unless `force`.
pub fn check_folder(dir: &Path, files: &[&str], force: bool) -> Result<(), OutputError> {
    if dir.exists() && !dir.is_dir() {
        return Err(OutputError::NotAFolder(dir.to_path_buf()));
    }
    if !force {
        let found: Vec<String> = files
            .iter()
            .filter(|f| dir.join(f).exists())
            .map(|f| f.to_string())
            .collect();
        if !found.is_empty() {
            return Err(OutputError::Exists {
                dir: dir.to_path_buf(),
                files: found,
            });
        }
    }
    Ok(())
}

/// Runs `sc`, passes every sample's row to `also` (figures, a progress bar) and writes the
/// trace and summary into `dir` as `opts` says.
pub fn run_to_dir_with(
    sc: &Scenario,
    dir: &Path,
    opts: &RunOptions,
    also: &mut dyn Recorder,
) -> Result<RunFiles, OutputError> {
    write_run(sc, dir, opts, also, &mut |rec| Ok(simulate(sc, rec)?))
}

/// What makes a run's rows: a simulation writing each sample's row to the recorder it is
/// given.
pub type Runner<'a> = dyn FnMut(&mut dyn Recorder) -> Result<RunSummary, OutputError> + 'a;

/// Writes the files of the run that `run` makes of `sc` (its rows to the traces and to `also`,
/// its summary with `sc` as the resolved scenario) into `dir` as `opts` says; a Monte Carlo
/// sample reruns this way with its drawn machine and its sensors.
pub fn write_run(
    sc: &Scenario,
    dir: &Path,
    opts: &RunOptions,
    also: &mut dyn Recorder,
    run: &mut Runner,
) -> Result<RunFiles, OutputError> {
    let trace = dir.join(TRACE_FILE);
    let summary = dir.join(SUMMARY_FILE);
    let mdf = opts.mdf.then(|| dir.join(MDF_FILE));
    let mut ours = vec![TRACE_FILE, SUMMARY_FILE];
    if opts.mdf {
        ours.push(MDF_FILE);
    }
    ours.extend(&opts.also_files);
    check_folder(dir, &ours, opts.force)?;
    let created = !dir.exists();
    fs::create_dir_all(dir).map_err(|source| OutputError::CreateFolder {
        path: dir.to_path_buf(),
        source,
    })?;
    let trace_tmp = dir.join(".trace.csv.tmp");
    let mdf_tmp = dir.join(".trace.mf4.tmp");
    let summary_tmp = dir.join(".summary.json.tmp");
    let result = (|| {
        let f = File::create(&trace_tmp).map_err(io(&trace_tmp))?;
        let csv = CsvRecorder::new(BufWriter::with_capacity(1 << 18, f)).map_err(io(&trace_tmp))?;
        let mdf_rec = match opts.mdf {
            true => Some(MdfRecorder::create(&mdf_tmp, &sc.faults).map_err(io(&mdf_tmp))?),
            false => None,
        };
        let threaded =
            (crate::run::sample_count(sc) as u64 + 1) / opts.trace_every.max(1) > INLINE_ROWS;
        let writer = Writer::start(csv, mdf_rec, threaded);
        let mut traces = EveryNth::new(writer, opts.trace_every);
        let simulated = {
            let mut tee = Tee(vec![&mut traces, also]);
            run(&mut tee)
        };
        let writer = traces.into_inner();
        // A failure to write is the cause of a failed run, if there is one.
        let (csv, mdf_rec) = writer.finish().map_err(|(e, mdf)| OutputError::Io {
            path: if mdf {
                mdf_tmp.clone()
            } else {
                trace_tmp.clone()
            },
            source: e,
        })?;
        let result = simulated?;
        let trace_rows = csv.rows();
        let mut w = csv.finish().map_err(io(&trace_tmp))?;
        w.flush().map_err(io(&trace_tmp))?;
        if let Some(m) = mdf_rec {
            m.finish().map_err(io(&mdf_tmp))?;
        }
        let json = summary_json(sc, &result);
        let mut text =
            serde_json::to_string_pretty(&json).map_err(|e| io(&summary_tmp)(e.into()))?;
        text.push('\n');
        fs::write(&summary_tmp, text).map_err(io(&summary_tmp))?;
        Ok((result, trace_rows))
    })();
    let (result, trace_rows) = match result {
        Ok(r) => r,
        Err(e) => {
            for f in [&trace_tmp, &mdf_tmp, &summary_tmp] {
                let _ = fs::remove_file(f);
            }
            if created {
                // Leave no empty folder behind a failed run.
                let _ = fs::remove_dir(dir);
            }
            return Err(e);
        }
    };
    fs::rename(&trace_tmp, &trace).map_err(io(&trace))?;
    if let Some(m) = &mdf {
        fs::rename(&mdf_tmp, m).map_err(io(m))?;
    } else {
        // An MDF4 trace of an earlier run would no longer match this one.
        let _ = fs::remove_file(dir.join(MDF_FILE));
    }
    fs::rename(&summary_tmp, &summary).map_err(io(&summary))?;
    Ok(RunFiles {
        trace,
        trace_rows,
        mdf,
        summary,
        result,
    })
}

/// Rows a batch carries to the writer thread.
const BATCH: usize = 1024;
/// Longest trace written without a writer thread \[rows\].
pub const INLINE_ROWS: u64 = 20_000;

type Csv = CsvRecorder<BufWriter<File>>;

/// The trace writers, on a thread of their own (the rows go to it in batches) or inline.
enum Writer {
    Thread(Threaded),
    /// The writers, and the first error (whether the MDF4 writer gave it).
    Inline(Box<Inline>),
}

/// The writers, and the first error they gave (and whether the MDF4 writer gave it).
type Inline = (Csv, Option<MdfRecorder>, Option<(std::io::Error, bool)>);

struct Threaded {
    tx: Option<mpsc::SyncSender<Vec<TraceRow>>>,
    back: mpsc::Receiver<Vec<TraceRow>>,
    batch: Vec<TraceRow>,
    thread: Option<std::thread::JoinHandle<WriterResult>>,
}

/// The writers back, or the first error and whether the MDF4 writer gave it.
type WriterResult = Result<(Csv, Option<MdfRecorder>), (std::io::Error, bool)>;

impl Writer {
    fn start(csv: Csv, mdf: Option<MdfRecorder>, threaded: bool) -> Self {
        if threaded {
            Writer::Thread(Threaded::start(csv, mdf))
        } else {
            Writer::Inline(Box::new((csv, mdf, None)))
        }
    }

    fn finish(self) -> WriterResult {
        match self {
            Writer::Thread(t) => t.finish(),
            Writer::Inline(b) => match *b {
                (_, _, Some(e)) => Err(e),
                (csv, mdf, None) => Ok((csv, mdf)),
            },
        }
    }
}

impl Recorder for Writer {
    fn record(&mut self, row: &TraceRow) -> std::io::Result<()> {
        match self {
            Writer::Thread(t) => t.record(row),
            Writer::Inline(b) => {
                let (csv, mdf, failed) = &mut **b;
                // The error goes back with its file from `finish`; the run just stops.
                let r = csv
                    .record(row)
                    .map_err(|e| (e, false))
                    .and_then(|()| match mdf {
                        Some(m) => m.record(row).map_err(|e| (e, true)),
                        None => Ok(()),
                    });
                r.map_err(|e| {
                    *failed = Some(e);
                    std::io::Error::other("the trace writer stopped")
                })
            }
        }
    }
}

impl Threaded {
    fn start(mut csv: Csv, mut mdf: Option<MdfRecorder>) -> Self {
        let (tx, rx) = mpsc::sync_channel::<Vec<TraceRow>>(2);
        let (give_back, back) = mpsc::channel::<Vec<TraceRow>>();
        let thread = std::thread::spawn(move || -> WriterResult {
            for mut rows in rx {
                for r in &rows {
                    csv.record(r).map_err(|e| (e, false))?;
                    if let Some(m) = mdf.as_mut() {
                        m.record(r).map_err(|e| (e, true))?;
                    }
                }
                rows.clear();
                // The buffer goes back to be filled again (if the run is still going).
                let _ = give_back.send(rows);
            }
            Ok((csv, mdf))
        });
        Self {
            tx: Some(tx),
            back,
            batch: Vec::with_capacity(BATCH),
            thread: Some(thread),
        }
    }

    fn send(&mut self) -> std::io::Result<()> {
        let next = self
            .back
            .try_recv()
            .unwrap_or_else(|_| Vec::with_capacity(BATCH));
        let full = std::mem::replace(&mut self.batch, next);
        match &self.tx {
            Some(tx) => tx
                .send(full)
                .map_err(|_| std::io::Error::other("the trace writer stopped")),
            None => Ok(()),
        }
    }

    /// Sends what is left, waits for the thread and returns the writers.
    fn finish(mut self) -> WriterResult {
        let sent = if self.batch.is_empty() {
            Ok(())
        } else {
            self.send()
        };
        drop(self.tx.take());
        let joined = match self.thread.take().map(|t| t.join()) {
            Some(Ok(r)) => r,
            _ => Err((std::io::Error::other("the trace writer failed"), false)),
        };
        match (joined, sent) {
            (Ok(w), Ok(())) => Ok(w),
            (Err(e), _) => Err(e),
            (Ok(_), Err(e)) => Err((e, false)),
        }
    }
}

impl Recorder for Threaded {
    fn record(&mut self, row: &TraceRow) -> std::io::Result<()> {
        self.batch.push(*row);
        if self.batch.len() >= BATCH {
            self.send()?;
        }
        Ok(())
    }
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
