//! The paper's power-shift controller: a phase selector and a torque generator.
//!
//! Xiang et al., sections "Power shift Controller" and "Control algorithm", read with the
//! signs of the project notes (section 3). The controller tracks the drive-torque demand
//! `T_d*` through the whole shift with the clutch capacities, while the motor controls the
//! slip of the clutch that decides the shift. It is tuned by two calibration parameters:
//!
//! * `Γ2,1 > 0` \[rad/s²\]: the slip rate at which the downshift's first smooth phase (P1)
//!   reaches the cross-shift slip `Ω2,1`;
//! * `Γ2,2 < 0` \[rad/s²\]: the slip rate at lock-up of the oncoming clutch, in both
//!   directions. It sets the lock-up torque step, paper eq. TorqueDrop:
//!   `T_d(+) - T_d(-) = R eta J_m J_v Γ2,2 / (J_v + J_m R² eta)`.
//!
//! Everything else is derived from the machine's parameters and limits, or is one of the
//! documented constants in [`constants`].
//!
//! ## Torque generator
//!
//! *Clutches.* While clutch k slips forward it transmits exactly its capacity, so the
//! capacity that delivers `T_d*` through gear k alone is `c_k* = T_d* / (eta R_k)`; during a
//! handover the off-going target is `φ c_off*` and the oncoming one `(1 - φ) c_on*`, with `φ`
//! falling linearly from 1 to 0, which keeps `eta i_f (i_1 c_1 + i_2 c_2) = T_d*` (paper
//! eq. cp4_td). Commands are the deadbeat inverse of the actuator lag
//! ([`crate::actuators::ActuatorModel::deadbeat_capacity`]).
//!
//! *Motor* (paper eq. ddws and torqueDesired). With the motor lag the slip `s` of the
//! controlled clutch obeys `s'' + s'/theta_m = u`, and the motor command that realises `u` is
//!
//! `T_m' = T_c + J_m R â_v + theta_m (J_m u + T_c')`,
//!
//! with `T_c` the torque of the slipping clutches and `T_c'` its rate, both from the actuator
//! model, and `â_v` the estimated wheel acceleration (the vehicle's jerk `w_p''` is
//! neglected). The smooth phases use the critically damped law
//! `u = -(s - Ω0)/(4 theta_m²)`, whose exponential trajectories satisfy
//! `s + 2 theta_m s' = Ω0`; with `Ω0 = Ω2 + 2 theta_m Γ2` they pass `s = Ω2` at the rate `Γ2`.
//! A fast phase gives way to its smooth phase at the paper's trigger
//! `s = Ω1(t) = Ω2 + 2 theta_m (Γ2 - ṡ(t))`, i.e. when `s + 2 theta_m ṡ` reaches `Ω0`. The
//! forced phase holds `u = Γ2,2 / theta_m`, which keeps `ṡ = Γ2,2` through zero slip.
//!
//! ## Phase selector
//!
//! The controller is an explicit state machine (`paper/state.rs`): each state carries its own
//! data, the selector (`paper/selector.rs`) holds every transition of the upshift and the
//! downshift, and `PaperController::apply` applies them with their entry actions, the only
//! place the state is assigned. The torque generator (`paper/generator.rs`) computes the
//! commands of the state. The fault reactions ([`fault`], `paper/limp.rs`) are states too,
//! entered through the same function.
//!
//! Upshift 1 → 2: `torque-release` (clutch 1 down to `c_1*`, still stuck), `torque-slip` (the
//! motor makes it slip toward the torque-phase slip, sized to pay for the motor's lag and
//! limits), `torque-handover` (led by the motor, with a deadline), `inertia-fast`,
//! `inertia-smooth`, `inertia-forced`, `lockup-clamp`.
//!
//! Downshift 2 → 1: `p0-first-fast` (clutch 2 down to `c_2*`, then the motor at its limit),
//! `p1-first-smooth`, `p2-second-fast` (a clutch-led cross-shift, then the fast reduction),
//! `p3-second-smooth`, `p4-forced`, `lockup-clamp`.
//!
//! Every transition condition, with its symbols, is in `docs/controller.md`. Robustness: a
//! fast or smooth phase whose slip stops approaching its target moves on after
//! `STALL_THETA_M theta_m`; the forced phase closes a proportional-integral loop on the
//! measured slip rate; lock-up is recognised from the speeds in every phase after the
//! handover; a watchdog ends a shift that has not locked up after `SHIFT_WATCHDOG_S`.
//!
//! ## Refusals and limits
//!
//! A shift is refused, and the reason reported, if the demand is not positive, if a downshift
//! would take the motor above 95 % of its speed limit, or if the motor could not hold the
//! downshift's off-going clutch at the low gear's speed. During a shift the tracked demand is
//! bounded so that the motor can carry the held clutch together with its own acceleration
//! (the closest feasible torque, reported), held at the bounded value while the slip nears
//! zero, and brought back along a ramp after lock-up. A downshift whose low-gear speed comes
//! too close to the speed limit while it runs is aborted. Every motor command respects the
//! torque and power limits at the measured speed and a speed governor.

