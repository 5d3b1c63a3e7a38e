//! The front of the optimum: the minimum shift duration against the bound on the lock-up
//! step (at a given RMS bound), and against the bound on the tracking RMS (at a given step
//! bound). Each point is a minimum-time solve ([`crate::search::min_time`]); a sweep's Pareto
//! figure draws the two curves beside the controllers' fronts (`powershift sweep --optimum`).
//!
//! `front.csv`: one row per point, `curve` (`step` or `rms`, the names of the sweep's two
//! fronts), `step_bound_nm`, `rms_bound_rel`, `min_time_s` (the shift metrics' duration of the
//! solution; empty if no shift within the run meets the bounds), and the solution's
//! `lockup_torque_step_nm`, `tracking_rms_rel`, `tracking_ise_n2m2s`.

use crate::problem::Problem;
use crate::search::{Effort, min_time};
use crate::transcription::Bounds;
use powershift_sim::recorder::fmt_f64;

/// The CSV header of `front.csv`.
pub const HEADER: &str = "curve,step_bound_nm,rms_bound_rel,min_time_s,lockup_torque_step_nm,tracking_rms_rel,tracking_ise_n2m2s";

/// The bounds of the two curves.
#[derive(Debug, Clone, PartialEq)]
pub struct FrontSpec {
    /// Step bounds of the `step` curve \[N·m\].
    pub step_bounds_nm: Vec<f64>,
    /// The RMS bound along the `step` curve \[-\].
    pub rms_of_step_curve: f64,
    /// RMS bounds of the `rms` curve \[-\].
    pub rms_bounds_rel: Vec<f64>,
    /// The step bound along the `rms` curve \[N·m\].
    pub step_of_rms_curve_nm: f64,
}

impl FrontSpec {
    /// Ten step bounds from 1 % to 10 % of `demand_nm` at an RMS of 0.5 %, and RMS bounds of
    /// 0.1, 0.2, 0.5, 1, 2 and 5 % at a step of 1 % of the demand.
    pub fn default_for(demand_nm: f64) -> Self {
        let d = demand_nm.abs();
        FrontSpec {
            step_bounds_nm: (1..=10).map(|i| d * i as f64 / 100.0).collect(),
            rms_of_step_curve: crate::DEFAULT_MAX_RMS_REL,
            rms_bounds_rel: vec![0.001, 0.002, 0.005, 0.01, 0.02, 0.05],
            step_of_rms_curve_nm: d * crate::DEFAULT_MAX_STEP_REL,
        }
    }
}

/// One point of a front.
#[derive(Debug, Clone, PartialEq)]
pub struct FrontPoint {
    /// `step` or `rms`.
    pub curve: String,
    /// Its step bound \[N·m\].
    pub step_bound_nm: f64,
    /// Its RMS bound \[-\].
    pub rms_bound_rel: f64,
    /// The minimum shift duration \[s\], if any shift meets the bounds.
    pub min_time_s: Option<f64>,
    /// The solution's lock-up step \[N·m\].
    pub lockup_torque_step_nm: Option<f64>,
    /// The solution's tracking RMS \[-\].
    pub tracking_rms_rel: Option<f64>,
    /// The solution's ISE \[N²·m²·s\].
    pub tracking_ise_n2m2s: Option<f64>,
}

/// The two curves of `p` (with `max_error_rel` as the band on every sample, if any), and the
/// total effort. `progress` is called after each point.
pub fn compute(
    p: &Problem,
    spec: &FrontSpec,
    max_error_rel: Option<f64>,
    progress: &mut dyn FnMut(&FrontPoint),
) -> (Vec<FrontPoint>, Effort) {
    let mut effort = Effort::default();
    let mut out = Vec::new();
    let runs = spec
        .step_bounds_nm
        .iter()
        .map(|&s| ("step", s, spec.rms_of_step_curve))
        .chain(
            spec.rms_bounds_rel
                .iter()
                .map(|&r| ("rms", spec.step_of_rms_curve_nm, r)),
        );
    for (curve, step, rms) in runs {
        let bounds = Bounds {
            max_step_nm: step,
            max_error_rel,
        };
        let found = min_time(p, &bounds, rms);
        let point = match found {
            Some(o) => {
                effort.plans += o.effort.plans;
                effort.qps += o.effort.qps;
                let m = p.trajectory(&o.solution).shift;
                FrontPoint {
                    curve: curve.to_string(),
                    step_bound_nm: step,
                    rms_bound_rel: rms,
                    min_time_s: m.shift_duration_s,
                    lockup_torque_step_nm: m.lockup_torque_step_nm,
                    tracking_rms_rel: Some(m.tracking_rms_rel),
                    tracking_ise_n2m2s: Some(m.tracking_ise_n2m2s),
                }
            }
            None => FrontPoint {
                curve: curve.to_string(),
                step_bound_nm: step,
                rms_bound_rel: rms,
                min_time_s: None,
                lockup_torque_step_nm: None,
                tracking_rms_rel: None,
                tracking_ise_n2m2s: None,
            },
        };
        progress(&point);
        out.push(point);
    }
    (out, effort)
}

