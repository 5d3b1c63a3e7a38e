//! Automatic shifting: the shift manager ([`crate::manager`]) over the paper's power-shift
//! controller ([`crate::paper`]) and the interrupted shift ([`crate::interrupted`]).
//!
//! In drive the paper's controller tracks the demand in the engaged gear and the manager
//! watches speed, demand and the estimated resistance. When it wants another gear it picks
//! the kind of shift: a power shift is the paper's controller given the target gear; an
//! interrupted shift is ramped down and up by the paper's controller in drive, with the
//! clutch opening, the synchronisation and the engagement commanded here. Every sample's
//! telemetry carries the kind, the decision and its reason ([`crate::ShiftInfo`]).
//!
//! No tie-up by construction: in drive one clutch is clamped and the other commanded to zero;
//! the power shift hands over between two slipping clutches; the interrupted shift opens the
//! off-going clutch before the oncoming one receives any capacity.

use crate::actuators::ActuatorModel;
use crate::brake::ServiceBrake;
use crate::interrupted::{self, Interrupted, Step};
use crate::manager::{ManagerConfig, ShiftManager};
use crate::paper::{PaperConfig, PaperController};
use crate::{
    Command, ConfigError, Controller, Decision, Demand, Gear, KindReason, Measurement, Phase,
    Reason, ShiftInfo, ShiftKind, Telemetry,
};
use powershift_plant::{Range, RangeError};

/// Allowed torque ramp time of the interrupted shift \[s\].
pub const RAMP_RANGE: Range = Range::closed(0.01, 5.0);

/// Settings of [`AutoShift`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AutoConfig {
    /// The power-shift controller (its model, start gear and period are the whole
    /// controller's).
    pub paper: PaperConfig,
    /// The shift manager (its model should be the paper's).
    pub manager: ManagerConfig,
    /// Torque ramp time of the interrupted shift, down and up \[s\]. Default
    /// [`interrupted::DEFAULT_RAMP_S`].
    pub ramp_s: f64,
}

impl AutoConfig {
    /// Defaults for the paper's settings `paper`.
    pub fn new(paper: PaperConfig) -> Self {
        Self {
            manager: ManagerConfig::new(paper.model),
            paper,
            ramp_s: interrupted::DEFAULT_RAMP_S,
        }
    }

    /// Checks the power-shift controller's settings, the manager's and the ramp time.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.paper.validate()?;
        self.manager.validate()?;
        RangeError::check("ramp_s", self.ramp_s, RAMP_RANGE)?;
        Ok(())
    }

    /// Validates the settings into a runnable controller.
    pub fn build(&self) -> Result<AutoShift, ConfigError> {
        self.validate()?;
        let mut paper = self.paper.build()?;
        // The brake is this controller's: it sees the interrupted shift and the neutral too.
        paper.brake.own = false;
        let mut manager = self.manager.build(self.paper.gear)?;
        manager.set_ramp_s(self.ramp_s);
        let p = &self.paper.model;
        Ok(AutoShift {
            paper,
            manager,
            int: Interrupted::new(p, self.paper.period_s, self.ramp_s),
            act: ActuatorModel::new(p, self.paper.period_s),
            kind: ShiftKind::None,
            decision: Decision::None,
            kind_reason: KindReason::None,
            to: self.paper.gear,
            last: Command::default(),
            t_first_s: None,
            t_end_s: f64::NEG_INFINITY,
            neutral: None,
            ratio: [p.total_ratio(Gear::First), p.total_ratio(Gear::Second)],
            eta: p.eta,
            j_m: p.j_m_kg_m2,
            limits: crate::limits::MotorLimits::of(p),
            settle_s: 5.0 * p.theta_m_s.max(crate::paper::constants::ACCEL_FILTER_TAU_S),
            brake: ServiceBrake::new(p.brake_torque_max_nm, p.theta_b_s, p.motor_speed_max_rad_s),
        })
    }
}

