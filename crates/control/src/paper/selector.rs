//! The phase selector: which phase, and the torque generator's commands for it.
//!
//! Transitions are decided on the measurements of the present sample, then the commands are
//! those of the (possibly new) phase. At most one transition happens per sample.

use super::generator::{
    Sample, bound_shift_motor, critically_damped, critically_damped_at, drive_motor,
    drive_motor_led, slip_motor, slip_rate, tracking_capacity,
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
    let deadbeat = |ctl: &PaperController, g: Gear, target: f64| {
        ctl.act
            .deadbeat_capacity(g.index(), m.t_s, target)
            .clamp(0.0, k.clamp_nm)
    };
    let released = |g: Gear, target: f64| {
        s.capacity[g.index()] <= target * (1.0 + c::RELEASE_TOLERANCE) + 1.0
            || s.slip[g.index()] >= 0.5 * c::TORQUE_PHASE_SLIP_RAD_S
    };
    let emptied = |ctl: &PaperController| {
        ctl.substep_target_zero && s.capacity[off.index()] <= c::EMPTY_FRACTION * c_off + 0.5
    };
    let s_on = s.slip[on.index()];
    let s_off = s.slip[off.index()];
    let rate_on = slip_rate(&k, &s, on);
    let rate_off = slip_rate(&k, &s, off);
    let wn_fast = c::TORQUE_PHASE_BANDWIDTH_FACTOR / (2.0 * k.theta_m);
    let slip_target = torque_phase_slip(&k, &s, c_on, on);
    let two_theta = 2.0 * k.theta_m;
    let lock_rate = 0.3 * libm::fabs(k.gamma_22) * k.period_s;
    let locked = s_on <= 0.0 || lock_seen(s_on, ctl.last_slip_rad_s[on.index()], lock_rate);

    // One transition out of a shift phase, on this sample's measurements.
    let next = match ctl.phase {
        Phase::TorqueRelease if released(off, c_off) => Some(Phase::TorqueSlip),
        Phase::TorqueSlip if s_off >= c::HANDOVER_START_FRACTION * slip_target => {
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
            drive_motor_led(&k, &s, ctl.gear, d.drive_torque_nm)
        }
        Phase::TorqueRelease => {
            caps[off.index()] = deadbeat(ctl, off, c_off);
            drive_motor(&k, &s, off, tracked)
        }
        Phase::TorqueSlip => {
            caps[off.index()] = deadbeat(ctl, off, c_off);
            let u = critically_damped_at(&k, s_off, rate_off, slip_target, wn_fast);
            slip_motor(&k, &ctl.act, &s, off, u, caps)
        }
        Phase::TorqueHandover => {
            let (motor, c) = handover(ctl, &k, &s, off, tracked, s_off, slip_target);
            caps = c;
            motor
        }
        Phase::InertiaFast => {
            caps = oncoming_alone(ctl, &k, &s, off, tracked);
            bound_shift_motor(&s, c::SHIFT_MOTOR_TORQUE_MIN_NM)
        }
        Phase::InertiaSmooth | Phase::P3SecondSmooth => {
            caps = oncoming_alone(ctl, &k, &s, off, tracked);
            let u = critically_damped(&k, s_on, k.omega0_second);
            slip_motor(&k, &ctl.act, &s, on, u, caps)
        }
        Phase::InertiaForced | Phase::P4Forced => {
            caps = oncoming_alone(ctl, &k, &s, off, tracked);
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
            // The downshift's cross-shift lowers the clutch torque, which the clutch
            // actuators limit: the clutches lead along a ramp and the motor follows with the
            // slip law (eq. torqueDesired), which includes their rate.
            caps = ramped_handover(ctl, &k, &s, off, tracked);
            let u = critically_damped(&k, s_on, c::CROSS_SHIFT_SLIP_RAD_S);
            slip_motor(&k, &ctl.act, &s, on, u, caps)
        }
        Phase::P2SecondFast => {
            caps = oncoming_alone(ctl, &k, &s, off, tracked);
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

/// Slip the upshift torque phase builds on the off-going clutch before and during the
/// handover: at least `Ω_tp`, and enough to pay for what the motor will lack while it takes
/// the oncoming clutch's torque over. That deficit is its lag, led down to
/// `theta_m / (1 + DRIVE_LEAD_GAIN)`, from the present torque to `c_on*`, plus, if the motor
/// cannot reach `c_on* + J_m R_1 â_v` at all, the shortfall over the time the off-going
/// clutch needs to empty (`theta_c ln(1/EMPTY_FRACTION)`); the slip is that deficit over
/// `J_m`, with a 30 % margin.
fn torque_phase_slip(
    k: &super::Constants,
    s: &super::generator::Sample,
    c_on: f64,
    on: Gear,
) -> f64 {
    let lag = k.theta_m / (1.0 + c::DRIVE_LEAD_GAIN) * (c_on - s.motor_nm).max(0.0);
    let shortfall = (c_on + k.j_m * k.ratio[0] * s.accel_v - s.motor_max_nm).max(0.0);
    let empty_s = k.theta_c[on.other().index()] * libm::log(1.0 / c::EMPTY_FRACTION);
    let bank = (lag + shortfall * empty_s) / k.j_m;
    c::TORQUE_PHASE_SLIP_RAD_S.max(1.3 * bank)
}

/// Capacity commands of a clutch-led handover: the off-going target falls linearly from
/// `c_off*` to zero over `HANDOVER_THETA_C theta_c` (`ctl.phi` from 1 to 0), and the oncoming
/// clutch completes what the off-going one will really carry one sample later, so that
/// `eta i_f (i_1 c_1 + i_2 c_2) = T_d*` holds even where the off-going actuator cannot follow
/// its ramp.
fn ramped_handover(
    ctl: &mut PaperController,
    k: &super::Constants,
    s: &super::generator::Sample,
    off: Gear,
    tracked: f64,
) -> [f64; 2] {
    let on = off.other();
    let span = c::HANDOVER_THETA_C * k.theta_c[off.index()];
    ctl.phi = (ctl.phi - k.period_s / span).max(0.0);
    if ctl.phi == 0.0 {
        ctl.substep_target_zero = true;
    }
    let off_target = ctl.phi * tracked / (k.eta * k.ratio[off.index()]);
    let off_cmd = ctl
        .act
        .deadbeat_capacity(off.index(), s.t_s, off_target)
        .clamp(0.0, k.clamp_nm);
    let off_next = ctl.act.predict_capacity(off.index(), s.t_s, off_cmd);
    let need = ((tracked / k.eta - k.ratio[off.index()] * off_next) / k.ratio[on.index()]).max(0.0);
    let mut caps = [0.0; 2];
    caps[off.index()] = off_cmd;
    caps[on.index()] = ctl
        .act
        .deadbeat_capacity(on.index(), s.t_s, need)
        .clamp(0.0, k.clamp_nm);
    caps
}

/// Capacity commands once the oncoming clutch carries the drive alone: the off-going one is
/// open, and the oncoming one completes what the off-going one's decaying residual still
/// transmits (in the direction of its slip), so that `T_d` stays on `T_d*`.
fn oncoming_alone(
    ctl: &PaperController,
    k: &super::Constants,
    s: &super::generator::Sample,
    off: Gear,
    tracked: f64,
) -> [f64; 2] {
    let on = off.other();
    let residual = ctl.act.predict_capacity(off.index(), s.t_s, 0.0);
    let sign = if s.slip[off.index()] < 0.0 { -1.0 } else { 1.0 };
    let need =
        ((tracked / k.eta - k.ratio[off.index()] * sign * residual) / k.ratio[on.index()]).max(0.0);
    let mut caps = [0.0; 2];
    caps[on.index()] = ctl
        .act
        .deadbeat_capacity(on.index(), s.t_s, need)
        .clamp(0.0, k.clamp_nm);
    caps
}

fn enter(ctl: &mut PaperController, p: Phase, t_s: f64) {
    ctl.phase = p;
    ctl.t_phase_s = t_s;
    ctl.substep_done = false;
    ctl.substep_target_zero = false;
    ctl.phi = 1.0;
}

/// Motor and capacity commands of a torque handover from the clutch of gear `off` to the
/// other, led by the motor (the torque generator's answer to the motor's lag and limits).
///
/// The motor is commanded toward what it must carry once the oncoming clutch has the whole
/// torque, `c_on* + J_m R â_v`, leading its lag like the drive law. The clutches then take
/// from it, at each sample, exactly the torque it will really give one sample later less what
/// keeps the regulated slip `s` moving toward `target` with time constant
/// `2 theta_m / TORQUE_PHASE_BANDWIDTH_FACTOR`:
///
/// `c_1 + c_2 = T̂_m(t + T) - J_m (R â_v + (target - s)/tau)`, and
/// `i_1 c_1 + i_2 c_2 = T_d* / (eta i_f)` (the wheel torque is tracked throughout).
///
/// So the handover goes as fast as the motor can take the torque over, never faster, and the
/// slip of the off-going clutch cannot be dragged to zero by a motor at its limit.
fn handover(
    ctl: &mut PaperController,
    k: &super::Constants,
    s: &super::generator::Sample,
    off: Gear,
    tracked: f64,
    slip: f64,
    target: f64,
) -> (f64, [f64; 2]) {
    let on = off.other();
    let (r_reg, i_off, i_on) = (k.ratio[0], k.ratio[off.index()], k.ratio[on.index()]);
    let c_on = tracked / (k.eta * i_on);
    let lead = |goal: f64| goal + c::DRIVE_LEAD_GAIN * (goal - s.motor_nm);
    let goal = c_on + k.j_m * r_reg * s.accel_v;
    let motor = bound_shift_motor(s, lead(goal));
    let motor_next = ctl
        .act
        .predict_motor(s.t_s, motor)
        .clamp(-s.motor_max_nm, s.motor_max_nm);
    let tau = 2.0 * k.theta_m / c::TORQUE_PHASE_BANDWIDTH_FACTOR;
    // The motor cannot carry the oncoming clutch's torque at all at this speed.
    let saturated = goal >= s.motor_max_nm;
    let sum = motor_next - k.j_m * (r_reg * s.accel_v + (target - slip) / tau);
    // Gearbox output torque to deliver, in units of clutch torque times total ratio.
    let g = tracked / k.eta;
    // c_on + c_off = sum, R_on c_on + R_off c_off = g.
    let on_t = (g - i_off * sum) / (i_on - i_off);
    let mut off_t = sum - on_t;
    if on_t < 0.0 {
        // The slip needs more than the motor gives: keep the off-going clutch on its own.
        off_t = g / i_off;
    }
    if off_t <= 0.0 || saturated {
        // Done, or the motor is at its limit and cannot take more: the off-going clutch is
        // emptied as fast as its actuator allows and the slip bank pays the motor's deficit.
        off_t = 0.0;
        ctl.substep_target_zero = true;
    }
    let off_cmd = ctl
        .act
        .deadbeat_capacity(off.index(), s.t_s, off_t.max(0.0))
        .clamp(0.0, k.clamp_nm);
    // The oncoming clutch completes what the off-going one will really carry next sample.
    let off_next = ctl.act.predict_capacity(off.index(), s.t_s, off_cmd);
    let on_need = ((g - i_off * off_next) / i_on).max(0.0);
    let mut caps = [0.0; 2];
    caps[off.index()] = off_cmd;
    caps[on.index()] = ctl
        .act
        .deadbeat_capacity(on.index(), s.t_s, on_need)
        .clamp(0.0, k.clamp_nm);
    (motor, caps)
}