/// `front.csv` of `points`.
pub fn csv(points: &[FrontPoint]) -> String {
    let o = |v: Option<f64>| v.map(fmt_f64).unwrap_or_default();
    let mut s = format!("{HEADER}\n");
    for p in points {
        s.push_str(&format!(
            "{},{},{},{},{},{},{}\n",
            p.curve,
            fmt_f64(p.step_bound_nm),
            fmt_f64(p.rms_bound_rel),
            o(p.min_time_s),
            o(p.lockup_torque_step_nm),
            o(p.tracking_rms_rel),
            o(p.tracking_ise_n2m2s)
        ));
    }
    s
}

/// The points of a `front.csv`; an error names the line and what is wrong with it.
pub fn parse_csv(text: &str) -> Result<Vec<FrontPoint>, String> {
    let mut lines = text.lines();
    match lines.next() {
        Some(h) if h.trim() == HEADER => {}
        Some(h) => {
            return Err(format!(
                "line 1: header {h:?} is not that of a front.csv ({HEADER:?})"
            ));
        }
        None => return Err("empty file: no front.csv header".to_string()),
    }
    let mut out = Vec::new();
    for (i, line) in lines.enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let n = i + 2;
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != 7 {
            return Err(format!(
                "line {n}: {} fields, a front.csv row has 7",
                f.len()
            ));
        }
        let num = |k: usize, name: &str| -> Result<f64, String> {
            f[k].parse::<f64>()
                .map_err(|_| format!("line {n}: {name} = {:?} is not a number", f[k]))
        };
        let opt = |k: usize, name: &str| -> Result<Option<f64>, String> {
            if f[k].is_empty() {
                Ok(None)
            } else {
                num(k, name).map(Some)
            }
        };
        if f[0] != "step" && f[0] != "rms" {
            return Err(format!(
                "line {n}: curve = {:?} is neither \"step\" nor \"rms\"",
                f[0]
            ));
        }
        out.push(FrontPoint {
            curve: f[0].to_string(),
            step_bound_nm: num(1, "step_bound_nm")?,
            rms_bound_rel: num(2, "rms_bound_rel")?,
            min_time_s: opt(3, "min_time_s")?,
            lockup_torque_step_nm: opt(4, "lockup_torque_step_nm")?,
            tracking_rms_rel: opt(5, "tracking_rms_rel")?,
            tracking_ise_n2m2s: opt(6, "tracking_ise_n2m2s")?,
        });
    }
    Ok(out)
}

/// A markdown table of `points`.
pub fn table(points: &[FrontPoint]) -> String {
    let mut s = String::from(
        "| curve | step bound N m | RMS bound % | minimum time s | its step N m | its RMS % | its ISE N² m² s |\n| --- | --- | --- | --- | --- | --- | --- |\n",
    );
    for p in points {
        let f = |v: Option<f64>, scale: f64, d: usize| {
            v.map_or("none".to_string(), |v| format!("{:.*}", d, v * scale))
        };
        s.push_str(&format!(
            "| {} | {:.0} | {:.2} | {} | {} | {} | {} |\n",
            p.curve,
            p.step_bound_nm,
            100.0 * p.rms_bound_rel,
            f(p.min_time_s, 1.0, 3),
            f(p.lockup_torque_step_nm, 1.0, 0),
            f(p.tracking_rms_rel, 100.0, 3),
            f(p.tracking_ise_n2m2s, 1.0, 0)
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_round_trips_and_bad_rows_are_named() {
        let pts = vec![
            FrontPoint {
                curve: "step".into(),
                step_bound_nm: 100.0,
                rms_bound_rel: 0.005,
                min_time_s: Some(0.544),
                lockup_torque_step_nm: Some(-100.0),
                tracking_rms_rel: Some(0.0044),
                tracking_ise_n2m2s: Some(2098.7),
            },
            FrontPoint {
                curve: "rms".into(),
                step_bound_nm: 100.0,
                rms_bound_rel: 0.001,
                min_time_s: None,
                lockup_torque_step_nm: None,
                tracking_rms_rel: None,
                tracking_ise_n2m2s: None,
            },
        ];
        let text = csv(&pts);
        assert_eq!(parse_csv(&text).unwrap(), pts);
        let bad = text.replace("0.544", "fast");
        let e = parse_csv(&bad).unwrap_err();
        assert!(e.contains("line 2") && e.contains("min_time_s"), "{e}");
        assert!(parse_csv("a,b\n").unwrap_err().contains("header"));
    }
}
