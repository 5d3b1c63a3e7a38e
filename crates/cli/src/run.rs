//! `powershift run`: one scenario, its trace and summary written, its figures drawn, and what
//! happened printed.

use crate::files::{folder_name, load};
use anyhow::Result;
use powershift_sim::Scenario;
use powershift_sim::output::{RunFiles, RunOptions, run_to_dir_with};
use powershift_sim::recorder::{Recorder, Tee, TraceRow};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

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
    /// Override a scenario key, e.g. --set road.grade_percent=15 (repeatable); an empty value
    /// (--set controller.gamma_21=) unsets the key; --set controller.kind=KIND switches the
    /// controller and drops the file's settings of other kinds.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Run with this controller kind (paper, open-loop, hold, auto): the same as
    /// --set controller.kind=KIND.
    #[arg(long, value_name = "KIND")]
    pub controller: Option<String>,
    /// Write every N-th sample to the trace (the samples at 0, N T, 2 N T, ... with T the
    /// controller period); the summary and the figures still use every sample.
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=1_000_000))]
    pub trace_every: u64,
    /// Also write DIR/trace.mf4 (ASAM MDF 4: every trace channel with its unit, the phase and
    /// the reasons as value-to-text conversions) for CANape, INCA or asammdf.
    #[arg(long)]
    pub mdf: bool,
    /// Do not draw DIR/plot.svg and DIR/plot.png.
    #[arg(long)]
    pub no_plot: bool,
}

/// The overrides of `a`: its `--set`s, and `--controller` as the last.
pub fn sets_of(sets: &[String], controller: Option<&str>) -> Vec<String> {
    let mut out = sets.to_vec();
    if let Some(k) = controller {
        out.push(format!("controller.kind={k}"));
    }
    out
}

/// A progress bar on standard error, shown when it is a terminal and the run has lasted a
/// second (it counts from the start, hidden until then, so that its estimate of the time left
/// is the whole run's rate).
pub struct Progress {
    start: Instant,
    seen: u64,
    terminal: bool,
    shown: bool,
    bar: indicatif::ProgressBar,
}

impl Progress {
    /// A bar for a run of `total` samples.
    pub fn new(total: u64) -> Self {
        let bar = indicatif::ProgressBar::with_draw_target(
            Some(total),
            indicatif::ProgressDrawTarget::hidden(),
        );
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {percent:>3} % of the run, {eta} left",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        Self {
            start: Instant::now(),
            seen: 0,
            terminal: std::io::stderr().is_terminal(),
            shown: false,
            bar,
        }
    }

    /// Clears the bar, if it showed.
    pub fn finish(self) {
        self.bar.finish_and_clear();
    }
}

impl Recorder for Progress {
    fn record(&mut self, _row: &TraceRow) -> std::io::Result<()> {
        self.seen += 1;
        if !self.seen.is_multiple_of(2048) || !self.terminal {
            return Ok(());
        }
        self.bar.set_position(self.seen);
        if !self.shown && self.start.elapsed() >= Duration::from_secs(1) {
            self.bar
                .set_draw_target(indicatif::ProgressDrawTarget::stderr());
            self.shown = true;
        }
        Ok(())
    }
}

/// Runs the scenario, writes its files and prints what happened.
pub fn run(a: &Args) -> Result<()> {
    let sc = load(&a.scenario, &sets_of(&a.sets, a.controller.as_deref()))?;
    let dir = a
        .out
        .clone()
        .unwrap_or_else(|| Path::new("out").join(folder_name(&sc.name)));
    let opts = RunOptions {
        force: a.force,
        trace_every: a.trace_every,
        mdf: a.mdf,
        also_files: if a.no_plot {
            Vec::new()
        } else {
            powershift_report::FIGURE_FILES.to_vec()
        },
    };
    let total = powershift_sim::run::sample_count(&sc) as u64 + 1;
    let mut progress = Progress::new(total);
    let mut table = (!a.no_plot).then(|| powershift_report::table_recorder(&sc));
    let files = {
        let mut also: Vec<&mut dyn Recorder> = vec![&mut progress];
        if let Some(t) = table.as_mut() {
            also.push(t);
        }
        run_to_dir_with(&sc, &dir, &opts, &mut Tee(also))
    };
    progress.finish();
    let files = files?;
    print_summary(&a.scenario, &sc, &files, a.trace_every);
    match table {
        None => {
            // Figures of an earlier run would no longer match this trace.
            for f in powershift_report::FIGURE_FILES {
                let _ = std::fs::remove_file(dir.join(f));
            }
        }
        Some(t) => {
            let summary = powershift_sim::output::summary_json(&sc, &files.result);
            let (svg, png) = powershift_report::write_figures_of(&dir, &t.finish(), &summary)?;
            say_figures(&dir, &svg, &png);
        }
    }
    Ok(())
}

