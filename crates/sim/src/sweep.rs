//! Parameter sweeps: any scenario key over a grid, points run in parallel, one row each.
//!
//! A grid axis is `KEY=START:STOP:N` (N evenly spaced values, both ends included; N = 1 gives
//! START). Several axes make a cartesian product, the first axis varying slowest. Each point is
//! the scenario with its values applied as `--set KEY=VALUE`, so a point is checked exactly as
//! a scenario file is, and a point that fails (a bad value, a run that cannot go on) becomes a
//! row that says why. Rows come out in point order whatever the number of threads, so the
//! output is identical with one thread or many.
//!
//! The Pareto fronts are the points of completed shifts that no other such point beats in
//! both shift duration and the other figure (|lock-up step|, or tracking RMS): smaller is
//! better in both.

pub use crate::front::{Objectives, fronts, pareto_csv, pareto_front};

use crate::error::ScenarioError;
use crate::recorder::{NullRecorder, fmt_f64};
use crate::scenario::Scenario;
use crate::shift::ShiftMetrics;
use rayon::prelude::*;

/// One axis of a grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// Scenario key (dotted path).
    pub key: String,
    /// Its values, in order.
    pub values: Vec<f64>,
}

impl Axis {
    /// Parses `KEY=START:STOP:N`.
    pub fn parse(spec: &str) -> Result<Axis, ScenarioError> {
        let bad = |m: &str| ScenarioError::Grid {
            arg: spec.to_string(),
            message: m.to_string(),
        };
        let (key, range) = spec
            .split_once('=')
            .ok_or_else(|| bad("expected KEY=START:STOP:N"))?;
        let parts: Vec<&str> = range.split(':').collect();
        let [a, b, n] = parts[..] else {
            return Err(bad("expected KEY=START:STOP:N"));
        };
        let num = |s: &str| s.trim().parse::<f64>().ok().filter(|v| v.is_finite());
        let (Some(a), Some(b)) = (num(a), num(b)) else {
            return Err(bad("START and STOP must be finite numbers"));
        };
        let n: usize = n
            .trim()
            .parse()
            .ok()
            .filter(|n| (1..=10_000).contains(n))
            .ok_or_else(|| bad("N must be a whole number in [1, 10000]"))?;
        let values = (0..n)
            .map(|i| {
                if n == 1 {
                    a
                } else {
                    a + (b - a) * i as f64 / (n - 1) as f64
                }
            })
            .collect();
        Ok(Axis {
            key: key.trim().to_string(),
            values,
        })
    }
}

/// A grid: the cartesian product of its axes, the first axis varying slowest. Its points are
/// made one at a time from their index, so a grid of 10⁶ points holds only its axes.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    /// The axes, slowest first.
    pub axes: Vec<Axis>,
}

impl Grid {
    /// The number of points: the product of the axes' lengths (1 for no axis).
    pub fn len(&self) -> usize {
        self.axes.iter().map(|a| a.values.len()).product()
    }

    /// Whether the grid has no point (an axis without values).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Point `index` (below [`Grid::len`]) as `(key, value)` pairs, in axis order.
    pub fn point(&self, index: usize) -> Vec<(String, f64)> {
        let mut rest = index;
        let mut out: Vec<(String, f64)> = self
            .axes
            .iter()
            .rev()
            .map(|a| {
                let n = a.values.len().max(1);
                let v = a.values.get(rest % n).copied().unwrap_or(f64::NAN);
                rest /= n;
                (a.key.clone(), v)
            })
            .collect();
        out.reverse();
        out
    }
}

/// The points of a grid, each a list of `(key, value)`, the first axis varying slowest.
pub fn points(axes: &[Axis]) -> Vec<Vec<(String, f64)>> {
    let g = Grid {
        axes: axes.to_vec(),
    };
    (0..g.len()).map(|i| g.point(i)).collect()
}

/// The result of one point.
#[derive(Debug, Clone, PartialEq)]
pub struct PointResult {
    /// Its settings.
    pub settings: Vec<(String, f64)>,
    /// Its shift metrics, or why there are none.
    pub outcome: Result<Option<ShiftMetrics>, String>,
}

/// Runs one point: `text` is the scenario, `base` the sweep's own `--set`s.
pub fn run_point(
    text: &str,
    name: &str,
    base: &[String],
    settings: &[(String, f64)],
) -> PointResult {
    let mut sets = base.to_vec();
    sets.extend(settings.iter().map(|(k, v)| format!("{k}={v:?}")));
    let outcome = Scenario::from_toml_str(text, name, &sets)
        .map_err(|e| e.to_string())
        .and_then(|sc| crate::run::simulate(&sc, &mut NullRecorder).map_err(|e| e.to_string()))
        .map(|r| r.shift);
    PointResult {
        settings: settings.to_vec(),
        outcome,
    }
}

