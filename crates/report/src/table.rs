//! A run's trace as the figures draw it: the columns they plot, thinned to what a pixel column
//! can show, and the controller's phases and the injected faults as bands over time.
//!
//! A figure is some 1200 pixels wide; a 600 s run has 600,001 samples. The table cuts the run
//! into [`BUCKETS`] equal spans of time and keeps, of each span, its first and last sample and
//! the samples where any kept column has its minimum or its maximum. Every line drawn through
//! the kept samples then covers, in each pixel column, the same range as through all of them
//! (the envelope and the spikes stay), and the figure and its data (`plot.csv`) no longer grow
//! with the run. A trace of at most [`KEEP_ALL`] samples is kept whole. The bands are made from
//! every sample.
//!
//! The table is filled as the run goes ([`TraceTable::recorder`], a
//! [`powershift_sim::recorder::Recorder`]) or from a `trace.csv` read line by line
//! ([`TraceTable::from_csv`]); both keep the same samples, since the CSV's numbers read back to
//! the very values.

use powershift_sim::recorder::{COLUMNS, Recorder, TraceRow, Value};
use std::io::BufRead;
use std::path::Path;

/// Number of spans of time a long trace is cut into.
pub const BUCKETS: usize = 1500;
/// Longest trace kept whole.
pub const KEEP_ALL: u64 = 4 * BUCKETS as u64;

/// A stretch of time with one name: a controller phase, or an injected fault.
#[derive(Debug, Clone, PartialEq)]
pub struct Band {
    /// Start \[s\].
    pub start_s: f64,
    /// End \[s\] (the next band's start, or the last sample).
    pub end_s: f64,
    /// The phase's or the fault's name.
    pub name: String,
}

/// The trace of one run as the figures draw it.
#[derive(Debug, Clone, Default)]
pub struct TraceTable {
    names: Vec<String>,
    numeric: Vec<Vec<f64>>,
    /// The controller's phases, from every sample.
    pub phases: Vec<Band>,
    /// The injected faults while active, from every sample.
    pub faults: Vec<Band>,
    samples: u64,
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
    #[error("{path}: no column `{column}`; is it a trace.csv written by `powershift run`?")]
    Missing {
        /// The file.
        path: String,
        /// The column.
        column: String,
    },
}

/// Fills a [`TraceTable`] sample by sample.
#[derive(Debug, Clone)]
pub struct TableBuilder {
    names: Vec<String>,
    out: Vec<Vec<f64>>,
    t0: f64,
    t1: f64,
    keep_all: bool,
    bucket: Option<usize>,
    /// The samples of the present span: their values, column after column of each sample.
    pending: Vec<f64>,
    phases: Vec<Band>,
    faults: Vec<Band>,
    fault_open: bool,
    last_t: f64,
    samples: u64,
}

impl TableBuilder {
    /// A table of `columns` (the first is the time) for a run from `t0_s` to `t1_s` of about
    /// `expected` samples.
    pub fn new(columns: &[&str], t0_s: f64, t1_s: f64, expected: u64) -> Self {
        Self {
            names: columns.iter().map(|c| c.to_string()).collect(),
            out: vec![Vec::new(); columns.len()],
            t0: t0_s,
            t1: t1_s.max(t0_s + 1e-9),
            keep_all: expected <= KEEP_ALL,
            bucket: None,
            pending: Vec::new(),
            phases: Vec::new(),
            faults: Vec::new(),
            fault_open: false,
            last_t: t0_s,
            samples: 0,
        }
    }

    /// Takes one sample: the values of the columns (time first), the phase's name and the
    /// injected fault's (empty for none).
    pub fn push(&mut self, values: &[f64], phase: &str, fault: &str) {
        let t = values[0];
        self.samples += 1;
        self.last_t = t;
        match self.phases.last_mut() {
            Some(b) if b.name == phase => b.end_s = t,
            _ => {
                if let Some(b) = self.phases.last_mut() {
                    b.end_s = t;
                }
                self.phases.push(Band {
                    start_s: t,
                    end_s: t,
                    name: phase.to_string(),
                });
            }
        }
        match (self.fault_open, self.faults.last_mut()) {
            (true, Some(b)) if b.name == fault => b.end_s = t,
            (open, last) => {
                if let (true, Some(b)) = (open, last) {
                    b.end_s = t;
                }
                self.fault_open = !fault.is_empty();
                if self.fault_open {
                    self.faults.push(Band {
                        start_s: t,
                        end_s: t,
                        name: fault.to_string(),
                    });
                }
            }
        }
        if self.keep_all {
            for (c, v) in self.out.iter_mut().zip(values) {
                c.push(*v);
            }
            return;
        }
        let b = (((t - self.t0) / (self.t1 - self.t0)) * BUCKETS as f64)
            .floor()
            .clamp(0.0, (BUCKETS - 1) as f64) as usize;
        if self.bucket != Some(b) {
            self.flush();
            self.bucket = Some(b);
        }
        self.pending.extend_from_slice(values);
    }

