//! The torque generator: the motor and clutch commands for the state the selector chose.
//!
//! *Clutches.* While clutch k slips forward it transmits exactly its capacity, so the capacity
//! that delivers `T_d*` through gear k alone is `c_k* = T_d* / (eta R_k)`; during a handover
//! the two share it so that `eta i_f (i_1 c_1 + i_2 c_2) = T_d*` (paper eq. cp4_td). Commands
//! are the deadbeat inverse of the actuator lag
//! ([`crate::actuators::ActuatorModel::deadbeat_capacity`]).
//!
//! *Motor* (paper eq. ddws and torqueDesired). The slip `s` of the controlled clutch obeys
//! `s'' + s'/theta_m = u`, and the motor command that realises `u` is
//! `T_m' = T_c + J_m R â_v + theta_m (J_m u + T_c')` ([`slip_motor`]). The smooth phases use
//! the critically damped law ([`crate::laws`]); the forced phases a slip-rate loop
//! ([`forced_rate_loop`]); in gear the drive law ([`drive_motor`], [`drive_motor_led`]).
//!
//! Each law is a function of its own; [`commands`] picks the one of the state.

use super::engage::travel;
use super::sample::{Sample, sgn};
use super::state::{CrossShift, Forced, Handover, Normal};
use super::{Constants, ShiftTimes, constants as c};
use crate::actuators::ActuatorModel;
use crate::damping::DriveShaft;
use crate::landing::Engagement;
use crate::laws::{critically_damped, critically_damped_at};
use crate::{Command, Gear};

/// The commands of `state` at sample `s`, tracking `tracked` \[N·m\] at the wheels, with the
/// clutch of `gear` carrying the drive (the off-going one until lock-up); `shaft` is the drive
/// shaft's rate constraint, when the model has a shaft ([`crate::damping`]).
#[allow(clippy::too_many_arguments)]
pub(super) fn commands(
    k: &Constants,
    act: &ActuatorModel,
    state: &mut Normal,
    gear: Gear,
    times: &ShiftTimes,
    s: &Sample,
    tracked: f64,
    shaft: Option<&mut DriveShaft>,
) -> Command {
    let (off, on) = (gear, gear.other());
    let s_on = s.slip[on.index()];
    let s_off = s.slip[off.index()];
    let c_off = tracking_capacity(k, off, tracked);
    // Each clutch is commanded what makes it transmit its target, at its estimated gain.
    let deadbeat = |g: Gear, target: f64| command_for(k, act, s, g, target);
    let mut caps = [0.0; 2];
    // The rate constraint runs in drive and clamp only, and starts afresh from the motor's
    // torque each time they are entered.
    let mut shaft = shaft;
    if !matches!(state, Normal::Drive | Normal::Clamp)
        && let Some(sh) = shaft.take()
    {
        sh.release();
    }
    if k.engagement == Engagement::Landing
        && let Some(t) = travel(k, state, on)
    {
        let motor = match state {
            Normal::P0Fast | Normal::P1FirstSmooth => {
                caps[off.index()] = deadbeat(off, c_off);
                if matches!(state, Normal::P0Fast) {
                    t.bang_motor(s)
                } else {
                    slip_motor(k, act, s, on, t.landing_u(k, s), caps)
                }
            }
            _ => {
                caps = complement(k, act, s, off, 0.0, tracked);
                if matches!(state, Normal::InertiaFast | Normal::P2Fast) {
                    t.bang_motor(s)
                } else {
                    slip_motor(k, act, s, on, t.landing_u(k, s), caps)
                }
            }
        };
        return Command {
            motor_torque_nm: motor,
            capacity_nm: caps,
            brake_nm: 0.0,
        };
    }
    let motor = match state {
        Normal::Drive => {
            caps[off.index()] = k.clamp_nm;
            drive_in_gear(k, s, off, tracked, shaft)
        }
        Normal::Clamp => {
            caps[off.index()] = clamp(k, s, off, tracked, s.t_s - times.phase_s);
            drive_in_gear(k, s, off, tracked, shaft)
        }
        Normal::TorqueRelease | Normal::P0Release => {
            caps[off.index()] = release(k, act, s, off, c_off);
            drive_motor(k, s, off, tracked)
        }
        Normal::TorqueSlip => {
            caps[off.index()] = deadbeat(off, c_off);
            let target = torque_phase_slip(k, s, tracking_capacity(k, on, tracked), on);
            let wn = c::TORQUE_PHASE_BANDWIDTH_FACTOR / (2.0 * k.theta_m);
            let u = critically_damped_at(k.theta_m, s_off, slip_rate(s, off), target, wn);
            slip_motor(k, act, s, off, u, caps)
        }
        Normal::TorqueHandover(h) => {
            let target = torque_phase_slip(k, s, tracking_capacity(k, on, tracked), on);
            let (motor, c) = handover(k, act, s, off, tracked, target, times.phase_s, h);
            caps = c;
            motor
        }
        Normal::InertiaFast | Normal::P2Fast => {
            caps = complement(k, act, s, off, 0.0, tracked);
            fast_motor(k, s, on, s.t_s - times.request_s)
        }
        Normal::InertiaSmooth | Normal::P3SecondSmooth => {
            caps = complement(k, act, s, off, 0.0, tracked);
            let u = critically_damped(k.theta_m, s_on, k.omega0_second);
            slip_motor(k, act, s, on, u, caps)
        }
        Normal::InertiaForced(f) | Normal::P4Forced(f) => {
            caps = complement(k, act, s, off, 0.0, tracked);
            let u = forced_rate_loop(k, s, on, f);
            slip_motor(k, act, s, on, u, caps)
        }
        Normal::P0Fast => {
            caps[off.index()] = deadbeat(off, c_off);
            bound_shift_motor(s, s.motor_max_nm)
        }
        Normal::P1FirstSmooth => {
            caps[off.index()] = deadbeat(off, c_off);
            let u = critically_damped(k.theta_m, s_on, k.omega0_first);
            slip_motor(k, act, s, on, u, caps)
        }
        Normal::P2CrossShift(x) => {
            // The downshift's cross-shift lowers the clutch torque, which the clutch
            // actuators limit: the clutches lead along a ramp and the motor follows with the
            // slip law (eq. torqueDesired), which includes their rate.
            caps = ramped_handover(k, act, s, off, tracked, x);
            let u = critically_damped(k.theta_m, s_on, c::CROSS_SHIFT_SLIP_RAD_S);
            slip_motor(k, act, s, on, u, caps)
        }
    };
    Command {
        motor_torque_nm: motor,
        capacity_nm: caps,
        brake_nm: 0.0,
    }
}

