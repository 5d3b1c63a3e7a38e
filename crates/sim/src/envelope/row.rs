//! One row of `envelope.csv`: the point, whether it met the targets, its shift metrics and
//! feasibility (the sweep's columns, [`crate::sweep::METRIC_COLUMNS`]), how long the
//! controller bounded the tracked demand, and why it failed. Every number is written in
//! shortest round-trip form, so a row read back ([`Record::parse`]) is the row's own numbers.

use super::axes::EnvelopePoint;
use super::targets::Targets;
use crate::recorder::fmt_f64;
use crate::shift::ShiftMetrics;
use crate::sweep::{METRIC_COLUMNS, metric_fields};

/// The reason a controller gives while it bounds the tracked demand in a shift.
pub const BOUNDED_REASON: &str = "demand-bounded-by-motor-limit";

/// The columns before the sweep's metrics.
pub const POINT_COLUMNS: [&str; 8] = [
    "point",
    "grade_percent",
    "demand_fraction",
    "demand_nm",
    "start_speed_m_s",
    "resistance_nm",
    "limit_nm",
    "success",
];
/// The columns after the sweep's metrics (`failure` last, quoted).
pub const TAIL_COLUMNS: [&str; 3] = ["demand_bounded_samples", "excess", "failure"];

/// The header line of `envelope.csv`, with its newline.
pub fn header() -> String {
    let cols: Vec<&str> = POINT_COLUMNS
        .iter()
        .chain(METRIC_COLUMNS.iter())
        .chain(TAIL_COLUMNS.iter())
        .copied()
        .collect();
    format!("{}\n", cols.join(","))
}

/// What one point gave.
#[derive(Debug, Clone, PartialEq)]
pub struct PointRun {
    /// The point.
    pub point: EnvelopePoint,
    /// Its shift metrics and the samples at which the controller bounded the tracked demand,
    /// or why it has none.
    pub outcome: Result<(ShiftMetrics, usize), String>,
}

impl PointRun {
    /// Why the point misses `targets` (`None` when it meets them).
    pub fn failure(&self, targets: &Targets) -> Option<String> {
        match &self.outcome {
            Err(e) => Some(e.clone()),
            Ok((m, _)) => targets.verdict(m, self.point.demand_nm),
        }
    }

    /// The line of `envelope.csv` for point `index`, with its newline.
    pub fn csv_line(&self, index: usize, targets: &Targets) -> String {
        let p = &self.point;
        let o = |v: Option<f64>| v.map(fmt_f64).unwrap_or_default();
        let mut f = vec![
            index.to_string(),
            fmt_f64(p.grade_percent),
            o(p.demand_fraction),
            fmt_f64(p.demand_nm),
            fmt_f64(p.speed_m_s),
            fmt_f64(p.resistance_nm),
            fmt_f64(p.limit_nm),
        ];
        let failure = self.failure(targets);
        match &self.outcome {
            Ok((m, bounded)) => {
                f.push(u8::from(failure.is_none()).to_string());
                f.extend(metric_fields(m));
                f.push(bounded.to_string());
                f.push(fmt_f64(targets.excess(m, p.demand_nm)));
            }
            Err(_) => {
                f.push(String::new());
                f.extend(std::iter::repeat_n(String::new(), METRIC_COLUMNS.len() + 2));
            }
        }
        f.push(format!(
            "\"{}\"",
            failure.unwrap_or_default().replace('"', "'")
        ));
        let mut line = f.join(",");
        line.push('\n');
        line
    }
}

/// A row of `envelope.csv` read back: what the figures and the summary need.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    /// The point's index in the whole grid.
    pub index: usize,
    /// Grade \[%\].
    pub grade_percent: f64,
    /// The relative demand, if the axis is relative \[-\].
    pub demand_fraction: Option<f64>,
    /// Demand \[N·m\].
    pub demand_nm: f64,
    /// Start speed \[m/s\].
    pub speed_m_s: f64,
    /// `Some(true)` when it met the targets, `None` when it did not run.
    pub success: Option<bool>,
    /// Whether the demand was trackable through the shift at its request (`None` unknown).
    pub trackable: Option<bool>,
    /// What bounds the demand, a feasibility bound's name (empty when unknown).
    pub feasibility_bound: String,
    /// Largest trackable demand at the request \[N·m\].
    pub max_trackable_demand_nm: Option<f64>,
    /// Tracking RMS, of the mean demand \[-\].
    pub tracking_rms_rel: Option<f64>,
    /// Lock-up step \[N·m\].
    pub lockup_step_nm: Option<f64>,
    /// Shift duration \[s\].
    pub shift_duration_s: Option<f64>,
    /// Samples at which the controller bounded the tracked demand.
    pub bounded_samples: Option<usize>,
    /// How far from the targets ([`Targets::excess`]).
    pub excess: Option<f64>,
    /// Why it failed (empty on success).
    pub failure: String,
}

impl Record {
    /// Reads one line of `envelope.csv` (without its newline); `None` if it does not parse.
    pub fn parse(line: &str) -> Option<Record> {
        let n = POINT_COLUMNS.len() + METRIC_COLUMNS.len() + TAIL_COLUMNS.len();
        // The failure column is last and quoted; it may hold commas, so it is never split.
        let f: Vec<&str> = line.splitn(n, ',').collect();
        if f.len() != n {
            return None;
        }
        let col = |name: &str| -> Option<&str> {
            POINT_COLUMNS
                .iter()
                .chain(METRIC_COLUMNS.iter())
                .chain(TAIL_COLUMNS.iter())
                .position(|c| *c == name)
                .map(|i| f[i])
        };
        let opt = |name: &str| -> Option<Option<f64>> {
            let s = col(name)?;
            if s.is_empty() {
                Some(None)
            } else {
                s.parse().ok().map(Some)
            }
        };
        let req = |name: &str| -> Option<f64> { opt(name)? };
        let flag = |name: &str| -> Option<Option<bool>> {
            match col(name)? {
                "" => Some(None),
                "1" => Some(Some(true)),
                "0" => Some(Some(false)),
                _ => None,
            }
        };
        let failure = col("failure")?;
        let failure = failure
            .strip_prefix('"')
            .and_then(|s| s.strip_suffix('"'))?;
        Some(Record {
            index: col("point")?.parse().ok()?,
            grade_percent: req("grade_percent")?,
            demand_fraction: opt("demand_fraction")?,
            demand_nm: req("demand_nm")?,
            speed_m_s: req("start_speed_m_s")?,
            success: flag("success")?,
            trackable: flag("trackable")?,
            feasibility_bound: col("feasibility_bound")?.to_string(),
            max_trackable_demand_nm: opt("max_trackable_demand_nm")?,
            tracking_rms_rel: opt("tracking_rms_rel")?,
            lockup_step_nm: opt("lockup_torque_step_nm")?,
            shift_duration_s: opt("shift_duration_s")?,
            bounded_samples: opt("demand_bounded_samples")?.map(|v| v as usize),
            excess: opt("excess")?,
            failure: failure.to_string(),
        })
    }

    /// Whether the controller bounded the tracked demand at some sample.
    pub fn bounded(&self) -> bool {
        self.bounded_samples.is_some_and(|n| n > 0)
    }
}
