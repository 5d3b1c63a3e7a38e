//! The simulator loop: plant and controller exchanging signals at a fixed period.
//!
//! At each sample `t_k = k · period` the controller reads the measured speeds and the demand,
//! its command is applied to the actuators and held until `t_{k+1}` (zero-order hold), and
//! the plant is integrated across the sample by [`crate::integrator::advance`]. The controller
//! sees only [`Measurement`]: time, motor speed and output speed. Times are computed as
//! `k · period`, never accumulated, so a run is bit-for-bit repeatable.
//!
//! The run starts in equilibrium (notes, "Initial conditions"). Before `t = 0` the controller
//! is stepped for [`SETTLE_S`] on the measurements of the steady motion the machine would
//! have if it delivered the demand exactly (wheel acceleration `a* = (T_d*(0) - T_v)/J_v`, or
//! standing still when it starts at standstill), so that its estimates have converged; at
//! `t = 0` the actuators start at rest at its command. The controller sees only those
//! measurements, never the plant's state.

use crate::cycle::{CycleTracker, Inputs};
use crate::faults::{ActuatorFaults, SensorFaults};
use crate::integrator::IntegrationError;
use crate::metrics::{Metrics, RunSummary};
use crate::recorder::Recorder;
use crate::scenario::{ControllerKind, Scenario};
use crate::session::Session;
use crate::shift::ShiftTracker;
use powershift_control::auto::AutoConfig;
use powershift_control::hold::HoldConfig;
use powershift_control::manager::ManagerConfig;
use powershift_control::openloop::OpenLoopConfig;
use powershift_control::paper::PaperConfig;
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
// One is built per run and stepped in place: the size difference between variants costs
// nothing, and boxing would put a pointer chase in the sample loop.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum AnyController {
    /// The paper's controller.
    Paper(powershift_control::paper::PaperController),
    /// The open-loop baseline.
    OpenLoop(powershift_control::openloop::OpenLoop),
    /// Hold the engaged gear.
    Hold(powershift_control::hold::HoldGear),
    /// Automatic shifting.
    Auto(powershift_control::auto::AutoShift),
}

impl Controller for AnyController {
    fn step(&mut self, m: &Measurement, d: &Demand) -> (Command, Telemetry) {
        match self {
            AnyController::Paper(c) => c.step(m, d),
            AnyController::OpenLoop(c) => c.step(m, d),
            AnyController::Hold(c) => c.step(m, d),
            AnyController::Auto(c) => c.step(m, d),
        }
    }
}

/// The controller's model of the machine: the scenario's machine with the clutch friction
/// gains at their nominal 1, since those gains describe a friction error the controller does
/// not know.
pub fn controller_model(sc: &Scenario) -> powershift_plant::MachineParams {
    powershift_plant::MachineParams {
        clutch1_gain: 1.0,
        clutch2_gain: 1.0,
        ..sc.machine
    }
}

