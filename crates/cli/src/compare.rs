//! `powershift compare`: scenarios side by side, their shift metrics in one table, and with
//! `--report` the runs and one HTML report of them.

use crate::files::{folder_name, load};
use anyhow::{Context, Result};
use powershift_sim::output::run_to_dir;
use powershift_sim::scenario::ControllerKind;
use std::path::{Path, PathBuf};

/// The arguments of `powershift compare`.
#[derive(clap::Args)]
pub struct Args {
    /// Scenario files (TOML).
    #[arg(required = true)]
    pub scenarios: Vec<PathBuf>,
    /// Run each scenario with each of these controller kinds, e.g. --kinds paper,open-loop.
    #[arg(long, value_delimiter = ',')]
    pub kinds: Vec<String>,
    /// Override a scenario key in every scenario (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Also write the runs (into FILE's folder, under FILE_STEM-runs/) and an HTML report.
    #[arg(long, value_name = "FILE")]
    pub report: Option<PathBuf>,
    /// With --report: overwrite an existing report and its runs.
    #[arg(long)]
    pub force: bool,
}

/// Runs the scenarios (each with each kind asked for), prints their shift metrics side by
/// side, and writes the runs and the report if asked.
pub fn run(a: &Args) -> Result<()> {
    let (paths, kinds, sets, force) = (&a.scenarios, &a.kinds, &a.sets, a.force);
    let report = a.report.as_deref();
    if let Some(file) = report {
        anyhow::ensure!(
            force || !file.exists(),
            "{} exists; pass --force to overwrite it and its runs",
            file.display()
        );
    }
    let mut runs = Vec::new();
    for p in paths {
        let sc = load(p, sets)?;
        if kinds.is_empty() {
            runs.push(sc);
            continue;
        }
        for k in kinds {
            let kind = ControllerKind::ALL
                .into_iter()
                .find(|c| c.name() == k)
                .ok_or_else(|| {
                    anyhow::anyhow!(
                        "--kinds: unknown controller {k:?}; the kinds are: {}",
                        ControllerKind::ALL.map(|c| c.name()).join(", ")
                    )
                })?;
            let mut sc = sc.clone();
            sc.controller.kind = kind;
            runs.push(sc);
        }
    }
    let mut cols: Vec<(String, Option<powershift_sim::shift::ShiftMetrics>, f64)> = Vec::new();
    let mut dirs = Vec::new();
    for (i, sc) in runs.iter().enumerate() {
        let label = format!("{} [{}]", sc.name, sc.controller.kind.name());
        let r = match report {
            Some(file) => {
                let stem = file.file_stem().map(|s| s.to_string_lossy().into_owned());
                let base = file
                    .parent()
                    .unwrap_or(Path::new(""))
                    .join(format!("{}-runs", stem.unwrap_or_else(|| "report".into())));
                let name = format!(
                    "{i:02}-{}-{}",
                    folder_name(&sc.name),
                    sc.controller.kind.name()
                );
                let dir = base.join(name);
                let files =
                    run_to_dir(sc, &dir, force).with_context(|| format!("running {label}"))?;
                powershift_report::write_figures(&dir)?;
                dirs.push(dir);
                files.result
            }
            None => powershift_sim::simulate(sc, &mut powershift_sim::recorder::NullRecorder)
                .with_context(|| format!("running {label}"))?,
        };
        cols.push((label, r.shift, r.friction_energy_j));
    }
    let opt = |v: Option<f64>, scale: f64, prec: usize| match v {
        Some(x) => format!("{:.*}", prec, x * scale),
        None => "-".to_string(),
    };
    type Row = (
        &'static str,
        fn(&powershift_sim::shift::ShiftMetrics) -> Option<f64>,
        f64,
        usize,
    );
    let rows: [Row; 11] = [
        (
            "completed (1 = yes)",
            |m| Some(m.completed as u8 as f64),
            1.0,
            0,
        ),
        ("shift_duration_s", |m| m.shift_duration_s, 1.0, 3),
        (
            "tracking_rms_rel [%]",
            |m| Some(m.tracking_rms_rel),
            100.0,
            3,
        ),
        (
            "tracking_max_rel [%]",
            |m| Some(m.tracking_max_rel),
            100.0,
            2,
        ),
        ("tracking_ise_n2m2s", |m| Some(m.tracking_ise_n2m2s), 1.0, 0),
        ("lockup_torque_step_nm", |m| m.lockup_torque_step_nm, 1.0, 1),
        (
            "lockup_step_predicted_nm",
            |m| m.lockup_torque_step_predicted_nm,
            1.0,
            1,
        ),
        (
            "friction_energy_j (window)",
            |m| Some(m.friction_energy_j),
            1.0,
            0,
        ),
        ("peak_jerk_m_s3", |m| Some(m.peak_jerk_m_s3), 1.0, 2),
        (
            "lock_transitions c1+c2",
            |m| Some((m.lock_transitions.clutch1 + m.lock_transitions.clutch2) as f64),
            1.0,
            0,
        ),
        ("slip_reversals", |m| Some(m.slip_reversals as f64), 1.0, 0),
    ];
    let width = cols.iter().map(|c| c.0.len()).max().unwrap_or(10).max(12);
    say_raw!("{:<28}", "metric");
    for c in &cols {
        say_raw!(" {:>width$}", c.0);
    }
    say!();
    for (name, f, scale, prec) in rows {
        say_raw!("{name:<28}");
        for c in &cols {
            let v = c.1.as_ref().and_then(f);
            say_raw!(" {:>width$}", opt(v, scale, prec));
        }
        say!();
    }
    if let Some(file) = report {
        powershift_report::report::write(&dirs, file, force)?;
        say!(
            "wrote {} and the runs under {}",
            file.display(),
            dirs.first()
                .and_then(|d| d.parent())
                .unwrap_or(Path::new(""))
                .display()
        );
    }
    Ok(())
}
