//! The drivetrain plant and the shift metrics through the C ABI, so that a C program can close
//! the loop around the controller exactly as `powershift run` does (same integrator, same
//! events, same metrics), without a second implementation to keep in sync.

use crate::{PsCommand, PsMachine, PsMeasurement, PsStatus, PsTelemetry, guard};
use powershift_control::{Phase, Reason, Telemetry};
use powershift_plant::model::{IDX_OMEGA_M, IDX_OMEGA_V};
use powershift_plant::{Gear, MachineParams, Plant, Road, State};
use powershift_sim::events::EventLog;
use powershift_sim::integrator::{self, Stats};
use powershift_sim::recorder::TraceRow;
use powershift_sim::scenario::ShiftRequest;
use powershift_sim::shift::ShiftTracker;

/// The plant with its state and event log (opaque).
pub struct PsPlant {
    plant: Plant,
    x: State,
    events: EventLog,
    stats: Stats,
}

/// The shift metrics of a run (opaque).
pub struct PsShiftMetrics {
    tracker: ShiftTracker,
    reasons: Vec<String>,
}

/// Shift metrics, as in `summary.json` under `"shift"`; a figure that needs a lock-up is NaN
/// when the shift did not complete.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PsShiftResult {
    /// 1 if the oncoming clutch locked up.
    pub completed: u8,
    /// Command time \[s\].
    pub shift_start_s: f64,
    /// Lock-up time \[s\].
    pub lockup_s: f64,
    /// Command to lock-up \[s\].
    pub shift_duration_s: f64,
    /// RMS tracking error over mean |T_d*| \[-\].
    pub tracking_rms_rel: f64,
    /// Maximum tracking error over mean |T_d*|, the lock-up instant aside \[-\].
    pub tracking_max_rel: f64,
    /// `∫ (T_d - T_d*)² dt` \[N²·m²·s\].
    pub tracking_ise_n2m2s: f64,
    /// Drive-torque step at lock-up \[N·m\].
    pub lockup_torque_step_nm: f64,
    /// Eq. TorqueDrop's step \[N·m\].
    pub lockup_torque_step_predicted_nm: f64,
    /// Clutch heat over the window \[J\].
    pub friction_energy_j: f64,
    /// Peak filtered jerk \[m/s³\].
    pub peak_jerk_m_s3: f64,
    /// Stick/slip changes of clutch 1 and 2 in the window.
    pub lock_transitions: [u32; 2],
    /// Slip reversals of a torque-carrying clutch in the window.
    pub slip_reversals: u32,
}

fn all_finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Creates a plant for `machine` on a road (`grade_percent`, `rolling_resistance`) at
/// `speed_m_s` with `gear` (1 or 2) engaged.
///
/// # Safety
/// `machine` must be null or point to a `PsMachine`; `out` must be null or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ps_plant_new(
    machine: *const PsMachine,
    grade_percent: f64,
    rolling_resistance: f64,
    speed_m_s: f64,
    gear: u8,
    out: *mut *mut PsPlant,
) -> PsStatus {
    guard(|| {
        if machine.is_null() || out.is_null() {
            return PsStatus::NullPointer;
        }
        // SAFETY: non-null and, by the contract, a PsMachine.
        let params: MachineParams = unsafe { &*machine }.into();
        let machine_finite = powershift_plant::FIELDS
            .iter()
            .all(|f| (f.get)(&params).is_finite());
        if !machine_finite || !all_finite(&[grade_percent, rolling_resistance, speed_m_s]) {
            return PsStatus::NotFinite;
        }
        if !powershift_sim::scenario::SPEED_RANGE.contains(speed_m_s) {
            return PsStatus::OutOfRange;
        }
        let road = Road {
            grade_percent,
            rolling_resistance,
        };
        let (Some(gear), true, true) = (
            Gear::from_number(gear as i64),
            powershift_plant::road::GRADE_RANGE.contains(grade_percent),
            powershift_plant::road::ROLLING_RANGE.contains(rolling_resistance),
        ) else {
            return PsStatus::OutOfRange;
        };
        let Ok(plant) = Plant::new(params, &road) else {
            return PsStatus::OutOfRange;
        };
        let x = plant.initial_state(speed_m_s, gear);
        let events = EventLog::new(&plant);
        let p = PsPlant {
            plant,
            x,
            events,
            stats: Stats::default(),
        };
        // SAFETY: `out` is non-null and writable by the contract.
        unsafe { *out = Box::into_raw(Box::new(p)) };
        PsStatus::Ok
    })
}