mod bounds;
mod config;
pub mod constants;
mod demand;
pub mod drag;
mod engage;
pub mod fault;
mod generator;
mod limp;
mod sample;
mod selector;
mod state;

use crate::actuators::ActuatorModel;
use crate::adaptation::{AdaptationConfig, Adapted};
use crate::brake::{BrakeCause, BrakeInputs, BrakeModel, ServiceBrake};
use crate::damping::{DriveShaft, ShaftInputs};
use crate::estimator::{Coupling, Estimate, Estimator, Inputs};
use crate::monitor::{self, Fault, Monitor, ResponseModel};
use crate::{Command, Controller, Demand, Gear, Measurement, Phase, Reason, Telemetry};
use config::Constants;
pub use config::{
    ADAPTATION_STEP_RANGE, ADAPTATION_TRUST_RANGE, DEFAULT_GAMMA_21, DEFAULT_GAMMA_22,
    GAIN_ERROR_RANGE, GAMMA_21_MAP_FIELDS, GAMMA_21_RANGE, GAMMA_22_MAP_FIELDS, GAMMA_22_RANGE,
    PERIOD_RANGE, PaperConfig,
};
use demand::Tracking;
use drag::DragCheck;
use sample::Sample;
use state::{Normal, Reaction, State, Transition};

/// The times a shift keeps.
#[derive(Debug, Clone, Copy, PartialEq)]
struct ShiftTimes {
    /// Entry into the present state \[s\].
    phase_s: f64,
    /// The present (or last) shift's request \[s\].
    request_s: f64,
    /// No new shift before this time (after an aborted one) \[s\].
    retry_after_s: f64,
}

/// The service brake as this controller commands it ([`crate::brake`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct BrakeControl {
    /// The brake's law.
    law: ServiceBrake,
    /// Whether this controller commands the brake (not when it runs inside
    /// `AutoShift`, which does).
    pub(crate) own: bool,
    /// The brake holds the machine against a roll-back ([`ServiceBrake::holding`]): no shift
    /// starts.
    pub(crate) holding: bool,
    /// The brake it (or `AutoShift`) commands: an input of the estimator, and the drive law's
    /// lead.
    pub(crate) model: BrakeModel,
}

/// Runtime form of the paper's controller. Its state is a few kilobytes (its two calibration
/// maps, `MAP_MAX²` values each, among it) and its `step` has no loop whose count depends on
/// data.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperController {
    k: Constants,
    /// The `Γ2,1` and `Γ2,2` maps, read into `k` at each shift's request.
    maps: [crate::calibration::CalibrationMap; 2],
    act: ActuatorModel,
    /// The model has a compliant drive shaft (treated or not).
    compliant_model: bool,
    /// The drive shaft, when the model has one and its compliance is treated
    /// ([`crate::damping`]).
    shaft: Option<DriveShaft>,
    /// The drivetrain estimator ([`crate::estimator`]).
    est: Estimator,
    /// Its estimate at this sample, with the present modelled torques.
    now: Estimate,
    /// The last sample's time.
    t_last_s: Option<f64>,
    /// The first sample's time: shifts wait [`constants::ESTIMATOR_SETTLE_S`] after it.
    t_first_s: Option<f64>,
    /// The estimator has settled since power-up: shifts may start.
    settled: bool,
    state: State,
    /// The gear whose clutch carries the drive: the off-going one until lock-up.
    gear: Gear,
    times: ShiftTimes,
    tracking: Tracking,
    last_slip_rad_s: [f64; 2],
    last: Command,
    monitor: Monitor,
    drag: DragCheck,
    pub(crate) brake: BrakeControl,
    /// The friction gains adapted from shift to shift ([`crate::adaptation`]).
    adapted: Adapted,
    adaptation: AdaptationConfig,
    /// The present shift has gone without abort, watchdog or fault reaction so far.
    shift_clean: bool,
    /// The estimator's motor disturbance when the motor's reading was lost \[rad/s²\]: it
    /// holds it from then on, and it is taken out of its input ([`Self::estimate`]).
    held_disturbance_rad_s2: Option<f64>,
    /// The estimator's road load when the first fault latched \[N·m\]: what the check of a
    /// limp's surviving reading predicts its motion with (`paper/limp.rs`).
    fault_load_nm: Option<f64>,
}

