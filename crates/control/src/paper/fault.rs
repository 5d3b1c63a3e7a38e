//! The controller's reaction to a latched sensor fault ([`crate::monitor`]).
//!
//! | fault | when detected | reaction (phase) |
//! | --- | --- | --- |
//! | one speed sensor lost (range, rate) | in drive, or in a shift before the torque handover | `fault-limp`: back to (or stay in) the off-going gear, its clutch clamped, the other open; the lost speed is substituted from the other through that gear's ratio; the demand is tracked; no more shifts |
//! | one speed sensor lost | in a shift after the handover | `fault-neutral`: motor torque to zero, both clutch capacities ramped to zero over [`FAULT_RAMP_S`]: a controlled neutral |
//! | speeds disagree with the clamped gear | in drive | `fault-torque-off`: stay in gear, clutch clamped, the motor torque ramped to zero over [`FAULT_RAMP_S`]; no more shifts |
//! | the motor does not respond as modelled | in a shift before the handover | `fault-limp`, the motor speed taken from the output speed through the off-going gear |
//! | the motor does not respond as modelled | in a shift after the handover | `fault-neutral` |
//!
//! None of them closes the second clutch, reverses the motor torque against the demand, or
//! lifts the speed governor.

use super::PaperController;
use crate::monitor::Fault;
use crate::{Command, Demand, Measurement, Phase, Reason, Telemetry};

/// Ramp time of the fault reactions that take the torque away \[s\].
pub const FAULT_RAMP_S: f64 = 0.5;

/// The reason that names a fault.
pub fn reason(f: Fault) -> Reason {
    match f {
        Fault::MotorSensor => Reason::FaultMotorSensor,
        Fault::OutputSensor => Reason::FaultOutputSensor,
        Fault::Mismatch => Reason::FaultSpeedMismatch,
        Fault::Response => Reason::FaultMotorResponse,
    }
}

/// Chooses the reaction to `f`, newly latched at `t_s`.
pub(super) fn enter(ctl: &mut PaperController, f: Fault, t_s: f64) {
    let phase = match f {
        Fault::Mismatch => Phase::FaultTorqueOff,
        _ if ctl.after_handover() || ctl.phase == Phase::Clamp => Phase::FaultNeutral,
        _ => Phase::FaultLimp,
    };
    ctl.phase = phase;
    ctl.t_phase_s = t_s;
    ctl.fault_from = ctl.last;
    ctl.recovering = false;
    ctl.limp_engaging = true;
}

/// One sample of the reaction in progress.
pub(super) fn step(
    ctl: &mut PaperController,
    f: Fault,
    m: &Measurement,
    d: &Demand,
    tel: &mut Telemetry,
) -> Command {
    tel.reason = reason(f);
    let x = ((m.t_s - ctl.t_phase_s) / FAULT_RAMP_S).clamp(0.0, 1.0);
    let from = ctl.fault_from;
    match ctl.phase {
        Phase::FaultNeutral => Command {
            motor_torque_nm: 0.0,
            capacity_nm: [
                from.capacity_nm[0] * (1.0 - x),
                from.capacity_nm[1] * (1.0 - x),
            ],
        },
        Phase::FaultTorqueOff => {
            let mut caps = [0.0; 2];
            caps[ctl.gear.index()] = ctl.k.clamp_nm;
            Command {
                motor_torque_nm: from.motor_torque_nm * (1.0 - x),
                capacity_nm: caps,
            }
        }
        _ => limp(ctl, f, m, d, tel),
    }
}