/// The wheel acceleration of the steady motion delivering `demand_nm` from the plant's start
/// speed, for the controller's pre-roll before `t = 0` (as `powershift run` does).
///
/// # Safety
/// `p` must be null or a live plant; `out` must be null or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ps_plant_steady_accel(
    p: *const PsPlant,
    demand_nm: f64,
    out: *mut f64,
) -> PsStatus {
    guard(|| {
        if p.is_null() || out.is_null() {
            return PsStatus::NullPointer;
        }
        if !demand_nm.is_finite() {
            return PsStatus::NotFinite;
        }
        // SAFETY: non-null pointers, valid by the contract.
        let p = unsafe { &*p };
        let a = powershift_sim::run::steady_wheel_accel(&p.plant, p.x[IDX_OMEGA_V], demand_nm);
        // SAFETY: `out` is writable by the contract.
        unsafe { *out = a };
        PsStatus::Ok
    })
}

/// What the sensors read now, stamped `t_s`.
///
/// # Safety
/// `p` must be null or a live plant; `out` must be null or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ps_plant_measure(
    p: *const PsPlant,
    t_s: f64,
    out: *mut PsMeasurement,
) -> PsStatus {
    guard(|| {
        if p.is_null() || out.is_null() {
            return PsStatus::NullPointer;
        }
        if !t_s.is_finite() {
            return PsStatus::NotFinite;
        }
        // SAFETY: non-null pointers, valid by the contract.
        let p = unsafe { &*p };
        // SAFETY: `out` is writable by the contract.
        unsafe {
            *out = PsMeasurement {
                t_s,
                omega_m_rad_s: p.x[IDX_OMEGA_M],
                omega_v_rad_s: p.x[IDX_OMEGA_V],
            }
        };
        PsStatus::Ok
    })
}

fn with_plant(p: *mut PsPlant, f: impl FnOnce(&mut PsPlant) -> PsStatus) -> PsStatus {
    guard(|| {
        if p.is_null() {
            return PsStatus::NullPointer;
        }
        // SAFETY: non-null; by the contract a live plant not aliased during the call.
        f(unsafe { &mut *p })
    })
}

fn read_cmd(cmd: *const PsCommand) -> Result<powershift_control::Command, PsStatus> {
    if cmd.is_null() {
        return Err(PsStatus::NullPointer);
    }
    // SAFETY: non-null and, by the contract, a PsCommand.
    let c = unsafe { *cmd };
    if all_finite(&[
        c.motor_torque_nm,
        c.capacity_nm[0],
        c.capacity_nm[1],
        c.brake_nm,
    ]) {
        Ok(c.into())
    } else {
        Err(PsStatus::NotFinite)
    }
}

/// Starts the plant at `t = 0` with its actuators at rest at `held` (the command held before
/// the start) and selects its stick/slip modes.
///
/// # Safety
/// `p` must be null or a live plant; `held` must be null or a `PsCommand`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ps_plant_start(p: *mut PsPlant, held: *const PsCommand) -> PsStatus {
    with_plant(p, |p| match read_cmd(held) {
        Ok(c) => match p.plant.start(0.0, &mut p.x, &c) {
            Ok(()) => {
                p.events = EventLog::new(&p.plant);
                PsStatus::Ok
            }
            Err(_) => PsStatus::OutOfRange,
        },
        Err(e) => e,
    })
}

/// Applies a command at `t_s`, held until the next call.
///
/// # Safety
/// `p` must be null or a live plant; `cmd` must be null or a `PsCommand`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ps_plant_apply(
    p: *mut PsPlant,
    t_s: f64,
    cmd: *const PsCommand,
) -> PsStatus {
    with_plant(p, |p| match read_cmd(cmd) {
        Ok(c) if t_s.is_finite() => match p.plant.apply_command(t_s, &c) {
            Ok(()) => PsStatus::Ok,
            Err(_) => PsStatus::NotFinite,
        },
        Ok(_) => PsStatus::NotFinite,
        Err(e) => e,
    })
}

/// Allowed longest integration step of [`ps_plant_advance`] \[s\].
pub const MAX_STEP_RANGE_S: (f64, f64) = (1e-7, 0.1);