/// The capacity command that releases the clutch of gear `g`, still stuck, down to `target`
/// transmitted \[N·m\] without ever passing below it, whatever its actuator's true lag: as
/// fast as the actuator allows (the deadbeat command, clipped) while the modelled capacity is
/// above [`c::RELEASE_FAST_FACTOR`] times the target, then the target itself, which a
/// first-order lag approaches from above at its own pace. A deadbeat command all the way down
/// would pass below the target on an actuator faster than modelled, and the clutch would slip
/// away with less torque than the demand needs.
fn release(k: &Constants, act: &ActuatorModel, s: &Sample, g: Gear, target: f64) -> f64 {
    if s.transmitted(g.index()) > c::RELEASE_FAST_FACTOR * target {
        command_for(k, act, s, g, target)
    } else {
        (target / s.gain[g.index()]).clamp(0.0, k.clamp_nm)
    }
}

/// Capacity that delivers `drive_nm` at the wheels through gear `g` alone, `T_d / (eta R_g)`.
pub(super) fn tracking_capacity(k: &Constants, g: Gear, drive_nm: f64) -> f64 {
    drive_nm / (k.eta * k.ratio[g.index()])
}

/// Drive law in gear `g`: `T_d*/(eta R_g) + J_m R_g â_v`, bounded by the motor; with a
/// shaft in the model, the compliant law of [`crate::damping`] (the shaft carries the demand,
/// the inertia term at the acceleration that gives, the damping term).
pub(super) fn drive_motor(k: &Constants, s: &Sample, g: Gear, drive_nm: f64) -> f64 {
    let r = k.ratio[g.index()];
    let gain = crate::limits::wheel_gain(k.eta, r, drive_nm, s.omega_v);
    let t = match &s.shaft {
        Some(f) => f.drive_target(g, gain, k.j_m, r, drive_nm),
        None => drive_nm / gain + k.j_m * r * s.accel_v,
    };
    t.clamp(s.motor_min_nm, s.motor_max_nm)
}

/// The drive law in gear `g` in drive and clamp: [`drive_motor_led`], or with a shaft in the
/// model its target under the shaft's rate constraint (when that is the variant), starting
/// from the modelled motor torque, then led.
fn drive_in_gear(
    k: &Constants,
    s: &Sample,
    g: Gear,
    drive_nm: f64,
    shaft: Option<&mut DriveShaft>,
) -> f64 {
    let Some(sh) = shaft else {
        return drive_motor_led(k, s, g, drive_nm);
    };
    let r = k.ratio[g.index()];
    let gain = crate::limits::wheel_gain(k.eta, r, drive_nm, s.omega_v);
    let target = sh.constrain(
        g,
        gain,
        drive_nm,
        s.motor_nm,
        drive_motor(k, s, g, drive_nm),
    );
    (target + c::DRIVE_LEAD_GAIN * (target - s.motor_nm)).clamp(s.motor_min_nm, s.motor_max_nm)
}

