//! The controller's reaction to a latched sensor fault ([`crate::monitor`]).
//!
//! | fault | when detected | reaction (phase) |
//! | --- | --- | --- |
//! | one speed sensor lost (range, rate) | in drive, or in a shift before the torque handover | `fault-limp`: back to (or stay in) the off-going gear, its clutch clamped, the other open; the lost speed is substituted from the other through that gear's ratio; the demand is tracked; no more shifts |
//! | one speed sensor lost | in a shift after the handover | `fault-neutral`: motor torque to zero, both clutch capacities ramped to zero over [`FAULT_RAMP_S`] (the carrying gear's from the torque it carries): a controlled neutral |
//! | speeds disagree with the clamped gear | in drive | `fault-torque-off`: the motor torque ramped to zero over [`FAULT_RAMP_S`], the gear's clutch declutched, its capacity ramped to zero from the torque it carries over the same time; no more shifts |
//! | the motor does not respond as modelled | in a shift before the handover | `fault-limp`, the motor speed taken from the output speed through the off-going gear |
//! | the motor does not respond as modelled | in a shift after the handover | `fault-neutral` |
//! | a clutch the model has open holds (stuck closed, dragging) | in a shift ([`crate::monitor`]'s release check), or just after its lock-up (`paper/drag.rs`) | `fault-limp` in that clutch's gear, which is never commanded closed beyond what it must carry |
//!
//! The limp's law is in `paper/limp.rs`. None of the reactions closes the second clutch,
//! reverses the motor torque against the demand, or lifts the speed governor.

use super::state::{Limp, Normal, Reaction, State, Transition};
use super::{PaperController, limp};
use crate::monitor::Fault;
use crate::{Command, Demand, Measurement, Reason, Telemetry};

/// Ramp time of the fault reactions that take the torque away \[s\].
pub const FAULT_RAMP_S: f64 = 0.5;

/// The reason that names a fault.
pub fn reason(f: Fault) -> Reason {
    match f {
        Fault::MotorSensor => Reason::FaultMotorSensor,
        Fault::OutputSensor => Reason::FaultOutputSensor,
        Fault::Mismatch => Reason::FaultSpeedMismatch,
        Fault::Response => Reason::FaultMotorResponse,
        Fault::ClutchHolds(_) => Reason::FaultClutchHolds,
    }
}

/// Chooses the reaction to `f`, newly latched at `t_s`, and starts it.
pub(super) fn enter(ctl: &mut PaperController, f: Fault, t_s: f64) {
    if ctl.fault_load_nm.is_none() && ctl.now.load_nm.is_finite() {
        ctl.fault_load_nm = Some(ctl.now.load_nm);
    }
    let (to, gear) = match f {
        Fault::Mismatch => (
            Reaction::TorqueOff {
                from: torque_off(ctl),
            },
            ctl.gear,
        ),
        // The machine is in the gear whose clutch holds, whatever was commanded: drive in it
        // (before or after the handover alike); taking the torque away would leave that clutch
        // braking the wheels. That clutch is not commanded closed: if it is stuck, the command
        // changes nothing; if it is not (a motor far slower than modelled looks the same at
        // first), it must not grab while the motor still lags.
        Fault::ClutchHolds(g) => (Reaction::Limp(Limp::start(true, false)), g),
        _ if ctl.state.after_handover() || ctl.state.is(Normal::Clamp) => (
            Reaction::Neutral {
                from: declutched(ctl),
            },
            ctl.gear,
        ),
        _ => (
            Reaction::Limp(Limp::start(false, ctl.state.clamped())),
            ctl.gear,
        ),
    };
    ctl.apply(Transition::React { to, gear }, t_s);
}

/// One sample of the reaction in progress (entered by [`enter`] when the fault latched).
pub(super) fn step(
    ctl: &mut PaperController,
    f: Fault,
    m: &Measurement,
    d: &Demand,
    tel: &mut Telemetry,
) -> Command {
    tel.reason = reason(f);
    let x = ((m.t_s - ctl.times.phase_s) / FAULT_RAMP_S).clamp(0.0, 1.0);
    match ctl.state {
        State::Reaction(Reaction::Neutral { from }) => Command {
            motor_torque_nm: 0.0,
            capacity_nm: [
                from.capacity_nm[0] * (1.0 - x),
                from.capacity_nm[1] * (1.0 - x),
            ],
            brake_nm: 0.0,
        },
        State::Reaction(Reaction::TorqueOff { from }) => {
            let mut caps = [0.0; 2];
            let k = ctl.gear.index();
            caps[k] = from.capacity_nm[k] * (1.0 - x);
            Command {
                motor_torque_nm: governed(ctl, m, from.motor_torque_nm * (1.0 - x)),
                capacity_nm: caps,
                brake_nm: 0.0,
            }
        }
        _ => match limp::step(ctl, f, m, d, tel) {
            limp::Outcome::Command(cmd) => cmd,
            limp::Outcome::TorqueOff => torque_off_from_now(ctl, m.t_s),
        },
    }
}

