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
    /// Run a scenario and write DIR/trace.csv, DIR/summary.json, DIR/plot.svg and DIR/plot.png.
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
        /// Do not draw DIR/plot.svg and DIR/plot.png.
        #[arg(long)]
        no_plot: bool,
    },
    /// Run scenarios side by side and print their shift metrics (no files are written).
    Compare {
        /// Scenario files (TOML).
        #[arg(required = true)]
        scenarios: Vec<PathBuf>,
        /// Run each scenario with each of these controller kinds, e.g. --kinds paper,open-loop.
        #[arg(long, value_delimiter = ',')]
        kinds: Vec<String>,
        /// Override a scenario key in every scenario (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// Also write the runs (into FILE's folder, under FILE_STEM-runs/) and an HTML report.
        #[arg(long, value_name = "FILE")]
        report: Option<PathBuf>,
        /// With --report: overwrite an existing report and its runs.
        #[arg(long)]
        force: bool,
    },
    /// Sweep scenario keys over a grid, in parallel: DIR/sweep.csv, DIR/pareto.csv, DIR/pareto.svg.
    Sweep {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// A grid axis KEY=START:STOP:N, e.g. controller.gamma_22=-5:-60:12 (repeatable).
        #[arg(long = "grid", value_name = "KEY=START:STOP:N", required = true)]
        grid: Vec<String>,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
        /// Threads [default: all cores].
        #[arg(long)]
        jobs: Option<usize>,
        /// Override a scenario key at every point (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// Run only shard K of N (points i with i % N == K-1): DIR/sweep.csv holds its rows and
        /// DIR/shard.toml says what it was cut from; join shards with `powershift merge`.
        #[arg(long, value_name = "K/N")]
        shard: Option<String>,
        /// Overwrite existing outputs.
        #[arg(long)]
        force: bool,
    },
    /// Monte Carlo: the nominal controller against machines drawn around its model, with noisy,
    /// quantized sensors: DIR/samples.csv, DIR/summary.csv, DIR/histograms.svg.
    Robust {
        /// Scenario file (TOML); its machine is the controller's nominal model.
        scenario: PathBuf,
        /// Number of samples.
        #[arg(long, default_value_t = 200)]
        samples: u64,
        /// Seed of the study (each sample's own seed is derived from it).
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Run only shard K of N of the samples (index i with i % N == K-1); join with `merge`.
        #[arg(long, value_name = "K/N")]
        shard: Option<String>,
        /// Rerun only the sample with this seed (from samples.csv or summary.csv) and print it.
        #[arg(long, value_name = "SAMPLE_SEED")]
        rerun: Option<u64>,
        /// Output folder (not needed with --rerun).
        #[arg(long, required_unless_present = "rerun")]
        out: Option<PathBuf>,
        /// Threads [default: all cores].
        #[arg(long)]
        jobs: Option<usize>,
        /// Override a scenario key (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// Relative half-width of J_m and J_v.
        #[arg(long, default_value_t = 0.2)]
        inertia_rel: f64,
        /// Relative half-width of the actuator time constants.
        #[arg(long, default_value_t = 0.3)]
        theta_rel: f64,
        /// Relative half-width of eta.
        #[arg(long, default_value_t = 0.05)]
        eta_rel: f64,
        /// Relative half-width of the clutch friction gains.
        #[arg(long, default_value_t = 0.15)]
        clutch_gain_rel: f64,
        /// Half-width of the road grade [%].
        #[arg(long, default_value_t = 3.0)]
        grade_percent: f64,
        /// Half-width of the rolling resistance coefficient.
        #[arg(long, default_value_t = 0.01)]
        rolling: f64,
        /// Pulses per motor revolution (0: no quantization).
        #[arg(long, default_value_t = 60)]
        motor_ppr: u32,
        /// Pulses per wheel revolution (0: no quantization).
        #[arg(long, default_value_t = 1000)]
        wheel_ppr: u32,
        /// Motor speed noise, one standard deviation [rad/s].
        #[arg(long, default_value_t = 0.2)]
        motor_noise: f64,
        /// Wheel speed noise, one standard deviation [rad/s].
        #[arg(long, default_value_t = 0.005)]
        wheel_noise: f64,
        /// Overwrite existing outputs.
        #[arg(long)]
        force: bool,
    },
    /// Join the shard folders of one sweep into the files one unsharded run writes.
    Merge {
        /// Shard folders written by `sweep --shard K/N` or `robust --shard K/N`, every K once.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
        /// Overwrite existing outputs.
        #[arg(long)]
        force: bool,
    },
    /// Write one self-contained HTML report comparing run folders written by `run`.
    Report {
        /// Run folders (each with trace.csv and summary.json).
        #[arg(required = true)]
        runs: Vec<PathBuf>,
        /// The HTML file to write.
        #[arg(long)]
        out: PathBuf,
        /// Overwrite an existing report.
        #[arg(long)]
        force: bool,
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
    /// Build an FMI 2.0 co-simulation FMU (Linux x86-64): the closed loop, or the controller
    /// alone with --controller-only.
    Fmu {
        /// The FMU file to write.
        #[arg(long)]
        out: PathBuf,
        /// The controller alone (inputs: measured speeds, demand, target gear; outputs:
        /// commands and phase) instead of drivetrain and controller.
        #[arg(long)]
        controller_only: bool,
        /// Scenario whose machine, calibration, period and start give the parameters' start
        /// values (default: the shipped upshift).
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// Override a scenario key (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// The FMU's shared library (default: libpowershift_fmu.so beside this executable,
        /// built by `cargo build --release -p powershift-fmu`).
        #[arg(long)]
        lib: Option<PathBuf>,
        /// Overwrite an existing file.
        #[arg(long)]
        force: bool,
    },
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
            no_plot,
        } => {
            let sc = load(&scenario, &sets)?;
            let dir = out.unwrap_or_else(|| Path::new("out").join(folder_name(&sc.name)));
            if !force && !no_plot {
                for f in [powershift_report::SVG_FILE, powershift_report::PNG_FILE] {
                    anyhow::ensure!(
                        !dir.join(f).exists(),
                        "{} exists; pass --force to overwrite it, or choose another --out folder",
                        dir.join(f).display()
                    );
                }
            }
            let files = run_to_dir(&sc, &dir, force)?;
            print_summary(&scenario, &sc, &files);
            if no_plot {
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
        Command::Compare {
            scenarios,
            kinds,
            sets,
            report,
            force,
        } => compare(&scenarios, &kinds, &sets, report.as_deref(), force),
        Command::Sweep {
            scenario,
            grid,
            out,
            jobs,
            sets,
            shard,
            force,
        } => sweep::run(&scenario, &grid, &out, jobs, &sets, shard.as_deref(), force),
        Command::Merge { dirs, out, force } => merge(&dirs, &out, force),
        Command::Fmu {
            out,
            controller_only,
            scenario,
            sets,
            lib,
            force,
        } => fmu::build(&fmu::Build {
            out: &out,
            controller_only,
            scenario: scenario.as_deref(),
            sets: &sets,
            lib: lib.as_deref(),
            force,
        }),
        Command::Robust {
            scenario,
            samples,
            seed,
            shard,
            rerun,
            out,
            jobs,
            sets,
            inertia_rel,
            theta_rel,
            eta_rel,
            clutch_gain_rel,
            grade_percent,
            rolling,
            motor_ppr,
            wheel_ppr,
            motor_noise,
            wheel_noise,
            force,
        } => {
            let spread = powershift_sim::robust::Spread {
                inertia_rel,
                theta_rel,
                eta_rel,
                clutch_gain_rel,
                grade_percent,
                rolling,
            };
            let sensors = powershift_sim::robust::SensorSpec {
                motor_pulses_per_rev: motor_ppr,
                wheel_pulses_per_rev: wheel_ppr,
                motor_noise_rad_s: motor_noise,
                wheel_noise_rad_s: wheel_noise,
            };
            robust::run(&robust::Study {
                scenario: &scenario,
                sets: &sets,
                samples,
                seed,
                shard: shard.as_deref(),
                rerun,
                out: out.as_deref(),
                jobs,
                spread,
                sensors,
                force,
            })
        }
        Command::Report { runs, out, force } => {
            powershift_report::report::write(&runs, &out, force)?;
            println!("wrote {} ({} runs)", out.display(), runs.len());
            Ok(())
        }
        Command::Check { scenario, sets } => {
            let sc = load(&scenario, &sets)?;
            println!("{}", serde_json::to_string_pretty(&sc.to_json())?);
            Ok(())
        }
        Command::Presets => {
            for p in PRESETS {
                let m = &p.params();
                println!("{}", p.name);
                println!("  {}", p.description);
                println!(
                    "  mass {:.0} kg, wheel radius {:.3} m, ratios i1 {} i2 {} final {:.3}, eta {}; J_m {:.2} kg m2",
                    m.mass_kg, m.wheel_radius_m, m.i_1, m.i_2, m.i_final, m.eta, m.j_m_kg_m2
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

pub(crate) fn load(path: &Path, sets: &[String]) -> Result<Scenario> {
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

fn compare(
    paths: &[PathBuf],
    kinds: &[String],
    sets: &[String],
    report: Option<&Path>,
    force: bool,
) -> Result<()> {
    use powershift_sim::scenario::ControllerKind;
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
    print!("{:<28}", "metric");
    for c in &cols {
        print!(" {:>width$}", c.0);
    }
    println!();
    for (name, f, scale, prec) in rows {
        print!("{name:<28}");
        for c in &cols {
            let v = c.1.as_ref().and_then(f);
            print!(" {:>width$}", opt(v, scale, prec));
        }
        println!();
    }
    if let Some(file) = report {
        powershift_report::report::write(&dirs, file, force)?;
        println!(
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

mod fmu;
mod sweep;

mod robust;

fn merge(dirs: &[PathBuf], out: &Path, force: bool) -> Result<()> {
    let mut kinds: Vec<(String, &Path)> = Vec::with_capacity(dirs.len());
    for d in dirs {
        let manifest = d.join("shard.toml");
        anyhow::ensure!(
            manifest.exists(),
            "{} has no shard.toml: merge joins folders written with --shard K/N",
            d.display()
        );
        let text = std::fs::read_to_string(&manifest)
            .with_context(|| format!("reading {}", manifest.display()))?;
        let kind = powershift_sim::shard::kind_of(&text)
            .map_err(|e| anyhow::anyhow!("{}: {e}", d.display()))?;
        if let Some((k0, d0)) = kinds.first() {
            anyhow::ensure!(
                *k0 == kind,
                "{} is a {kind} shard but {} is a {k0} shard: not the same study",
                d.display(),
                d0.display()
            );
        }
        // Writing into a shard would destroy it.
        anyhow::ensure!(
            !same_dir(d, out),
            "--out {} is one of the shard folders; choose another",
            out.display()
        );
        kinds.push((kind, d.as_path()));
    }
    let kind = kinds.first().map(|k| k.0.clone()).unwrap_or_default();
    let data = if kind == "robust" {
        "samples.csv"
    } else {
        "sweep.csv"
    };
    let mut shards = Vec::with_capacity(dirs.len());
    for d in dirs {
        let read = |f: &str| {
            std::fs::read_to_string(d.join(f))
                .with_context(|| format!("reading {}", d.join(f).display()))
        };
        shards.push((d.display().to_string(), read("shard.toml")?, read(data)?));
    }
    if kind == "robust" {
        return robust::merge(&shards, out, force);
    }
    let m = powershift_sim::shard::merge(&shards).map_err(|e| anyhow::anyhow!(e))?;
    let files = ["sweep.csv", "pareto.csv", "pareto.svg"];
    refuse_overwrite(out, &files, force)?;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    write_atomic(out, "sweep.csv", m.sweep_csv)?;
    sweep::write_fronts_streamed(out, &m.keys, &powershift_sim::sweep::fronts(&m.objectives))?;
    println!(
        "powershift merge: {} sweep shards, {} points",
        dirs.len(),
        m.objectives.len()
    );
    for f in files {
        println!("  wrote {}", out.join(f).display());
    }
    Ok(())
}

fn same_dir(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => false,
    }
}

pub(crate) fn refuse_overwrite(out: &Path, files: &[&str], force: bool) -> Result<()> {
    if !force {
        for f in files {
            anyhow::ensure!(
                !out.join(f).exists(),
                "{} exists; pass --force to overwrite it",
                out.join(f).display()
            );
        }
    }
    Ok(())
}

/// Writes through a temporary file and a rename, so that no half-written file is left.
pub(crate) fn write_atomic(out: &Path, name: &str, body: String) -> Result<()> {
    let tmp = out.join(format!(".{name}.tmp"));
    std::fs::write(&tmp, body).with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, out.join(name))
        .with_context(|| format!("writing {}", out.join(name).display()))?;
    Ok(())
}

pub(crate) fn toml_string(m: &powershift_sim::shard::Manifest) -> Result<String> {
    Ok(format!(
        "kind = \"{}\"\nshard = \"{}\"\npoints = {}\nfingerprint = \"{}\"\n",
        m.kind, m.shard, m.points, m.fingerprint
    ))
}
