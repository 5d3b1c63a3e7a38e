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
//!
//! The jump is looked for twice: in the estimator's road load, and in the load the measured
//! wheel deceleration gives over each [`DRAG_WINDOW_S`], `T_L = K T_m - J_eq Δw_v/Δt`. The
//! estimator learns a road in gear slowly on purpose (a 3 kN·m step in some 0.2 s), and a
//! stuck clutch brakes a 10 t machine from 1.5 m/s to a stop in half a second: the measured
//! deceleration names it within one window.

use super::PaperController;
use super::state::Normal;
use crate::Measurement;
use crate::monitor::Fault;

/// The check starts this long after the lock-up, past its torque step \[s\].
pub const DRAG_SETTLE_S: f64 = 0.1;
/// ...and ends this long after it \[s\].
pub const DRAG_CHECK_S: f64 = 0.6;
/// Jump in the estimated resistance allowed on top of the shift's drive torque \[N·m\].
pub const DRAG_MARGIN_NM: f64 = 2000.0;
/// How long the jump must last \[s\].
pub const DRAG_SUSTAIN_S: f64 = 0.05;
/// The window of the measured deceleration \[s\]: with the realistic output pickup (0.005 rad/s
/// of noise at the wheels) its load is known to some 2 kN·m, a tenth of a stuck clutch's.
pub const DRAG_WINDOW_S: f64 = 0.05;

/// The drag check's state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct DragCheck {
    /// The resistance estimate and the demand at the present (or last) shift's request.
    reference: Option<(f64, f64)>,
    /// Lock-up of the last shift \[s\].
    t_lockup_s: f64,
    /// Since when the check has seen a jump.
    since_s: Option<f64>,
    /// The measured deceleration's window: its start (time, measured wheel speed).
    window: Option<(f64, f64)>,
    /// Whether the measured deceleration is looked at: only with a rigid model. On a
    /// compliant driveline the output pickup reads the gear side, which rings at the shaft's
    /// mode (a few hertz) through the tenths of a second after a lock-up, and a 50 ms window
    /// reads the ringing.
    measured: bool,
}

impl DragCheck {
    /// No shift yet.
    pub const NEW: DragCheck = DragCheck {
        reference: None,
        t_lockup_s: f64::NEG_INFINITY,
        since_s: None,
        window: None,
        measured: true,
    };

    /// No shift yet, for a machine whose model is `p`.
    pub const fn for_model(p: &powershift_plant::MachineParams) -> DragCheck {
        DragCheck {
            measured: p.shaft_stiffness_nm_per_rad <= 0.0,
            ..DragCheck::NEW
        }
    }

    /// A shift is requested with the resistance estimate `load_nm` and the demand `demand_nm`.
    pub fn shift_requested(&mut self, load_nm: f64, demand_nm: f64) {
        self.reference = Some((load_nm, demand_nm));
        self.t_lockup_s = f64::NEG_INFINITY;
    }

    /// The shift locked up at `t_s`.
    pub fn locked_up(&mut self, t_s: f64) {
        self.t_lockup_s = t_s;
        self.window = None;
    }
}

/// The resistance estimate at the wheels: the estimator's road load ([`crate::estimator`])
/// \[N·m\].
pub(super) fn load_nm(ctl: &PaperController) -> f64 {
    ctl.now.load_nm
}

/// One sample of the check; returns the fault it finds.
pub(super) fn check(ctl: &mut PaperController, m: &Measurement, drive_nm: f64) -> Option<Fault> {
    let _ = drive_nm;
    let (load_ref, drive_ref) = ctl.drag.reference?;
    if !(ctl.state.is(Normal::Drive) || ctl.state.is(Normal::Clamp)) || !m.is_finite() {
        return None;
    }
    let since = m.t_s - ctl.drag.t_lockup_s;
    if since > DRAG_CHECK_S {
        // Past the window, or the shift ended without a lock-up (aborted).
        ctl.drag.reference = None;
        return None;
    }
    if since < DRAG_SETTLE_S {
        ctl.drag.since_s = None;
        ctl.drag.window = None;
        return None;
    }
    let limit = libm::fabs(drive_ref) + DRAG_MARGIN_NM;
    if ctl.drag.measured && measured_load_nm(ctl, m).is_some_and(|l| l - load_ref > limit) {
        return Some(Fault::ClutchHolds(ctl.gear.other()));
    }
    let jump = load_nm(ctl) - load_ref;
    if jump <= limit {
        ctl.drag.since_s = None;
        return None;
    }
    let t0 = *ctl.drag.since_s.get_or_insert(m.t_s);
    (m.t_s - t0 >= DRAG_SUSTAIN_S).then_some(Fault::ClutchHolds(ctl.gear.other()))
}

/// The road load the measured wheel deceleration gives at the end of each [`DRAG_WINDOW_S`],
/// `K T_m - J_eq Δw_v/Δt` with the clutch of the present gear clamped (`None` in between).
fn measured_load_nm(ctl: &mut PaperController, m: &Measurement) -> Option<f64> {
    let Some((t0, w0)) = ctl.drag.window else {
        ctl.drag.window = Some((m.t_s, m.omega_v_rad_s));
        return None;
    };
    if m.t_s - t0 < DRAG_WINDOW_S - 1e-9 {
        return None;
    }
    ctl.drag.window = Some((m.t_s, m.omega_v_rad_s));
    let a = (m.omega_v_rad_s - w0) / (m.t_s - t0);
    let r = ctl.k.ratio[ctl.gear.index()];
    let t_m = ctl.act.motor_nm(m.t_s);
    let k = crate::limits::wheel_gain(ctl.k.eta, r, t_m, m.omega_v_rad_s);
    let j_eq = ctl.k.j_v + k * ctl.k.j_m * r;
    let load = k * t_m - j_eq * a;
    load.is_finite().then_some(load)
}
