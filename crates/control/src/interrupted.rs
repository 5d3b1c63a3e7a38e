//! The interrupted shift: traction given up for a shift with almost no clutch friction.
//!
//! Xiang et al., section "Shift management": outside the uphill, low-speed case "we recommend
//! to engage the upcoming gear after the ongoing gear was totally disengaged". The sequence:
//!
//! 1. `int-ramp-down`: the drive torque tracked in the off-going gear falls linearly from the
//!    demand to zero over `ramp_s` (clutch still clamped; the paper's controller in drive
//!    does the tracking);
//! 2. `int-open`: the off-going clutch's capacity is commanded to zero and the motor to
//!    `J_m R â_v`, the torque that leaves the still-stuck clutch carrying nothing; the phase
//!    ends when the modelled capacity is below [`OPEN_NM`];
//! 3. `int-sync`: no clutch carries torque, so the oncoming slip `s = w_m - R_on w_v` obeys
//!    `s'' + s'/theta_m = u` with `T_m' = J_m R_on â_v + theta_m J_m u` (notes, section 3, with
//!    `T_c = 0`). With `σ = sign(s_0) s` the motor runs at its bound toward `σ = 0` until
//!    `σ + 2 theta_m σ' <= Ω0`, then follows the critically damped law
//!    `u_σ = -(σ - Ω0)/(4 theta_m²)` with `Ω0 = Ω_e + 2 theta_m Γ_s`, which passes `σ = Ω_e` at
//!    the rate `Γ_s` ([`ENGAGE_SLIP_RAD_S`], [`SYNC_RATE_RAD_S2`]);
//! 4. `int-engage`: below `Ω_e` the oncoming clutch is brought to [`ENGAGE_FRACTION`] of its
//!    clamp capacity, and the motor holds the slip rate at `Γ_e` ([`ENGAGE_RATE_RAD_S2`]; the
//!    paper's forced phase, `u_σ = Γ_e / theta_m`), with the clutch's torque `T_c = c sign(s)`
//!    and its rate paid for (`T_m' = T_c + J_m R â_v + theta_m (J_m u + T_c')`), which drives
//!    the slip through zero at `Γ_e`; the clutch locks with the motor carrying
//!    almost nothing, so the lock-up step is eq. TorqueDrop at `Γ_e`, not the demand;
//! 5. `int-ramp-up`: lock-up seen in the speeds, the oncoming gear's clutch is clamped and the
//!    tracked drive torque goes linearly over `ramp_s` from what the engaging clutch delivered
//!    just before lock-up (`c K sign(s)`, [`crate::limits::wheel_gain`]) to the demand.
//!
//! A watchdog ([`ENGAGE_WATCHDOG_S`]) clamps the oncoming clutch if the slip has not crossed
//! zero in time.

use crate::actuators::ActuatorModel;
use crate::detect::lock_seen;
use crate::estimate::RateEstimator;
use crate::limits::MotorLimits;
use crate::{Command, Gear, Measurement, Phase};
use powershift_plant::MachineParams;

/// Capacity below which the off-going clutch counts as open \[N·m\], at most: see
/// [`OPEN_DRIVE_FRACTION`].
pub const OPEN_NM: f64 = 5.0;
/// ...and below which what is left of it, slipping against the synchronisation, brakes the
/// wheels by no more than this fraction of the demand (`c R / eta`): a small demand waits for
/// a cleaner release \[-\].
pub const OPEN_DRIVE_FRACTION: f64 = 0.05;
/// The open threshold never falls below this \[N·m\].
pub const OPEN_FLOOR_NM: f64 = 0.2;
/// Slip at which the oncoming clutch starts to engage, `Ω_e` \[rad/s\].
pub const ENGAGE_SLIP_RAD_S: f64 = 10.0;
/// Slip rate at which the synchronisation reaches `Ω_e`, `|Γ_s|` \[rad/s²\].
pub const SYNC_RATE_RAD_S2: f64 = 60.0;
/// Slip rate held through zero slip while the oncoming clutch engages, `|Γ_e|` \[rad/s²\]:
/// the lock-up step is eq. TorqueDrop at this rate.
pub const ENGAGE_RATE_RAD_S2: f64 = 20.0;
/// While the engaging clutch's torque opposes the demand, its capacity brakes the wheels by no
/// more than this fraction of the demand \[-\].
pub const OPPOSING_ENGAGE_FRACTION: f64 = 0.1;
/// Oncoming capacity during engagement, as a fraction of the clamp capacity \[-\].
pub const ENGAGE_FRACTION: f64 = 0.05;
/// Fraction of the motor's torque bound the synchronisation uses \[-\].
pub const SYNC_TORQUE_FRACTION: f64 = 0.9;
/// Longest engagement before the oncoming clutch is clamped regardless \[s\].
pub const ENGAGE_WATCHDOG_S: f64 = 1.0;
/// Longest clutch opening or synchronisation before the shift is given up \[s\].
pub const PHASE_WATCHDOG_S: f64 = 1.5;
/// Default torque ramp time \[s\].
pub const DEFAULT_RAMP_S: f64 = 0.2;
/// Time constant of the slip-rate estimate \[s\].
pub const SLIP_RATE_FILTER_S: f64 = 0.01;