/// The drive law with the motor lag compensated: the command leads the target by
/// `DRIVE_LEAD_GAIN` times the modelled error, `T_m' = T* + G (T* - T̂_m)`, so that the motor
/// settles with `theta_m / (1 + G)` instead of `theta_m` (after a lock-up, for instance).
pub(super) fn drive_motor_led(k: &Constants, s: &Sample, g: Gear, drive_nm: f64) -> f64 {
    let target = drive_motor(k, s, g, drive_nm);
    (target + c::DRIVE_LEAD_GAIN * (target - s.motor_nm)).clamp(s.motor_min_nm, s.motor_max_nm)
}

/// Motor command realising `s'' + s'/theta_m = u` for the slip of the clutch of gear `g`
/// (eq. ddws inverted): `T_m' = T_c + J_m R â_v + theta_m (J_m u + T_c')`, bounded by the
/// motor's limits (it may brake: the slip laws need that when the demand falls during a
/// shift). `cap_cmd` are the capacity commands of this sample, from which `T_c'` follows
/// through the actuator model.
pub(super) fn slip_motor(
    k: &Constants,
    act: &ActuatorModel,
    s: &Sample,
    g: Gear,
    u: f64,
    cap_cmd: [f64; 2],
) -> f64 {
    let r = k.ratio[g.index()];
    let mut tc_rate = 0.0;
    for (c, cmd) in cap_cmd.iter().enumerate() {
        tc_rate += sgn(s.slip[c]) * s.gain[c] * act.capacity_rate(c, s.t_s, *cmd);
    }
    let t = s.clutch_torque()
        + k.j_m * (r * s.accel_v - s.motor_dist)
        + k.theta_m * (k.j_m * u + tc_rate);
    t.clamp(s.motor_min_nm, s.motor_max_nm)
}

/// Bounds a motor command to the shift range.
pub(super) fn bound_shift_motor(s: &Sample, t: f64) -> f64 {
    t.clamp(
        c::SHIFT_MOTOR_TORQUE_MIN_NM.min(s.motor_max_nm),
        s.motor_max_nm,
    )
}

/// The estimated rate of the slip of the clutch of gear `g` ([`crate::estimator`]).
pub(super) fn slip_rate(s: &Sample, g: Gear) -> f64 {
    s.slip_rate[g.index()]
}

/// The capacity command that makes the clutch of gear `g` transmit `target` \[N·m\] one
/// sample later at its estimated gain: the deadbeat inverse of its actuator, clipped.
pub(super) fn command_for(
    k: &Constants,
    act: &ActuatorModel,
    s: &Sample,
    g: Gear,
    target: f64,
) -> f64 {
    act.deadbeat_capacity(g.index(), s.t_s, target / s.gain[g.index()])
        .clamp(0.0, k.clamp_nm)
}

/// The forced phase's slip-rate loop: `u = Γ2,2/theta_m + K_p e + ∫ K_i e`, `e = Γ2,2 - ṡ`
/// on the measured slip rate; with `1/theta_m + K_p = 2 w_f` and `K_i = w_f²` the rate error
/// decays critically damped at `w_f`, and a constant error in the controller's model (a
/// clutch that grips less than modelled, say) is integrated away instead of stalling the slip.
pub(super) fn forced_rate_loop(k: &Constants, s: &Sample, on: Gear, f: &mut Forced) -> f64 {
    let wf = c::FORCED_BANDWIDTH_FACTOR / (2.0 * k.theta_m);
    // Once the estimator has the clutch stuck its slip rate is zero by the model: the loop
    // holds what it has integrated instead of winding up against a locked clutch.
    let e = if s.stuck[on.index()] {
        0.0
    } else {
        k.gamma_22 - s.slip_rate[on.index()]
    };
    let kp = 2.0 * wf - 1.0 / k.theta_m;
    f.integral += wf * wf * e * k.period_s;
    k.gamma_22 / k.theta_m + kp * e + f.integral
}

