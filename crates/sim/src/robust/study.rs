//! A study of many samples: success against [`Limits`], percentiles, and its CSV files.
use super::{Sample, SensorsSpec, Spread, run_machine, sample_seed};
use crate::Scenario;
use crate::shift::ShiftMetrics;

/// What makes a sample a success, beyond a completed shift with no slip reversal of a loaded
/// clutch. The defaults are generous against the nominal paper machine (shifts of 1.28–1.32 s,
/// RMS 0.2–0.4 %, max 1.1–2.3 %, lock-up steps of 256–347 N·m; docs/robustness.md).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Longest shift \[s\]. Default 2.0.
    pub shift_duration_s: f64,
    /// Largest RMS tracking error relative to the demand \[-\]. Default 0.05.
    pub tracking_rms_rel: f64,
    /// Largest tracking error relative to the demand, lock-up excluded \[-\]. Default 0.25.
    pub tracking_max_rel: f64,
    /// Largest |lock-up torque step| \[N·m\]. Default 1500.
    pub lockup_step_nm: f64,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            shift_duration_s: 2.0,
            tracking_rms_rel: 0.05,
            tracking_max_rel: 0.25,
            lockup_step_nm: 1500.0,
        }
    }
}

impl Limits {
    /// Why `s` is not a success, or `None` when it is.
    pub fn verdict(&self, s: &Sample) -> Option<String> {
        let m = match &s.outcome {
            Err(e) => return Some(e.clone()),
            Ok(None) => return Some("the scenario requests no shift".into()),
            Ok(Some(m)) => m,
        };
        if !m.completed {
            return Some(format!(
                "shift not completed: {}",
                m.incomplete_reason.as_deref().unwrap_or("?")
            ));
        }
        if m.slip_reversals > 0 {
            return Some(format!(
                "{} slip reversal(s) of a loaded clutch",
                m.slip_reversals
            ));
        }
        let over = |name: &str, v: f64, lim: f64| {
            (v.is_nan() || v > lim).then(|| format!("{name} {v} > {lim}"))
        };
        over(
            "shift_duration_s",
            m.shift_duration_s.unwrap_or(f64::NAN),
            self.shift_duration_s,
        )
        .or_else(|| {
            over(
                "tracking_rms_rel",
                m.tracking_rms_rel,
                self.tracking_rms_rel,
            )
        })
        .or_else(|| {
            over(
                "tracking_max_rel",
                m.tracking_max_rel,
                self.tracking_max_rel,
            )
        })
        .or_else(|| {
            over(
                "|lockup_torque_step_nm|",
                m.lockup_torque_step_nm.map(f64::abs).unwrap_or(f64::NAN),
                self.lockup_step_nm,
            )
        })
    }
}

/// Reads one metric of a shift.
pub type MetricOf = fn(&ShiftMetrics) -> Option<f64>;

/// The metrics a study reports percentiles of, with how to read each from a shift.
pub const STUDY_METRICS: [(&str, MetricOf); 7] = [
    ("shift_duration_s", |m| m.shift_duration_s),
    ("tracking_rms_rel", |m| Some(m.tracking_rms_rel)),
    ("tracking_max_rel", |m| Some(m.tracking_max_rel)),
    ("abs_lockup_torque_step_nm", |m| {
        m.lockup_torque_step_nm.map(f64::abs)
    }),
    ("friction_energy_j", |m| Some(m.friction_energy_j)),
    ("peak_jerk_m_s3", |m| Some(m.peak_jerk_m_s3)),
    ("slip_reversals", |m| Some(f64::from(m.slip_reversals))),
];

/// The nearest-rank percentile `p` (0 < p <= 100) of sorted `v`.
pub fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let rank = ((p / 100.0) * sorted.len() as f64).ceil() as usize;
    sorted[rank.clamp(1, sorted.len()) - 1]
}