impl PaperController {
    /// The adapted friction gains, what a TCU writes to non-volatile memory
    /// ([`crate::adaptation`]); give them back at power-up as [`PaperConfig::gain_error`].
    pub fn adapted(&self) -> Adapted {
        self.adapted
    }

    /// Present phase.
    pub fn phase(&self) -> Phase {
        self.state.phase()
    }

    /// The gear whose clutch carries the drive.
    pub fn gear(&self) -> Gear {
        self.gear
    }

    /// The controller's model of the actuators, as its commands have left them.
    pub fn actuators(&self) -> &ActuatorModel {
        &self.act
    }

    /// Feeds a sample to the monitor and the estimator only, while another controller
    /// commands the machine (the interrupted shift of `AutoShift`) with the
    /// actuators as `act` models them, so that they are converged when this
    /// controller takes over again; `model` is what that controller's model predicts, for the
    /// response check. Returns the latched fault.
    pub fn observe(
        &mut self,
        m: &Measurement,
        model: Option<ResponseModel>,
        act: &ActuatorModel,
    ) -> Option<Fault> {
        self.monitor
            .check_response(m.t_s, m.omega_m_rad_s, m.omega_v_rad_s, model);
        let f = self
            .monitor
            .check(m.t_s, m.omega_m_rad_s, m.omega_v_rad_s, None);
        // The model's mode is the estimator's own meanwhile: the clutch being opened stays stuck
        // in it until it breaks away, and the engaging one sticks when its slip reaches zero.
        self.estimate(m, act);
        f
    }

    /// Takes over again in drive in `gear`, with the actuators where `act` says they are and
    /// `last` as the command in force: the end of an interrupted shift.
    pub fn resume(&mut self, gear: Gear, act: &ActuatorModel, last: Command) {
        self.act = *act;
        self.last = last;
        self.apply(Transition::Resume(gear), self.times.phase_s);
    }

    /// The estimator's state (its estimate at the last sample: [`Self::estimate_now`]).
    pub fn estimator(&self) -> &Estimator {
        &self.est
    }

    /// The drive shaft as the controller models and observes it, when its model has one and
    /// its compliance is treated ([`crate::damping`]).
    pub fn shaft(&self) -> Option<&DriveShaft> {
        self.shaft.as_ref()
    }

    /// The estimate at the last sample.
    pub fn estimate_now(&self) -> &Estimate {
        &self.now
    }

    /// Starts the reaction to `f`, latched at `t_s` by the monitor while another controller
    /// commanded the machine (see [`Self::observe`]).
    pub fn react(&mut self, f: Fault, t_s: f64) {
        fault::enter(self, f, t_s);
    }

    /// The sensor fault latched, if any.
    pub fn fault(&self) -> Option<Fault> {
        self.monitor.fault()
    }

    /// Applies a transition with its entry actions: the one place the state changes.
    fn apply(&mut self, t: Transition, t_s: f64) {
        let to = match t {
            Transition::Start {
                to,
                load_nm,
                demand_nm,
            } => {
                self.times.request_s = t_s;
                // The shift's calibration: the maps at the demand and the estimated vehicle
                // speed of its request, for the whole shift.
                let v_m_s = self.now.omega_v_rad_s * self.k.wheel_radius_m;
                self.k = self.k.with_gammas(
                    self.maps[0].at(demand_nm, v_m_s),
                    self.maps[1].at(demand_nm, v_m_s),
                );
                self.shift_clean = true;
                self.drag.shift_requested(load_nm, demand_nm);
                self.tracking.last_nm = demand_nm;
                State::Normal(to)
            }
            Transition::Next(to) => {
                if to == Normal::Drive && self.state.is(Normal::Clamp) && self.shift_clean {
                    self.adapt();
                }
                State::Normal(to)
            }
            Transition::Abort { to, .. } => {
                self.shift_clean = false;
                self.times.retry_after_s = t_s + constants::RETRY_HOLD_S;
                State::Normal(to)
            }
            Transition::React { to, gear } => {
                self.shift_clean = false;
                self.gear = gear;
                self.tracking.recovering = false;
                State::Reaction(to)
            }
            Transition::Resume(gear) => {
                self.gear = gear;
                self.tracking.recovering = false;
                State::Normal(Normal::Drive)
            }
        };
        if to == State::Normal(Normal::Clamp) && !self.state.is(Normal::Clamp) {
            // Lock-up seen (or forced by the watchdog): the oncoming gear carries the drive.
            self.gear = self.gear.other();
            self.drag.locked_up(t_s);
        }
        self.state = to;
        self.times.phase_s = t_s;
        let wanted = self.coupling();
        // A lock-up of the oncoming clutch the estimator has just seen stands when the shift
        // moves on to a phase that slips by design (the phase change and the lock-up can fall
        // on one sample, most often at a long period): the selector clamps on it next.
        let seen_lockup = wanted == Coupling::Slipping
            && self.state.after_handover()
            && self.est.coupling() == Coupling::Locked(self.gear.other());
        if !seen_lockup {
            self.est.set_coupling(wanted);
        }
    }