/// Runs every point on `threads` threads (rows in point order), calling `tick` after each.
pub fn run_all(
    text: &str,
    name: &str,
    base: &[String],
    points: &[Vec<(String, f64)>],
    threads: usize,
    tick: &(dyn Fn() + Sync),
) -> Vec<PointResult> {
    in_pool(threads, || {
        points
            .par_iter()
            .map(|p| {
                let r = run_point(text, name, base, p);
                tick();
                r
            })
            .collect()
    })
}

fn in_pool<R: Send>(threads: usize, work: impl FnOnce() -> R + Send) -> R {
    match rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .build()
    {
        Ok(pool) => pool.install(work),
        Err(_) => work(),
    }
}

/// Points a streamed sweep runs at once for each thread: enough to keep the threads busy
/// between two writes, few enough that the rows in flight stay a few hundred kB.
pub const CHUNK_PER_THREAD: usize = 64;

/// Runs the points of `grid` whose index `owns` accepts, on `threads` threads, and hands each
/// result to `each` in index order as soon as its chunk is done; `tick` is called after each
/// point. Only one chunk of results is held at a time, so memory does not grow with the grid.
/// The first error from `each` stops the sweep and is returned.
#[allow(clippy::too_many_arguments)]
pub fn run_stream<E: Send>(
    text: &str,
    name: &str,
    base: &[String],
    grid: &Grid,
    owns: &(dyn Fn(usize) -> bool + Sync),
    threads: usize,
    tick: &(dyn Fn() + Sync),
    each: &mut (dyn FnMut(usize, PointResult) -> Result<(), E> + Send),
) -> Result<(), E> {
    stream_indexed(
        grid.len(),
        owns,
        threads,
        &|i| {
            let r = run_point(text, name, base, &grid.point(i));
            tick();
            r
        },
        each,
    )
}

/// The streaming of [`run_stream`] for any point function: runs `point(i)` for the indices
/// below `len` that `owns` accepts, on `threads` threads, a chunk at a time, and hands each
/// result to `each` in index order. The results do not depend on the number of threads.
pub fn stream_indexed<R: Send, E: Send>(
    len: usize,
    owns: &(dyn Fn(usize) -> bool + Sync),
    threads: usize,
    point: &(dyn Fn(usize) -> R + Sync),
    each: &mut (dyn FnMut(usize, R) -> Result<(), E> + Send),
) -> Result<(), E> {
    let chunk = CHUNK_PER_THREAD * threads.max(1);
    in_pool(threads, || {
        let mut indices = (0..len).filter(|&i| owns(i)).peekable();
        while indices.peek().is_some() {
            let batch: Vec<usize> = indices.by_ref().take(chunk).collect();
            let rows: Vec<R> = batch.par_iter().map(|&i| point(i)).collect();
            for (i, r) in batch.into_iter().zip(rows) {
                each(i, r)?;
            }
        }
        Ok(())
    })
}

/// The metric columns of `sweep.csv`, after the settings.
/// Four are the compliant driveline's ride figures ([`crate::ride`]), empty for the rigid one;
/// the last three the feasibility of the demand at the request
/// ([`crate::shift::FeasibilityAtRequest`]: 1 or 0, the bound's name, the largest trackable
/// demand), empty when the run has none.
pub const METRIC_COLUMNS: [&str; 17] = [
    "completed",
    "shift_duration_s",
    "tracking_rms_rel",
    "tracking_max_rel",
    "tracking_ise_n2m2s",
    "lockup_torque_step_nm",
    "lockup_torque_step_predicted_nm",
    "friction_energy_j",
    "peak_jerk_m_s3",
    "slip_reversals",
    "oscillation_pp_rel",
    "settling_s",
    "peak_accel_m_s2",
    "vdv_m_s175",
    "trackable",
    "feasibility_bound",
    "max_trackable_demand_nm",
];

pub(crate) fn metric_fields(m: &ShiftMetrics) -> Vec<String> {
    let o = |v: Option<f64>| v.map(fmt_f64).unwrap_or_default();
    vec![
        (m.completed as u8).to_string(),
        o(m.shift_duration_s),
        fmt_f64(m.tracking_rms_rel),
        fmt_f64(m.tracking_max_rel),
        fmt_f64(m.tracking_ise_n2m2s),
        o(m.lockup_torque_step_nm),
        o(m.lockup_torque_step_predicted_nm),
        fmt_f64(m.friction_energy_j),
        fmt_f64(m.peak_jerk_m_s3),
        m.slip_reversals.to_string(),
        o(m.driveline.and_then(|d| d.oscillation_pp_rel)),
        o(m.driveline.and_then(|d| d.settling_s)),
        o(m.driveline.map(|d| d.peak_accel_m_s2)),
        o(m.driveline.map(|d| d.vdv_m_s175)),
        m.feasibility
            .map(|f| (f.trackable as u8).to_string())
            .unwrap_or_default(),
        m.feasibility
            .map(|f| f.bound.to_string())
            .unwrap_or_default(),
        o(m.feasibility.and_then(|f| f.max_demand_nm)),
    ]
}

