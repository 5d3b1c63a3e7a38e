//! The phase selector: every transition of the upshift and the downshift, decided on the
//! measurements of the present sample. It decides and nothing else; the controller applies
//! the transition ([`super::PaperController::apply`]) and the torque generator
//! ([`super::generator`]) computes the commands of the state it leads to.
//!
//! Upshift 1 → 2: drive → `torque-release` (clutch 1 down to `c_1*`) → `torque-slip` (once
//! released) → `torque-handover` (once the slip reaches [`c::HANDOVER_START_FRACTION`] of its
//! target) → `inertia-fast` (once clutch 1 is empty) → `inertia-smooth` (at the paper's trigger
//! `s + 2 theta_m ṡ <= Ω0`, or a stall) → `inertia-forced` (below [`c::FORCED_SLIP_RAD_S`], or
//! a stall) → `lockup-clamp` (lock-up seen) → drive (clamped).
//!
//! Downshift 2 → 1: drive → P0 release (clutch 2 down to `c_2*`) → P0 fast (once released) →
//! P1 (at the trigger toward `Ω2,1`, or at `Ω2,1`) → P2 cross-shift (at `Ω2,1`) → P2 fast
//! (once clutch 2 is empty) → P3 (at the trigger) → P4 (below `Ω_f`) → `lockup-clamp` → drive.
//!
//! Aborts: the watchdog ([`c::SHIFT_WATCHDOG_S`]; before the handover back to drive, after it
//! the clamp), a roll-back before the oncoming clutch takes any torque, a downshift whose low
//! gear nears the speed limit. Lock-up is recognised in the speeds in every state after the
//! handover, and in the cross-shift.

use super::bounds::{downshift_bound, downshift_overspeeds};
use super::generator::{slip_rate, torque_phase_slip, tracking_capacity};
use super::sample::Sample;
use super::state::{CrossShift, Forced, Handover, Normal, State, Transition};
use super::{PaperController, constants as c, drag};
use crate::landing::Engagement;
use crate::{Demand, Gear, Measurement, Reason, Telemetry};

/// A shift request in drive: the shift's start, or the reason it is refused (named in `tel`);
/// during a shift, a request for another gear is named as waiting.
pub(super) fn request(
    ctl: &PaperController,
    m: &Measurement,
    d: &Demand,
    s: &Sample,
    tel: &mut Telemetry,
) -> Option<Transition> {
    let k = &ctl.k;
    if !ctl.state.is(Normal::Drive) {
        if d.target_gear.is_some_and(|g| g != ctl.gear.other()) && !ctl.state.is(Normal::Clamp) {
            tel.reason = Reason::ShiftInProgress;
        }
        return None;
    }
    let to = d.target_gear.filter(|g| *g != ctl.gear)?;
    let refusal = if m.t_s < ctl.times.retry_after_s {
        // After an aborted shift the gear is held a while, so that the speeds can be
        // cross-checked in it before the shift is tried again.
        Some(Reason::ShiftRetryWait)
    } else if d.drive_torque_nm <= 0.0 {
        Some(Reason::ShiftNeedsPositiveDemand)
    } else if !ctl.settled {
        Some(Reason::ShiftRefusedEstimatorSettling)
    } else if rolling_back(m) || ctl.brake.holding {
        // (Or stopped and held by the brake against a roll-back: the same machine.)
        Some(Reason::ShiftRefusedRollingBack)
    } else if to == Gear::First && downshift_overspeeds(k, s) {
        Some(Reason::DownshiftWouldOverspeed)
    } else if to == Gear::First && downshift_bound(k, s) <= 0.0 {
        Some(Reason::DownshiftNeedsMotorPower)
    } else {
        None
    };
    if let Some(r) = refusal {
        tel.reason = r;
        return None;
    }
    Some(Transition::Start {
        to: if to == Gear::Second {
            Normal::TorqueRelease
        } else {
            Normal::P0Release
        },
        load_nm: drag::load_nm(ctl),
        demand_nm: d.drive_torque_nm,
    })
}