/// Slip the upshift torque phase builds on the off-going clutch before and during the
/// handover: at least `Ω_tp`, and enough to pay for what the motor will lack while it takes
/// the oncoming clutch's torque over. That deficit is its lag, led down to
/// `theta_m / (1 + DRIVE_LEAD_GAIN)`, from the present torque to `c_on*`, plus, if the motor
/// cannot reach `c_on* + J_m R_1 â_v` at all, the shortfall over the time the off-going
/// clutch needs to empty (`theta_c ln(c_on* / EMPTY_NM)`); the slip is that deficit over
/// `J_m`, with a 30 % margin.
pub(super) fn torque_phase_slip(k: &Constants, s: &Sample, c_on: f64, on: Gear) -> f64 {
    let lag = k.theta_m / (1.0 + c::DRIVE_LEAD_GAIN) * (c_on - s.motor_nm).max(0.0);
    let shortfall = (c_on + k.j_m * k.ratio[0] * s.accel_v - s.motor_max_nm).max(0.0);
    let empty_s = k.theta_c[on.other().index()] * libm::log((c_on / c::EMPTY_NM).max(1.0));
    let bank = (lag + shortfall * empty_s) / k.j_m;
    c::TORQUE_PHASE_SLIP_RAD_S.max(1.3 * bank)
}

/// Capacity commands of a clutch-led handover: the off-going target falls linearly from
/// `c_off*` to zero over `HANDOVER_THETA_C theta_c` (`φ` from 1 to 0), and the oncoming
/// clutch completes what the off-going one will really carry one sample later, so that
/// `eta i_f (i_1 c_1 + i_2 c_2) = T_d*` holds even where the off-going actuator cannot follow
/// its ramp.
fn ramped_handover(
    k: &Constants,
    act: &ActuatorModel,
    s: &Sample,
    off: Gear,
    tracked: f64,
    x: &mut CrossShift,
) -> [f64; 2] {
    let span = c::HANDOVER_THETA_C * k.theta_c[off.index()];
    x.phi = (x.phi - k.period_s / span).max(0.0);
    if x.phi == 0.0 {
        x.emptying = true;
    }
    let off_target = x.phi * tracked / (k.eta * k.ratio[off.index()]);
    let off_cmd = command_for(k, act, s, off, off_target);
    complement(k, act, s, off, off_cmd, tracked)
}

/// Motor command of the fast phase after the handover, `since_request_s` after the shift's
/// request: the paper's zero (the oncoming clutch alone moves the slip toward `Ω0`), unless
/// the clutch at the tracked torque is too weak to get there by [`c::FAST_PHASE_DEADLINE_S`]
/// after the request (a small demand, a weak motor); then the motor adds what the slip needs
/// to, `T_m = T_c + J_m (R â_v + ṡ*)` with `ṡ* = -(s - Ω0)/t_left`, so that the shift does
/// not run into the watchdog and its forced lock-up. The wheel torque stays the tracked one;
/// only the motor's power flow turns.
fn fast_motor(k: &Constants, s: &Sample, on: Gear, since_request_s: f64) -> f64 {
    let s_on = s.slip[on.index()];
    let base = bound_shift_motor(s, c::SHIFT_MOTOR_TORQUE_MIN_NM);
    let left = (c::FAST_PHASE_DEADLINE_S - since_request_s).max(k.period_s);
    let rate = -(s_on - k.omega0_second) / left;
    let needed =
        s.clutch_torque() + k.j_m * (k.ratio[on.index()] * s.accel_v + rate - s.motor_dist);
    if (needed - base) * rate > 0.0 {
        needed.clamp(s.motor_min_nm, s.motor_max_nm.max(s.motor_min_nm))
    } else {
        base
    }
}