    /// A clean shift has ended: each clutch whose gain the estimator is sure of adapts.
    fn adapt(&mut self) {
        for k in 0..2 {
            let filter = self.now.gain_filter[k];
            self.adapted.learn(&self.adaptation, k, filter);
        }
        self.shift_clean = false;
    }

    /// Which clutch the present state has stuck, for the estimator's model.
    fn coupling(&self) -> Coupling {
        match self.state {
            State::Normal(
                Normal::Drive | Normal::TorqueRelease | Normal::P0Release | Normal::Clamp,
            )
            | State::Reaction(Reaction::TorqueOff { .. }) => Coupling::Locked(self.gear),
            State::Reaction(Reaction::Limp(l)) if !l.engaging => Coupling::Locked(self.gear),
            // A limp that starts with its gear's clutch stuck keeps it so while the other lets
            // go (a lost reading cannot show a break-away, and nothing slips it).
            State::Reaction(Reaction::Limp(_))
                if self.est.coupling() == Coupling::Locked(self.gear) =>
            {
                Coupling::Locked(self.gear)
            }
            _ => Coupling::Slipping,
        }
    }

    /// Steps the estimator to this sample with the actuators as `act` models them: the mean
    /// torques since the last sample drive it, the readings the monitor trusts correct it.
    fn estimate(&mut self, m: &Measurement, act: &ActuatorModel) {
        let t = m.t_s;
        if self.t_last_s == Some(t) {
            return;
        }
        let t0 = self.t_last_s.unwrap_or(t);
        let (motor_nm, capacity_nm) = act.mean(t0, t);
        let fault = self.monitor.fault();
        // (Both lost: the model carries both speeds.)
        let blind = self.monitor.blind();
        let motor = (fault != Some(Fault::MotorSensor) && !blind).then_some(m.omega_m_rad_s);
        let output = (fault != Some(Fault::OutputSensor) && !blind).then_some(m.omega_v_rad_s);
        // With the motor's reading lost, the disturbance the estimator had learnt on the motor
        // (from readings now known faulty) can no longer be seen, nor corrected: while the
        // motor turns free of the wheels it is dead-reckoned on the actuator model alone, that
        // disturbance (held by the estimator as it was) taken out of the torque it is added
        // to, and the laws are given none.
        let reckoned = motor.is_none() && self.est.coupling() == Coupling::Slipping;
        if reckoned && self.held_disturbance_rad_s2.is_none() {
            self.held_disturbance_rad_s2 = Some(self.now.motor_disturbance_rad_s2);
        }
        let held_nm = match self.held_disturbance_rad_s2 {
            Some(d) if reckoned => self.k.j_m * d,
            _ => 0.0,
        };
        let u = Inputs {
            motor_nm: motor_nm - held_nm,
            capacity_nm,
            brake_nm: self.brake.model.mean_nm(t0, t),
        };
        if let Some(shaft) = &self.shaft {
            // The gear side's swing about the driveline's centre of mass, as the observer has
            // it: what the output reading carries that the rigid estimator cannot model.
            let swing = shaft.observer().gear_side_swing(self.est.coupling());
            self.est
                .set_output_model_error(if self.settled { swing } else { 0.0 });
        }
        self.est.step(t, &u, motor, output);
        if let Some(shaft) = &mut self.shaft {
            // The shaft observer runs on the same mean torques, each slipping clutch at its
            // estimated gain in the direction of its estimated slip.
            let e = self.est.estimate(&u);
            let mut clutch_nm = [0.0; 2];
            for c in 0..2 {
                clutch_nm[c] = sample::sgn(e.slip_rad_s[c]) * e.gain[c] * capacity_nm[c];
            }
            let inputs = ShaftInputs {
                motor_nm,
                clutch_nm,
                brake_nm: u.brake_nm,
            };
            shaft.observe(self.est.coupling(), &inputs, output, motor);
            if !self.settled {
                // Until the estimator has settled after power-up, the observer is held at the
                // steady motion it estimates.
                shaft.settle(e.omega_v_rad_s, e.accel_v_rad_s2, e.load_nm);
            }
        }
        let now = Inputs {
            motor_nm: act.motor_nm(t) - held_nm,
            capacity_nm: [act.capacity_nm(0, t), act.capacity_nm(1, t)],
            brake_nm: self.brake.model.torque_nm(t),
        };
        self.now = self.est.estimate(&now);
        if self.monitor.fault().is_some() {
            // Once a fault is latched the gains learnt are suspect (an actuator slower than
            // modelled reads as low friction), and a reaction must never give the wheels more
            // than the demand: none is used below its nominal 1, so that a clutch commanded
            // for a torque transmits at most that, at its nominal friction or less.
            // (At the gain 0.84 learnt from a clutch three times slower, a limp gave the
            // wheels 1.2 times the demand for 0.55 s: `regression_limp_learnt_gain.rs`.)
            for g in &mut self.now.gain {
                *g = g.max(1.0);
            }
        }
        if motor.is_none() {
            self.now.motor_disturbance_rad_s2 = 0.0;
        }
        if t.is_finite() {
            let t0 = *self.t_first_s.get_or_insert(t);
            self.settled |= t - t0 >= constants::ESTIMATOR_SETTLE_S;
        }
        if t.is_finite() {
            self.t_last_s = Some(t);
        }
    }
}