/// The next state of a shift (or of the clamp after it), if this sample calls for one, with
/// the drive torque `tracked` \[N·m\].
pub(super) fn next(
    ctl: &PaperController,
    m: &Measurement,
    s: &Sample,
    tracked: f64,
) -> Option<Transition> {
    let State::Normal(n) = ctl.state else {
        return None;
    };
    let k = &ctl.k;
    let (off, on) = (ctl.gear, ctl.gear.other());
    let two_theta = 2.0 * k.theta_m;
    let c_off = tracking_capacity(k, off, tracked);
    let released = |g: Gear, target: f64| {
        s.transmitted(g.index()) <= target * (1.0 + c::RELEASE_TOLERANCE) + c::RELEASE_ALLOWANCE_NM
            || s.slip[g.index()] >= 0.5 * c::TORQUE_PHASE_SLIP_RAD_S
    };
    let emptied = |emptying: bool| emptying && s.capacity[off.index()] <= c::EMPTY_NM;
    let s_on = s.slip[on.index()];
    let s_off = s.slip[off.index()];
    let last_on = ctl.last_slip_rad_s[on.index()];
    let rate_on = slip_rate(s, on);
    let measured_rate_on = s.slip_rate[on.index()];
    // The estimator's model has the oncoming clutch stuck, and past the doubt of its slip
    // estimate; or the estimate is past zero by that doubt.
    let past_zero = -c::LOCK_SIGMAS * s.slip_sd[on.index()];
    let locked = s.stuck_sure[on.index()] || (!s.stuck[on.index()] && s_on <= past_zero);
    let in_phase_s = m.t_s - ctl.times.phase_s;
    let stalled_fast =
        in_phase_s > c::STALL_THETA_M * k.theta_m && measured_rate_on > -libm::fabs(k.gamma_22);
    let stalled_smooth =
        in_phase_s > c::STALL_THETA_M * k.theta_m && measured_rate_on > 0.5 * k.gamma_22;
    // The landing engagement's bang ends where its landing must start (`paper/engage.rs`).
    let landing = k.engagement == Engagement::Landing;
    let land_now = landing && super::engage::travel(k, &n, on).is_some_and(|t| t.must_land(k, s));
    let abort = |to: Normal, reason: Reason| Some(Transition::Abort { to, reason });
    let go = |to: Normal| Some(Transition::Next(to));
    match n {
        // Lock-up seen in the speeds, whichever state it comes in after the handover.
        _ if n.after_handover() && locked => go(Normal::Clamp),
        // The cross-shift of a downshift locked up clutch 1 early: it carries the drive.
        Normal::P2CrossShift(_) if locked && last_on > past_zero => go(Normal::Clamp),
        // The watchdog: before the handover, back to the off-going gear; after it, clamp.
        _ if n.in_shift() && m.t_s - ctl.times.request_s > c::SHIFT_WATCHDOG_S => {
            let to = if n.after_handover() {
                Normal::Clamp
            } else {
                Normal::Drive
            };
            abort(to, Reason::ShiftWatchdog)
        }
        // Rolling back against the demand before the oncoming clutch takes any torque: a
        // power shift carries the drive forward, so the gear is kept.
        Normal::TorqueRelease | Normal::TorqueSlip | Normal::P0Release | Normal::P0Fast
            if rolling_back(m) =>
        {
            abort(Normal::Drive, Reason::ShiftAbortedRollingBack)
        }
        Normal::P0Release | Normal::P0Fast | Normal::P1FirstSmooth
            if downshift_overspeeds(k, s) =>
        {
            abort(Normal::Drive, Reason::DownshiftAbortedOverspeed)
        }
        Normal::TorqueRelease if released(off, c_off) => go(Normal::TorqueSlip),
        Normal::TorqueSlip
            if s_off
                >= c::HANDOVER_START_FRACTION
                    * torque_phase_slip(k, s, tracking_capacity(k, on, tracked), on) =>
        {
            go(Normal::TorqueHandover(Handover::START))
        }
        Normal::TorqueHandover(h) if emptied(h.emptying) => go(Normal::InertiaFast),
        Normal::InertiaFast | Normal::P2Fast if landing => {
            (land_now || stalled_fast).then(|| Transition::Next(smooth_after(n)))
        }
        // The landing arrives at its target on its own plan (or stalls): the forced loop takes
        // over.
        Normal::InertiaSmooth | Normal::P3SecondSmooth if landing => {
            let target =
                super::engage::travel(k, &n, on).map_or(c::LANDING_SLIP_RAD_S, |t| t.target(s));
            (s_on <= target || stalled_smooth).then(|| Transition::Next(forced_after(n)))
        }
        Normal::P0Fast if landing => (land_now || s_on >= c::CROSS_SHIFT_SLIP_RAD_S)
            .then_some(Transition::Next(Normal::P1FirstSmooth)),
        Normal::InertiaFast if s_on + two_theta * rate_on <= k.omega0_second || stalled_fast => {
            go(Normal::InertiaSmooth)
        }
        Normal::InertiaSmooth if s_on <= c::FORCED_SLIP_RAD_S || stalled_smooth => {
            go(Normal::InertiaForced(Forced::default()))
        }
        Normal::P0Release if released(off, c_off) => go(Normal::P0Fast),
        Normal::P0Fast
            if s_on + two_theta * rate_on >= k.omega0_first
                || s_on >= c::CROSS_SHIFT_SLIP_RAD_S =>
        {
            go(Normal::P1FirstSmooth)
        }
        Normal::P1FirstSmooth if s_on >= c::CROSS_SHIFT_SLIP_RAD_S => {
            go(Normal::P2CrossShift(CrossShift::START))
        }
        // The landing's bang starts once the off-going target is zero: the oncoming clutch
        // completes what the decaying residual of clutch 2, slipping far forward, still gives.
        Normal::P2CrossShift(x) if emptied(x.emptying) || (landing && x.emptying) => {
            go(Normal::P2Fast)
        }
        Normal::P2Fast if s_on + two_theta * rate_on <= k.omega0_second || stalled_fast => {
            go(Normal::P3SecondSmooth)
        }
        Normal::P3SecondSmooth if s_on <= c::FORCED_SLIP_RAD_S || stalled_smooth => {
            go(Normal::P4Forced(Forced::default()))
        }
        Normal::Clamp if s.capacity[ctl.gear.index()] >= c::CLAMP_DONE_FRACTION * k.clamp_nm => {
            go(Normal::Drive)
        }
        _ => None,
    }
}

/// The smooth phase after the fast phase `n` (upshift or downshift).
fn smooth_after(n: Normal) -> Normal {
    if n == Normal::InertiaFast {
        Normal::InertiaSmooth
    } else {
        Normal::P3SecondSmooth
    }
}

/// The forced phase after the smooth phase `n` (upshift or downshift).
fn forced_after(n: Normal) -> Normal {
    if n == Normal::InertiaSmooth {
        Normal::InertiaForced(Forced::default())
    } else {
        Normal::P4Forced(Forced::default())
    }
}

/// Whether the wheels turn backwards, against the (positive) demand of a power shift, faster
/// than [`c::ROLLBACK_RAD_S`].
fn rolling_back(m: &Measurement) -> bool {
    m.omega_v_rad_s < -c::ROLLBACK_RAD_S
}