/// One metric's spread over the completed shifts of a study.
#[derive(Debug, Clone, PartialEq)]
pub struct MetricSummary {
    /// Its name.
    pub name: &'static str,
    /// p50, p95, p99 and worst (largest).
    pub p50: f64,
    /// 95th percentile.
    pub p95: f64,
    /// 99th percentile.
    pub p99: f64,
    /// Largest.
    pub worst: f64,
    /// Seed of the sample with the largest value (the first, on a tie).
    pub worst_seed: u64,
    /// Every value, in sample order (for histograms).
    pub values: Vec<f64>,
}

/// What a summary needs of one sample: its seed and, for a completed shift, each of
/// [`STUDY_METRICS`] (`None` where the shift has none).
#[derive(Debug, Clone, PartialEq)]
pub struct StudyRow {
    /// The sample's own seed.
    pub seed: u64,
    /// Which shift of its machine, from 1.
    pub shift: u32,
    /// The metrics of a completed shift; `None` for any other sample.
    pub values: Option<[Option<f64>; STUDY_METRICS.len()]>,
}

impl StudyRow {
    /// The row of a sample that ran.
    pub fn of(s: &Sample) -> StudyRow {
        let values = match &s.outcome {
            Ok(Some(m)) if m.completed => Some(STUDY_METRICS.map(|(_, get)| get(m))),
            _ => None,
        };
        StudyRow {
            seed: s.seed,
            shift: s.shift,
            values,
        }
    }

    /// The row of one line of `samples.csv`: exact, since every number there is written in
    /// shortest round-trip form.
    pub fn parse(line: &str) -> Option<StudyRow> {
        let metrics = crate::sweep::METRIC_COLUMNS;
        let first = 6 + TRUTH_COLUMNS.len();
        // The last column (why) is quoted and may hold commas, so it is never split.
        let f: Vec<&str> = line.splitn(first + metrics.len() + 1, ',').collect();
        if f.len() != first + metrics.len() + 1 {
            return None;
        }
        let seed = f[1].parse().ok()?;
        let shift = f[2].parse().ok()?;
        let col = |name: &str| {
            metrics
                .iter()
                .position(|c| *c == name)
                .map(|i| f[first + i])
        };
        if col("completed")? != "1" {
            return Some(StudyRow {
                seed,
                shift,
                values: None,
            });
        }
        let num = |name: &str| -> Option<Option<f64>> {
            let v = col(name)?;
            if v.is_empty() {
                Some(None)
            } else {
                v.parse().ok().map(Some)
            }
        };
        let values = [
            num("shift_duration_s")?,
            num("tracking_rms_rel")?,
            num("tracking_max_rel")?,
            num("lockup_torque_step_nm")?.map(f64::abs),
            num("friction_energy_j")?,
            num("peak_jerk_m_s3")?,
            num("slip_reversals")?,
        ];
        Some(StudyRow {
            seed,
            shift,
            values: Some(values),
        })
    }
}

/// Every metric's [`MetricSummary`] over `rows`.
pub fn summarize(rows: &[StudyRow]) -> Vec<MetricSummary> {
    STUDY_METRICS
        .iter()
        .enumerate()
        .map(|(k, (name, _))| {
            let pairs: Vec<(f64, u64)> = rows
                .iter()
                .filter_map(|r| {
                    r.values
                        .and_then(|v| v[k])
                        .filter(|v| v.is_finite())
                        .map(|v| (v, r.seed))
                })
                .collect();
            let values: Vec<f64> = pairs.iter().map(|p| p.0).collect();
            let mut sorted = values.clone();
            sorted.sort_by(f64::total_cmp);
            let (worst, worst_seed) = pairs.iter().fold((f64::NAN, 0), |(w, ws), &(v, s)| {
                if w.is_nan() || v > w { (v, s) } else { (w, ws) }
            });
            MetricSummary {
                name,
                p50: percentile(&sorted, 50.0),
                p95: percentile(&sorted, 95.0),
                p99: percentile(&sorted, 99.0),
                worst,
                worst_seed,
                values,
            }
        })
        .collect()
}

