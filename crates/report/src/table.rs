//! A run's trace as columns, read back from `trace.csv` or taken from memory.

use powershift_sim::recorder::{COLUMNS, TraceRow};
use std::path::Path;

/// The trace of one run, column by column.
#[derive(Debug, Clone, Default)]
pub struct TraceTable {
    names: Vec<String>,
    numeric: Vec<Vec<f64>>,
    /// The controller phase at each sample.
    pub phase: Vec<String>,
}

/// The trace could not be read.
#[derive(Debug, thiserror::Error)]
pub enum TableError {
    /// Reading or parsing the CSV failed.
    #[error("{path}: {message}")]
    Csv {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// A column the figures need is missing.
    #[error("{path}: no column `{column}`")]
    Missing {
        /// The file.
        path: String,
        /// The column.
        column: String,
    },
}

impl TraceTable {
    /// Reads a `trace.csv` written by `powershift run`.
    pub fn from_csv(path: &Path) -> Result<Self, TableError> {
        let err = |message: String| TableError::Csv {
            path: path.display().to_string(),
            message,
        };
        let mut rd = csv::Reader::from_path(path).map_err(|e| err(e.to_string()))?;
        let headers: Vec<String> = rd
            .headers()
            .map_err(|e| err(e.to_string()))?
            .iter()
            .map(String::from)
            .collect();
        let phase_col =
            headers
                .iter()
                .position(|h| h == "phase")
                .ok_or_else(|| TableError::Missing {
                    path: path.display().to_string(),
                    column: "phase".into(),
                })?;
        let mut t = TraceTable {
            names: headers.clone(),
            numeric: vec![Vec::new(); headers.len()],
            phase: Vec::new(),
        };
        for rec in rd.records() {
            let rec = rec.map_err(|e| err(e.to_string()))?;
            for (i, field) in rec.iter().enumerate() {
                if i == phase_col {
                    t.phase.push(field.to_string());
                }
                // Text columns (phase, reason) read as NaN and are not plotted.
                t.numeric[i].push(field.parse::<f64>().unwrap_or(f64::NAN));
            }
        }
        // The figures need these columns, and at least one sample.
        for column in [
            "t_s",
            "omega_m_rad_s",
            "omega_v_rad_s",
            "drive_torque_nm",
            "drive_torque_demand_nm",
        ] {
            if t.col(column).is_none() {
                return Err(TableError::Missing {
                    path: path.display().to_string(),
                    column: column.into(),
                });
            }
        }
        if t.is_empty() {
            return Err(err("the trace has no sample".into()));
        }
        Ok(t)
    }

    /// The trace of rows kept in memory.
    pub fn from_rows(rows: &[TraceRow]) -> Self {
        // Through the same text form as the CSV, so that a figure made during a run and one
        // made later from its trace are identical.
        let mut t = TraceTable {
            names: COLUMNS.iter().map(|s| s.to_string()).collect(),
            numeric: vec![Vec::with_capacity(rows.len()); COLUMNS.len()],
            phase: Vec::with_capacity(rows.len()),
        };
        for r in rows {
            for (i, field) in r.fields().iter().enumerate() {
                t.numeric[i].push(field.parse::<f64>().unwrap_or(f64::NAN));
            }
            t.phase.push(r.phase.name().to_string());
        }
        t
    }

    /// The table thinned to at most about `max_rows` rows: every k-th row, the last one kept.
    pub fn decimated(&self, max_rows: usize) -> TraceTable {
        let n = self.len();
        if n <= max_rows || max_rows < 2 {
            return self.clone();
        }
        let k = n.div_ceil(max_rows - 1);
        let keep: Vec<usize> = (0..n).step_by(k).chain(std::iter::once(n - 1)).collect();
        let mut keep = keep;
        keep.dedup();
        TraceTable {
            names: self.names.clone(),
            numeric: self
                .numeric
                .iter()
                .map(|c| keep.iter().map(|&i| c[i]).collect())
                .collect(),
            phase: keep.iter().map(|&i| self.phase[i].clone()).collect(),
        }
    }

    /// A numeric column by name.
    pub fn col(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.numeric[i].as_slice())
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.phase.len()
    }

    /// Whether the trace has no sample.
    pub fn is_empty(&self) -> bool {
        self.phase.is_empty()
    }
}