/// Integrates the plant from `t0_s` to `t1_s` (at most 1 s later: one controller sample) in
/// steps of at most `max_step_s` (in [1e-7, 0.1] s), locating every lock-up, break-away and
/// stop on the way.
///
/// # Safety
/// `p` must be null or a live plant.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ps_plant_advance(
    p: *mut PsPlant,
    t0_s: f64,
    t1_s: f64,
    max_step_s: f64,
) -> PsStatus {
    with_plant(p, |p| {
        if !all_finite(&[t0_s, t1_s, max_step_s]) {
            return PsStatus::NotFinite;
        }
        // The step is bounded below as in scenario files, so that a call always ends.
        if !(MAX_STEP_RANGE_S.0..=MAX_STEP_RANGE_S.1).contains(&max_step_s)
            || t1_s < t0_s
            || t1_s - t0_s > 1.0
        {
            return PsStatus::OutOfRange;
        }
        let events = &mut p.events;
        match integrator::advance(
            &mut p.plant,
            &mut p.x,
            t0_s,
            t1_s,
            max_step_s,
            &mut p.stats,
            &mut |t, pl, x| events.observe(t, pl, x),
        ) {
            Ok(()) => PsStatus::Ok,
            Err(_) => PsStatus::SimulationFailed,
        }
    })
}

/// Releases a plant (null is allowed).
///
/// # Safety
/// `p` must be null or come from [`ps_plant_new`] and not be freed already.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ps_plant_free(p: *mut PsPlant) {
    if !p.is_null() {
        // SAFETY: from Box::into_raw in ps_plant_new, freed once.
        drop(unsafe { Box::from_raw(p) });
    }
}

/// Creates the shift metrics of a shift from `from_gear` requested at `at_s` to `to_gear`.
///
/// # Safety
/// `out` must be null or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ps_shift_metrics_new(
    at_s: f64,
    from_gear: u8,
    to_gear: u8,
    out: *mut *mut PsShiftMetrics,
) -> PsStatus {
    guard(|| {
        if out.is_null() {
            return PsStatus::NullPointer;
        }
        if !at_s.is_finite() {
            return PsStatus::NotFinite;
        }
        let (Some(_), Some(to)) = (
            Gear::from_number(from_gear as i64),
            Gear::from_number(to_gear as i64),
        ) else {
            return PsStatus::OutOfRange;
        };
        let m = PsShiftMetrics {
            tracker: ShiftTracker::new(ShiftRequest { at_s, to_gear: to }, from_gear),
            reasons: Vec::new(),
        };
        // SAFETY: `out` is writable by the contract.
        unsafe { *out = Box::into_raw(Box::new(m)) };
        PsStatus::Ok
    })
}

/// Takes the sample at `t_s`: the plant's state, the command and telemetry of that sample and
/// the demand.
///
/// # Safety
/// `m` and `p` must be null or live objects; `cmd` and `tel` null or valid.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ps_shift_metrics_observe(
    m: *mut PsShiftMetrics,
    p: *const PsPlant,
    t_s: f64,
    cmd: *const PsCommand,
    tel: *const PsTelemetry,
    demand_nm: f64,
) -> PsStatus {
    guard(|| {
        if m.is_null() || p.is_null() || tel.is_null() {
            return PsStatus::NullPointer;
        }
        let cmd = match read_cmd(cmd) {
            Ok(c) => c,
            Err(e) => return e,
        };
        // SAFETY: non-null pointers, valid and unaliased by the contract.
        let (m, p, tel) = unsafe { (&mut *m, &*p, *tel) };
        let numbers = [
            t_s,
            demand_nm,
            tel.accel_v_est_rad_s2,
            tel.slip_rate_est_rad_s2,
            tel.demand_tracked_nm,
        ];
        if !all_finite(&numbers) {
            return PsStatus::NotFinite;
        }
        let (Some(phase), Some(reason), Some(gear)) = (
            Phase::ALL.get(tel.phase as usize),
            Reason::ALL.get(tel.reason as usize),
            Gear::from_number(tel.gear as i64),
        ) else {
            return PsStatus::OutOfRange;
        };
        let t = Telemetry {
            phase: *phase,
            gear,
            reason: *reason,
            accel_v_est_rad_s2: tel.accel_v_est_rad_s2,
            slip_rate_est_rad_s2: tel.slip_rate_est_rad_s2,
            demand_tracked_nm: tel.demand_tracked_nm,
            shift: powershift_control::ShiftInfo::NONE,
            estimate: None,
        };
        if *reason != Reason::None && !m.reasons.iter().any(|r| r == reason.name()) {
            m.reasons.push(reason.name().to_string());
        }
        let row = TraceRow::new(&p.plant, t_s, &p.x, &cmd, &t, demand_nm);
        m.tracker.observe(&row, &p.events.events);
        PsStatus::Ok
    })
}