/// What the interrupted shift asks for at one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Step {
    /// Drive in `gear` tracking `tracked_nm` (the ramps): the caller's drive controller does it.
    Drive {
        /// The gear whose clutch is clamped.
        gear: Gear,
        /// The drive torque to track \[N·m\].
        tracked_nm: f64,
    },
    /// This command, from the shift itself (open, sync, engage).
    Own(Command),
    /// The shift is over: drive on in the oncoming gear.
    Done,
    /// The clutch opening or the synchronisation took longer than [`PHASE_WATCHDOG_S`]: an
    /// actuator or a sensor does not do what the model says.
    Failed,
}

/// Where an interrupted shift is, with the data of each phase.
#[derive(Debug, Clone, Copy, PartialEq)]
enum State {
    /// No shift.
    Idle,
    /// `int-ramp-down`.
    RampDown,
    /// `int-open`.
    Open,
    /// `int-sync`.
    Sync(Sync),
    /// `int-engage`.
    Engage {
        /// The synchronisation's law, still in force.
        sync: Sync,
        /// Estimated wheel acceleration when the engagement started \[rad/s²\].
        accel_at_engage: f64,
    },
    /// `int-ramp-up`.
    RampUp {
        /// Drive torque at the start of the ramp up \[N·m\].
        from_nm: f64,
    },
}

/// The synchronisation's law: toward `σ = 0`, fast, then critically damped.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Sync {
    /// Sign of the oncoming slip at the start of the synchronisation.
    sign: f64,
    /// Still in the fast part (the motor at its bound).
    fast: bool,
}

impl State {
    const fn phase(&self) -> Phase {
        match self {
            State::Idle => Phase::Drive,
            State::RampDown => Phase::InterruptRampDown,
            State::Open => Phase::InterruptOpen,
            State::Sync(_) => Phase::InterruptSync,
            State::Engage { .. } => Phase::InterruptEngage,
            State::RampUp { .. } => Phase::InterruptRampUp,
        }
    }
}

/// An interrupted shift in progress (or none).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interrupted {
    ratio: [f64; 2],
    j_m: f64,
    theta_m: f64,
    clamp_nm: f64,
    limits: MotorLimits,
    period_s: f64,
    ramp_s: f64,
    eta: f64,
    j_v: f64,
    state: State,
    from: Gear,
    t_phase_s: f64,
    slip_rate: RateEstimator,
    last_slip_rad_s: f64,
    /// The gear has been handed over (the oncoming clutch locked).
    engaged: bool,
}

impl Interrupted {
    /// An idle sequencer for machine `p` at `period_s`, with torque ramps of `ramp_s`.
    pub fn new(p: &MachineParams, period_s: f64, ramp_s: f64) -> Self {
        Self {
            ratio: [p.total_ratio(Gear::First), p.total_ratio(Gear::Second)],
            j_m: p.j_m_kg_m2,
            theta_m: p.theta_m_s,
            clamp_nm: p.clutch_capacity_max_nm,
            limits: MotorLimits::of(p),
            period_s,
            ramp_s,
            eta: p.eta,
            j_v: p.j_v_kg_m2(),
            state: State::Idle,
            from: Gear::First,
            t_phase_s: 0.0,
            slip_rate: RateEstimator::new(SLIP_RATE_FILTER_S),
            last_slip_rad_s: 0.0,
            engaged: false,
        }
    }

    /// Whether a shift is in progress.
    pub fn active(&self) -> bool {
        self.state != State::Idle
    }

    /// Present phase ([`Phase::Drive`] when idle).
    pub fn phase(&self) -> Phase {
        self.state.phase()
    }

    /// The gear whose clutch carries the drive: the off-going one until lock-up.
    pub fn gear(&self) -> Gear {
        if self.engaged {
            self.from.other()
        } else {
            self.from
        }
    }