/// `motor_nm` under the speed governor, in the clamped gear: with the torque off, a machine
/// rolling down a grade (forward or back) drives the motor through that gear, and the
/// governor brakes it at the speed limit. It watches the motor's own reading (the speeds
/// disagree with the gear: the output's, through a clutch that may slip or be lost, is no
/// measure of the motor; a stuck motor reading is caught as such before it gets here), the
/// output's through the gear only if that is lost; with both lost, none.
fn governed(ctl: &PaperController, m: &Measurement, motor_nm: f64) -> f64 {
    let r = ctl.k.ratio[ctl.gear.index()];
    // With both readings lost there is no speed to govern at (a dead-reckoned estimate drifts
    // without bound): the ramp to zero as it is, the service brake stopping the machine.
    let w = if ctl.monitor.blind() {
        f64::NAN
    } else if m.omega_m_rad_s.is_finite() {
        m.omega_m_rad_s
    } else {
        r * m.omega_v_rad_s
    };
    if !w.is_finite() {
        return motor_nm;
    }
    let t = ctl.k.limits.torque_max_at(w);
    let fade = crate::limits::governor_fade(ctl.k.limits.speed_max_rad_s, libm::fabs(w));
    let (lo, hi) = crate::limits::governed_range(t, fade, w);
    motor_nm.clamp(lo, hi)
}

/// Escalates the limp reaction to `fault-torque-off` at `t_s`: the ramp to zero starts from
/// the command in force, the limp gear's clutch clamped.
fn torque_off_from_now(ctl: &mut PaperController, t_s: f64) -> Command {
    let from = torque_off(ctl);
    let to = Reaction::TorqueOff { from };
    ctl.apply(Transition::React { to, gear: ctl.gear }, t_s);
    from
}

/// `fault-torque-off` from the command in force, in the gear that carries the drive: the
/// motor's torque ramps to zero from it, and the gear's clutch declutches, its capacity
/// ramped to zero from the torque it carries ([`carried_nm`]). A clutch left clamped while
/// the service brake stops the machine couples the motor's inertia to the wheels: its torque
/// `eta R_k J_m R_k |a|` drives them against the brake, in gear 1 of the 10 t machine twice the
/// demand through most of the stop (`eta J_m R_1²` exceeds the vehicle's inertia), with the
/// brake's load doubled. Declutched, the drive torque falls to zero over the ramp (once the
/// clutch's actuator has brought it down from its clamp), as wheel loaders declutch under hard
/// braking; the motor's torque ramps down with the clutch's capacity, never above it.
/// Returns the command the ramps start from.
fn torque_off(ctl: &PaperController) -> Command {
    let mut from = declutched(ctl);
    from.capacity_nm[ctl.gear.other().index()] = 0.0;
    // The motor's ramp starts no higher than the clutch's: a motor torque above what the
    // declutching clutch transmits would speed the unloaded motor up (with both readings lost
    // on a 25 % downhill, from 351 to 420 rad/s, past its limit, with no speed to govern at).
    let c = from.capacity_nm[ctl.gear.index()];
    from.motor_torque_nm = from.motor_torque_nm.clamp(-c, c);
    from
}

/// The command in force with the capacity of the gear that carries the drive brought down to
/// the torque its clutch carries ([`carried_nm`]): the ramps of `fault-torque-off` and
/// `fault-neutral` start from it, so that they let go of the wheels at once (a ramp from the
/// clamp would leave the clutch stuck, and the motor's inertia coupled, for most of it).
fn declutched(ctl: &PaperController) -> Command {
    let mut from = ctl.last;
    let k = ctl.gear.index();
    from.capacity_nm[k] = carried_nm(ctl).min(from.capacity_nm[k]).min(ctl.k.clamp_nm);
    from
}

/// The torque the clutch of the gear that carries the drive transmits, from the modelled
/// motor torque and the estimated acceleration, `|T_m - J_m R_k a_v|`, or its modelled
/// capacity if that is less (a clutch that slips carries its capacity) \[N·m\].
fn carried_nm(ctl: &PaperController) -> f64 {
    let t_s = ctl.t_last_s.unwrap_or(0.0);
    let carried = ctl.carried_stuck_nm(t_s);
    let cap = ctl.act.capacity_nm(ctl.gear.index(), t_s);
    if carried.is_finite() {
        carried.min(cap)
    } else {
        cap
    }
}