impl Controller for PaperController {
    fn step(&mut self, m: &Measurement, d: &Demand) -> (Command, Telemetry) {
        let mut tel = Telemetry {
            phase: self.state.phase(),
            gear: self.gear,
            reason: Reason::None,
            accel_v_est_rad_s2: self.now.accel_v_rad_s2,
            slip_rate_est_rad_s2: 0.0,
            demand_tracked_nm: d.drive_torque_nm,
            shift: crate::ShiftInfo::NONE,
            estimate: None,
        };
        // The sensors' plausibility; a latched fault takes over with its reaction.
        // Right after an aborted shift the clamped gear may still be closing a slip the shift
        // had opened (a downshift aborted with the motor far above the high gear's speed):
        // until it has, within the retry hold, the speeds are not cross-checked against it.
        // The wait ends the cross-check's own hold (and two samples) before the retry may
        // start, so that a slip that has not closed by then is checked before the next shift
        // takes the clutch away again: a clutch lost in gear on a downhill was retried every
        // 3.5 s and never named.
        let gear_slip = m.omega_m_rad_s - self.k.ratio[self.gear.index()] * m.omega_v_rad_s;
        let wait_until_s = self.times.retry_after_s - monitor::CROSS_HOLD_S - 2.0 * self.k.period_s;
        let closing =
            m.t_s < wait_until_s && libm::fabs(gear_slip) > monitor::cross_tol(m.omega_m_rad_s);
        let clamped = (self.state.is(Normal::Drive) && !closing).then_some(self.gear);
        let model = self.response_model(m);
        self.monitor
            .check_response(m.t_s, m.omega_m_rad_s, m.omega_v_rad_s, model);
        let fault = self
            .monitor
            .check(m.t_s, m.omega_m_rad_s, m.omega_v_rad_s, clamped);
        let act = self.act;
        // The last sample's estimate bounds the tracked torque in drive (`bound_drive`), as
        // the automatic shifting around this controller has it.
        let accel_before = self.now.accel_v_rad_s2;
        self.estimate(m, &act);
        tel.accel_v_est_rad_s2 = self.now.accel_v_rad_s2;
        // Both readings frozen together in the clamped gear: the model's motion against them.
        let fault = match (fault, clamped) {
            (None, Some(g)) => {
                let r = self.k.ratio[g.index()];
                // The wheels' torque from the motor, less the service brake's, which opposes
                // the motion: a brake that holds a downhill at the governor's speed leaves
                // readings that are constant to the last bit, and a model without it moves.
                let brake_nm = libm::copysign(self.brake.model.torque_nm(m.t_s), m.omega_v_rad_s);
                // Through the final drive in the direction the power flows (a braking motor
                // is driven by the wheels, `r / eta`).
                let t_m = act.motor_nm(m.t_s);
                let k = crate::limits::wheel_gain(self.k.eta, r, t_m, m.omega_v_rad_s);
                let wheel_nm = k * t_m - brake_nm;
                let j_eq = self.k.j_v + self.k.eta * self.k.j_m * r * r;
                self.monitor.check_both_frozen(
                    m.t_s,
                    m.omega_m_rad_s,
                    m.omega_v_rad_s,
                    (self.now.load_nm, self.now.load_sd_nm),
                    wheel_nm,
                    j_eq,
                    r,
                )
            }
            (f, _) => f,
        };
        if let Some(f) = fault {
            if let State::Normal(_) = self.state {
                fault::enter(self, f, m.t_s);
            }
            let cmd = fault::step(self, f, m, d, &mut tel);
            return self.finish(m, d.drive_torque_nm, cmd, tel);
        }
        if let Some(f) = drag::check(self, m, d.drive_torque_nm) {
            self.monitor.latch(f);
            fault::enter(self, f, m.t_s);
            let cmd = fault::step(self, f, m, d, &mut tel);
            return self.finish(m, d.drive_torque_nm, cmd, tel);
        }
        if !d.is_finite() {
            return crate::guard::hold(self.last, tel, Reason::DemandNotFinite);
        }
        let cmd = self.shift(m, d, self.law_accel(m.t_s), &mut tel);
        self.bound_drive(m, accel_before, &mut tel);
        self.finish(m, d.drive_torque_nm, cmd, tel)
    }
}