/// The shift metrics so far; `PS_STATUS_OUT_OF_RANGE` before the sample of the request.
///
/// # Safety
/// `m` must be null or a live object; `out` null or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ps_shift_metrics_result(
    m: *const PsShiftMetrics,
    out: *mut PsShiftResult,
) -> PsStatus {
    guard(|| {
        if m.is_null() || out.is_null() {
            return PsStatus::NullPointer;
        }
        // SAFETY: non-null, valid by the contract.
        let m = unsafe { &*m };
        let Some(r) = m.tracker.finish(&m.reasons) else {
            return PsStatus::OutOfRange;
        };
        let nan = f64::NAN;
        let res = PsShiftResult {
            completed: r.completed as u8,
            shift_start_s: r.shift_start_s,
            lockup_s: r.lockup_s.unwrap_or(nan),
            shift_duration_s: r.shift_duration_s.unwrap_or(nan),
            tracking_rms_rel: r.tracking_rms_rel,
            tracking_max_rel: r.tracking_max_rel,
            tracking_ise_n2m2s: r.tracking_ise_n2m2s,
            lockup_torque_step_nm: r.lockup_torque_step_nm.unwrap_or(nan),
            lockup_torque_step_predicted_nm: r.lockup_torque_step_predicted_nm.unwrap_or(nan),
            friction_energy_j: r.friction_energy_j,
            peak_jerk_m_s3: r.peak_jerk_m_s3,
            lock_transitions: [r.lock_transitions.clutch1, r.lock_transitions.clutch2],
            slip_reversals: r.slip_reversals,
        };
        // SAFETY: `out` is writable by the contract.
        unsafe { *out = res };
        PsStatus::Ok
    })
}

/// Releases shift metrics (null is allowed).
///
/// # Safety
/// `m` must be null or come from [`ps_shift_metrics_new`] and not be freed already.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ps_shift_metrics_free(m: *mut PsShiftMetrics) {
    if !m.is_null() {
        // SAFETY: from Box::into_raw in ps_shift_metrics_new, freed once.
        drop(unsafe { Box::from_raw(m) });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plant() -> *mut PsPlant {
        let m = crate::ps_machine_wheel_loader_10t();
        let mut p = std::ptr::null_mut();
        // SAFETY: valid pointers to locals.
        let status = unsafe { ps_plant_new(&m, 10.0, 0.02, 2.0, 1, &mut p) };
        assert_eq!(status, PsStatus::Ok);
        p
    }

    #[test]
    fn misuse_gets_a_status_and_never_hangs() {
        let p = plant();
        let mut a = 0.0;
        // SAFETY: `p` is live; the other pointers are to locals.
        unsafe {
            assert_eq!(
                ps_plant_steady_accel(p, f64::NAN, &mut a),
                PsStatus::NotFinite
            );
            assert_eq!(ps_plant_advance(p, 1.0, 1.001, 1e-20), PsStatus::OutOfRange);
            assert_eq!(ps_plant_advance(p, 0.0, 5.0, 1e-3), PsStatus::OutOfRange);
            let mut m = PsMeasurement::default();
            assert_eq!(
                ps_plant_measure(p, f64::INFINITY, &mut m),
                PsStatus::NotFinite
            );
            let mut bad = crate::ps_machine_wheel_loader_10t();
            bad.eta = f64::NAN;
            let mut q = std::ptr::null_mut();
            assert_eq!(
                ps_plant_new(&bad, 10.0, 0.02, 2.0, 1, &mut q),
                PsStatus::NotFinite
            );
            let good = crate::ps_machine_wheel_loader_10t();
            assert_eq!(
                ps_plant_new(&good, 10.0, 0.02, 1e300, 1, &mut q),
                PsStatus::OutOfRange
            );
            assert!(q.is_null());
            ps_plant_free(p);
        }
    }
}
