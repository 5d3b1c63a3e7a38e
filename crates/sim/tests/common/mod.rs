//! Helpers shared by the physics tests: scenarios from TOML snippets and scripted controllers.
#![allow(dead_code)]

pub mod fault_classes;

use powershift_control::{Command, Controller, Demand, Gear, Measurement, Telemetry};
use powershift_sim::Scenario;
use powershift_sim::metrics::RunSummary;
use powershift_sim::recorder::{MemoryRecorder, TraceRow};

/// A scenario from TOML text (panics with the error on a bad snippet).
pub fn scenario(text: &str) -> Scenario {
    Scenario::from_toml_str(text, "test", &[]).unwrap_or_else(|e| panic!("{e}"))
}

/// A scenario with `--set` overrides.
pub fn scenario_with(text: &str, sets: &[&str]) -> Scenario {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Scenario::from_toml_str(text, "test", &sets).unwrap_or_else(|e| panic!("{e}"))
}

/// An open-loop controller whose command is a function of time only.
pub struct Scripted<F: FnMut(f64) -> Command> {
    pub f: F,
}

impl<F: FnMut(f64) -> Command> Controller for Scripted<F> {
    fn step(&mut self, m: &Measurement, _d: &Demand) -> (Command, Telemetry) {
        let tel = Telemetry::drive(Gear::First);
        ((self.f)(m.t_s), tel)
    }
}

/// Runs `sc` with a scripted controller and keeps the trace.
pub fn run_scripted(sc: &Scenario, f: impl FnMut(f64) -> Command) -> (RunSummary, Vec<TraceRow>) {
    let mut rec = MemoryRecorder::default();
    let mut c = Scripted { f };
    let r = powershift_sim::simulate_with(sc, &mut c, &mut rec).unwrap_or_else(|e| panic!("{e}"));
    (r, rec.rows)
}

/// Runs `sc` with its own controller and keeps the trace.
pub fn run(sc: &Scenario) -> (RunSummary, Vec<TraceRow>) {
    let mut rec = MemoryRecorder::default();
    let r = powershift_sim::simulate(sc, &mut rec).unwrap_or_else(|e| panic!("{e}"));
    (r, rec.rows)
}

/// Runs `sc` with its own controller and keeps the trace, without the fault-free twin that
/// `simulate` runs for a scenario with faults (`fault_response.drive_torque_moved` is `None`).
pub fn run_alone(sc: &Scenario) -> (RunSummary, Vec<TraceRow>) {
    let mut rec = MemoryRecorder::default();
    let mut c = powershift_sim::run::build_controller(sc).unwrap_or_else(|e| panic!("{e}"));
    let r = powershift_sim::simulate_with(sc, &mut c, &mut rec).unwrap_or_else(|e| panic!("{e}"));
    (r, rec.rows)
}

/// Linear ramp from `a` at `t0` to `b` at `t1`, held outside.
pub fn ramp(t: f64, t0: f64, t1: f64, a: f64, b: f64) -> f64 {
    if t <= t0 {
        a
    } else if t >= t1 {
        b
    } else {
        a + (b - a) * (t - t0) / (t1 - t0)
    }
}

/// The paper's 10 t wheel loader in gear 1 at 2 m/s up 10 %, for `duration` seconds.
pub const UPHILL: &str = r#"
[machine]
preset = "wheel-loader-10t"
[road]
grade_percent = 10.0
rolling_resistance = 0.02
[start]
speed_m_s = 2.0
gear = 1
[demand]
drive_torque_nm = 10000.0
[controller]
kind = "hold"
period_s = 0.001
[sim]
duration_s = 2.5
"#;

/// A script that makes clutch 1 break away and lock up again, then hands over to clutch 2,
/// which locks up: slipping phases and lock-ups of both clutches, with constant motor torque.
pub fn slip_and_lock_script(t: f64) -> Command {
    let c1 = if t < 0.8 {
        ramp(t, 0.2, 0.5, 1500.0, 120.0)
    } else {
        ramp(t, 0.8, 1.0, 120.0, 1500.0).min(ramp(t, 1.3, 1.7, 1500.0, 0.0))
    };
    let c2 = ramp(t, 1.3, 1.7, 0.0, 700.0);
    Command {
        motor_torque_nm: 300.0,
        capacity_nm: [c1, c2],
        brake_nm: 0.0,
    }
}
