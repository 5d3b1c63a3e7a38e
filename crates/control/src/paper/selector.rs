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
    slip_rates: [f64; 2],
    tel: &mut Telemetry,
) -> Command {
    let k = ctl.k;
    // The gear whose speed the governor also watches: after the handover the oncoming gear,
    // which carries the drive and whose speed the motor is being brought to (the off-going
    // gear's speed is no bound any more: after an upshift's handover the motor is leaving
    // it), otherwise the gear that carries the drive.
    let guard = if ctl.after_handover() {
        k.ratio[ctl.gear.other().index()]
    } else {
        k.ratio[ctl.gear.index()]
    };
    let s = Sample::new(&k, &ctl.act, m, accel_v, slip_rates, guard);
    let two_theta = 2.0 * k.theta_m;

    // A shift request, or a refusal.
    if matches!(ctl.phase, Phase::Drive | Phase::Safe) {
        ctl.phase = Phase::Drive;
        if let Some(to) = d.target_gear.filter(|g| *g != ctl.gear) {
            if m.t_s < ctl.retry_after_s {
                // After an aborted shift the gear is held a while, so that the speeds can be
                // cross-checked in it before the shift is tried again.
                tel.reason = Reason::ShiftRetryWait;
            } else if d.drive_torque_nm <= 0.0 {
                tel.reason = Reason::ShiftNeedsPositiveDemand;
            } else if rolling_back(m) || ctl.brake_holding {
                // (Or stopped and held by the brake against a roll-back: the same machine.)
                tel.reason = Reason::ShiftRefusedRollingBack;
            } else if to == Gear::First && downshift_overspeeds(&k, &s) {
                tel.reason = Reason::DownshiftWouldOverspeed;
            } else if to == Gear::First && downshift_bound(&k, &s) <= 0.0 {
                tel.reason = Reason::DownshiftNeedsMotorPower;
            } else {
                let p = if to == Gear::Second {
                    Phase::TorqueRelease
                } else {
                    Phase::P0FirstFast
                };
                enter(ctl, p, m.t_s);
                ctl.t_shift_s = m.t_s;
                ctl.t_locked_s = f64::NEG_INFINITY;
                ctl.drag_ref = Some((
                    super::drag::load_nm(ctl, m, ctl.gear, accel_v, d.drive_torque_nm),
                    d.drive_torque_nm,
                ));
                ctl.handed_over = false;
                ctl.last_tracked_nm = d.drive_torque_nm;
            }
        }
    } else if d.target_gear.is_some_and(|g| g != ctl.gear.other()) && ctl.phase != Phase::Clamp {
        tel.reason = Reason::ShiftInProgress;
    }
    let off = ctl.gear;
    let on = off.other();

    // The drive torque tracked during a shift: positive, bounded by the motor, and brought
    // back to the demand along a ramp when a bound is lifted.
    let in_shift = !matches!(ctl.phase, Phase::Drive | Phase::Clamp);
    let tracked = if in_shift {
        let mut demand = d.drive_torque_nm;
        if demand < 0.0 {
            tel.reason = Reason::ShiftDemandHeldAtZero;
            demand = 0.0;
        }
        let bound = match ctl.phase {
            // The downshift's off-going clutch holds its capacity up to the low gear's speed.
            Phase::P0FirstFast | Phase::P1FirstSmooth => downshift_bound(&k, &s),
            Phase::P2SecondFast if !ctl.substep_done => downshift_bound(&k, &s),
            // The upshift's motor carries the oncoming clutch at gear 1's speed, and keeps
            // accelerating with the machine.
            Phase::TorqueRelease | Phase::TorqueSlip | Phase::TorqueHandover => {
                let avail =
                    c::MOTOR_MARGIN * s.motor_max_nm - k.j_m * k.ratio[0] * s.accel_v.max(0.0);
                avail * k.eta * k.ratio[1]
            }
            _ => c::MOTOR_MARGIN * s.motor_max_nm * k.eta * k.ratio[on.index()],
        };
        let mut t = demand.min(bound.max(0.0));
        if t < demand {
            tel.reason = Reason::DemandBoundedByMotor;
        }
        let fast_after_handover = ctl.phase == Phase::InertiaFast
            || (ctl.phase == Phase::P2SecondFast && ctl.substep_done);
        let smooth_or_forced = matches!(
            ctl.phase,
            Phase::InertiaSmooth | Phase::InertiaForced | Phase::P3SecondSmooth | Phase::P4Forced
        );
        let ramp = ctl.last_tracked_nm + c::BOUND_RECOVERY_PER_S * demand * k.period_s;
        if ctl.recovering && fast_after_handover {
            // After a bounded handover the torque comes back along a ramp while the slip
            // falls fast...
            t = t.min(ramp);
        } else if ctl.recovering && smooth_or_forced {
            // ...but not while it approaches zero: raising it then would speed the slip
            // through zero and enlarge the lock-up step.
            t = t.min(ctl.last_tracked_nm);
        }
        ctl.recovering |= t < demand;
        t
    } else if ctl.recovering {
        // After a bounded shift the drive torque returns to the demand along a ramp.
        let ramp = ctl.last_tracked_nm
            + c::BOUND_RECOVERY_PER_S * libm::fabs(d.drive_torque_nm) * k.period_s;
        let t = d.drive_torque_nm.min(ramp);
        ctl.recovering = t < d.drive_torque_nm;
        t
    } else {
        d.drive_torque_nm
    };
    ctl.last_tracked_nm = tracked;
    tel.demand_tracked_nm = tracked;
    if s.governed && s.omega_m > 0.0 {
        tel.reason = Reason::MotorSpeedGoverned;
    }

    let c_off = tracking_capacity(&k, off, tracked);
    let c_on = tracking_capacity(&k, on, tracked);
    let deadbeat = |ctl: &PaperController, g: Gear, target: f64| {
        ctl.act
            .deadbeat_capacity(g.index(), m.t_s, target)
            .clamp(0.0, k.clamp_nm)
    };
    let released = |g: Gear, target: f64| {
        s.capacity[g.index()] <= target * (1.0 + c::RELEASE_TOLERANCE) + c::RELEASE_ALLOWANCE_NM
            || s.slip[g.index()] >= 0.5 * c::TORQUE_PHASE_SLIP_RAD_S
    };
    let emptied =
        |ctl: &PaperController| ctl.substep_target_zero && s.capacity[off.index()] <= c::EMPTY_NM;
    let s_on = s.slip[on.index()];
    let s_off = s.slip[off.index()];
    let rate_on = slip_rate(&k, &s, on);
    let rate_off = slip_rate(&k, &s, off);
    let measured_rate_on = s.slip_rate_meas[on.index()];
    let wn_fast = c::TORQUE_PHASE_BANDWIDTH_FACTOR / two_theta;
    let slip_target = torque_phase_slip(&k, &s, c_on, on);
    let lock_rate = c::LOCK_RATE_FRACTION * libm::fabs(k.gamma_22) * k.period_s;
    let locked = s_on <= 0.0 || lock_seen(s_on, ctl.last_slip_rad_s[on.index()], lock_rate);
    let in_phase_s = m.t_s - ctl.t_phase_s;
    let stalled_fast =
        in_phase_s > c::STALL_THETA_M * k.theta_m && measured_rate_on > -libm::fabs(k.gamma_22);
    let stalled_smooth =
        in_phase_s > c::STALL_THETA_M * k.theta_m && measured_rate_on > 0.5 * k.gamma_22;
    let after_handover = ctl.after_handover();

    // One transition, on this sample's measurements.
    let next = match ctl.phase {
        // Lock-up seen in the speeds, whichever phase it comes in after the handover.
        _ if after_handover && locked => Some(Phase::Clamp),
        // The cross-shift of a downshift locked up clutch 1 early: it carries the drive.
        Phase::P2SecondFast if s_on <= 0.0 && ctl.last_slip_rad_s[on.index()] > 0.0 => {
            Some(Phase::Clamp)
        }
        // The watchdog: before the handover, back to the off-going gear; after it, clamp.
        p if in_shift && p != Phase::Clamp && m.t_s - ctl.t_shift_s > c::SHIFT_WATCHDOG_S => {
            tel.reason = Reason::ShiftWatchdog;
            ctl.retry_after_s = m.t_s + c::RETRY_HOLD_S;
            if ctl.handed_over {
                Some(Phase::Clamp)
            } else {
                Some(Phase::Drive)
            }
        }
        // Rolling back against the demand before the oncoming clutch takes any torque: a
        // power shift carries the drive forward, so the gear is kept.
        Phase::TorqueRelease | Phase::TorqueSlip | Phase::P0FirstFast if rolling_back(m) => {
            tel.reason = Reason::ShiftAbortedRollingBack;
            ctl.retry_after_s = m.t_s + c::RETRY_HOLD_S;
            Some(Phase::Drive)
        }
        Phase::P0FirstFast | Phase::P1FirstSmooth if downshift_overspeeds(&k, &s) => {
            tel.reason = Reason::DownshiftAbortedOverspeed;
            ctl.retry_after_s = m.t_s + c::RETRY_HOLD_S;
            Some(Phase::Drive)
        }
        Phase::TorqueRelease if released(off, c_off) => Some(Phase::TorqueSlip),
        Phase::TorqueSlip if s_off >= c::HANDOVER_START_FRACTION * slip_target => {
            Some(Phase::TorqueHandover)
        }
        Phase::TorqueHandover if emptied(ctl) => Some(Phase::InertiaFast),
        Phase::InertiaFast if s_on + two_theta * rate_on <= k.omega0_second || stalled_fast => {
            Some(Phase::InertiaSmooth)
        }
        Phase::InertiaSmooth if s_on <= c::FORCED_SLIP_RAD_S || stalled_smooth => {
            Some(Phase::InertiaForced)
        }
        Phase::P0FirstFast if !ctl.substep_done && released(off, c_off) => {
            ctl.substep_done = true;
            None
        }
        Phase::P0FirstFast
            if ctl.substep_done
                && (s_on + two_theta * rate_on >= k.omega0_first
                    || s_on >= c::CROSS_SHIFT_SLIP_RAD_S) =>
        {
            Some(Phase::P1FirstSmooth)
        }
        Phase::P1FirstSmooth if s_on >= c::CROSS_SHIFT_SLIP_RAD_S => Some(Phase::P2SecondFast),
        Phase::P2SecondFast if !ctl.substep_done && emptied(ctl) => {
            ctl.substep_done = true;
            ctl.handed_over = true;
            ctl.t_phase_s = m.t_s;
            None
        }
        Phase::P2SecondFast
            if ctl.substep_done
                && (s_on + two_theta * rate_on <= k.omega0_second || stalled_fast) =>
        {
            Some(Phase::P3SecondSmooth)
        }
        Phase::P3SecondSmooth if s_on <= c::FORCED_SLIP_RAD_S || stalled_smooth => {
            Some(Phase::P4Forced)
        }
        Phase::Clamp if s.capacity[ctl.gear.index()] >= c::CLAMP_DONE_FRACTION * k.clamp_nm => {
            Some(Phase::Drive)
        }
        _ => None,
    };
    if let Some(p) = next {
        if p == Phase::Clamp && ctl.phase != Phase::Clamp {
            // Lock-up seen (or forced by the watchdog): the oncoming gear now carries the drive.
            ctl.gear = on;
            ctl.t_locked_s = m.t_s;
        }
        if p == Phase::InertiaFast {
            ctl.handed_over = true;
        }
        enter(ctl, p, m.t_s);
    }
    ctl.last_slip_rad_s = s.slip;

    // Commands of the phase.
    let (off, on) = (ctl.gear, ctl.gear.other());
    let s_on = s.slip[on.index()];
    let mut caps = [0.0; 2];
    let motor = match ctl.phase {
        Phase::Drive | Phase::Safe | Phase::Clamp => {
            caps[ctl.gear.index()] = k.clamp_nm;
            drive_motor_led(&k, &s, ctl.gear, tracked)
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
            fast_motor(ctl, &k, &s, on, s_on, m.t_s)
        }
        Phase::InertiaSmooth | Phase::P3SecondSmooth => {
            caps = oncoming_alone(ctl, &k, &s, off, tracked);
            let u = critically_damped(&k, s_on, k.omega0_second);
            slip_motor(&k, &ctl.act, &s, on, u, caps)
        }
        Phase::InertiaForced | Phase::P4Forced => {
            caps = oncoming_alone(ctl, &k, &s, off, tracked);
            let u = forced_rate_loop(ctl, &s, on);
            slip_motor(&k, &ctl.act, &s, on, u, caps)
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
            fast_motor(ctl, &k, &s, on, s_on, m.t_s)
        }
        Phase::Overlap
        | Phase::Sync
        | Phase::InterruptRampDown
        | Phase::InterruptOpen
        | Phase::InterruptSync
        | Phase::InterruptEngage
        | Phase::InterruptRampUp
        | Phase::FaultLimp
        | Phase::FaultTorqueOff
        | Phase::FaultNeutral => {
            // Phases of the open-loop baseline, of the interrupted shift and of the fault
            // reactions; never entered here.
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
        brake_nm: 0.0,
    }
}

/// Whether the low gear would put the motor above `DOWNSHIFT_SPEED_FRACTION` of its limit.
/// Whether the wheels turn backwards, against the (positive) demand of a power shift, faster
/// than [`c::ROLLBACK_RAD_S`].
fn rolling_back(m: &Measurement) -> bool {
    m.omega_v_rad_s < -c::ROLLBACK_RAD_S
}

fn downshift_overspeeds(k: &super::Constants, s: &super::generator::Sample) -> bool {
    k.ratio[0] * s.omega_v + c::CROSS_SHIFT_SLIP_RAD_S
        > c::DOWNSHIFT_SPEED_FRACTION * k.limits.speed_max_rad_s
}

/// The largest drive torque a downshift can track while clutch 2 holds it: the motor must
/// carry clutch 2 at the low gear's speed, follow the machine's acceleration there and still
/// raise the oncoming slip at `DOWNSHIFT_MIN_SYNC_RATE_RAD_S2`.
fn downshift_bound(k: &super::Constants, s: &super::generator::Sample) -> f64 {
    let w_low = k.ratio[0] * s.omega_v + c::CROSS_SHIFT_SLIP_RAD_S;
    let avail = c::MOTOR_MARGIN * k.limits.torque_max_at(w_low)
        - k.j_m * (k.ratio[0] * s.accel_v.max(0.0) + c::DOWNSHIFT_MIN_SYNC_RATE_RAD_S2);
    avail * k.eta * k.ratio[1]
}

/// The forced phase's slip-rate loop: `u = Γ2,2/theta_m + K_p e + ∫ K_i e`, `e = Γ2,2 - ṡ`
/// on the measured slip rate; with `1/theta_m + K_p = 2 w_f` and `K_i = w_f²` the rate error
/// decays critically damped at `w_f`, and a constant error in the controller's model (a
/// clutch that grips less than modelled, say) is integrated away instead of stalling the slip.
fn forced_rate_loop(ctl: &mut PaperController, s: &super::generator::Sample, on: Gear) -> f64 {
    let k = &ctl.k;
    let wf = c::FORCED_BANDWIDTH_FACTOR / (2.0 * k.theta_m);
    let e = k.gamma_22 - s.slip_rate_meas[on.index()];
    let kp = 2.0 * wf - 1.0 / k.theta_m;
    ctl.forced_integral += wf * wf * e * k.period_s;
    k.gamma_22 / k.theta_m + kp * e + ctl.forced_integral
}

/// Slip the upshift torque phase builds on the off-going clutch before and during the
/// handover: at least `Ω_tp`, and enough to pay for what the motor will lack while it takes
/// the oncoming clutch's torque over. That deficit is its lag, led down to
/// `theta_m / (1 + DRIVE_LEAD_GAIN)`, from the present torque to `c_on*`, plus, if the motor
/// cannot reach `c_on* + J_m R_1 â_v` at all, the shortfall over the time the off-going
/// clutch needs to empty (`theta_c ln(c_on* / EMPTY_NM)`); the slip is that deficit over
/// `J_m`, with a 30 % margin.
fn torque_phase_slip(
    k: &super::Constants,
    s: &super::generator::Sample,
    c_on: f64,
    on: Gear,
) -> f64 {
    let lag = k.theta_m / (1.0 + c::DRIVE_LEAD_GAIN) * (c_on - s.motor_nm).max(0.0);
    let shortfall = (c_on + k.j_m * k.ratio[0] * s.accel_v - s.motor_max_nm).max(0.0);
    let empty_s = k.theta_c[on.other().index()] * libm::log((c_on / c::EMPTY_NM).max(1.0));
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
    complement(ctl, k, s, off, off_cmd, tracked)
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
    complement(ctl, k, s, off, 0.0, tracked)
}

/// Motor command of the fast phase after the handover: the paper's zero (the oncoming clutch
/// alone moves the slip toward `Ω0`), unless the clutch at the tracked torque is too weak to
/// get there by [`c::FAST_PHASE_DEADLINE_S`] after the request (a small demand, a weak
/// motor); then the motor adds what the slip needs to, `T_m = T_c + J_m (R â_v + ṡ*)` with
/// `ṡ* = -(s - Ω0)/t_left`, so that the shift does not run into the watchdog and its forced
/// lock-up. The wheel torque stays the tracked one; only the motor's power flow turns.
fn fast_motor(
    ctl: &PaperController,
    k: &super::Constants,
    s: &super::generator::Sample,
    on: Gear,
    s_on: f64,
    t_s: f64,
) -> f64 {
    let base = bound_shift_motor(s, c::SHIFT_MOTOR_TORQUE_MIN_NM);
    let left = (c::FAST_PHASE_DEADLINE_S - (t_s - ctl.t_shift_s)).max(k.period_s);
    let rate = -(s_on - k.omega0_second) / left;
    let needed = s.clutch_torque() + k.j_m * (k.ratio[on.index()] * s.accel_v + rate);
    if (needed - base) * rate > 0.0 {
        needed.clamp(s.motor_min_nm, s.motor_max_nm.max(s.motor_min_nm))
    } else {
        base
    }
}

fn enter(ctl: &mut PaperController, p: Phase, t_s: f64) {
    ctl.phase = p;
    ctl.t_phase_s = t_s;
    ctl.substep_done = false;
    ctl.substep_target_zero = false;
    ctl.phi = 1.0;
    ctl.forced_integral = 0.0;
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
        .clamp(s.motor_min_nm, s.motor_max_nm);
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
    // A deadline keeps the handover going where the motor's torque cannot be trusted to rise
    // (a model error, a motor near its limit): the off-going target falls at least along a
    // ramp to zero in `HANDOVER_DEADLINE_THETA_C theta_c`, and the slip bank pays.
    let deadline = c::HANDOVER_DEADLINE_THETA_C * k.theta_c[off.index()];
    let ramp = (g / i_off) * (1.0 - (s.t_s - ctl.t_phase_s) / deadline).max(0.0);
    off_t = off_t.min(ramp);
    // Open the off-going clutch at once if its slip nears zero while it still carries torque
    // (the notes' weak spot): a reversed residual torque would dip the drive.
    let guard = slip <= c::HANDOVER_GUARD_FRACTION * target;
    if off_t <= 0.0 || saturated || guard {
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
    let caps = complement(ctl, k, s, off, off_cmd, tracked);
    (motor, caps)
}

/// Capacity commands with the off-going clutch at `off_cmd` and the oncoming clutch completing
/// the wheel torque: `c_on = (T_d*/eta - R_off ĉ_off(t + T) sign(s_off)) / R_on`, with
/// `ĉ_off(t + T)` what the off-going clutch will really have one sample later (its actuator
/// may lag its command), transmitted in the direction of its slip.
fn complement(
    ctl: &PaperController,
    k: &super::Constants,
    s: &super::generator::Sample,
    off: Gear,
    off_cmd: f64,
    tracked: f64,
) -> [f64; 2] {
    let on = off.other();
    let off_next = ctl.act.predict_capacity(off.index(), s.t_s, off_cmd);
    let sign = if s.slip[off.index()] < 0.0 { -1.0 } else { 1.0 };
    let need =
        ((tracked / k.eta - k.ratio[off.index()] * sign * off_next) / k.ratio[on.index()]).max(0.0);
    let mut caps = [0.0; 2];
    caps[off.index()] = off_cmd;
    caps[on.index()] = ctl
        .act
        .deadbeat_capacity(on.index(), s.t_s, need)
        .clamp(0.0, k.clamp_nm);
    caps
}
