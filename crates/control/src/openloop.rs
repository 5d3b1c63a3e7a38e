//! The baseline: a conventional open-loop overlapping power shift.
//!
//! As in conventional power-shift transmissions, the shift is a fixed schedule with no slip
//! control:
//! * `overlap`: at the request the off-going capacity drops to the tracking value
//!   `T_d*/(eta R_off)` and ramps linearly to zero over `overlap_s`, while the oncoming
//!   capacity ramps linearly from zero to `overpressure · T_d*/(eta R_on)`;
//! * `sync`: the off-going clutch is open, the oncoming one held at its overpressure capacity,
//!   which synchronises the motor to the new gear;
//! * `lockup-clamp`: once lock-up is seen in the speeds, the oncoming clutch is clamped.
//!
//! The motor follows the demand for the engaged gear throughout: the off-going gear until
//! lock-up, then the new one (the same drive law as [`crate::hold`]). Its two settings were
//! tuned over a grid on the shipped shift scenarios (see the docs); the best values are the
//! defaults.

use crate::detect::lock_seen;
use crate::estimate::RateEstimator;
use crate::limits::MotorLimits;
use crate::{
    Command, ConfigError, Controller, Demand, Gear, Measurement, Phase, Reason, Telemetry,
};
use powershift_plant::{MachineParams, Range};

/// Default overlap time \[s\] (tuned).
pub const DEFAULT_OVERLAP_S: f64 = 0.4;
/// Default overpressure factor \[-\] (tuned).
pub const DEFAULT_OVERPRESSURE: f64 = 1.0;
/// Time spent in `lockup-clamp` before `drive` \[s\].
pub const CLAMP_S: f64 = 0.1;
/// Allowed overlap time \[s\].
pub const OVERLAP_RANGE: Range = Range::closed(0.01, 5.0);
/// Allowed overpressure factor \[-\].
pub const OVERPRESSURE_RANGE: Range = Range::closed(1.0, 5.0);

/// Settings of [`OpenLoop`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OpenLoopConfig {
    /// The controller's model of the machine.
    pub model: MachineParams,
    /// The gear engaged at start.
    pub gear: Gear,
    /// Sample period \[s\].
    pub period_s: f64,
    /// Overlap time of the capacity ramps \[s\].
    pub overlap_s: f64,
    /// Oncoming capacity over its tracking value \[-\].
    pub overpressure: f64,
}

impl OpenLoopConfig {
    /// Default settings for `model` starting in `gear`.
    pub fn new(model: MachineParams, gear: Gear, period_s: f64) -> Self {
        Self {
            model,
            gear,
            period_s,
            overlap_s: DEFAULT_OVERLAP_S,
            overpressure: DEFAULT_OVERPRESSURE,
        }
    }

    /// Checks every setting against its range, and the model.
    pub fn validate(&self) -> Result<(), ConfigError> {
        crate::check_config(
            &self.model,
            &[
                ("overlap_s", self.overlap_s, OVERLAP_RANGE),
                ("overpressure", self.overpressure, OVERPRESSURE_RANGE),
                ("period_s", self.period_s, crate::paper::PERIOD_RANGE),
            ],
        )
    }

    /// Validates the settings into a runnable controller.
    pub fn build(&self) -> Result<OpenLoop, ConfigError> {
        self.validate()?;
        let p = &self.model;
        Ok(OpenLoop {
            ratio: [p.total_ratio(Gear::First), p.total_ratio(Gear::Second)],
            eta: p.eta,
            j_m: p.j_m_kg_m2,
            clamp_nm: p.clutch_capacity_max_nm,
            limits: MotorLimits::of(p),
            period_s: self.period_s,
            overlap_s: self.overlap_s,
            overpressure: self.overpressure,
            accel: RateEstimator::new(crate::paper::constants::ACCEL_FILTER_TAU_S),
            state: State::Drive,
            gear: self.gear,
            t0_s: 0.0,
            last_slip_rad_s: 0.0,
            last: Command::default(),
        })
    }
}

/// Runtime form of the open-loop baseline.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OpenLoop {
    ratio: [f64; 2],
    eta: f64,
    j_m: f64,
    clamp_nm: f64,
    limits: MotorLimits,
    period_s: f64,
    overlap_s: f64,
    overpressure: f64,
    accel: RateEstimator,
    state: State,
    gear: Gear,
    /// Start of the overlap, then of the clamp \[s\].
    t0_s: f64,
    last_slip_rad_s: f64,
    last: Command,
}

