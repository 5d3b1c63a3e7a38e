//! The phase selector: which phase, and the torque generator's commands for it.
//!
//! Transitions are decided on the measurements of the present sample, then the commands are
//! those of the (possibly new) phase. At most one transition happens per sample.

use super::generator::{
    Sample, bound_shift_motor, critically_damped, drive_motor, slip_motor, slip_rate,
    tracking_capacity,
};
use super::{PaperController, constants as c};
use crate::detect::lock_seen;
use crate::{Command, Demand, Gear, Measurement, Phase, Reason, Telemetry};

pub(super) fn step(
    ctl: &mut PaperController,
    m: &Measurement,
    d: &Demand,
    accel_v: f64,
    tel: &mut Telemetry,
) -> Command {
    let k = ctl.k;
    let s = Sample::new(
        &k,
        &ctl.act,
        m.t_s,
        m.omega_m_rad_s,
        m.omega_v_rad_s,
        accel_v,
    );
    let off = ctl.gear;
    let on = off.other();
    let upshift = off == Gear::First;

    // Transitions.
    let prev_phase = ctl.phase;
    match ctl.phase {
        Phase::Drive | Phase::Safe => {
            ctl.phase = Phase::Drive;
            if let Some(to) = d.target_gear.filter(|g| *g != ctl.gear) {
                if d.drive_torque_nm <= 0.0 {
                    tel.reason = Reason::ShiftNeedsPositiveDemand;
                } else if to == Gear::First
                    && k.ratio[0] * m.omega_v_rad_s
                        > c::DOWNSHIFT_SPEED_FRACTION * k.limits.speed_max_rad_s
                {
                    tel.reason = Reason::DownshiftWouldOverspeed;
                } else {
                    ctl.phase = if to == Gear::Second {
                        Phase::TorqueRelease
                    } else {
                        Phase::P0FirstFast
                    };
                }
            }
        }
        _ => {
            if d.target_gear.is_some_and(|g| g != on) && ctl.phase != Phase::Clamp {
                tel.reason = Reason::ShiftInProgress;
            }
        }
    }
    if ctl.phase != Phase::Drive && prev_phase != ctl.phase {
        enter(ctl, ctl.phase, m.t_s);
    }

    // The drive torque tracked during a shift, bounded by the motor.
    let demand = d.drive_torque_nm.max(0.0);
    let tracked = if ctl.phase == Phase::Drive || ctl.phase == Phase::Clamp {
        d.drive_torque_nm
    } else {
        let (held_gear, motor_avail) = match ctl.phase {
            // The downshift's off-going clutch must hold its capacity up to the low gear's speed.
            Phase::P0FirstFast | Phase::P1FirstSmooth => (
                Gear::Second,
                k.limits
                    .torque_max_at(k.ratio[0] * m.omega_v_rad_s + c::CROSS_SHIFT_SLIP_RAD_S),
            ),
            _ => (if upshift { on } else { Gear::First }, s.motor_max_nm),
        };
        let bound = c::MOTOR_MARGIN * motor_avail * k.eta * k.ratio[held_gear.index()];
        if demand > bound {
            tel.reason = Reason::DemandBoundedByMotor;
            bound
        } else {
            demand
        }
    };
    tel.demand_tracked_nm = tracked;

    let c_off = tracking_capacity(&k, off, tracked);
    let c_on = tracking_capacity(&k, on, tracked);
    let t_next = m.t_s + k.period_s;
    let deadbeat = |ctl: &PaperController, g: Gear, target: f64| {
        ctl.act
            .deadbeat_capacity(g.index(), m.t_s, target)
            .clamp(0.0, k.clamp_nm)
    };
    let handover = |ctl: &PaperController, t: f64| {
        let span = c::HANDOVER_THETA_C * k.theta_c[on.index()];
        (1.0 - (t - ctl.t_phase_s) / span).clamp(0.0, 1.0)
    };
    let released = |g: Gear, target: f64| {
        s.capacity[g.index()] <= target * (1.0 + c::RELEASE_TOLERANCE) + 1.0
            || s.slip[g.index()] >= 0.5 * c::TORQUE_PHASE_SLIP_RAD_S
    };
    let emptied = |ctl: &PaperController| {
        handover(ctl, m.t_s) == 0.0 && s.capacity[off.index()] <= c::EMPTY_FRACTION * c_off + 0.5
    };
    let s_on = s.slip[on.index()];
    let s_off = s.slip[off.index()];
    let rate_on = slip_rate(&k, &s, on);
    let two_theta = 2.0 * k.theta_m;
    let lock_rate = 0.3 * libm::fabs(k.gamma_22) * k.period_s;
    let locked = s_on <= 0.0 || lock_seen(s_on, ctl.last_slip_rad_s[on.index()], lock_rate);

    // One transition out of a shift phase, on this sample's measurements.
    let next = match ctl.phase {
        Phase::TorqueRelease if released(off, c_off) => Some(Phase::TorqueSlip),
        Phase::TorqueSlip if s_off >= 0.5 * c::TORQUE_PHASE_SLIP_RAD_S => {
            Some(Phase::TorqueHandover)
        }
        Phase::TorqueHandover if emptied(ctl) => Some(Phase::InertiaFast),
        Phase::InertiaFast if s_on + two_theta * rate_on <= k.omega0_second => {
            Some(Phase::InertiaSmooth)
        }
        Phase::InertiaSmooth if s_on <= c::FORCED_SLIP_RAD_S => Some(Phase::InertiaForced),
        Phase::P0FirstFast if !ctl.substep_done && released(off, c_off) => {
            ctl.substep_done = true;
            None
        }
        Phase::P0FirstFast if ctl.substep_done && s_on + two_theta * rate_on >= k.omega0_first => {
            Some(Phase::P1FirstSmooth)
        }
        Phase::P1FirstSmooth if s_on >= c::CROSS_SHIFT_SLIP_RAD_S => Some(Phase::P2SecondFast),
        Phase::P2SecondFast if !ctl.substep_done && emptied(ctl) => {
            ctl.substep_done = true;
            None
        }
        Phase::P2SecondFast
            if ctl.substep_done && s_on + two_theta * rate_on <= k.omega0_second =>
        {
            Some(Phase::P3SecondSmooth)
        }
        Phase::P3SecondSmooth if s_on <= c::FORCED_SLIP_RAD_S => Some(Phase::P4Forced),
        Phase::InertiaForced | Phase::P4Forced if locked => Some(Phase::Clamp),
        Phase::Clamp if s.capacity[ctl.gear.index()] >= c::CLAMP_DONE_FRACTION * k.clamp_nm => {
            Some(Phase::Drive)
        }
        _ => None,
    };
    if let Some(p) = next {
        if p == Phase::Clamp {
            // Lock-up seen: the oncoming gear now carries the drive.
            ctl.gear = on;
        }
        enter(ctl, p, m.t_s);
    }
    ctl.last_slip_rad_s = s.slip;

    // Commands of the phase.
    let (off, on) = (ctl.gear, ctl.gear.other());
    let mut caps = [0.0; 2];
    let motor = match ctl.phase {
        Phase::Drive | Phase::Safe | Phase::Clamp => {
            caps[ctl.gear.index()] = k.clamp_nm;
            drive_motor(&k, &s, ctl.gear, d.drive_torque_nm)
        }
        Phase::TorqueRelease => {
            caps[off.index()] = deadbeat(ctl, off, c_off);
            drive_motor(&k, &s, off, tracked)
        }
        Phase::TorqueSlip => {
            caps[off.index()] = deadbeat(ctl, off, c_off);
            let u = critically_damped(&k, s_off, c::TORQUE_PHASE_SLIP_RAD_S);
            slip_motor(&k, &ctl.act, &s, off, u, caps)
        }
        Phase::TorqueHandover => {
            let phi = handover(ctl, t_next);
            caps[off.index()] = deadbeat(ctl, off, phi * c_off);
            caps[on.index()] = deadbeat(ctl, on, (1.0 - phi) * c_on);
            let u = critically_damped(&k, s_off, c::TORQUE_PHASE_SLIP_RAD_S);
            slip_motor(&k, &ctl.act, &s, off, u, caps)
        }
        Phase::InertiaFast => {
            caps[on.index()] = deadbeat(ctl, on, c_on);
            bound_shift_motor(&s, c::SHIFT_MOTOR_TORQUE_MIN_NM)
        }
        Phase::InertiaSmooth | Phase::P3SecondSmooth => {
            caps[on.index()] = deadbeat(ctl, on, c_on);
            let u = critically_damped(&k, s_on, k.omega0_second);
            slip_motor(&k, &ctl.act, &s, on, u, caps)
        }
        Phase::InertiaForced | Phase::P4Forced => {
            caps[on.index()] = deadbeat(ctl, on, c_on);
            slip_motor(&k, &ctl.act, &s, on, k.gamma_22 / k.theta_m, caps)
        }
        Phase::P0FirstFast if !ctl.substep_done => {
            caps[off.index()] = deadbeat(ctl, off, c_off);
            drive_motor(&k, &s, off, tracked)
        }
        Phase::P0FirstFast => {
            caps[off.index()] = deadbeat(ctl, off, c_off);
            bound_shift_motor(&s, s.motor_max_nm)
        }
        Phase::P1FirstSmooth => {
            caps[off.index()] = deadbeat(ctl, off, c_off);
            let u = critically_damped(&k, s_on, k.omega0_first);
            slip_motor(&k, &ctl.act, &s, on, u, caps)
        }
        Phase::P2SecondFast if !ctl.substep_done => {
            let phi = handover(ctl, t_next);
            caps[off.index()] = deadbeat(ctl, off, phi * c_off);
            caps[on.index()] = deadbeat(ctl, on, (1.0 - phi) * c_on);
            let u = critically_damped(&k, s_on, c::CROSS_SHIFT_SLIP_RAD_S);
            slip_motor(&k, &ctl.act, &s, on, u, caps)
        }
        Phase::P2SecondFast => {
            caps[on.index()] = deadbeat(ctl, on, c_on);
            bound_shift_motor(&s, c::SHIFT_MOTOR_TORQUE_MIN_NM)
        }
        Phase::Overlap | Phase::Sync => {
            // Phases of the open-loop baseline; never entered here.
            caps[ctl.gear.index()] = k.clamp_nm;
            drive_motor(&k, &s, ctl.gear, d.drive_torque_nm)
        }
    };
    tel.slip_rate_est_rad_s2 = if ctl.phase == Phase::Drive {
        0.0
    } else {
        slip_rate(&k, &s, on)
    };
    Command {
        motor_torque_nm: motor,
        capacity_nm: caps,
    }
}

fn enter(ctl: &mut PaperController, p: Phase, t_s: f64) {
    ctl.phase = p;
    ctl.t_phase_s = t_s;
    ctl.substep_done = false;
}
