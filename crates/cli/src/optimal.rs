//! `powershift optimal`: the optimal-control reference of a scenario's shift (the minimum-ISE
//! or the minimum-time shift, `powershift_optimal`), written as a run (trace, summary, figure),
//! or with `--front` the minimum time against the lock-up step bound and the RMS bound.

use crate::files::{folder_name, load, refuse_overwrite, write_atomic};
use anyhow::{Context, Result};
use powershift_optimal::front::{self, FrontSpec};
use powershift_optimal::{Objective, Request};
use std::path::{Path, PathBuf};

/// What to minimise.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Goal {
    /// The paper's goal integral ∫ (T_d - T_d*)² dt over the shift metrics' window.
    Ise,
    /// The shift duration, with the tracking RMS within --max-rms-rel.
    Time,
}

/// The arguments of `powershift optimal`.
#[derive(clap::Args)]
pub struct Args {
    /// Scenario file (TOML) with a [shift].
    pub scenario: PathBuf,
    /// What to minimise.
    #[arg(long, value_enum)]
    pub objective: Goal,
    /// Largest |lock-up torque step| [N m] [default: 1 % of the demand at the request].
    #[arg(long, allow_negative_numbers = true)]
    pub max_step_nm: Option<f64>,
    /// With --objective time: largest tracking RMS over the mean demand [-] [default: 0.005].
    #[arg(long, allow_negative_numbers = true)]
    pub max_rms_rel: Option<f64>,
    /// Largest tracking error of any sample over the demand [-] (the 20 ms after lock-up
    /// aside) [default: none].
    #[arg(long, allow_negative_numbers = true)]
    pub max_error_rel: Option<f64>,
    /// With --objective ise: lock up this long after the request [s] [default: the shortest
    /// shift within 1 % of the least ISE].
    #[arg(long, allow_negative_numbers = true)]
    pub duration_s: Option<f64>,
    /// Lowest motor torque command [N m] [default: minus the machine's torque limit; 0 keeps
    /// the motor from braking].
    #[arg(long, allow_negative_numbers = true)]
    pub motor_torque_min_nm: Option<f64>,
    /// Largest capacity of a clutch slipping backwards [N m] [default: 1, below which the
    /// shift metrics count no slip reversal].
    #[arg(long, allow_negative_numbers = true)]
    pub open_capacity_nm: Option<f64>,
    /// With --objective time: write DIR/front.csv, the minimum time at step bounds of 1..10 %
    /// of the demand (at --max-rms-rel) and at RMS bounds of 0.1..5 % (at --max-step-nm),
    /// instead of one solution.
    #[arg(long)]
    pub front: bool,
    /// Output folder [default: out/NAME-optimal-OBJECTIVE, or out/NAME-optimal-front].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Overwrite existing outputs.
    #[arg(long)]
    pub force: bool,
    /// Override a scenario key (repeatable); e.g. --set controller.period_s=0.01 for a
    /// 10 ms grid.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Do not draw DIR/plot.svg and DIR/plot.png.
    #[arg(long)]
    pub no_plot: bool,
}