impl Controller for OpenLoop {
    fn step(&mut self, m: &Measurement, d: &Demand) -> (Command, Telemetry) {
        let mut tel = Telemetry {
            phase: self.state.phase(),
            gear: self.gear,
            reason: Reason::None,
            accel_v_est_rad_s2: self.accel.rate(),
            slip_rate_est_rad_s2: 0.0,
            demand_tracked_nm: d.drive_torque_nm,
            shift: crate::ShiftInfo::NONE,
            estimate: None,
        };
        if !m.is_finite() {
            return crate::guard::hold(self.last, tel, Reason::MeasurementNotFinite);
        }
        let a_v = self.accel.update(m.t_s, m.omega_v_rad_s);
        tel.accel_v_est_rad_s2 = a_v;
        if !d.is_finite() {
            return crate::guard::hold(self.last, tel, Reason::DemandNotFinite);
        }
        let on = self.gear.other();
        let s_on = m.omega_m_rad_s - self.ratio[on.index()] * m.omega_v_rad_s;
        if let Some(to) = self.next(m, d, s_on, &mut tel) {
            self.enter(to, m.t_s);
        }
        self.last_slip_rad_s = s_on;
        let gear = self.gear;
        let r = self.ratio[gear.index()];
        let t_max = self.limits.torque_max_at(m.omega_m_rad_s);
        let motor = (d.drive_torque_nm / (self.eta * r) + self.j_m * r * a_v).clamp(-t_max, t_max);
        let mut caps = [0.0; 2];
        match self.state {
            State::Overlap | State::Sync => {
                let x = ((m.t_s + self.period_s - self.t0_s) / self.overlap_s).clamp(0.0, 1.0);
                let demand = d.drive_torque_nm.max(0.0);
                caps[gear.index()] = (1.0 - x) * demand / (self.eta * r);
                caps[on.index()] =
                    x * self.overpressure * demand / (self.eta * self.ratio[on.index()]);
            }
            _ => caps[gear.index()] = self.clamp_nm,
        }
        let cmd = Command {
            motor_torque_nm: motor,
            capacity_nm: [
                caps[0].clamp(0.0, self.clamp_nm),
                caps[1].clamp(0.0, self.clamp_nm),
            ],
            brake_nm: 0.0,
        };
        self.last = cmd;
        tel.phase = self.state.phase();
        tel.gear = self.gear;
        (cmd, tel)
    }
}

impl OpenLoop {
    /// Every transition of the schedule, decided on this sample.
    fn next(&self, m: &Measurement, d: &Demand, s_on: f64, tel: &mut Telemetry) -> Option<State> {
        let on = self.gear.other();
        match self.state {
            State::Drive if d.target_gear.is_some_and(|g| g != self.gear) => {
                if on == Gear::First
                    && self.ratio[0] * m.omega_v_rad_s > self.limits.speed_max_rad_s
                {
                    tel.reason = Reason::DownshiftWouldOverspeed;
                    None
                } else {
                    Some(State::Overlap)
                }
            }
            // Lock-up seen at 1 rad/s^2 of slip rate or less.
            State::Overlap | State::Sync
                if lock_seen(s_on, self.last_slip_rad_s, self.period_s) && m.t_s > self.t0_s =>
            {
                Some(State::Clamp)
            }
            State::Overlap if m.t_s - self.t0_s >= self.overlap_s => Some(State::Sync),
            State::Clamp if m.t_s - self.t0_s >= CLAMP_S => Some(State::Drive),
            _ => None,
        }
    }

    /// The one place the state changes, with its entry actions.
    fn enter(&mut self, to: State, t_s: f64) {
        match to {
            State::Overlap => self.t0_s = t_s,
            State::Clamp => {
                // The oncoming gear carries the drive from lock-up on.
                self.gear = self.gear.other();
                self.t0_s = t_s;
            }
            State::Drive | State::Sync => {}
        }
        self.state = to;
    }
}

/// Where the schedule is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum State {
    Drive,
    Overlap,
    Sync,
    Clamp,
}

impl State {
    const fn phase(self) -> Phase {
        match self {
            State::Drive => Phase::Drive,
            State::Overlap => Phase::Overlap,
            State::Sync => Phase::Sync,
            State::Clamp => Phase::Clamp,
        }
    }
}