    /// Starts a shift out of `from` at `t_s`.
    pub fn start(&mut self, t_s: f64, from: Gear) {
        self.from = from;
        self.engaged = false;
        self.slip_rate = RateEstimator::new(SLIP_RATE_FILTER_S);
        self.enter(State::RampDown, t_s);
    }

    /// The one place the state changes.
    fn enter(&mut self, to: State, t_s: f64) {
        if matches!(to, State::RampUp { .. }) {
            self.engaged = true;
        }
        self.state = to;
        self.t_phase_s = t_s;
    }

    /// The capacity below which the off-going clutch counts as open under demand `demand_nm`
    /// \[N·m\] ([`OPEN_NM`], [`OPEN_DRIVE_FRACTION`], [`OPEN_FLOOR_NM`]).
    pub fn open_nm(&self, demand_nm: f64) -> f64 {
        let r = self.ratio[self.from.index()];
        let by_demand = OPEN_DRIVE_FRACTION * libm::fabs(demand_nm) * self.eta / r;
        if by_demand.is_finite() {
            OPEN_NM.min(by_demand).max(OPEN_FLOOR_NM)
        } else {
            OPEN_NM
        }
    }

    /// One sample: measurement `m`, demand `demand_nm`, the actuators as modelled, the
    /// estimated wheel acceleration.
    pub fn step(
        &mut self,
        m: &Measurement,
        demand_nm: f64,
        act: &ActuatorModel,
        accel_v_rad_s2: f64,
    ) -> Step {
        let on = self.from.other();
        let r_on = self.ratio[on.index()];
        let s_on = m.omega_m_rad_s - r_on * m.omega_v_rad_s;
        let rate = self.slip_rate.update(m.t_s, s_on);
        if let Some(end) = self.transition(m, s_on, rate, demand_nm, act, accel_v_rad_s2) {
            return end;
        }
        self.last_slip_rad_s = s_on;
        let elapsed = m.t_s - self.t_phase_s;
        match self.state {
            State::Idle => Step::Done,
            State::RampDown => Step::Drive {
                gear: self.from,
                tracked_nm: demand_nm * (1.0 - (elapsed + self.period_s) / self.ramp_s).max(0.0),
            },
            State::Open => Step::Own(Command {
                motor_torque_nm: self
                    .governed(m, self.j_m * self.ratio[self.from.index()] * accel_v_rad_s2),
                capacity_nm: [0.0; 2],
                brake_nm: 0.0,
            }),
            State::Sync(sync) => {
                Step::Own(self.sync_command(m, s_on, sync, None, demand_nm, act, accel_v_rad_s2))
            }
            State::Engage {
                sync,
                accel_at_engage,
            } => Step::Own(self.sync_command(
                m,
                s_on,
                sync,
                Some(accel_at_engage),
                demand_nm,
                act,
                accel_v_rad_s2,
            )),
            State::RampUp { from_nm } => {
                let x = ((elapsed + self.period_s) / self.ramp_s).min(1.0);
                Step::Drive {
                    gear: on,
                    tracked_nm: from_nm + (demand_nm - from_nm) * x,
                }
            }
        }
    }