/// Runtime form of the automatic controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AutoShift {
    paper: PaperController,
    manager: ShiftManager,
    int: Interrupted,
    act: ActuatorModel,
    kind: ShiftKind,
    decision: Decision,
    kind_reason: KindReason,
    /// Target of the present power shift.
    to: Gear,
    last: Command,
    t_first_s: Option<f64>,
    /// End of the last shift \[s\].
    t_end_s: f64,
    /// The controlled neutral after a fault: the fault, its time, the command then.
    neutral: Option<(crate::monitor::Fault, f64, Command)>,
    /// The service brake's law ([`crate::brake`]).
    brake: ServiceBrake,
    ratio: [f64; 2],
    eta: f64,
    j_m: f64,
    limits: crate::limits::MotorLimits,
    settle_s: f64,
}

impl AutoShift {
    /// The power shifts' adapted friction gains ([`crate::adaptation`]).
    pub fn adapted(&self) -> crate::adaptation::Adapted {
        self.paper.adapted()
    }
}

impl AutoShift {
    /// The shift manager.
    pub fn manager(&self) -> &ShiftManager {
        &self.manager
    }

    fn drive_demand(nm: f64, target: Option<Gear>) -> Demand {
        Demand {
            drive_torque_nm: nm,
            target_gear: target,
        }
    }

    fn shift_step(&mut self, m: &Measurement, d: &Demand, a_v: f64) -> (Command, Telemetry) {
        match self.kind {
            ShiftKind::Interrupted => match self.int.step(m, d.drive_torque_nm, &self.act, a_v) {
                Step::Drive { gear, tracked_nm } => {
                    if gear != self.paper.gear() {
                        // Lock-up seen on this sample: the paper's controller takes the ramp
                        // up from here, with the actuators where this shift left them.
                        self.paper.resume(gear, &self.act, self.last);
                    }
                    let (cmd, mut tel) = self.paper.step(m, &Self::drive_demand(tracked_nm, None));
                    if self.paper.fault().is_some() {
                        // A fault in a ramp, with a clutch clamped: the paper's controller's
                        // reaction in that gear takes over.
                        self.end_shift(m.t_s);
                        return (cmd, tel);
                    }
                    tel.phase = self.int.phase();
                    tel.gear = self.int.gear();
                    (cmd, tel)
                }
                Step::Own(cmd) => {
                    // The response check on what this shift commands: no clutch clamped, the
                    // motor against the modelled clutch torques.
                    let model = (self.int.phase() != Phase::InterruptOpen).then(|| {
                        let open = crate::monitor::OPEN_FRACTION * self.limits.torque_max_nm;
                        let from = self.int.gear();
                        self.act.response_model(
                            m,
                            self.ratio,
                            self.j_m,
                            [(1.0, 0.0); 2],
                            from,
                            open,
                        )
                    });
                    if let Some(f) = self.paper.observe(m, model, &self.act) {
                        if let crate::monitor::Fault::ClutchHolds(g) = f {
                            // A clutch holds that this shift has opened: the machine is in
                            // its gear, and the paper's limp reaction drives in it.
                            self.paper.resume(g, &self.act, self.last);
                            self.paper.react(f, m.t_s);
                            self.end_shift(m.t_s);
                            return self
                                .paper
                                .step(m, &Self::drive_demand(d.drive_torque_nm, None));
                        }
                        // No clutch carries the drive: the controlled neutral it is.
                        self.neutral = Some((f, m.t_s, self.last));
                        self.end_shift(m.t_s);
                        return self.neutral_step(m);
                    }
                    let tel = Telemetry {
                        phase: self.int.phase(),
                        gear: self.int.gear(),
                        reason: if self.int.governing(m) {
                            Reason::MotorSpeedGoverned
                        } else {
                            Reason::None
                        },
                        accel_v_est_rad_s2: a_v,
                        slip_rate_est_rad_s2: 0.0,
                        demand_tracked_nm: 0.0,
                        shift: ShiftInfo::NONE,
                        estimate: Some(self.paper.estimated()),
                    };
                    (cmd, tel)
                }
                Step::Failed => {
                    self.paper.observe(m, None, &self.act);
                    self.neutral = Some((crate::monitor::Fault::Response, m.t_s, self.last));
                    self.end_shift(m.t_s);
                    self.neutral_step(m)
                }
                Step::Done => {
                    self.end_shift(m.t_s);
                    self.paper
                        .step(m, &Self::drive_demand(d.drive_torque_nm, None))
                }
            },
            _ => {
                let (cmd, tel) = self
                    .paper
                    .step(m, &Self::drive_demand(d.drive_torque_nm, Some(self.to)));
                if self.paper.phase() == Phase::Drive || self.paper.fault().is_some() {
                    self.end_shift(m.t_s);
                }
                (cmd, tel)
            }
        }
    }

