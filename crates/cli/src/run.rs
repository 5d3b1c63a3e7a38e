//! `powershift run`: one scenario, its trace and summary written, its figures drawn, and what
//! happened printed.

use crate::files::{folder_name, load};
use anyhow::Result;
use powershift_sim::Scenario;
use powershift_sim::output::{RunFiles, run_to_dir};
use std::path::{Path, PathBuf};

/// The arguments of `powershift run`.
#[derive(clap::Args)]
pub struct Args {
    /// Scenario file (TOML).
    pub scenario: PathBuf,
    /// Output folder [default: out/NAME, NAME the scenario's name].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Overwrite existing outputs.
    #[arg(long)]
    pub force: bool,
    /// Override a scenario key, e.g. --set road.grade_percent=15 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Do not draw DIR/plot.svg and DIR/plot.png.
    #[arg(long)]
    pub no_plot: bool,
}

/// Runs the scenario, writes its files and prints what happened.
pub fn run(a: &Args) -> Result<()> {
    let sc = load(&a.scenario, &a.sets)?;
    let dir = a
        .out
        .clone()
        .unwrap_or_else(|| Path::new("out").join(folder_name(&sc.name)));
    if !a.force && !a.no_plot {
        for f in [powershift_report::SVG_FILE, powershift_report::PNG_FILE] {
            anyhow::ensure!(
                !dir.join(f).exists(),
                "{} exists; pass --force to overwrite it, or choose another --out folder",
                dir.join(f).display()
            );
        }
    }
    let files = run_to_dir(&sc, &dir, a.force)?;
    print_summary(&a.scenario, &sc, &files);
    if a.no_plot {
        // Figures of an earlier run would no longer match this trace.
        for f in [
            powershift_report::SVG_FILE,
            powershift_report::PNG_FILE,
            powershift_report::PLOT_CSV_FILE,
            powershift_report::cycle::SVG_FILE,
            powershift_report::cycle::PNG_FILE,
            powershift_report::cycle::CSV_FILE,
        ] {
            let _ = std::fs::remove_file(dir.join(f));
        }
    } else {
        let (svg, png) = powershift_report::write_figures(&dir)?;
        println!("        {}", svg.display());
        println!("        {}", png.display());
        println!(
            "        {} (the data the figure plots)",
            dir.join(powershift_report::PLOT_CSV_FILE).display()
        );
        let cycle = dir.join(powershift_report::cycle::SVG_FILE);
        if cycle.exists() {
            println!(
                "        {}, {} and {} (gear and shifts over the cycle)",
                cycle.display(),
                dir.join(powershift_report::cycle::PNG_FILE).display(),
                dir.join(powershift_report::cycle::CSV_FILE).display()
            );
        }
    }
    Ok(())
}

/// What the run did, in a few lines: the machine and controller, the end state, the heat and
/// the energy balance, the cycle's shifts or the requested shift, the controller's reasons.
fn print_summary(path: &Path, sc: &Scenario, files: &RunFiles) {
    let r = &files.result;
    let m = &sc.machine;
    println!("powershift run: {} ({})", sc.name, path.display());
    println!(
        "  machine {}, controller {} at {} ms, {} s simulated, {} samples, {} events",
        sc.machine_preset,
        sc.controller.kind.name(),
        sc.controller.period_s * 1e3,
        r.final_time_s,
        r.samples,
        r.event_count
    );
    println!(
        "  end: {:.3} m/s in gear {}; highest motor speed {:.1} rad/s (limit {:.1}){}",
        r.final_speed_m_s,
        r.final_gear,
        r.max_motor_speed_rad_s,
        m.motor_speed_max_rad_s,
        if r.overspeed_samples > 0 {
            format!(", OVERSPEED in {} samples", r.overspeed_samples)
        } else {
            String::new()
        }
    );
    println!(
        "  clutch heat {:.1} J (clutch 1 {:.1} J, clutch 2 {:.1} J); lock transitions clutch 1: {}, clutch 2: {}",
        r.friction_energy_j,
        r.energy.clutch1_friction_j,
        r.energy.clutch2_friction_j,
        r.lock_transitions.clutch1,
        r.lock_transitions.clutch2
    );
    println!(
        "  energy balance error {:.2e} of {:.1} kJ throughput (motor work {:.1} kJ)",
        r.energy_balance_rel_error,
        r.energy.throughput_j / 1e3,
        r.energy.motor_work_j / 1e3
    );
    if let Some(c) = &r.cycle {
        let s = &c.shifts;
        println!(
            "  cycle: {} shifts (power up {}, down {}; interrupted up {}, down {}; aborted {}, unfinished {}), {:.1} m; traction interrupted {:.2} s, lost impulse {:.0} N m s; tracking RMS {:.1} % of the demand, {:.1} % of what the gear could deliver; refused {}",
            s.total,
            s.power_upshifts,
            s.power_downshifts,
            s.interrupted_upshifts,
            s.interrupted_downshifts,
            s.aborted,
            s.unfinished,
            c.distance_m,
            c.traction_interruption_s,
            c.lost_impulse_nms,
            100.0 * c.tracking_rms_rel,
            100.0 * c.tracking_rms_tracked_rel,
            c.refusals.iter().map(|r| r.count).sum::<u32>()
        );
        for x in &c.shift_log {
            println!(
                "    {:>8.3} s at {:>6.1} m, {:.2} m/s, grade {:.1} % (estimated {:.1} %): {} {} {} -> {} ({}; {}), {:.2} s, {:.0} J, traction interrupted {:.2} s",
                x.start_s,
                x.distance_m,
                x.speed_m_s,
                x.grade_percent,
                x.resistance_grade_est_percent,
                x.kind,
                x.direction,
                x.from_gear,
                x.to_gear,
                x.decision,
                x.kind_reason,
                x.duration_s,
                x.friction_energy_j,
                x.traction_interruption_s
            );
        }
    }
    if let Some(m) = &r.shift {
        match m.lockup_s {
            Some(t) => println!(
                "  {} {} -> {}: lock-up at {:.3} s, {:.3} s after the request; tracking RMS {:.2} %, max {:.2} %; lock-up step {:.0} N m (eq. TorqueDrop: {:.0})",
                m.direction,
                m.from_gear,
                m.to_gear,
                t,
                m.shift_duration_s.unwrap_or(f64::NAN),
                100.0 * m.tracking_rms_rel,
                100.0 * m.tracking_max_rel,
                m.lockup_torque_step_nm.unwrap_or(f64::NAN),
                m.lockup_torque_step_predicted_nm.unwrap_or(f64::NAN)
            ),
            None => println!(
                "  {} {} -> {}: NOT COMPLETED: {}",
                m.direction,
                m.from_gear,
                m.to_gear,
                m.incomplete_reason.as_deref().unwrap_or("")
            ),
        }
    }
    for reason in &r.reasons {
        println!(
            "  controller said {:?} from {:.3} s on ({} samples)",
            reason.reason, reason.first_t_s, reason.samples
        );
    }
    println!("  wrote {} ({} rows)", files.trace.display(), r.samples);
    println!("        {}", files.summary.display());
}