    /// Every transition of the shift at this sample; `Some` ends the shift ([`Step::Done`],
    /// [`Step::Failed`]).
    fn transition(
        &mut self,
        m: &Measurement,
        s_on: f64,
        rate: f64,
        demand_nm: f64,
        act: &ActuatorModel,
        accel_v_rad_s2: f64,
    ) -> Option<Step> {
        let on = self.from.other();
        let r_on = self.ratio[on.index()];
        let elapsed = m.t_s - self.t_phase_s;
        if matches!(self.state, State::Open | State::Sync(_)) && elapsed > PHASE_WATCHDOG_S {
            self.enter(State::Idle, m.t_s);
            return Some(Step::Failed);
        }
        match self.state {
            State::RampDown if elapsed + self.period_s >= self.ramp_s => {
                self.enter(State::Open, m.t_s)
            }
            State::Open if act.capacity_nm(self.from.index(), m.t_s) <= self.open_nm(demand_nm) => {
                let sign = if s_on >= 0.0 { 1.0 } else { -1.0 };
                self.enter(State::Sync(Sync { sign, fast: true }), m.t_s);
            }
            State::Sync(sync) if sync.sign * s_on <= ENGAGE_SLIP_RAD_S => self.enter(
                State::Engage {
                    sync,
                    accel_at_engage: accel_v_rad_s2,
                },
                m.t_s,
            ),
            State::Engage { .. }
                if lock_seen(
                    s_on,
                    self.last_slip_rad_s,
                    self.period_s * ENGAGE_RATE_RAD_S2,
                ) || elapsed >= ENGAGE_WATCHDOG_S =>
            {
                // The ramp up starts from the drive torque the engaging clutch delivered just
                // before it locked, `c K sign(s)`, so that it adds no step of its own.
                let c = act.capacity_nm(on.index(), m.t_s);
                let t_c = if self.last_slip_rad_s >= 0.0 { c } else { -c };
                let from_nm = t_c * crate::limits::wheel_gain(self.eta, r_on, t_c, m.omega_v_rad_s);
                self.enter(State::RampUp { from_nm }, m.t_s);
            }
            State::RampUp { .. } if elapsed >= self.ramp_s => {
                self.enter(State::Idle, m.t_s);
                self.last_slip_rad_s = s_on;
                return Some(Step::Done);
            }
            _ => {}
        }
        // The synchronisation's law turns from fast to critically damped at the trigger
        // `σ + 2 theta_m σ' <= Ω0`.
        let omega0 = ENGAGE_SLIP_RAD_S - 2.0 * self.theta_m * SYNC_RATE_RAD_S2;
        if let State::Sync(sync) | State::Engage { sync, .. } = &mut self.state {
            let sigma = sync.sign * s_on;
            if sync.fast && sigma + 2.0 * self.theta_m * (sync.sign * rate) <= omega0 {
                sync.fast = false;
            }
        }
        None
    }

    /// The motor command of the synchronisation and, with the acceleration at its start, of
    /// the engagement (module doc, steps 3 and 4).
    #[allow(clippy::too_many_arguments)]
    fn sync_command(
        &self,
        m: &Measurement,
        s_on: f64,
        sync: Sync,
        engage: Option<f64>,
        demand_nm: f64,
        act: &ActuatorModel,
        accel_v_rad_s2: f64,
    ) -> Command {
        let on = self.from.other();
        let r_on = self.ratio[on.index()];
        let omega0 = ENGAGE_SLIP_RAD_S - 2.0 * self.theta_m * SYNC_RATE_RAD_S2;
        let sigma = sync.sign * s_on;
        let mut caps = [0.0; 2];
        if engage.is_some() {
            // The engaging clutch transmits its capacity in the direction of the slip.
            // Where that opposes the demand (a downshift engaged from below, braking,
            // while the driver asks for traction again), it gets no more than brakes
            // the wheels by a tenth of the demand: the motor moves the slip through
            // zero all the same, and the ramp-up clamps the clutch there.
            let full = ENGAGE_FRACTION * self.clamp_nm;
            caps[on.index()] = if s_on * demand_nm < 0.0 {
                full.min(OPPOSING_ENGAGE_FRACTION * libm::fabs(demand_nm) * self.eta / r_on)
            } else {
                full
            };
        }
        // The engaging clutch transmits its capacity against the slip, `T_c = c sign(s)`;
        // the motor pays for it and its rate (eq. ddws with `T_c`), so that the slip
        // keeps its designed rate into lock-up.
        let c_sign = if s_on >= 0.0 { 1.0 } else { -1.0 };
        let t_c = c_sign * act.capacity_nm(on.index(), m.t_s);
        let t_c_rate = c_sign * act.capacity_rate(on.index(), m.t_s, caps[on.index()]);
        // The clutch also pushes the vehicle, `J_v Δdw_v = K T_c`, faster than the
        // acceleration estimate follows: while it engages, the clutch output's
        // acceleration and jerk come from the acceleration before the engagement and
        // the modelled clutch torque (eq. ddws keeps `w_p''`).
        let (w_p_dot, w_p_ddot) = match engage {
            Some(accel_at_engage) => {
                let k = crate::limits::wheel_gain(self.eta, r_on, t_c, m.omega_v_rad_s);
                (
                    r_on * (accel_at_engage + k * t_c / self.j_v),
                    r_on * k * t_c_rate / self.j_v,
                )
            }
            None => (r_on * accel_v_rad_s2, 0.0),
        };
        let feed = self.j_m * w_p_dot + t_c;
        let u = if engage.is_some() {
            // Forced: `σ'' + σ'/theta_m = -Γ_e/theta_m` holds `σ' = -Γ_e` through zero.
            -ENGAGE_RATE_RAD_S2 / self.theta_m
        } else {
            crate::laws::critically_damped(self.theta_m, sigma, omega0)
        };
        let motor = if sync.fast {
            feed - sync.sign * SYNC_TORQUE_FRACTION * self.limits.torque_max_at(m.omega_m_rad_s)
        } else {
            feed + self.theta_m * (self.j_m * (sync.sign * u + w_p_ddot) + t_c_rate)
        };
        Command {
            motor_torque_nm: self.bounded(m, motor),
            capacity_nm: caps,
            brake_nm: 0.0,
        }
    }