    /// In drive the tracked torque is what the engaged gear can deliver
    /// ([`crate::limits::MotorLimits::bound_drive`]), so that a driver's anti-windup sees the
    /// limit. The paper's controller bounds it so itself, at the same estimate, so this is a
    /// guard only (it never changes what the paper's controller reported).
    fn bound_tracked(&self, m: &Measurement, a_v: f64, tel: &mut Telemetry) {
        if tel.phase != Phase::Drive {
            return;
        }
        let k = crate::limits::DriveInGear {
            ratio: self.ratio[tel.gear.index()],
            eta: self.eta,
            j_m_kg_m2: self.j_m,
            omega_m_rad_s: m.omega_m_rad_s,
            omega_v_rad_s: m.omega_v_rad_s,
            accel_v_rad_s2: a_v,
        };
        let (t, why) = self.limits.bound_drive(&k, tel.demand_tracked_nm);
        tel.demand_tracked_nm = t;
        if let Some(why) = why
            && tel.reason == Reason::None
        {
            tel.reason = why;
        }
    }

    /// The controlled neutral after a fault with no clutch clamped: motor torque to zero and
    /// the capacities ramped to zero ([`crate::paper::fault`]).
    fn neutral_step(&mut self, m: &Measurement) -> (Command, Telemetry) {
        let Some((f, t0, from)) = self.neutral else {
            return (self.last, Telemetry::drive(self.paper.gear()));
        };
        let x = ((m.t_s - t0) / crate::paper::fault::FAULT_RAMP_S).clamp(0.0, 1.0);
        let cmd = Command {
            motor_torque_nm: 0.0,
            capacity_nm: [
                from.capacity_nm[0] * (1.0 - x),
                from.capacity_nm[1] * (1.0 - x),
            ],
            brake_nm: 0.0,
        };
        let tel = Telemetry {
            phase: Phase::FaultNeutral,
            gear: self.paper.gear(),
            reason: crate::paper::fault::reason(f),
            accel_v_est_rad_s2: self.paper.estimate_now().accel_v_rad_s2,
            slip_rate_est_rad_s2: 0.0,
            demand_tracked_nm: 0.0,
            shift: ShiftInfo::NONE,
            estimate: Some(self.paper.estimated()),
        };
        (cmd, tel)
    }

    fn end_shift(&mut self, t_s: f64) {
        self.manager.shift_ended(t_s);
        self.t_end_s = t_s;
        self.kind = ShiftKind::None;
        self.kind_reason = KindReason::None;
        self.decision = Decision::None;
    }

    fn start_interrupted(&mut self, m: &Measurement) {
        self.int.start(m.t_s, self.paper.gear());
        // The ramp-down's first sample: the sequencer computes it.
    }
}

