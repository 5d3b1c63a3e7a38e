//! `trace.csv` and `summary.json` of an optimum, in the schema `powershift run` writes, all or
//! nothing.
//!
//! The trace has the run's columns (`powershift_sim::recorder::COLUMNS`): the scenario's own
//! controller before the request, the solution from it to the end of the shift metrics' window.
//! The summary holds the resolved scenario (its `controller.kind` named `optimal-ise` or
//! `optimal-time`, the controller that drove the machine up to the request under
//! `controller.before_request`), the optimum (objective, value, bounds, plan, solver), the
//! shift metrics computed from the trace by the simulator's own code, the events, and the
//! replay: the simulator's figures when fed the solution's commands, and how far they are.

use crate::transcription::REGULARISATION;
use crate::{Objective, Optimum};
use powershift_sim::recorder::{CsvRecorder, Recorder};
use std::path::{Path, PathBuf};

/// Why the files could not be written.
#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    /// An output exists and `force` was not given.
    #[error("{0} exists; pass --force to overwrite it, or choose another --out folder")]
    Exists(PathBuf),
    /// A file-system error.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> WriteError + '_ {
    move |source| WriteError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// The content of `summary.json`.
pub fn summary_json(o: &Optimum) -> serde_json::Value {
    let p = &o.problem;
    let s = &o.solution;
    let mut scenario = p.scenario.to_json();
    let kind = format!("optimal-{}", o.request.objective.name());
    if let Some(c) = scenario
        .get_mut("controller")
        .and_then(|c| c.as_object_mut())
    {
        let before = serde_json::Value::Object(c.clone());
        c.clear();
        c.insert("kind".into(), kind.into());
        c.insert("period_s".into(), p.period.into());
        c.insert("before_request".into(), before);
    }
    let (rms_bound, duration) = match o.request.objective {
        Objective::Time { max_rms_rel } => (Some(max_rms_rel), None),
        Objective::Ise { duration_s } => (None, duration_s),
    };
    let names: Vec<&str> = (0..4)
        .map(|i| crate::trajectory::phase_name(p.is_upshift(), i).name())
        .collect();
    let plan = &s.plan;
    let optimal = serde_json::json!({
        "objective": o.request.objective.name(),
        "value": o.value,
        "value_unit": match o.request.objective { Objective::Time { .. } => "s", Objective::Ise { .. } => "N^2 m^2 s" },
        "least_ise_n2m2s": o.least_ise_n2m2s,
        "bounds": {
            "max_step_nm": o.max_step_nm,
            "max_rms_rel": rms_bound,
            "max_error_rel": o.request.max_error_rel,
            "duration_s": duration,
            "motor_torque_min_nm": p.limits.motor_torque_min_nm,
            "open_capacity_nm": p.limits.open_capacity_nm,
        },
        "plan": {
            "phases": names,
            "phase_starts_s": [p.t(plan.b[0]), p.t(plan.b[1]), p.t(plan.b[2]), p.t(plan.b[3])],
            "lockup_node_s": p.t(plan.b[3]),
        },
        "solution": {
            "tracking_ise_n2m2s": s.ise_n2m2s,
            "tracking_rms_rel": s.rms_rel,
            "lockup_torque_step_nm": s.step_nm,
            "lockup_slip_rate_rad_s2": s.slip_rate_rad_s2,
        },
        "solver": {
            "method": "direct transcription (exact zero-order hold), sequential convexification of the power limit, clarabel interior point",
            "clarabel": "0.11.1",
            "grid_s": p.h,
            "regularisation_s": REGULARISATION,
            "plans_solved": o.effort.plans,
            "qps_solved": o.effort.qps,
            "interior_point_iterations_last": s.iterations,
        },
    });
    let replay = serde_json::json!({
        "shift": o.replay.shift,
        "events": o.replay.events,
        "energy_balance_rel_error": o.replay.energy_balance_rel_error,
        "deviation": o.deviation,
    });
    serde_json::json!({
        "powershift_version": env!("CARGO_PKG_VERSION"),
        "scenario": scenario,
        "optimal": optimal,
        "shift": o.trajectory.shift,
        "events": o.trajectory.events,
        "replay": replay,
    })
}

/// Writes `trace.csv` and `summary.json` of `o` into `dir` (refusing to overwrite unless
/// `force`); returns their paths.
pub fn write(o: &Optimum, dir: &Path, force: bool) -> Result<[PathBuf; 2], WriteError> {
    let trace = dir.join(powershift_sim::output::TRACE_FILE);
    let summary = dir.join(powershift_sim::output::SUMMARY_FILE);
    if !force {
        for p in [&trace, &summary] {
            if p.exists() {
                return Err(WriteError::Exists(p.clone()));
            }
        }
    }
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let trace_tmp = dir.join(".trace.csv.tmp");
    let summary_tmp = dir.join(".summary.json.tmp");
    let written = (|| {
        let f = std::fs::File::create(&trace_tmp).map_err(io(&trace_tmp))?;
        let mut rec = CsvRecorder::new(std::io::BufWriter::new(f)).map_err(io(&trace_tmp))?;
        for row in &o.trajectory.rows {
            rec.record(row).map_err(io(&trace_tmp))?;
        }
        let mut w = rec.finish().map_err(io(&trace_tmp))?;
        std::io::Write::flush(&mut w).map_err(io(&trace_tmp))?;
        let mut text = serde_json::to_string_pretty(&summary_json(o))
            .map_err(|e| io(&summary_tmp)(e.into()))?;
        text.push('\n');
        std::fs::write(&summary_tmp, text).map_err(io(&summary_tmp))
    })();
    if let Err(e) = written {
        let _ = std::fs::remove_file(&trace_tmp);
        let _ = std::fs::remove_file(&summary_tmp);
        return Err(e);
    }
    std::fs::rename(&trace_tmp, &trace).map_err(io(&trace))?;
    std::fs::rename(&summary_tmp, &summary).map_err(io(&summary))?;
    Ok([trace, summary])
}