/// Drive in the engaged gear on one sensor: the other speed follows from the clamped gear.
fn limp(
    ctl: &mut PaperController,
    f: Fault,
    m: &Measurement,
    d: &Demand,
    tel: &mut Telemetry,
) -> Command {
    let r = ctl.k.ratio[ctl.gear.index()];
    let sub = match f {
        // The motor's reading is lost: it follows from the output through the clamped gear.
        Fault::MotorSensor => Measurement {
            omega_m_rad_s: r * m.omega_v_rad_s,
            ..*m
        },
        Fault::OutputSensor => Measurement {
            omega_v_rad_s: m.omega_m_rad_s / r,
            ..*m
        },
        // An actuator, or the motor's reading, does not respond as modelled: both readings are
        // kept (the governor must see a motor that runs away), and the limp gear is watched.
        _ => *m,
    };
    if f == Fault::Response && !ctl.limp_engaging {
        // The limp gear's clutch must hold: if it slips beyond the cross-check's tolerance
        // (its capacity is gone), drive torque in it is no longer possible: take it off.
        let err = libm::fabs(m.omega_m_rad_s - r * m.omega_v_rad_s);
        let tol = crate::monitor::CROSS_TOL_RAD_S
            .max(crate::monitor::CROSS_TOL_REL * libm::fabs(m.omega_m_rad_s));
        if err > 3.0 * tol {
            return torque_off_from_now(ctl, m.t_s);
        }
    }
    // The reading the limp drives on must stay plausible too: a second sensor lost (not
    // finite, or jumping faster than the wheels can) leaves nothing to drive on, so the torque
    // goes off in gear.
    let w_v = sub.omega_v_rad_s;
    let jump = ctl.limp_last.is_some_and(|(t0, w0)| {
        let dt = sub.t_s - t0;
        dt > 0.0 && libm::fabs(w_v - w0) > ctl.monitor.output_rate_max() * dt + 0.05 / r
    });
    if !sub.is_finite() || jump {
        return torque_off_from_now(ctl, m.t_s);
    }
    ctl.limp_last = Some((sub.t_s, w_v));
    if !d.drive_torque_nm.is_finite() {
        let mut caps = [0.0; 2];
        caps[ctl.gear.index()] = ctl.k.clamp_nm;
        return Command {
            motor_torque_nm: 0.0,
            capacity_nm: caps,
        };
    }
    let a_v = ctl.accel.update(sub.t_s, sub.omega_v_rad_s);
    let rates = [0.0; 2];
    // The drive law of the selector's drive phase, on the substituted reading, with no shift.
    ctl.phase = Phase::Drive;
    let demand = Demand {
        drive_torque_nm: d.drive_torque_nm,
        target_gear: None,
    };
    let cmd = super::selector::step(ctl, &sub, &demand, a_v, rates, tel);
    ctl.phase = Phase::FaultLimp;
    // The fault is what the telemetry names, over any bound the drive law reported.
    tel.reason = reason(f);
    // The other clutch lets go first: re-clamping the limp gear while it still carries would
    // set one clutch against the other. Until its modelled capacity is below the opening
    // threshold the limp gear's clutch only carries the demand (its tracking capacity), and
    // the motor no more than that.
    let other = ctl.gear.other().index();
    let mut caps = [0.0; 2];
    let tracking = libm::fabs(d.drive_torque_nm) / (ctl.k.eta * r);
    ctl.limp_engaging = ctl.act.capacity_nm(other, m.t_s) > crate::interrupted::OPEN_NM;
    caps[ctl.gear.index()] = if ctl.limp_engaging {
        tracking.min(ctl.k.clamp_nm)
    } else {
        ctl.k.clamp_nm
    };
    let motor = if ctl.limp_engaging {
        cmd.motor_torque_nm.clamp(-tracking, tracking)
    } else {
        cmd.motor_torque_nm
    };
    Command {
        motor_torque_nm: motor,
        capacity_nm: caps,
    }
}

/// Escalates the limp reaction to `fault-torque-off` at `t_s`: the ramp to zero starts from
/// the command in force, the limp gear's clutch clamped.
fn torque_off_from_now(ctl: &mut PaperController, t_s: f64) -> Command {
    ctl.phase = Phase::FaultTorqueOff;
    ctl.t_phase_s = t_s;
    ctl.fault_from = ctl.last;
    let mut caps = [0.0; 2];
    caps[ctl.gear.index()] = ctl.k.clamp_nm;
    Command {
        motor_torque_nm: ctl.last.motor_torque_nm,
        capacity_nm: caps,
    }
}
