//! The simulator loop: plant and controller exchanging signals at a fixed period.
//!
//! At each sample `t_k = k · period` the controller reads the measured speeds and the demand,
//! its command is applied to the actuators and held until `t_{k+1}` (zero-order hold), and
//! the plant is integrated across the sample by [`crate::integrator::advance`]. The controller
//! sees only [`Measurement`]: time, motor speed and output speed. Times are computed as
//! `k · period`, never accumulated, so a run is bit-for-bit repeatable.
//!
//! The run starts in equilibrium, after the controller's pre-roll ([`crate::preroll`]). Each
//! sample's row goes to the recorder and to the figures: the whole run's ([`Metrics`]), the
//! requested shift's ([`ShiftTracker`]) and the work cycle's ([`CycleTracker`]), which close
//! into the [`RunSummary`].

pub use crate::controller::{AnyController, build_controller, controller_model};
pub use crate::error::SimError;
pub use crate::preroll::{SETTLE_S, steady_wheel_accel};

use crate::cycle::CycleTracker;
use crate::faults::{ActuatorFaults, SensorFaults, active_kind};
use crate::inputs::Inputs;
use crate::invariants::fault::{DriveTorqueRecorder, FaultFreeComparison};
use crate::metrics::Metrics;
use crate::recorder::Recorder;
use crate::ride::{RideSample, driveline_metrics};
use crate::scenario::{ControllerKind, Scenario};
use crate::sensors::Readings;
use crate::session::Session;
use crate::shift::ShiftTracker;
use crate::summary::RunSummary;
use powershift_control::{Controller, Measurement};
use powershift_plant::State;
use powershift_plant::model::{IDX_OMEGA_G, IDX_OMEGA_M};

/// Number of controller samples after `t = 0` (the run length rounded to whole periods).
pub fn sample_count(sc: &Scenario) -> usize {
    ((sc.duration_s / sc.controller.period_s).round() as usize).max(1)
}

/// Runs `sc` with its own controller, writing one row per sample to `recorder`. A scenario with
/// faults is run a second time without them first, and its drive torque compared with that
/// fault-free twin's ([`FaultResponse::drive_torque_moved`](crate::invariants::fault::FaultResponse)).
pub fn simulate(sc: &Scenario, recorder: &mut dyn Recorder) -> Result<RunSummary, SimError> {
    let mut ctrl = build_controller(sc)?;
    if sc.faults.is_empty() {
        return simulate_with(sc, &mut ctrl, recorder);
    }
    // A twin that fails compares nothing; the run itself still says what it can.
    let Ok(free) = fault_free_drive_torque(sc) else {
        return simulate_with(sc, &mut ctrl, recorder);
    };
    let mut compare = FaultFreeComparison::new(free, recorder);
    let mut summary = simulate_with(sc, &mut ctrl, &mut compare)?;
    if let Some(f) = summary.fault_response.as_mut() {
        f.drive_torque_moved = Some(compare.episodes());
    }
    Ok(summary)
}

/// The drive torque at each sample of `sc` run without its faults \[N·m\].
pub fn fault_free_drive_torque(sc: &Scenario) -> Result<Vec<f64>, SimError> {
    let mut free = sc.clone();
    free.faults.clear();
    let mut rec = DriveTorqueRecorder::default();
    let mut ctrl = build_controller(&free)?;
    simulate_with(&free, &mut ctrl, &mut rec)?;
    Ok(rec.drive_torque_nm)
}

/// Runs `sc` with any controller (tests use scripted ones), which reads the machine through
/// the scenario's pickups ([`crate::sensors`]).
pub fn simulate_with(
    sc: &Scenario,
    ctrl: &mut dyn Controller,
    recorder: &mut dyn Recorder,
) -> Result<RunSummary, SimError> {
    let mut readings = Readings::new(&sc.sensors, &sc.machine);
    let mut sense = |t: f64, x: &State| readings.read(t, x);
    simulate_sensed(sc, ctrl, &mut sense, recorder)
}

/// Runs `sc` with any controller, which reads the machine through `sense(t, state)` from
/// `t = 0` on (the pre-roll's steady motion is fed exactly); [`simulate_with`] passes the
/// scenario's pickups.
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
    row.fault_injected = active_kind(&sc.faults, 0.0);
    let mut metrics = Metrics::new(session.plant(), session.state(), &sc.faults);
    let mut tracker = sc.shift.map(|req| {
        ShiftTracker::new(req, sc.start_gear.number())
            .with_model(crate::scenario::controller_model(&sc.machine))
    });
    let mut cycle = (sc.driver.is_some() || sc.controller.kind == ControllerKind::Auto)
        .then(|| CycleTracker::new(sc.start_gear.number()));
    // The compliant driveline's ride figures of the shift.
    let mut estimation = crate::estimation::EstimatorTracker::new();
    let mut ride: Option<Vec<RideSample>> =
        (sc.machine.is_compliant() && sc.shift.is_some()).then(Vec::new);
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
            row.fault_injected = active_kind(&sc.faults, t);
        }
        metrics.observe(&row);
        if let Some(tr) = tracker.as_mut() {
            tr.observe(&row, &session.events().events);
        }
        if let Some(c) = cycle.as_mut() {
            c.observe(&row);
        }
        estimation.observe(&row);
        if let (Some(r), Some(shaft)) = (ride.as_mut(), row.shaft) {
            r.push(RideSample {
                t_s: row.t_s,
                accel_m_s2: row.vehicle_accel_m_s2,
                shaft_torque_nm: shaft.torque_nm,
                demand_nm: row.demand_tracked_nm,
            });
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
    if let (Some(s), Some(samples), Some(req)) = (summary.shift.as_mut(), ride, sc.shift) {
        let mode = powershift_plant::TorsionalMode::of(&sc.machine, req.to_gear);
        s.driveline = Some(driveline_metrics(
            &samples,
            sc.controller.period_s,
            s.shift_start_s,
            s.lockup_s,
            s.window_end_s,
            mode,
        ));
    }
    summary.cycle = cycle.map(|c| c.finish(&summary.energy));
    summary.estimator = estimation.finish();
    Ok(summary)
}

/// What the machine's sensors read: time, motor speed, output speed. The output speed is the
/// transmission's (over `i_final`, at the wheels): the gear side of a compliant shaft, which
/// the plant keeps equal to the wheel speed in the rigid driveline.
pub fn measure(t_s: f64, x: &State) -> Measurement {
    Measurement {
        t_s,
        omega_m_rad_s: x[IDX_OMEGA_M],
        omega_v_rad_s: x[IDX_OMEGA_G],
    }
}