/// The header line of `sweep.csv` (with its newline): `point`, the setting keys, the metrics,
/// `error`.
pub fn sweep_header(axes: &[Axis]) -> String {
    let mut out = String::from("point");
    for a in axes {
        out.push(',');
        out.push_str(&a.key);
    }
    for c in METRIC_COLUMNS {
        out.push(',');
        out.push_str(c);
    }
    out.push_str(",error\n");
    out
}

/// One line of `sweep.csv` (with its newline) for point `index` of the whole grid.
pub fn sweep_row(index: usize, r: &PointResult) -> String {
    let mut f = vec![index.to_string()];
    f.extend(r.settings.iter().map(|(_, v)| fmt_f64(*v)));
    let (metrics, error) = match &r.outcome {
        Ok(Some(m)) => (metric_fields(m), String::new()),
        Ok(None) => (
            vec![String::new(); METRIC_COLUMNS.len()],
            "the scenario requests no shift".into(),
        ),
        Err(e) => (vec![String::new(); METRIC_COLUMNS.len()], e.clone()),
    };
    f.extend(metrics);
    f.push(format!("\"{}\"", error.replace('"', "'")));
    let mut line = f.join(",");
    line.push('\n');
    line
}

/// `sweep.csv`: `point`, the settings, the metrics, and `error` (empty when the point ran).
pub fn sweep_csv(axes: &[Axis], rows: &[PointResult]) -> String {
    let mut out = sweep_header(axes);
    for (i, r) in rows.iter().enumerate() {
        out.push_str(&sweep_row(i, r));
    }
    out
}

// The objectives are the fronts' ([`crate::front`]); what a point and a row of `sweep.csv` give
// of them is this module's.
impl Objectives {
    /// The objectives of a point that ran.
    pub fn of(r: &PointResult) -> Objectives {
        let nan = f64::NAN;
        let (duration_s, step_abs_nm, rms_rel) = match &r.outcome {
            Ok(Some(m)) if m.completed => (
                m.shift_duration_s.unwrap_or(nan),
                m.lockup_torque_step_nm.map(f64::abs).unwrap_or(nan),
                m.tracking_rms_rel,
            ),
            _ => (nan, nan, nan),
        };
        Objectives {
            settings: r.settings.clone(),
            duration_s,
            step_abs_nm,
            rms_rel,
        }
    }

    /// The objectives of one line of `sweep.csv` with `n_settings` setting columns: the exact
    /// values, since every number there is written in shortest round-trip form.
    pub fn parse_row(keys: &[String], line: &str) -> Option<Objectives> {
        let n = keys.len();
        // The error column is last and quoted; it may hold commas, so it is never split.
        let f: Vec<&str> = line.splitn(n + METRIC_COLUMNS.len() + 2, ',').collect();
        if f.len() != n + METRIC_COLUMNS.len() + 2 {
            return None;
        }
        let num = |s: &str| -> Option<f64> {
            if s.is_empty() {
                Some(f64::NAN)
            } else {
                s.parse().ok()
            }
        };
        let mut settings = Vec::with_capacity(n);
        for (k, v) in keys.iter().zip(&f[1..=n]) {
            settings.push((k.clone(), v.parse().ok()?));
        }
        let col = |name: &str| {
            METRIC_COLUMNS
                .iter()
                .position(|c| *c == name)
                .map(|i| f[1 + n + i])
        };
        let nan = f64::NAN;
        let (duration_s, step_abs_nm, rms_rel) = if col("completed")? == "1" {
            (
                num(col("shift_duration_s")?)?,
                num(col("lockup_torque_step_nm")?)?.abs(),
                num(col("tracking_rms_rel")?)?,
            )
        } else {
            (nan, nan, nan)
        };
        Some(Objectives {
            settings,
            duration_s,
            step_abs_nm,
            rms_rel,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axes_parse_and_the_grid_is_the_cartesian_product_first_axis_slowest() {
        let a = Axis::parse("controller.gamma_22=-5:-60:12").unwrap();
        assert_eq!(a.values.len(), 12);
        assert_eq!((a.values[0], a.values[11]), (-5.0, -60.0));
        let b = Axis::parse("road.grade_percent=0:10:3").unwrap();
        let p = points(&[b.clone(), Axis::parse("x=1:2:2").unwrap()]);
        assert_eq!(p.len(), 6);
        assert_eq!(
            p[1],
            vec![
                ("road.grade_percent".to_string(), 0.0),
                ("x".to_string(), 2.0)
            ]
        );
        assert!(
            Axis::parse("k=1:2").is_err()
                && Axis::parse("k=a:2:3").is_err()
                && Axis::parse("k=1:2:0").is_err()
        );
    }
}