impl PaperController {
    /// In drive the drive law saturates at the motor's limits: the tracked torque reported is
    /// what the engaged gear then delivers, `K (T_m,max - J_m R â_v)`
    /// ([`crate::limits::MotorLimits::bound_drive`]), with the limit that bounds it. Only the
    /// telemetry: the commands are the drive law's.
    fn bound_drive(&self, m: &Measurement, accel_v_rad_s2: f64, tel: &mut Telemetry) {
        if !self.state.is(Normal::Drive) {
            return;
        }
        let k = crate::limits::DriveInGear {
            ratio: self.k.ratio[self.gear.index()],
            eta: self.k.eta,
            j_m_kg_m2: self.k.j_m,
            omega_m_rad_s: m.omega_m_rad_s,
            omega_v_rad_s: m.omega_v_rad_s,
            accel_v_rad_s2,
        };
        let (t, why) = self.k.limits.bound_drive(&k, tel.demand_tracked_nm);
        tel.demand_tracked_nm = t;
        if let Some(why) = why
            && tel.reason == Reason::None
        {
            tel.reason = why;
        }
    }

    /// The wheels' acceleration the drive laws are given: the estimate, led by what the brake
    /// will add over the drive law's settling time ([`BrakeModel::lead_correction`]).
    fn law_accel(&self, t_s: f64) -> f64 {
        with_correction(self.now.accel_v_rad_s2, self.brake_lead(t_s))
    }

    /// What the brake will add to the wheels' acceleration over the drive law's settling time
    /// ([`BrakeModel::lead_correction`]) \[rad/s²\].
    fn brake_lead(&self, t_s: f64) -> f64 {
        let j_eq = if self.state.clamped() {
            let r = self.k.ratio[self.gear.index()];
            self.k.j_v + self.k.eta * self.k.j_m * r * r
        } else {
            self.k.j_v
        };
        self.brake
            .model
            .lead_correction(t_s, self.now.omega_v_rad_s, j_eq)
    }
}

impl PaperController {
    /// One sample of driving and shifting: the selector's transitions, the tracked demand,
    /// the generator's commands.
    fn shift(&mut self, m: &Measurement, d: &Demand, accel_v: f64, tel: &mut Telemetry) -> Command {
        let mut k = self.k;
        // The gear whose speed the governor also watches: after the handover the oncoming
        // gear, which carries the drive and whose speed the motor is being brought to (the
        // off-going gear's speed is no bound any more: after an upshift's handover the motor
        // is leaving it), otherwise the gear that carries the drive.
        let guard = if self.state.after_handover() {
            k.ratio[self.gear.other().index()]
        } else {
            k.ratio[self.gear.index()]
        };
        let mut s = Sample::new(
            &k,
            &self.act,
            m.t_s,
            &self.now,
            self.est.stuck(),
            self.trusted_motor(m),
            accel_v,
            guard,
        );
        if let Some(shaft) = &self.shaft {
            let t = m.t_s;
            let mut clutch_nm = [0.0; 2];
            for c in 0..2 {
                clutch_nm[c] = sample::sgn(self.now.slip_rad_s[c])
                    * self.now.gain[c]
                    * self.act.capacity_nm(c, t);
            }
            let now = ShaftInputs {
                motor_nm: self.act.motor_nm(t),
                clutch_nm,
                brake_nm: self.brake.model.torque_nm(t),
            };
            let mut feed = shaft.feed(self.est.coupling(), &now);
            feed.accel_corr = self.brake_lead(m.t_s);
            s.shaft = Some(feed);
        }
        if let Some(t) = selector::request(self, m, d, &s, tel) {
            self.apply(t, m.t_s);
            // The request read the shift's calibration maps.
            k = self.k;
        }
        let State::Normal(n) = self.state else {
            return self.last;
        };
        let tracked = self
            .tracking
            .track(&n, &k, &s, self.gear.other(), d.drive_torque_nm, tel);
        if s.governed && s.omega_m > 0.0 {
            tel.reason = Reason::MotorSpeedGoverned;
        }
        if let Some(t) = selector::next(self, m, &s, tracked) {
            if let Transition::Abort { reason, .. } = t {
                tel.reason = reason;
            }
            self.apply(t, m.t_s);
        }
        self.last_slip_rad_s = s.slip;
        let on = self.gear.other().index();
        let doubt = self.state.after_handover() && s.stuck[on] && !s.stuck_sure[on];
        let State::Normal(n) = &mut self.state else {
            return self.last;
        };
        let cmd = if doubt {
            // The estimator has the oncoming clutch stuck, but its slip estimate crossed zero
            // within its own uncertainty: the commands are held, so that a clutch still
            // slipping closes at the rate it had, and a stuck one carries what it did.
            self.last
        } else {
            generator::commands(
                &k,
                &self.act,
                n,
                self.gear,
                &self.times,
                &s,
                tracked,
                self.shaft.as_mut(),
            )
        };
        tel.slip_rate_est_rad_s2 = if self.state.is(Normal::Drive) {
            0.0
        } else {
            s.slip_rate[self.gear.other().index()]
        };
        cmd
    }