/// Solves, writes and prints.
pub fn run(a: &Args) -> Result<()> {
    let sc = load(&a.scenario, &a.sets)?;
    let objective = match a.objective {
        Goal::Ise => {
            anyhow::ensure!(
                a.max_rms_rel.is_none(),
                "--max-rms-rel bounds the minimum-time shift; with --objective ise the RMS is what is minimised"
            );
            anyhow::ensure!(
                !a.front,
                "--front is a front of the minimum time: use --objective time"
            );
            Objective::Ise {
                duration_s: a.duration_s,
            }
        }
        Goal::Time => {
            anyhow::ensure!(
                a.duration_s.is_none(),
                "--duration-s fixes the duration of the minimum-ISE shift; with --objective time the duration is what is minimised"
            );
            Objective::Time {
                max_rms_rel: a
                    .max_rms_rel
                    .unwrap_or(powershift_optimal::DEFAULT_MAX_RMS_REL),
            }
        }
    };
    let req = Request {
        objective,
        max_step_nm: a.max_step_nm,
        max_error_rel: a.max_error_rel,
        motor_torque_min_nm: a.motor_torque_min_nm,
        open_capacity_nm: a.open_capacity_nm,
    };
    let suffix = if a.front {
        "front".to_string()
    } else {
        objective.name().to_string()
    };
    let dir = a.out.clone().unwrap_or_else(|| {
        Path::new("out").join(format!("{}-optimal-{suffix}", folder_name(&sc.name)))
    });
    if a.front {
        return run_front(a, &sc, &req, &dir);
    }
    if !a.force && !a.no_plot {
        for f in [powershift_report::SVG_FILE, powershift_report::PNG_FILE] {
            anyhow::ensure!(
                !dir.join(f).exists(),
                "{} exists; pass --force to overwrite it, or choose another --out folder",
                dir.join(f).display()
            );
        }
    }
    let o = powershift_optimal::solve(&sc, &req)
        .with_context(|| format!("the optimum of {}", a.scenario.display()))?;
    let [trace, summary] = powershift_optimal::output::write(&o, &dir, a.force)?;
    let m = &o.trajectory.shift;
    println!(
        "powershift optimal: {} ({}), {} {} -> {}, objective {}",
        sc.name,
        a.scenario.display(),
        m.direction,
        m.from_gear,
        m.to_gear,
        objective.name()
    );
    match objective {
        Objective::Time { max_rms_rel } => println!(
            "  bounds: |lock-up step| <= {:.1} N m, tracking RMS <= {:.3} %{}",
            o.max_step_nm,
            100.0 * max_rms_rel,
            band(&req)
        ),
        Objective::Ise { duration_s } => println!(
            "  bounds: |lock-up step| <= {:.1} N m{}; duration {}",
            o.max_step_nm,
            band(&req),
            duration_s.map_or(
                "free (the shortest within 1 % of the least ISE)".to_string(),
                |d| { format!("{d} s") }
            )
        ),
    }
    println!(
        "  optimum: duration {:.3} s, tracking RMS {:.3} %, max {:.2} %, ISE {:.1} N^2 m^2 s, lock-up step {:.1} N m (eq. TorqueDrop: {:.1}), clutch heat {:.0} J",
        m.shift_duration_s.unwrap_or(f64::NAN),
        100.0 * m.tracking_rms_rel,
        100.0 * m.tracking_max_rel,
        m.tracking_ise_n2m2s,
        m.lockup_torque_step_nm.unwrap_or(f64::NAN),
        m.lockup_torque_step_predicted_nm.unwrap_or(f64::NAN),
        m.friction_energy_j
    );
    if let Some(l) = o.least_ise_n2m2s {
        println!("  least ISE found {l:.3} N^2 m^2 s (at the longest shift the run has room for)");
    }
    let d = &o.deviation;
    println!(
        "  replayed through the simulator: |dw_m| <= {:.1e} rad/s, |dT_d| <= {:.1e} N m, lock-up {:+.1e} s, step {:+.1e} N m, ISE {:+.1e}",
        d.omega_m_rad_s, d.drive_torque_nm, d.lockup_s, d.lockup_step_nm, d.tracking_ise_n2m2s
    );
    println!(
        "  solver: {} plans, {} quadratic programs on a {} ms grid",
        o.effort.plans,
        o.effort.qps,
        o.problem.h * 1e3
    );
    println!(
        "  wrote {} ({} rows)",
        trace.display(),
        o.trajectory.rows.len()
    );
    println!("        {}", summary.display());
    if a.no_plot {
        for f in [
            powershift_report::SVG_FILE,
            powershift_report::PNG_FILE,
            powershift_report::PLOT_CSV_FILE,
        ] {
            let _ = std::fs::remove_file(dir.join(f));
        }
    } else {
        let (svg, png) = powershift_report::write_figures(&dir)?;
        println!("        {}", svg.display());
        println!("        {}", png.display());
    }
    Ok(())
}

fn band(req: &Request) -> String {
    req.max_error_rel.map_or(String::new(), |b| {
        format!(", every sample within {:.2} %", 100.0 * b)
    })
}

/// `--front`: the two curves into DIR/front.csv, and their table printed.
fn run_front(a: &Args, sc: &powershift_sim::Scenario, req: &Request, dir: &Path) -> Result<()> {
    refuse_overwrite(dir, &["front.csv"], a.force)?;
    let (p, bounds) = powershift_optimal::problem_of(sc, req)
        .with_context(|| format!("the optimum of {}", a.scenario.display()))?;
    let mut spec = FrontSpec::default_for(p.demand(0));
    if let Objective::Time { max_rms_rel } = req.objective {
        spec.rms_of_step_curve = max_rms_rel;
    }
    spec.step_of_rms_curve_nm = bounds.max_step_nm;
    println!(
        "powershift optimal --front: {} ({}), {} points on a {} ms grid",
        sc.name,
        a.scenario.display(),
        spec.step_bounds_nm.len() + spec.rms_bounds_rel.len(),
        p.h * 1e3
    );
    let (points, effort) = front::compute(&p, &spec, bounds.max_error_rel, &mut |pt| {
        println!(
            "  {} curve: step <= {:.0} N m, RMS <= {:.2} %: {}",
            pt.curve,
            pt.step_bound_nm,
            100.0 * pt.rms_bound_rel,
            pt.min_time_s
                .map_or("no shift within the run".to_string(), |t| format!(
                    "{t:.3} s"
                ))
        );
    });
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    write_atomic(dir, "front.csv", front::csv(&points))?;
    println!(
        "  {} plans, {} quadratic programs",
        effort.plans, effort.qps
    );
    print!("{}", front::table(&points));
    println!("  wrote {}", dir.join("front.csv").display());
    Ok(())
}
