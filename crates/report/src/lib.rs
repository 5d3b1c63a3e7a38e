//! # powershift-report
//!
//! Figures and reports of powershift runs: the run figure laid out like the paper's figure
//! pairs ([`figure`]), written as SVG and PNG beside the trace, and the self-contained HTML
//! report that compares runs ([`report`]). Text uses an embedded font ([`font`]).

pub mod cycle;
pub mod figure;
pub mod font;
pub mod histogram;
pub mod pareto;
pub mod report;
pub mod table;

pub use figure::{FigureInfo, to_png, to_svg};
pub use table::TraceTable;

use std::path::{Path, PathBuf};

/// Name of the SVG figure in a run folder.
pub const SVG_FILE: &str = "plot.svg";
/// Name of the PNG figure in a run folder.
pub const PNG_FILE: &str = "plot.png";
/// Name of the CSV of exactly the data the figure plots.
pub const PLOT_CSV_FILE: &str = "plot.csv";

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

/// Reads a run folder's `summary.json`, which must hold the resolved scenario.
pub fn read_summary(dir: &Path) -> Result<serde_json::Value, ReportError> {
    let p = dir.join(powershift_sim::output::SUMMARY_FILE);
    let text = std::fs::read_to_string(&p).map_err(|e| io_err(&p, e))?;
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| io_err(&p, e))?;
    if !v["scenario"]["machine"].is_object() {
        return Err(io_err(
            &p,
            "not a summary written by `powershift run` (no \"scenario\" with its \"machine\")",
        ));
    }
    Ok(v)
}

/// Draws `plot.svg` and `plot.png` of the run in `dir` from its `trace.csv` and
/// `summary.json`, and writes `plot.csv` with exactly the data they plot; each file is written
/// under a temporary name and renamed when complete.
pub fn write_figures(dir: &Path) -> Result<(PathBuf, PathBuf), ReportError> {
    let table = TraceTable::from_csv(&dir.join(powershift_sim::output::TRACE_FILE))?;
    let info = FigureInfo::from_summary(&read_summary(dir)?);
    let svg_path = dir.join(SVG_FILE);
    let png_path = dir.join(PNG_FILE);
    let draw_err = |p: &Path, e: Box<dyn std::error::Error>| ReportError::Draw {
        path: p.to_path_buf(),
        message: e.to_string(),
    };
    let svg = to_svg(&table, &info).map_err(|e| draw_err(&svg_path, e))?;
    let svg_tmp = dir.join(".plot.svg.tmp");
    std::fs::write(&svg_tmp, svg).map_err(|e| io_err(&svg_tmp, e))?;
    // The bitmap backend picks its encoder from the file name, so the temporary keeps `.png`.
    let png_tmp = dir.join(".plot.tmp.png");
    to_png(&table, &info, &png_tmp).map_err(|e| draw_err(&png_path, e))?;
    let csv_tmp = dir.join(".plot.csv.tmp");
    std::fs::write(&csv_tmp, figure::to_csv(&table, &info)).map_err(|e| io_err(&csv_tmp, e))?;
    std::fs::rename(&csv_tmp, dir.join(PLOT_CSV_FILE))
        .map_err(|e| io_err(&dir.join(PLOT_CSV_FILE), e))?;
    std::fs::rename(&svg_tmp, &svg_path).map_err(|e| io_err(&svg_path, e))?;
    std::fs::rename(&png_tmp, &png_path).map_err(|e| io_err(&png_path, e))?;
    write_cycle_figures(dir, &table)?;
    Ok((svg_path, png_path))
}

/// Draws `cycle.svg`, `cycle.png` and `cycle.csv` ([`cycle`]) for a run with shift management,
/// each through a temporary name; for any other run, removes those of an earlier run so that
/// they cannot be taken for this one's.
fn write_cycle_figures(dir: &Path, table: &TraceTable) -> Result<(), ReportError> {
    let summary = read_summary(dir)?;
    let files = [cycle::SVG_FILE, cycle::PNG_FILE, cycle::CSV_FILE];
    if !cycle::has_cycle(&summary) {
        for f in files {
            let _ = std::fs::remove_file(dir.join(f));
        }
        return Ok(());
    }
    let draw_err = |p: &Path, e: Box<dyn std::error::Error>| ReportError::Draw {
        path: p.to_path_buf(),
        message: e.to_string(),
    };
    let svg_path = dir.join(cycle::SVG_FILE);
    let svg = cycle::to_svg(table, &summary).map_err(|e| draw_err(&svg_path, e))?;
    let svg_tmp = dir.join(".cycle.svg.tmp");
    std::fs::write(&svg_tmp, svg).map_err(|e| io_err(&svg_tmp, e))?;
    let png_path = dir.join(cycle::PNG_FILE);
    let png_tmp = dir.join(".cycle.tmp.png");
    cycle::to_png(table, &summary, &png_tmp).map_err(|e| draw_err(&png_path, e))?;
    let csv_tmp = dir.join(".cycle.csv.tmp");
    std::fs::write(&csv_tmp, cycle::to_csv(table)).map_err(|e| io_err(&csv_tmp, e))?;
    for (tmp, name) in [
        (csv_tmp, cycle::CSV_FILE),
        (svg_tmp, cycle::SVG_FILE),
        (png_tmp, cycle::PNG_FILE),
    ] {
        std::fs::rename(&tmp, dir.join(name)).map_err(|e| io_err(&dir.join(name), e))?;
    }
    Ok(())
}
