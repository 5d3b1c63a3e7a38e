//! # powershift-report
//!
//! Figures and reports of powershift runs: the run figure laid out like the paper's figure
//! pairs ([`figure`]) and the cycle figure of a run with shift management ([`cycle`]), written
//! as SVG and PNG beside the trace; the Pareto figure of a sweep ([`pareto`]) and the
//! histograms of a Monte Carlo study ([`histogram`]); and the self-contained HTML report that
//! compares runs ([`report`]). Every figure draws a [`TraceTable`], the trace thinned to what
//! its pixels can show ([`table`]), so that it stays small and readable at any run length; its
//! text goes where it meets no other ([`layout`]), in an embedded font ([`font`]).

pub mod cycle;
pub mod envelope;
pub mod estimate;
pub mod figure;
pub mod font;
pub mod histogram;
pub mod layout;
pub mod pareto;
pub mod report;
pub mod table;

pub use figure::{FigureInfo, to_png, to_svg};
pub use table::TraceTable;

use powershift_sim::error::os_words;
use std::path::{Path, PathBuf};

/// Name of the SVG figure in a run folder.
pub const SVG_FILE: &str = "plot.svg";
/// Name of the PNG figure in a run folder.
pub const PNG_FILE: &str = "plot.png";
/// Name of the CSV of exactly the data the figure plots.
pub const PLOT_CSV_FILE: &str = "plot.csv";
/// Every file [`write_figures`] may write in a run folder.
pub const FIGURE_FILES: [&str; 9] = [
    SVG_FILE,
    PNG_FILE,
    PLOT_CSV_FILE,
    cycle::SVG_FILE,
    cycle::PNG_FILE,
    cycle::CSV_FILE,
    estimate::SVG_FILE,
    estimate::PNG_FILE,
    estimate::CSV_FILE,
];

/// Why a figure or report could not be made.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// The trace could not be read.
    #[error(transparent)]
    Table(#[from] table::TableError),
    /// A file could not be read or written.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// A folder is not one `powershift run` wrote.
    #[error(
        "{0} is not a run folder: it has no summary.json (`powershift run SCENARIO --out {0}` writes one)"
    )]
    NotARun(PathBuf),
    /// Drawing failed.
    #[error("drawing {path}: {message}")]
    Draw {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
}

fn io_err(path: &Path, e: impl std::fmt::Display) -> ReportError {
    ReportError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

fn io_words(path: &Path, e: &std::io::Error) -> ReportError {
    io_err(path, os_words(e))
}

/// Reads a run folder's `summary.json`, which must hold the resolved scenario.
pub fn read_summary(dir: &Path) -> Result<serde_json::Value, ReportError> {
    let p = dir.join(powershift_sim::output::SUMMARY_FILE);
    if !dir.is_dir() {
        return Err(io_err(dir, "no such folder"));
    }
    if !p.exists() {
        return Err(ReportError::NotARun(dir.to_path_buf()));
    }
    let text = std::fs::read_to_string(&p).map_err(|e| io_words(&p, &e))?;
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| io_err(&p, e))?;
    if !v["scenario"]["machine"].is_object() {
        return Err(io_err(
            &p,
            "not a summary written by `powershift run` (no \"scenario\" with its \"machine\")",
        ));
    }
    Ok(v)
}

/// The trace columns the figures draw, the time first.
pub fn figure_columns() -> Vec<&'static str> {
    let mut out = figure::columns();
    for c in cycle::columns().into_iter().chain(estimate::columns()) {
        if !out.contains(&c) {
            out.push(c);
        }
    }
    out
}

/// A recorder that fills the figures' table as the run of `sc` goes (so that the figures need
/// not read the trace back).
pub fn table_recorder(sc: &powershift_sim::Scenario) -> table::TableRecorder {
    let n = powershift_sim::run::sample_count(sc);
    let t1 = n as f64 * sc.controller.period_s;
    // The figures' columns are trace columns: a name that is not would be a bug of this crate.
    TraceTable::recorder(&figure_columns(), 0.0, t1, n as u64 + 1)
        .unwrap_or_else(|e| panic!("the figures plot a column the trace does not have: {e}"))
}

/// The figures' table of the run in `dir`, read from its `trace.csv`, with its `summary.json`.
pub fn read_table(dir: &Path, summary: &serde_json::Value) -> Result<TraceTable, ReportError> {
    let t1 = summary["final_time_s"].as_f64().unwrap_or(1.0);
    let n = summary["samples"].as_u64().unwrap_or(0) + 1;
    Ok(TraceTable::from_csv(
        &dir.join(powershift_sim::output::TRACE_FILE),
        &figure_columns(),
        0.0,
        t1,
        n,
    )?)
}

/// Draws `plot.svg` and `plot.png` of the run in `dir` from its `trace.csv` and
/// `summary.json`, and writes `plot.csv` with exactly the data they plot (and the cycle
/// figures for a run with shift management); each file is written under a temporary name and
/// renamed when complete.
pub fn write_figures(dir: &Path) -> Result<(PathBuf, PathBuf), ReportError> {
    let summary = read_summary(dir)?;
    let table = read_table(dir, &summary)?;
    write_figures_of(dir, &table, &summary)
}