/// Names the figure files written into `dir` (`svg`, `png`, their data, and the cycle and
/// estimator figures when the run has them), a line each, under the trace's line.
pub(crate) fn say_figures(dir: &Path, svg: &Path, png: &Path) {
    say!("        {}", svg.display());
    say!("        {}", png.display());
    say!(
        "        {} (the data the figure plots)",
        dir.join(powershift_report::PLOT_CSV_FILE).display()
    );
    use powershift_report::{cycle, estimate};
    for (files, what) in [
        (
            [cycle::SVG_FILE, cycle::PNG_FILE, cycle::CSV_FILE],
            "gear and shifts over the cycle",
        ),
        (
            [estimate::SVG_FILE, estimate::PNG_FILE, estimate::CSV_FILE],
            "the estimator's slips and slip rates against the true and measured ones",
        ),
    ] {
        if dir.join(files[0]).exists() {
            let [a, b, c] = files.map(|f| dir.join(f).display().to_string());
            say!("        {a}, {b} and {c} ({what})");
        }
    }
}

/// The paper controller's calibration as the run uses it: each `Γ2,x` (its scalar, or the
/// size of its map, read at each shift's request), the engagement and the shaft treatment;
/// `None` for the controllers without one.
fn calibration_line(sc: &Scenario) -> Option<String> {
    use powershift_sim::scenario::ControllerKind;
    let c = &sc.controller;
    if !matches!(c.kind, ControllerKind::Paper | ControllerKind::Auto) {
        return None;
    }
    let gamma = |name: &str, scalar: f64, map: Option<(usize, usize)>| match map {
        Some((n, m)) => {
            format!("{name} a {n} x {m} map over demand and speed (read at each request)")
        }
        None => format!("{name} = {scalar} rad/s²"),
    };
    let dims = |m: &Option<_>| {
        m.as_ref()
            .filter(|m: &&powershift_control::calibration::CalibrationMap| !m.is_flat())
            .map(|m| (m.demand_nm().len(), m.speed_m_s().len()))
    };
    Some(format!(
        "  calibration: {}, {}; engagement {}, shaft damping {}",
        gamma("Γ2,1", c.gamma_21, dims(&c.gamma_21_map)),
        gamma("Γ2,2", c.gamma_22, dims(&c.gamma_22_map)),
        c.engagement.name(),
        c.shaft_damping.name()
    ))
}

/// What the run did, in a few lines: the machine and controller, the end state, the heat and
/// the energy balance, the cycle's shifts or the requested shift, the controller's reasons.
fn print_summary(path: &Path, sc: &Scenario, files: &RunFiles, every: u64) {
    let r = &files.result;
    let m = &sc.machine;
    say!("powershift run: {} ({})", sc.name, path.display());
    say!(
        "  machine {}, controller {} at {} ms, {} s simulated, {} samples, {} events",
        sc.machine_preset,
        sc.controller.kind.name(),
        sc.controller.period_s * 1e3,
        r.final_time_s,
        r.samples,
        r.event_count
    );
    if let Some(line) = calibration_line(sc) {
        say!("{line}");
    }
    for f in &sc.faults {
        say!(
            "  injected fault: {} (the trace's fault_injected column names it while active)",
            powershift_report::figure::fault_text(&f.to_json())
        );
    }
    say!(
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
    say!(
        "  clutch heat {:.1} J (clutch 1 {:.1} J, clutch 2 {:.1} J); lock transitions clutch 1: {}, clutch 2: {}",
        r.friction_energy_j,
        r.energy.clutch1_friction_j,
        r.energy.clutch2_friction_j,
        r.lock_transitions.clutch1,
        r.lock_transitions.clutch2
    );
    say!(
        "  energy balance error {:.2e} of {:.1} kJ throughput (motor work {:.1} kJ)",
        r.energy_balance_rel_error,
        r.energy.throughput_j / 1e3,
        r.energy.motor_work_j / 1e3
    );
    if let Some(c) = &r.cycle {
        let s = &c.shifts;
        say!(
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
            say!(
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
            Some(t) => say!(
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
            None => say!(
                "  {} {} -> {}: NOT COMPLETED: {}",
                m.direction,
                m.from_gear,
                m.to_gear,
                m.incomplete_reason.as_deref().unwrap_or("")
            ),
        }
    }
    if let Some(e) = &r.estimator {
        say!(
            "  estimator in the shift: slip-rate error RMS {:.1} rad/s², p95 {:.1}, max {:.0} (a 20 ms filtered difference of the readings: {:.1}, {:.1}, {:.0})",
            e.slip_rate_rad_s2.rms,
            e.slip_rate_rad_s2.p95,
            e.slip_rate_rad_s2.max,
            e.difference_slip_rate_rad_s2.rms,
            e.difference_slip_rate_rad_s2.p95,
            e.difference_slip_rate_rad_s2.max
        );
    }
    for reason in &r.reasons {
        say!(
            "  controller said {:?} from {:.3} s on ({} samples)",
            reason.reason,
            reason.first_t_s,
            reason.samples
        );
    }
    let rows = if every > 1 {
        format!("{} rows, every {every}th sample", files.trace_rows)
    } else {
        format!("{} rows", files.trace_rows)
    };
    say!("  wrote {} ({rows})", files.trace.display());
    if let Some(m) = &files.mdf {
        say!("        {} (ASAM MDF 4, the same channels)", m.display());
    }
    say!("        {}", files.summary.display());
}