/// Runs samples `indices` of a study seeded `seed` on `threads` threads, in index order: `shifts`
/// shifts of each machine ([`run_machine`]), one row each.
pub fn run_study(
    nominal: &Scenario,
    spread: &Spread,
    sensors: &SensorsSpec,
    seed: u64,
    indices: &[u64],
    shifts: u32,
    threads: usize,
    tick: &(dyn Fn() + Sync),
) -> Vec<Sample> {
    use rayon::prelude::*;
    let work = || {
        let per: Vec<Vec<Sample>> = indices
            .par_iter()
            .map(|&i| {
                let s = run_machine(nominal, spread, sensors, i, sample_seed(seed, i), shifts);
                tick();
                s
            })
            .collect();
        per.into_iter().flatten().collect()
    };
    match rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .build()
    {
        Ok(pool) => pool.install(work),
        Err(_) => work(),
    }
}

/// The columns of `samples.csv` that describe the true machine.
pub const TRUTH_COLUMNS: [&str; 15] = [
    "j_m_kg_m2",
    "mass_kg",
    "j_wheels_kg_m2",
    "theta_m_s",
    "theta_c1_s",
    "theta_c2_s",
    "eta",
    "clutch1_gain",
    "clutch2_gain",
    "grade_percent",
    "rolling_resistance",
    "shaft_stiffness_nm_per_rad",
    "motor_latency_s",
    "output_latency_s",
    "jitter_s",
];

/// `samples.csv`: one row a sample: index, seed, the true machine, success, every shift metric,
/// and why it failed.
pub fn samples_csv(samples: &[Sample], limits: &Limits) -> String {
    use crate::recorder::fmt_f64;
    let mut out = String::from("sample,seed,shift,adapted_clutch1_gain,adapted_clutch2_gain");
    for c in TRUTH_COLUMNS
        .iter()
        .chain(&["success"])
        .chain(&crate::sweep::METRIC_COLUMNS)
    {
        out.push(',');
        out.push_str(c);
    }
    out.push_str(",why\n");
    for s in samples {
        let m = &s.truth.machine;
        let mut f = vec![s.index.to_string(), s.seed.to_string(), s.shift.to_string()];
        match s.adapted_gain {
            Some(g) => f.extend(g.map(fmt_f64)),
            None => f.extend([String::new(), String::new()]),
        }
        for v in [
            m.j_m_kg_m2,
            m.mass_kg,
            m.j_wheels_kg_m2,
            m.theta_m_s,
            m.theta_c1_s,
            m.theta_c2_s,
            m.eta,
            m.clutch1_gain,
            m.clutch2_gain,
            s.truth.road.grade_percent,
            s.truth.road.rolling_resistance,
            m.shaft_stiffness_nm_per_rad,
            s.truth.sensors.motor.latency_s,
            s.truth.sensors.output.latency_s,
            s.truth.controller.jitter_s,
        ] {
            f.push(fmt_f64(v));
        }
        let why = limits.verdict(s);
        f.push(u8::from(why.is_none()).to_string());
        match &s.outcome {
            Ok(Some(m)) => f.extend(crate::sweep::metric_fields(m)),
            _ => f.extend(vec![String::new(); crate::sweep::METRIC_COLUMNS.len()]),
        }
        f.push(format!("\"{}\"", why.unwrap_or_default().replace('"', "'")));
        out.push_str(&f.join(","));
        out.push('\n');
    }
    out
}

/// `summary.csv`: per metric, p50, p95, p99, worst and the worst sample's seed.
pub fn summary_csv(summary: &[MetricSummary]) -> String {
    use crate::recorder::fmt_f64;
    let mut out = String::from("metric,samples,p50,p95,p99,worst,worst_seed\n");
    for m in summary {
        out.push_str(&format!(
            "{},{},{},{},{},{},{}\n",
            m.name,
            m.values.len(),
            fmt_f64(m.p50),
            fmt_f64(m.p95),
            fmt_f64(m.p99),
            fmt_f64(m.worst),
            m.worst_seed
        ));
    }
    out
}