/// Draws the figures of `table` and `summary` into `dir`, as [`write_figures`] does.
pub fn write_figures_of(
    dir: &Path,
    table: &TraceTable,
    summary: &serde_json::Value,
) -> Result<(PathBuf, PathBuf), ReportError> {
    let info = FigureInfo::from_summary(summary);
    let svg_path = dir.join(SVG_FILE);
    let png_path = dir.join(PNG_FILE);
    let draw_err = |p: &Path, e: Box<dyn std::error::Error>| ReportError::Draw {
        path: p.to_path_buf(),
        message: e.to_string(),
    };
    let svg = to_svg(table, &info).map_err(|e| draw_err(&svg_path, e))?;
    let svg_tmp = dir.join(".plot.svg.tmp");
    std::fs::write(&svg_tmp, svg).map_err(|e| io_words(&svg_tmp, &e))?;
    // The bitmap backend picks its encoder from the file name, so the temporary keeps `.png`.
    let png_tmp = dir.join(".plot.tmp.png");
    to_png(table, &info, &png_tmp).map_err(|e| draw_err(&png_path, e))?;
    let csv_tmp = dir.join(".plot.csv.tmp");
    std::fs::write(&csv_tmp, figure::to_csv(table, &info)).map_err(|e| io_words(&csv_tmp, &e))?;
    for (tmp, path) in [
        (csv_tmp, dir.join(PLOT_CSV_FILE)),
        (svg_tmp, svg_path.clone()),
        (png_tmp, png_path.clone()),
    ] {
        std::fs::rename(&tmp, &path).map_err(|e| io_words(&path, &e))?;
    }
    write_cycle_figures(dir, table, summary)?;
    write_estimate_figures(dir, table, summary)?;
    Ok((svg_path, png_path))
}

/// A figure drawn beside the run figure for some runs only: its three files (SVG, PNG, the CSV
/// of what it plots) and how to draw them.
struct SideFigure {
    files: [&'static str; 3],
    svg: fn(&TraceTable, &serde_json::Value) -> Drawn<String>,
    png: fn(&TraceTable, &serde_json::Value, &Path) -> Drawn<()>,
    csv: fn(&TraceTable) -> String,
}

/// What a drawing gives.
type Drawn<T> = Result<T, Box<dyn std::error::Error>>;

/// The cycle figure ([`cycle`]), for a run with shift management.
const CYCLE_FIGURE: SideFigure = SideFigure {
    files: [cycle::SVG_FILE, cycle::PNG_FILE, cycle::CSV_FILE],
    svg: cycle::to_svg,
    png: cycle::to_png,
    csv: cycle::to_csv,
};

/// The estimator figure ([`estimate`]), for a run whose controller reported estimates.
const ESTIMATE_FIGURE: SideFigure = SideFigure {
    files: [estimate::SVG_FILE, estimate::PNG_FILE, estimate::CSV_FILE],
    svg: estimate::to_svg,
    png: estimate::to_png,
    csv: estimate::to_csv,
};

/// Draws `cycle.svg`, `cycle.png` and `cycle.csv` for a run with shift management.
fn write_cycle_figures(
    dir: &Path,
    table: &TraceTable,
    summary: &serde_json::Value,
) -> Result<(), ReportError> {
    write_side_figure(
        dir,
        table,
        summary,
        cycle::has_cycle(summary),
        &CYCLE_FIGURE,
    )
}

/// Draws `estimate.svg`, `estimate.png` and `estimate.csv` for a run whose controller
/// reported estimates.
fn write_estimate_figures(
    dir: &Path,
    table: &TraceTable,
    summary: &serde_json::Value,
) -> Result<(), ReportError> {
    let present = estimate::has_estimate(table);
    write_side_figure(dir, table, summary, present, &ESTIMATE_FIGURE)
}

/// Draws `fig`'s files when the run has it (`present`), each through a temporary name; for any
/// other run, removes those of an earlier run so that they cannot be taken for this one's.
fn write_side_figure(
    dir: &Path,
    table: &TraceTable,
    summary: &serde_json::Value,
    present: bool,
    fig: &SideFigure,
) -> Result<(), ReportError> {
    let [svg_file, png_file, csv_file] = fig.files;
    if !present {
        for f in fig.files {
            let _ = std::fs::remove_file(dir.join(f));
        }
        return Ok(());
    }
    let draw_err = |p: &Path, e: Box<dyn std::error::Error>| ReportError::Draw {
        path: p.to_path_buf(),
        message: e.to_string(),
    };
    let stem = |f: &str| f.rsplit_once('.').map_or(f, |(s, _)| s).to_string();
    let svg_path = dir.join(svg_file);
    let svg = (fig.svg)(table, summary).map_err(|e| draw_err(&svg_path, e))?;
    let svg_tmp = dir.join(format!(".{}.svg.tmp", stem(svg_file)));
    std::fs::write(&svg_tmp, svg).map_err(|e| io_words(&svg_tmp, &e))?;
    // The bitmap backend picks its encoder from the file name, so the temporary keeps `.png`.
    let png_path = dir.join(png_file);
    let png_tmp = dir.join(format!(".{}.tmp.png", stem(png_file)));
    (fig.png)(table, summary, &png_tmp).map_err(|e| draw_err(&png_path, e))?;
    let csv_tmp = dir.join(format!(".{}.csv.tmp", stem(csv_file)));
    std::fs::write(&csv_tmp, (fig.csv)(table)).map_err(|e| io_words(&csv_tmp, &e))?;
    for (tmp, name) in [
        (csv_tmp, csv_file),
        (svg_tmp, svg_file),
        (png_tmp, png_file),
    ] {
        std::fs::rename(&tmp, dir.join(name)).map_err(|e| io_words(&dir.join(name), &e))?;
    }
    Ok(())
}