/// Builds the controller a scenario names, with [`controller_model`] as its model.
pub fn build_controller(sc: &Scenario) -> Result<AnyController, SimError> {
    let c = &sc.controller;
    let model = controller_model(sc);
    let err = |e: &dyn std::fmt::Display| SimError::Controller(e.to_string());
    match c.kind {
        ControllerKind::Paper => PaperConfig {
            gamma_21: c.gamma_21,
            gamma_22: c.gamma_22,
            ..PaperConfig::new(model, sc.start_gear, c.period_s)
        }
        .build()
        .map(AnyController::Paper)
        .map_err(|e| err(&e)),
        ControllerKind::OpenLoop => OpenLoopConfig {
            overlap_s: c.overlap_s,
            overpressure: c.overpressure,
            ..OpenLoopConfig::new(model, sc.start_gear, c.period_s)
        }
        .build()
        .map(AnyController::OpenLoop)
        .map_err(|e| err(&e)),
        ControllerKind::Hold => HoldConfig {
            model,
            gear: sc.start_gear,
            inertia_compensation: sc.controller.inertia_compensation,
        }
        .build()
        .map(AnyController::Hold)
        .map_err(|e| SimError::Controller(e.to_string())),
        ControllerKind::Auto => AutoConfig {
            paper: PaperConfig {
                gamma_21: c.gamma_21,
                gamma_22: c.gamma_22,
                ..PaperConfig::new(model, sc.start_gear, c.period_s)
            },
            manager: ManagerConfig {
                model,
                ..sc.manager.config
            },
            ramp_s: sc.manager.ramp_s,
        }
        .build()
        .map(AnyController::Auto)
        .map_err(|e| err(&e)),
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
    simulate_sensed(sc, ctrl, &mut measure, recorder)
}

/// Runs `sc` with any controller, which reads the machine through `sense(t, state)` from
/// `t = 0` on (the pre-roll's steady motion is fed exactly). Monte Carlo studies pass noisy,
/// quantized sensors ([`crate::robust::Encoder`]); [`simulate_with`] passes the true speeds.
pub fn simulate_sensed(
    sc: &Scenario,
    ctrl: &mut dyn Controller,
    sense: &mut dyn FnMut(f64, &State) -> Measurement,
    recorder: &mut dyn Recorder,
) -> Result<RunSummary, SimError> {
    let n = sample_count(sc);
    let mut inputs = Inputs::new(sc)?;
    let mut sensor_faults = SensorFaults::new(&sc.faults);
    let mut sense = |t: f64, x: &State| sensor_faults.apply(t, sense(t, x));
    let (mut session, mut row) = Session::start(sc, ctrl, &inputs.first(sc), &mut sense)?;
    let faults = ActuatorFaults::new(&sc.faults, session.plant());
    session.set_actuator_faults(faults);
    row.target_speed_m_s = inputs.target_m_s;
    row.fault_injected = crate::faults::active_name(&sc.faults, 0.0);
    let mut metrics = Metrics::new(session.plant(), session.state());
    let mut tracker = sc
        .shift
        .map(|req| ShiftTracker::new(req, sc.start_gear.number()));
    let mut cycle = (sc.driver.is_some() || sc.controller.kind == ControllerKind::Auto)
        .then(|| CycleTracker::new(sc.start_gear.number()));
    for k in 0..=n {
        if k > 0 {
            let t = k as f64 * sc.controller.period_s;
            session.integrate()?;
            // The road of the coming period, at where the machine is now (the row of this
            // sample then shows the resistance of that road).
            if let Some(road) = inputs.road(t, session.distance_m()) {
                session.set_road(road);
            }
            // The sensors are read once per sample; the driver and the controller see the
            // same reading.
            let m = sense(t, session.state());
            let tracked = session.telemetry().demand_tracked_nm;
            let d = inputs.demand(sc, &m, tracked, session.distance_m());
            row = session.control(&d, &mut |_, _| m)?;
            row.target_speed_m_s = inputs.target_m_s;
            row.fault_injected = crate::faults::active_name(&sc.faults, t);
        }
        metrics.observe(&row);
        if let Some(tr) = tracker.as_mut() {
            tr.observe(&row, &session.events().events);
        }
        if let Some(c) = cycle.as_mut() {
            c.observe(&row);
        }
        recorder.record(&row)?;
    }
    let stats = *session.stats();
    let events = session.events().events.clone();
    let mut summary = metrics.finish(session.plant(), session.state(), &stats, n, events);
    let reasons: Vec<String> = summary
        .reasons
        .iter()
        .map(|r| r.reason.to_string())
        .collect();
    summary.shift = tracker.and_then(|tr| tr.finish(&reasons));
    summary.cycle = cycle.map(|c| c.finish(&summary.energy));
    Ok(summary)
}

/// Length of the pre-roll that lets the controller's estimates converge before `t = 0` \[s\].
pub const SETTLE_S: f64 = 0.2;

/// Steps `ctrl` on the measurements of steady motion at the start conditions, for
/// [`SETTLE_S`] up to (not including) `t = 0`, and returns its last command.
///
/// The speeds fed are those the machine's sensors would have read had it been delivering the
/// demand exactly: the wheel acceleration `a* = (T_d*(0) - T_v)/J_v`. This is the initial
/// condition of the experiment (a machine that has been driving steadily), computed by the
/// simulator; the controller receives only speeds, as always.
pub(crate) fn settle(
    sc: &Scenario,
    plant: &Plant,
    x: &State,
    ctrl: &mut dyn Controller,
) -> Option<Command> {
    let period = sc.controller.period_s;
    let n = (SETTLE_S / period).round() as usize;
    let omega_v0 = x[IDX_OMEGA_V];
    let accel = steady_wheel_accel(plant, omega_v0, sc.demand.value(0.0));
    let ratio = plant.driveline().ratio[sc.start_gear.index()];
    let d = Demand {
        drive_torque_nm: sc.demand.value(0.0),
        target_gear: None,
    };
    let mut last = None;
    for j in 0..n {
        let t = -((n - j) as f64) * period;
        let omega_v = omega_v0 + accel * t;
        let (cmd, _) = ctrl.step(
            &Measurement {
                t_s: t,
                omega_m_rad_s: ratio * omega_v,
                omega_v_rad_s: omega_v,
            },
            &d,
        );
        last = Some(cmd);
    }
    last
}

/// The wheel acceleration of the steady motion that delivers `demand_nm` at wheel speed
/// `omega_v0` (zero at standstill): `a* = (T_d* - T_v)/J_v`, the pre-roll's motion.
pub fn steady_wheel_accel(plant: &Plant, omega_v0: f64, demand_nm: f64) -> f64 {
    if omega_v0 == 0.0 {
        return 0.0;
    }
    (demand_nm - plant.resistance().steady_nm(omega_v0)) / plant.driveline().j_v
}

/// What the machine's sensors read: time, motor speed, output speed.
pub fn measure(t_s: f64, x: &State) -> Measurement {
    Measurement {
        t_s,
        omega_m_rad_s: x[IDX_OMEGA_M],
        omega_v_rad_s: x[IDX_OMEGA_V],
    }
}