impl Controller for AutoShift {
    fn step(&mut self, m: &Measurement, d: &Demand) -> (Command, Telemetry) {
        // The paper controller's estimate of the last sample: its estimator is stepped inside
        // its own step (or, while this shift commands, its observation), which comes later.
        let a_v = self.paper.estimate_now().accel_v_rad_s2;
        let in_shift = self.kind != ShiftKind::None;
        let (cmd, mut tel) = if self.neutral.is_some() {
            self.neutral_step(m)
        } else if in_shift {
            self.shift_step(m, d, a_v)
        } else if self.paper.fault().is_some() || !d.drive_torque_nm.is_finite() {
            // After a fault no more shifts: the paper's controller runs its reaction.
            self.paper
                .step(m, &Self::drive_demand(d.drive_torque_nm, None))
        } else {
            // The estimate starts once the acceleration estimate and the modelled motor torque
            // have settled from the first command: five of the slower time constant.
            let t0 = *self.t_first_s.get_or_insert(m.t_s);
            // ...and again after each shift, whose transients it would otherwise take in.
            let settled = m.t_s - t0 >= self.settle_s && m.t_s - self.t_end_s >= self.settle_s;
            if settled && self.paper.phase() == Phase::Drive {
                let motor = self.act.motor_nm(m.t_s);
                self.manager
                    .observe_drive(m.t_s, self.paper.gear(), motor, a_v, m.omega_v_rad_s);
            }
            let mut wish = self.manager.decide(
                m.t_s,
                self.paper.gear(),
                m.omega_m_rad_s,
                m.omega_v_rad_s,
                d.drive_torque_nm,
                d.target_gear,
            );
            if self.brake.holding() {
                // Stopped and held against a roll-back: the drive is losing, no shift starts.
                wish.to = None;
            }
            self.decision = wish.decision;
            match wish.to {
                None => {
                    let (cmd, mut tel) = self
                        .paper
                        .step(m, &Self::drive_demand(d.drive_torque_nm, None));
                    self.bound_tracked(m, a_v, &mut tel);
                    (cmd, tel)
                }
                Some(to) => {
                    let (kind, why) =
                        self.manager
                            .kind(m.omega_m_rad_s, m.omega_v_rad_s, to, d.drive_torque_nm);
                    self.kind = kind;
                    self.kind_reason = why;
                    self.to = to;
                    if kind == ShiftKind::Interrupted {
                        self.start_interrupted(m);
                        self.shift_step(m, d, a_v)
                    } else {
                        let (cmd, tel) = self
                            .paper
                            .step(m, &Self::drive_demand(d.drive_torque_nm, Some(to)));
                        if self.paper.phase() == Phase::Drive {
                            // Refused (the telemetry's reason says why): wait a dwell time.
                            self.end_shift(m.t_s);
                            self.decision = Decision::Refused;
                        }
                        (cmd, tel)
                    }
                }
            }
        };
        let clamped =
            self.kind == ShiftKind::None && self.neutral.is_none() && self.paper.clamped();
        // (The interrupted shift's motor turns free toward the new gear: the motor alone is
        // governed then, by the interrupted shift's own governor.)
        let guarded = self.kind != ShiftKind::Interrupted && self.neutral.is_none();
        let mut i = self
            .paper
            .brake_inputs(m, d.drive_torque_nm, clamped, guarded);
        i.safe_stop |= self.neutral.is_some();
        i.fault |= self.neutral.is_some();
        let (brake_nm, cause) = self.brake.step(&i);
        self.paper.brake.holding = self.brake.holding();
        self.paper.brake.model.command(m.t_s, brake_nm);
        crate::paper::brake_reason(&mut tel, cause);
        let cmd = Command { brake_nm, ..cmd };
        self.act.record(m.t_s, &cmd);
        self.last = cmd;
        tel.shift = ShiftInfo {
            kind: self.kind,
            decision: self.decision,
            kind_reason: self.kind_reason,
            resistance_grade_percent: self.manager.resistance_grade_percent(),
        };
        (cmd, tel)
    }
}
