//! The simulator loop: plant and controller exchanging signals at a fixed period.
//!
//! At each sample `t_k = k · period` the controller reads the measured speeds and the demand,
//! its command is applied to the actuators and held until `t_{k+1}` (zero-order hold), and
//! the plant is integrated across the sample by [`crate::integrator::advance`]. The controller
//! sees only [`Measurement`]: time, motor speed and output speed. Times are computed as
//! `k · period`, never accumulated, so a run is bit-for-bit repeatable.
//!
//! At `t = 0` the actuators start at rest at the controller's first command: the machine is in
//! the state it would reach by holding that command, which avoids a start-up transient.

use crate::integrator::{self, IntegrationError, Stats};
use crate::metrics::{EventLog, Metrics, RunSummary};
use crate::recorder::{Recorder, TraceRow};
use crate::scenario::{ControllerKind, Scenario};
use powershift_control::hold::HoldConfig;
use powershift_control::{Command, Controller, Demand, Measurement, Telemetry};
use powershift_plant::model::{IDX_OMEGA_M, IDX_OMEGA_V};
use powershift_plant::{Plant, PlantError, State};

/// A run that could not finish.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// The plant rejected its parameters or a command.
    #[error("plant: {0}")]
    Plant(String),
    /// The controller's settings are invalid.
    #[error("controller: {0}")]
    Controller(String),
    /// The integrator failed.
    #[error("integration: {0}")]
    Integration(#[from] IntegrationError),
    /// Writing the trace failed.
    #[error("writing the trace: {0}")]
    Io(#[from] std::io::Error),
}

impl From<PlantError> for SimError {
    fn from(e: PlantError) -> Self {
        SimError::Plant(e.to_string())
    }
}

/// Any controller a scenario can name.
#[derive(Debug, Clone)]
pub enum AnyController {
    /// Hold the engaged gear.
    Hold(powershift_control::hold::HoldGear),
}

impl Controller for AnyController {
    fn step(&mut self, m: &Measurement, d: &Demand) -> (Command, Telemetry) {
        match self {
            AnyController::Hold(c) => c.step(m, d),
        }
    }
}

/// Builds the controller a scenario names, with the scenario's machine as its model.
pub fn build_controller(sc: &Scenario) -> Result<AnyController, SimError> {
    match sc.controller.kind {
        ControllerKind::Hold => HoldConfig {
            model: sc.machine,
            gear: sc.start_gear,
            inertia_compensation: sc.controller.inertia_compensation,
        }
        .build()
        .map(AnyController::Hold)
        .map_err(|e| SimError::Controller(e.to_string())),
    }
}

/// Number of controller samples after `t = 0` (the run length rounded to whole periods).
pub fn sample_count(sc: &Scenario) -> usize {
    ((sc.duration_s / sc.controller.period_s).round() as usize).max(1)
}

/// Runs `sc` with its own controller, writing one row per sample to `recorder`.
pub fn simulate(sc: &Scenario, recorder: &mut dyn Recorder) -> Result<RunSummary, SimError> {
    let mut ctrl = build_controller(sc)?;
    simulate_with(sc, &mut ctrl, recorder)
}

/// Runs `sc` with any controller (tests use scripted ones).
pub fn simulate_with(
    sc: &Scenario,
    ctrl: &mut dyn Controller,
    recorder: &mut dyn Recorder,
) -> Result<RunSummary, SimError> {
    let mut plant = Plant::new(sc.machine, &sc.road)?;
    let mut x = plant.initial_state(sc.start_speed_m_s, sc.start_gear);
    let period = sc.controller.period_s;
    let n = sample_count(sc);
    let mut stats = Stats::default();
    let mut metrics = Metrics::new(&plant, &x);
    let mut events = EventLog::default();

    let demand = |t: f64| Demand {
        drive_torque_nm: sc.demand.value(t),
        target_gear: sc.shift.filter(|s| t >= s.at_s).map(|s| s.to_gear),
    };
    let (mut cmd, mut tel) = ctrl.step(&measure(0.0, &x), &demand(0.0));
    plant.start(0.0, &mut x, &cmd)?;
    events.reset(plant.modes());
    for k in 0..=n {
        let t = k as f64 * period;
        if k > 0 {
            let d = demand(t);
            (cmd, tel) = ctrl.step(&measure(t, &x), &d);
            plant.apply_command(t, &cmd)?;
        }
        let row = TraceRow::new(&plant, t, &x, &cmd, &tel, sc.demand.value(t));
        metrics.observe(&row);
        recorder.record(&row)?;
        if k == n {
            break;
        }
        integrator::advance(
            &mut plant,
            &mut x,
            t,
            (k + 1) as f64 * period,
            sc.max_step_s,
            &mut stats,
            &mut |t_ev, p: &Plant, xe| {
                events.observe(t_ev, p.modes(), p.inputs(t_ev, xe).capacity_nm)
            },
        )?;
    }
    Ok(metrics.finish(&plant, &x, &stats, n, events.events))
}

/// What the machine's sensors read: time, motor speed, output speed.
fn measure(t_s: f64, x: &State) -> Measurement {
    Measurement {
        t_s,
        omega_m_rad_s: x[IDX_OMEGA_M],
        omega_v_rad_s: x[IDX_OMEGA_V],
    }
}