/// Motor and capacity commands of a torque handover from the clutch of gear `off` to the
/// other, led by the motor (the torque generator's answer to the motor's lag and limits),
/// the handover having started at `t_start_s`.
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
#[allow(clippy::too_many_arguments)]
fn handover(
    k: &Constants,
    act: &ActuatorModel,
    s: &Sample,
    off: Gear,
    tracked: f64,
    target: f64,
    t_start_s: f64,
    h: &mut Handover,
) -> (f64, [f64; 2]) {
    let on = off.other();
    let slip = s.slip[off.index()];
    let (r_reg, i_off, i_on) = (k.ratio[0], k.ratio[off.index()], k.ratio[on.index()]);
    let c_on = tracked / (k.eta * i_on);
    let lead = |goal: f64| goal + c::DRIVE_LEAD_GAIN * (goal - s.motor_nm);
    let goal = c_on + k.j_m * (r_reg * s.accel_v - s.motor_dist);
    let motor = bound_shift_motor(s, lead(goal));
    let motor_next = act
        .predict_motor(s.t_s, motor)
        .clamp(s.motor_min_nm, s.motor_max_nm);
    let tau = 2.0 * k.theta_m / c::TORQUE_PHASE_BANDWIDTH_FACTOR;
    // The motor cannot carry the oncoming clutch's torque at all at this speed.
    let saturated = goal >= s.motor_max_nm;
    let sum = motor_next - k.j_m * (r_reg * s.accel_v + (target - slip) / tau - s.motor_dist);
    // Gearbox output torque to deliver, in units of clutch torque times total ratio.
    let g = tracked / k.eta;
    // c_on + c_off = sum, R_on c_on + R_off c_off = g.
    let on_t = (g - i_off * sum) / (i_on - i_off);
    let mut off_t = sum - on_t;
    if on_t < 0.0 {
        // The slip needs more than the motor gives: keep the off-going clutch on its own.
        off_t = g / i_off;
    }
    // A deadline keeps the handover going where the motor's torque cannot be trusted to rise
    // (a model error, a motor near its limit): the off-going target falls at least along a
    // ramp to zero in `HANDOVER_DEADLINE_THETA_C theta_c`, and the slip bank pays.
    let deadline = c::HANDOVER_DEADLINE_THETA_C * k.theta_c[off.index()];
    let ramp = (g / i_off) * (1.0 - (s.t_s - t_start_s) / deadline).max(0.0);
    off_t = off_t.min(ramp).min(h.off_target_nm);
    // Open the off-going clutch at once if its slip nears zero while it still carries torque
    // (the notes' weak spot): a reversed residual torque would dip the drive.
    let guard = slip <= c::HANDOVER_GUARD_FRACTION * target;
    if off_t <= 0.0 || saturated || guard {
        // Done, or the motor is at its limit and cannot take more: the off-going clutch is
        // emptied as fast as its actuator allows and the slip bank pays the motor's deficit.
        off_t = 0.0;
        h.emptying = true;
    }
    h.off_target_nm = off_t;
    let off_cmd = command_for(k, act, s, off, off_t.max(0.0));
    // The oncoming clutch completes what the off-going one will really carry next sample.
    let caps = complement(k, act, s, off, off_cmd, tracked);
    (motor, caps)
}

/// Capacity commands with the off-going clutch at `off_cmd` and the oncoming clutch completing
/// the wheel torque: `c_on = (T_d*/eta - R_off ĉ_off(t + T) sign(s_off)) / R_on`, with
/// `ĉ_off(t + T)` what the off-going clutch will really transmit one sample later (its actuator
/// may lag its command; its estimated gain), in the direction of its slip. With `off_cmd = 0` the
/// oncoming clutch carries the drive alone and completes what the off-going one's decaying
/// residual still transmits.
pub(super) fn complement(
    k: &Constants,
    act: &ActuatorModel,
    s: &Sample,
    off: Gear,
    off_cmd: f64,
    tracked: f64,
) -> [f64; 2] {
    let on = off.other();
    let off_next = s.gain[off.index()] * act.predict_capacity(off.index(), s.t_s, off_cmd);
    let sign = if s.slip[off.index()] < 0.0 { -1.0 } else { 1.0 };
    let need =
        ((tracked / k.eta - k.ratio[off.index()] * sign * off_next) / k.ratio[on.index()]).max(0.0);
    let mut caps = [0.0; 2];
    caps[off.index()] = off_cmd;
    caps[on.index()] = command_for(k, act, s, on, need);
    caps
}

/// The capacity of clutch `g` in the clamp phase, `in_phase_s` into it: rising at
/// [`c::CLAMP_SOFT_RATE_NM_S`] (its command leads the modelled capacity by its lag) for
/// [`c::CLAMP_SOFT_S`], never below the demand's need with [`c::CLAMP_SOFT_MARGIN`]; then, or
/// once the clutch slips by more than [`c::CLAMP_SOFT_SLIP_MAX_RAD_S`], the clamp.
pub(super) fn clamp(k: &Constants, s: &Sample, g: Gear, tracked: f64, in_phase_s: f64) -> f64 {
    let i = g.index();
    if in_phase_s >= c::CLAMP_SOFT_S || libm::fabs(s.slip[i]) > c::CLAMP_SOFT_SLIP_MAX_RAD_S {
        return k.clamp_nm;
    }
    let ramp = s.capacity[i] + c::CLAMP_SOFT_RATE_NM_S * k.theta_c[i];
    let need = (1.0 + c::CLAMP_SOFT_MARGIN) * tracking_capacity(k, g, tracked) / s.gain[i].max(0.5);
    ramp.max(need).min(k.clamp_nm)
}