    /// The motor's measured speed, unless the monitor has found its sensor faulty.
    pub(super) fn trusted_motor(&self, m: &Measurement) -> Option<f64> {
        (self.monitor.fault() != Some(Fault::MotorSensor)).then_some(m.omega_m_rad_s)
    }

    /// Bounds the command, records it in the actuator model, fills the telemetry.
    fn finish(
        &mut self,
        m: &Measurement,
        d_nm: f64,
        cmd: Command,
        mut tel: Telemetry,
    ) -> (Command, Telemetry) {
        let brake_nm = if self.brake.own {
            let i = self.brake_inputs(m, d_nm, self.state.clamped(), true);
            let (b, cause) = self.brake.law.step(&i);
            self.brake.holding = self.brake.law.holding();
            self.brake.model.command(m.t_s, b);
            brake_reason(&mut tel, cause);
            b
        } else {
            0.0
        };
        let cmd = Command {
            motor_torque_nm: finite_or(cmd.motor_torque_nm, self.last.motor_torque_nm)
                .clamp(-self.k.limits.torque_max_nm, self.k.limits.torque_max_nm),
            capacity_nm: [
                finite_or(cmd.capacity_nm[0], self.last.capacity_nm[0]).clamp(0.0, self.k.clamp_nm),
                finite_or(cmd.capacity_nm[1], self.last.capacity_nm[1]).clamp(0.0, self.k.clamp_nm),
            ],
            brake_nm,
        };
        self.act.record(m.t_s, &cmd);
        self.last = cmd;
        tel.phase = self.state.phase();
        tel.gear = self.gear;
        tel.estimate = Some(self.estimated());
        (cmd, tel)
    }

    /// The estimator's view of the machine now, as the telemetry reports it.
    pub fn estimated(&self) -> crate::Estimated {
        let e = &self.now;
        crate::Estimated {
            omega_m_rad_s: e.omega_m_rad_s,
            omega_v_rad_s: e.omega_v_rad_s,
            slip_rad_s: e.slip_rad_s,
            slip_rate_rad_s2: e.slip_rate_rad_s2,
            load_nm: e.load_nm,
            gain: e.gain,
        }
    }

    /// Whether the engaged gear's clutch is clamped in the present state.
    pub(crate) fn clamped(&self) -> bool {
        self.state.clamped()
    }

    /// What the brake law ([`crate::brake`]) sees: the readings the monitor still trusts, the
    /// motor's through the engaged gear's ratio only while that gear is `clamped`.
    pub(crate) fn brake_inputs(
        &self,
        m: &Measurement,
        demand_nm: f64,
        clamped: bool,
        guarded: bool,
    ) -> BrakeInputs {
        let fault = self.monitor.fault();
        let r = self.k.ratio[self.gear.index()];
        // The gear whose speed the governor watches besides the motor's (the generator's
        // guard): the one that carries the drive, after a handover the oncoming one; none in
        // a controlled neutral, where the motor turns free for good.
        let guard = match self.state {
            _ if !guarded => None,
            State::Reaction(Reaction::Neutral { .. }) => None,
            _ if self.state.after_handover() => Some(self.k.ratio[self.gear.other().index()]),
            _ => Some(r),
        };
        let motor_ok = m.omega_m_rad_s.is_finite() && fault != Some(Fault::MotorSensor);
        let output_ok = m.omega_v_rad_s.is_finite() && fault != Some(Fault::OutputSensor);
        // Speeds that disagree with the gear (a clutch that slips): the motor's reading is no
        // measure of the wheels'.
        let through_gear = clamped && fault != Some(Fault::Mismatch);
        let rw = self.k.wheel_radius_m;
        BrakeInputs {
            t_s: m.t_s,
            omega_gov_rad_s: match (motor_ok, output_ok, guard) {
                (true, true, Some(g)) => {
                    libm::fabs(m.omega_m_rad_s).max(g * libm::fabs(m.omega_v_rad_s))
                }
                (true, _, _) => m.omega_m_rad_s,
                (false, true, _) => r * m.omega_v_rad_s,
                (false, false, _) => f64::NAN,
            },
            speed_m_s: [
                if output_ok {
                    m.omega_v_rad_s * rw
                } else {
                    f64::NAN
                },
                if motor_ok && through_gear {
                    m.omega_m_rad_s / r * rw
                } else {
                    f64::NAN
                },
            ],
            accel_m_s2: self.now.accel_v_rad_s2 * rw,
            demand_nm,
            safe_stop: self.state.safe_stop(),
            fault: fault.is_some(),
        }
    }