    /// [`Self::bounded`], and the speed governor while the off-going clutch still couples the
    /// motor to the wheels (a downhill grade would otherwise push the motor past its limit
    /// while the clutch opens): it may brake, through that clutch.
    fn governed(&self, m: &Measurement, motor_nm: f64) -> f64 {
        // The motor's speed, or the one the output implies through the off-going gear; with
        // neither readable (the monitor names it at this very sample) no torque the governor
        // could not bound: a NaN bound would make the clamp panic.
        let w = if m.omega_m_rad_s.is_finite() {
            m.omega_m_rad_s
        } else {
            self.ratio[self.from.index()] * m.omega_v_rad_s
        };
        let fade = self.governor_fade(m);
        if !(w.is_finite() && fade.is_finite() && motor_nm.is_finite()) {
            return 0.0;
        }
        let t = self.limits.torque_max_at(w);
        let (lo, hi) = crate::limits::governed_range(t, fade, w);
        motor_nm.clamp(lo, hi)
    }

    fn governor_fade(&self, m: &Measurement) -> f64 {
        let r = self.ratio[self.from.index()];
        let w_gov = libm::fabs(m.omega_m_rad_s).max(r * libm::fabs(m.omega_v_rad_s));
        crate::limits::governor_fade(self.limits.speed_max_rad_s, w_gov)
    }

    /// Whether the speed governor bounds the motor at this sample (only while the off-going
    /// clutch opens: in the other phases of its own the motor is free or engaging).
    pub fn governing(&self, m: &Measurement) -> bool {
        self.state == State::Open && self.governor_fade(m) < 1.0
    }

    fn bounded(&self, m: &Measurement, motor_nm: f64) -> f64 {
        let t = self.limits.torque_max_at(m.omega_m_rad_s);
        // (A law on an unreadable speed gives no torque.)
        if motor_nm.is_finite() {
            motor_nm.clamp(-t, t)
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_open_threshold_keeps_a_slipping_remnant_below_a_twentieth_of_the_demand() {
        let p = MachineParams::wheel_loader_10t();
        let int = Interrupted::new(&p, 1e-3, DEFAULT_RAMP_S);
        let r1 = p.total_ratio(Gear::First);
        // A small demand: the remnant, slipping with the power flowing back, brakes the wheels
        // with `c R_1 / eta`, a twentieth of the demand.
        let c = int.open_nm(1500.0);
        assert!((c * r1 / p.eta - OPEN_DRIVE_FRACTION * 1500.0).abs() < 1e-9);
        // A large one: the fixed threshold; none: the floor.
        assert_eq!(int.open_nm(1e5), OPEN_NM);
        assert_eq!(int.open_nm(0.0), OPEN_FLOOR_NM);
    }

    #[test]
    fn the_governor_gives_no_torque_on_speeds_it_cannot_read_and_does_not_panic() {
        // Both speed readings NaN (both sensors lost while the off-going clutch opens): the
        // governor has no speed to bound the motor at, so the motor gets no torque; with one
        // reading left it bounds the motor on that one.
        let p = MachineParams::wheel_loader_10t();
        let mut int = Interrupted::new(&p, 1e-3, DEFAULT_RAMP_S);
        int.start(0.0, Gear::First);
        let blind = Measurement {
            t_s: 0.1,
            omega_m_rad_s: f64::NAN,
            omega_v_rad_s: f64::NAN,
        };
        assert_eq!(int.governed(&blind, 500.0), 0.0);
        assert_eq!(int.governed(&blind, f64::NAN), 0.0);
        assert_eq!(int.bounded(&blind, f64::NAN), 0.0);
        // At the speed limit through gear 1 (the motor's reading lost): nothing that speeds
        // the motor up.
        let w_v = p.motor_speed_max_rad_s / p.total_ratio(Gear::First);
        let at_limit = Measurement {
            omega_v_rad_s: w_v,
            ..blind
        };
        assert!(int.governed(&at_limit, 500.0) <= 0.0);
    }
}