    /// The kept samples of the present span, in time order.
    fn flush(&mut self) {
        let k = self.names.len();
        let n = self.pending.len() / k;
        if n == 0 {
            return;
        }
        let mut keep = vec![false; n];
        keep[0] = true;
        keep[n - 1] = true;
        for c in 1..k {
            let (mut lo, mut hi) = (None::<(usize, f64)>, None::<(usize, f64)>);
            for i in 0..n {
                let v = self.pending[i * k + c];
                if v.is_nan() {
                    continue;
                }
                if lo.is_none_or(|(_, x)| v < x) {
                    lo = Some((i, v));
                }
                if hi.is_none_or(|(_, x)| v > x) {
                    hi = Some((i, v));
                }
            }
            for (i, _) in lo.into_iter().chain(hi) {
                keep[i] = true;
            }
        }
        for (i, _) in keep.iter().enumerate().filter(|(_, k)| **k) {
            for (c, col) in self.out.iter_mut().enumerate() {
                col.push(self.pending[i * k + c]);
            }
        }
        self.pending.clear();
    }

    /// The table.
    pub fn finish(mut self) -> TraceTable {
        self.flush();
        if self.fault_open
            && let Some(b) = self.faults.last_mut()
        {
            b.end_s = self.last_t;
        }
        TraceTable {
            names: self.names,
            numeric: self.out,
            phases: self.phases,
            faults: self.faults,
            samples: self.samples,
        }
    }
}

/// A [`TableBuilder`] fed by a run's rows.
#[derive(Debug, Clone)]
pub struct TableRecorder {
    builder: TableBuilder,
    columns: Vec<usize>,
    values: Vec<f64>,
}

impl TableRecorder {
    /// The table so far.
    pub fn finish(self) -> TraceTable {
        self.builder.finish()
    }
}

fn number(v: Value) -> f64 {
    match v {
        Value::Real(x) => x,
        Value::Maybe(x) => x.unwrap_or(f64::NAN),
        Value::Count(n) => f64::from(n),
        Value::Text(_) => f64::NAN,
    }
}

impl Recorder for TableRecorder {
    fn record(&mut self, row: &TraceRow) -> std::io::Result<()> {
        self.values.clear();
        self.values.extend(
            self.columns
                .iter()
                .map(|&i| number((COLUMNS[i].value)(row))),
        );
        let fault = row.fault_injected.map_or("", |f| f.name());
        self.builder.push(&self.values, row.phase.name(), fault);
        Ok(())
    }
}

