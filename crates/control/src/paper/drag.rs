//! The drag check after a shift: a clutch the model has open, but that still carries torque
//! while it slips (stuck closed at its capacity), brakes the machine through the gear just
//! engaged.
//!
//! With the clutch of gear `g` clamped, the wheels feel `T_d = K (T_m - J_m R_g a_v)` from
//! it (`K` the flow-dependent gain, [`crate::limits::wheel_gain`]), and the road
//! `T_L = T_d - J_v a_v`, what the controller can estimate from the modelled motor torque and
//! the measured wheel acceleration. A clutch of the other gear still slipping at capacity `c`
//! adds `eta (R_g - R_o) c` to that estimate at once. The road's resistance does not jump in a
//! fraction of a second: a jump, between the shift's request and the first
//! [`DRAG_CHECK_S`] after its lock-up, larger than the drive torque the shift carried plus
//! [`DRAG_MARGIN_NM`] (the wheels decelerate as if the drive were reversed) latches
//! [`Fault::ClutchHolds`] for the other gear, whose clutch then carries the limp reaction.

use super::PaperController;
use crate::monitor::Fault;
use crate::{Gear, Measurement, Phase};

/// The check starts this long after the lock-up, past its torque step \[s\].
pub const DRAG_SETTLE_S: f64 = 0.1;
/// ...and ends this long after it \[s\].
pub const DRAG_CHECK_S: f64 = 0.6;
/// Jump in the estimated resistance allowed on top of the shift's drive torque \[N·m\].
pub const DRAG_MARGIN_NM: f64 = 2000.0;
/// How long the jump must last \[s\].
pub const DRAG_SUSTAIN_S: f64 = 0.05;

/// The resistance estimate at the wheels in gear `g`, `T_L = K (T̂_m - J_m R_g a_v) - J_v a_v`
/// \[N·m\].
pub(super) fn load_nm(
    ctl: &PaperController,
    m: &Measurement,
    g: Gear,
    a_v: f64,
    drive_nm: f64,
) -> f64 {
    let k = &ctl.k;
    let r = k.ratio[g.index()];
    let gain = crate::limits::wheel_gain(k.eta, r, drive_nm, m.omega_v_rad_s);
    gain * (ctl.act.motor_nm(m.t_s) - k.j_m * r * a_v) - k.j_v * a_v
}

/// One sample of the check; returns the fault it finds.
pub(super) fn check(
    ctl: &mut PaperController,
    m: &Measurement,
    a_v: f64,
    drive_nm: f64,
) -> Option<Fault> {
    let (load_ref, drive_ref) = ctl.drag_ref?;
    if !matches!(ctl.phase, Phase::Drive | Phase::Clamp) || !m.is_finite() {
        return None;
    }
    let since = m.t_s - ctl.t_locked_s;
    if since > DRAG_CHECK_S {
        // Past the window, or the shift ended without a lock-up (aborted).
        ctl.drag_ref = None;
        return None;
    }
    if since < DRAG_SETTLE_S {
        ctl.drag_since_s = None;
        return None;
    }
    let jump = load_nm(ctl, m, ctl.gear, a_v, drive_nm) - load_ref;
    if jump <= libm::fabs(drive_ref) + DRAG_MARGIN_NM {
        ctl.drag_since_s = None;
        return None;
    }
    let t0 = *ctl.drag_since_s.get_or_insert(m.t_s);
    (m.t_s - t0 >= DRAG_SUSTAIN_S).then_some(Fault::ClutchHolds(ctl.gear.other()))
}
