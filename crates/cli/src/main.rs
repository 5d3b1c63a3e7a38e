//! `powershift`: run HST + DCT power-shift scenarios from the command line.

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use powershift_plant::{FIELDS, PRESETS};
use powershift_sim::Scenario;
use powershift_sim::output::{RunFiles, run_to_dir};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "powershift",
    version,
    about = "Simulate power shifts of hydrostatic-mechanical machines with a dual-clutch transmission"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scenario and write DIR/trace.csv and DIR/summary.json.
    Run {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// Output folder [default: out/NAME, NAME the scenario's name].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Overwrite existing outputs.
        #[arg(long)]
        force: bool,
        /// Override a scenario key, e.g. --set road.grade_percent=15 (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
    },
    /// Check a scenario and print every value it resolves to, as JSON.
    Check {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// Override a scenario key (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
    },
    /// List the machine presets with their key figures.
    Presets,
    /// List the machine parameters with units, ranges and descriptions.
    Params,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match dispatch(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // Each error's text already carries its cause; print a cause only when it adds
            // something.
            let mut msg = e.to_string();
            for cause in e.chain().skip(1) {
                let c = cause.to_string();
                if !msg.contains(&c) {
                    msg = format!("{msg}: {c}");
                }
            }
            eprintln!("error: {msg}");
            ExitCode::FAILURE
        }
    }
}

fn dispatch(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Run {
            scenario,
            out,
            force,
            sets,
        } => {
            let sc = load(&scenario, &sets)?;
            let dir = out.unwrap_or_else(|| Path::new("out").join(folder_name(&sc.name)));
            let files = run_to_dir(&sc, &dir, force)?;
            print_summary(&scenario, &sc, &files);
            Ok(())
        }
        Command::Check { scenario, sets } => {
            let sc = load(&scenario, &sets)?;
            println!("{}", serde_json::to_string_pretty(&sc.to_json())?);
            Ok(())
        }
        Command::Presets => {
            for p in PRESETS {
                let m = &p.params;
                println!("{}", p.name);
                println!("  {}", p.description);
                println!(
                    "  mass {:.0} kg, wheel radius {:.3} m, ratios i1 {} i2 {} final {}, eta {}",
                    m.mass_kg, m.wheel_radius_m, m.i_1, m.i_2, m.i_final, m.eta
                );
                println!(
                    "  motor {:.0} N m, {:.0} kW, {:.0} rpm; clutch clamp {:.0} N m; theta_m {} s, theta_c {} s",
                    m.motor_torque_max_nm,
                    m.motor_power_max_w / 1e3,
                    m.motor_speed_max_rad_s * 60.0 / std::f64::consts::TAU,
                    m.clutch_capacity_max_nm,
                    m.theta_m_s,
                    m.theta_c1_s
                );
            }
            Ok(())
        }
        Command::Params => {
            println!(
                "{:<24} {:<8} {:<16} description",
                "key (under [machine])", "unit", "allowed"
            );
            for f in FIELDS {
                println!(
                    "{:<24} {:<8} {:<16} {}",
                    f.name,
                    f.unit,
                    f.range.to_string(),
                    f.doc
                );
            }
            Ok(())
        }
    }
}

fn load(path: &Path, sets: &[String]) -> Result<Scenario> {
    Scenario::load(path, sets).with_context(|| format!("in scenario {}", path.display()))
}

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
    println!("  wrote {} ({} rows)", files.trace.display(), r.samples);
    println!("        {}", files.summary.display());
}

/// A folder name from a scenario name: letters, digits, `-`, `_` and `.` kept, anything else
/// replaced by `_`, so that a name can never point outside `out/`.
fn folder_name(name: &str) -> String {
    let clean: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "-_.".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect();
    if clean.is_empty() || clean.chars().all(|c| c == '.') {
        "run".to_string()
    } else {
        clean
    }
}