    /// The motor's acceleration the actuator model predicts, `(T_m - T_c)/J_m` with each
    /// clutch at its estimated gain times its modelled capacity in the direction of its measured slip, in the states
    /// where both clutches slip by design (`None` elsewhere): the monitor's response check.
    fn response_model(&self, m: &Measurement) -> Option<ResponseModel> {
        // In the torque phase before the off-going clutch's slip shows, the frozen reading
        // alone: with both readings stuck that slip never shows, while the motor, its clutch
        // let go, runs up unseen.
        let frozen_only = self.state.is(Normal::TorqueSlip);
        // A clutch the estimator has stuck (a lock-up still in doubt) turns the motor with the
        // wheels: the free motor's response is not what to expect then (a frozen reading is
        // still one).
        if !(self.state.slipping_by_design() || frozen_only)
            || !m.is_finite()
            || (!frozen_only && self.est.stuck().is_some())
        {
            return None;
        }
        let model = self.act.response_model(
            m,
            self.k.ratio,
            self.k.j_m,
            // The clutches' estimated gains, and how sure of them the estimator is: a strong
            // clutch is no motor that fails to respond. On a compliant model the rigid
            // estimator can read the shaft's swing as friction: there the band also reaches
            // back to the model's own gain (a third of the distance per standard deviation, as
            // the check allows three), so that such an estimate names no motor fault alone.
            core::array::from_fn(|c| {
                let (g, sd) = (self.now.gain[c], self.now.gain_filter[c].1);
                let back = if self.compliant_model {
                    libm::fabs(g - 1.0) / 3.0
                } else {
                    0.0
                };
                (g, sd + back)
            }),
            self.gear,
            crate::monitor::OPEN_FRACTION * self.k.limits.torque_max_nm,
        );
        let mut model = model;
        if frozen_only {
            // In the torque slip the off-going clutch counts as let go once its modelled
            // capacity, even at the highest friction gain the estimator allows, is less than
            // the torque it would carry stuck, `T_m - J_m R_k a_v` (the oncoming clutch still
            // open): then it cannot hold unless it is stuck.
            let k = self.gear.index();
            let most =
                (1.0 + crate::estimator::GAIN_ERROR_RANGE.1) * self.act.capacity_nm(k, m.t_s);
            model.open[k] |= most < self.carried_stuck_nm(m.t_s);
        }
        Some(ResponseModel {
            frozen_only,
            ..model
        })
    }
}

impl PaperController {
    /// The torque the clutch of the gear that carries the drive would transmit stuck at `t_s`,
    /// `|T_m - J_m R_k a_v|` with the modelled motor torque and the estimated acceleration
    /// (the other clutch open) \[N·m\].
    fn carried_stuck_nm(&self, t_s: f64) -> f64 {
        let a_v = finite_or(self.now.accel_v_rad_s2, 0.0);
        let r = self.k.ratio[self.gear.index()];
        libm::fabs(self.act.motor_nm(t_s) - self.k.j_m * r * a_v)
    }
}

fn finite_or(v: f64, fallback: f64) -> f64 {
    if v.is_finite() { v } else { fallback }
}

/// Names the brake's cause in the telemetry, unless something else is worth saying.
pub(crate) fn brake_reason(tel: &mut Telemetry, cause: BrakeCause) {
    if tel.reason == Reason::None || tel.reason == Reason::MotorSpeedGoverned {
        tel.reason = match cause {
            BrakeCause::None => tel.reason,
            BrakeCause::Governor => Reason::BrakeSpeedGovernor,
            BrakeCause::RollBack => Reason::BrakeRollBackStop,
            // The fault reaction's reason says why.
            BrakeCause::SafeStop => tel.reason,
        };
    }
}

/// `a_v + corr`, with `a_v` untouched (its sign of zero included) when there is nothing to add.
#[inline]
pub(crate) fn with_correction(a_v: f64, corr: f64) -> f64 {
    if corr != 0.0 { a_v + corr } else { a_v }
}