impl TraceTable {
    /// A recorder that fills the table of `columns` (trace column names, the time first) as a
    /// run from `t0_s` to `t1_s` of `expected` samples goes. Unknown names are refused.
    pub fn recorder(
        columns: &[&str],
        t0_s: f64,
        t1_s: f64,
        expected: u64,
    ) -> Result<TableRecorder, TableError> {
        let idx = columns
            .iter()
            .map(|c| {
                powershift_sim::recorder::column(c)
                    .map(|(i, _)| i)
                    .ok_or_else(|| TableError::Missing {
                        path: "the trace".into(),
                        column: c.to_string(),
                    })
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(TableRecorder {
            builder: TableBuilder::new(columns, t0_s, t1_s, expected),
            columns: idx,
            values: Vec::with_capacity(columns.len()),
        })
    }

    /// The table of `columns` of rows kept in memory.
    pub fn from_rows(columns: &[&str], rows: &[TraceRow]) -> Result<Self, TableError> {
        let (t0, t1) = (
            rows.first().map_or(0.0, |r| r.t_s),
            rows.last().map_or(1.0, |r| r.t_s),
        );
        let mut rec = Self::recorder(columns, t0, t1, rows.len() as u64)?;
        for r in rows {
            let _ = rec.record(r);
        }
        Ok(rec.finish())
    }

    /// Reads the `columns` of a `trace.csv` written by `powershift run`, line by line, for a
    /// run from `t0_s` to `t1_s` of `expected` samples (from its `summary.json`).
    pub fn from_csv(
        path: &Path,
        columns: &[&str],
        t0_s: f64,
        t1_s: f64,
        expected: u64,
    ) -> Result<Self, TableError> {
        let err = |message: String| TableError::Csv {
            path: path.display().to_string(),
            message,
        };
        let file =
            std::fs::File::open(path).map_err(|e| err(powershift_sim::error::os_words(&e)))?;
        let mut lines = std::io::BufReader::with_capacity(1 << 16, file).lines();
        let header = match lines.next() {
            Some(h) => h.map_err(|e| err(powershift_sim::error::os_words(&e)))?,
            None => return Err(err("the file is empty".into())),
        };
        let headers: Vec<&str> = header.split(',').collect();
        let find = |name: &str| {
            headers
                .iter()
                .position(|h| *h == name)
                .ok_or_else(|| TableError::Missing {
                    path: path.display().to_string(),
                    column: name.into(),
                })
        };
        let idx = columns
            .iter()
            .map(|c| find(c))
            .collect::<Result<Vec<_>, _>>()?;
        let phase = find("phase")?;
        let fault = headers.iter().position(|h| *h == "fault_injected");
        let mut b = TableBuilder::new(columns, t0_s, t1_s, expected);
        let mut values = vec![0.0; columns.len()];
        for (n, line) in lines.enumerate() {
            let line = line.map_err(|e| err(powershift_sim::error::os_words(&e)))?;
            let fields: Vec<&str> = line.split(',').collect();
            if fields.len() != headers.len() {
                return Err(err(format!(
                    "line {}: {} fields, the header has {}",
                    n + 2,
                    fields.len(),
                    headers.len()
                )));
            }
            for (v, &i) in values.iter_mut().zip(&idx) {
                // An empty field (no driver's target) is no value.
                *v = if fields[i].is_empty() {
                    f64::NAN
                } else {
                    fields[i].parse().map_err(|_| {
                        err(format!(
                            "line {}: `{}` is not a number ({})",
                            n + 2,
                            fields[i],
                            headers[i]
                        ))
                    })?
                };
            }
            b.push(&values, fields[phase], fault.map_or("", |i| fields[i]));
        }
        let t = b.finish();
        if t.is_empty() {
            return Err(err("the trace has no sample".into()));
        }
        Ok(t)
    }

    /// A kept column by name.
    pub fn col(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.numeric[i].as_slice())
    }

    /// Number of kept samples.
    pub fn len(&self) -> usize {
        self.numeric.first().map_or(0, Vec::len)
    }

    /// Whether no sample is kept.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Number of samples the table was made from.
    pub fn samples(&self) -> u64 {
        self.samples
    }

    /// First and last time \[s\].
    pub fn span(&self) -> (f64, f64) {
        let t = self.numeric.first().map_or(&[][..], Vec::as_slice);
        (
            t.first().copied().unwrap_or(0.0),
            t.last().copied().unwrap_or(1.0),
        )
    }
}

/// A figure's plotted data as CSV: `t_s`, then one column a header of `headers` (name and unit)
/// with its values, a value that is not finite left empty. The figures write it beside
/// themselves, so that what they draw can be read back exactly.
pub fn plotted_csv(time: &[f64], headers: &[String], values: &[Vec<f64>]) -> String {
    let mut out = String::from("t_s");
    for h in headers {
        out.push(',');
        out.push_str(h);
    }
    out.push('\n');
    for (i, ti) in time.iter().enumerate() {
        out.push_str(&powershift_sim::recorder::fmt_f64(*ti));
        for x in values {
            out.push(',');
            let y = x.get(i).copied().unwrap_or(f64::NAN);
            if y.is_finite() {
                out.push_str(&powershift_sim::recorder::fmt_f64(y));
            }
        }
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn synthetic(n: u64) -> TraceTable {
        let mut b = TableBuilder::new(&["t_s", "a"], 0.0, (n - 1) as f64, n);
        for i in 0..n {
            // A slow sine with one spike at sample 777.
            let t = i as f64;
            let spike = if i == 777 { 50.0 } else { 0.0 };
            let phase = if i < n / 2 { "drive" } else { "lockup-clamp" };
            b.push(&[t, (t / 1000.0).sin() + spike], phase, "");
        }
        b.finish()
    }

    #[test]
    fn a_long_trace_keeps_every_span_s_extremes_and_a_short_one_is_whole() {
        let n = 600_001;
        let t = synthetic(n);
        assert_eq!(t.samples(), n);
        assert!(t.len() < 4 * BUCKETS + 2, "{} kept", t.len());
        let a = t.col("a").unwrap();
        assert!(a.iter().any(|v| *v > 50.0), "the spike is kept");
        let whole = synthetic(KEEP_ALL);
        assert_eq!(whole.len() as u64, KEEP_ALL);
        // The bands come from every sample.
        assert_eq!(t.phases.len(), 2);
        assert_eq!(t.phases[0].end_s, t.phases[1].start_s);
        assert_eq!(t.phases[1].end_s, (n - 1) as f64);
    }

    #[test]
    fn in_every_span_the_kept_samples_have_the_span_s_minimum_and_maximum() {
        let n = 100_000u64;
        let mut b = TableBuilder::new(&["t_s", "a"], 0.0, (n - 1) as f64, n);
        let mut x = 1u64;
        let mut all = Vec::new();
        for i in 0..n {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let v = (x >> 11) as f64 / (1u64 << 53) as f64;
            all.push((i as f64, v));
            b.push(&[i as f64, v], "drive", "");
        }
        let t = b.finish();
        let (kt, ka) = (t.col("t_s").unwrap(), t.col("a").unwrap());
        let span = |t: f64| {
            ((t / (n - 1) as f64) * BUCKETS as f64)
                .floor()
                .min((BUCKETS - 1) as f64) as usize
        };
        for s in 0..BUCKETS {
            let full: Vec<f64> = all.iter().filter(|p| span(p.0) == s).map(|p| p.1).collect();
            let kept: Vec<f64> = kt
                .iter()
                .zip(ka)
                .filter(|p| span(*p.0) == s)
                .map(|p| *p.1)
                .collect();
            let max = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let min = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
            assert_eq!(max(&full), max(&kept), "span {s}");
            assert_eq!(min(&full), min(&kept), "span {s}");
        }
    }
}
