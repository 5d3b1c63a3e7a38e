//! Plausibility of the two speed sensors, and the fault it latches.
//!
//! Three checks at every sample, on what the machine measures only:
//!
//! * **range**: each speed finite and within three times what the motor can reach (the output
//!   speed referred to the motor through gear 2);
//! * **rate**: each speed's change since the last sample within what the drivetrain can do.
//!   The motor cannot accelerate faster than `(T_max + 2 c_max) / J_m` (its torque limit and
//!   both clutches at their clamp, all pulling one way), the wheels not faster than
//!   `2 c_max R_1 / eta / J_v` plus the weight on a 45° slope; [`RATE_MARGIN`] times that, plus
//!   the reading's own resolution [`RATE_FLOOR_RAD_S`] per sample. A dropout to zero, an offset
//!   or scale that sets in, and a noise burst show here, and name their sensor;
//! * **cross-check**: while a clutch is clamped in drive, `w_m = R_k w_v` within
//!   [`CROSS_TOL_RAD_S`] or [`CROSS_TOL_REL`] of `w_m`, whichever is larger, for at most
//!   [`CROSS_HOLD_S`]. A sensor stuck at a value, or a clamped clutch that slips (pressure
//!   loss), shows here; which one it is cannot be told from two speeds.
//!
//! * **response**: while no clutch is clamped (in a shift), the measured motor speed must move
//!   the way the motor's modelled torque and the clutches' modelled torques make it move,
//!   `J_m w_m' = T_m - T_c`. Over each window of [`RESPONSE_WINDOW_S`] the measured change may
//!   differ from the predicted one by [`RESPONSE_TOL_REL`] of it plus [`RESPONSE_TOL_RAD_S`];
//!   two windows in a row outside that latch a response fault. A motor speed sensor stuck in a
//!   shift shows here, before the motor it no longer watches can run away; so does an actuator
//!   that does not do what the model says (a slow, weak or stuck clutch, a derated motor).
//!
//! * **release**: in a shift, the off-going clutch, once the model has it open (its modelled
//!   capacity below [`OPEN_FRACTION`] of the motor's torque limit), must let the motor move
//!   away from its gear's speed as the modelled torques make it move (the oncoming clutch is
//!   not checked: the motor is brought to its speed on purpose, and may linger there). In the
//!   upshift's torque slip, where the off-going clutch may still hold by design, it runs once
//!   the model has that clutch let go ([`ResponseModel::open`]). While the measured slip of that clutch
//!   stays within the cross-check's absolute tolerance, the slip the model predicts is integrated from
//!   it (the motor's predicted acceleration, less the gear's share of the measured wheel
//!   acceleration); the prediction beyond [`HOLD_TOL_FACTOR`] times that tolerance, plus its
//!   own accumulated doubt (three of the model's standard deviation), for [`HOLD_SUSTAIN_S`]
//!   from its first sample out, while the measured slip stays inside it, latches
//!   [`Fault::ClutchHolds`]: the clutch is stuck closed, or drags.
//!   A clutch that truly opened lets the slip follow the prediction out of the band long
//!   before, whatever the model's error. A motor sensor stuck near the gear's speed shows as
//!   a held slip too, but its reading does not change at all (a held gear's speed moves with
//!   the wheels): that is the frozen-reading check's [`Fault::MotorSensor`].
//!
//! * **frozen reading**: a motor speed reading that has not changed at all, to the bit, while
//!   the clamped gear's speed has moved by [`CROSS_TOL_RAD_S`] (in gear), or while the model
//!   has the motor move by twice that (in a shift), is a stuck sensor: a live reading always
//!   moves a little (noise, quantization, the motion itself). It latches
//!   [`Fault::MotorSensor`], before the cross-check or the response check would. In gear, an
//!   output reading (not zero) that has not changed while the motor has moved by
//!   [`CROSS_TOL_RAD_S`] latches [`Fault::OutputSensor`] the same way.
//!
//! * **the surviving reading**: after one speed sensor's fault the limp drives on the other
//!   alone ([`Monitor::survivor_lost`]): it is checked for range and rate as before (from the
//!   last sample accepted before the fault, so that both lost at once are seen at once), and
//!   for a freeze, which the lost sensor can no longer show: unchanged to the bit, not zero,
//!   while the estimated motion has moved it by twice [`CROSS_TOL_RAD_S`] (referred to the
//!   motor). Then neither speed can be trusted.
//!
//! * **both frozen in gear** ([`Monitor::check_both_frozen`]): with the gear clamped, both
//!   readings unchanged to the bit, not zero, while the modelled drive torque against the road
//!   load estimated when they last changed has moved the motor by twice [`CROSS_TOL_RAD_S`]:
//!   the in-gear frozen check compares each with the other, so two stuck at once pass it.
//!   Neither speed can be trusted either.
//!
//! A fault latches for the rest of the run: a real transmission controller clears it at the next
//! key cycle, after a service check, not on its own.

//! Each check is a type of its own, in a file of its own (`range.rs`, `frozen.rs`, `cross.rs`,
//! `release.rs`, `response.rs`); [`Monitor`] runs them in their order and latches the first
//! fault.

mod cross;
mod frozen;
mod range;
mod release;
mod response;
mod survivor;
#[cfg(test)]
mod tests;

use powershift_plant::{Gear, MachineParams};

/// Margin on the physical rate bounds \[-\].
pub const RATE_MARGIN: f64 = 1.5;
/// Change per sample always allowed, whatever the rate bound \[rad/s\].
pub const RATE_FLOOR_RAD_S: f64 = 0.05;
/// Cross-check tolerance, absolute \[rad/s\].
pub const CROSS_TOL_RAD_S: f64 = 3.0;
/// Cross-check tolerance, relative to the motor speed \[-\].
pub const CROSS_TOL_REL: f64 = 0.03;
/// The cross-check's tolerance at motor speed `omega_m` \[rad/s\]: [`CROSS_TOL_RAD_S`] or
/// [`CROSS_TOL_REL`] of the speed, whichever is larger.
#[inline]
pub fn cross_tol(omega_m_rad_s: f64) -> f64 {
    CROSS_TOL_RAD_S.max(CROSS_TOL_REL * libm::fabs(omega_m_rad_s))
}

/// How long the cross-check may fail before it latches a fault \[s\].
pub const CROSS_HOLD_S: f64 = 0.03;

/// Window of the response check \[s\].
pub const RESPONSE_WINDOW_S: f64 = 0.05;
/// Response check tolerance, relative to the predicted change \[-\].
pub const RESPONSE_TOL_REL: f64 = 0.5;
/// Response check tolerance, absolute \[rad/s\].
pub const RESPONSE_TOL_RAD_S: f64 = 2.0;

/// A clutch counts as open for the release check below this fraction of the motor's torque
/// limit of modelled capacity \[-\].
pub const OPEN_FRACTION: f64 = 0.02;
/// The release check's bound on the predicted slip, in cross-check tolerances \[-\].
pub const HOLD_TOL_FACTOR: f64 = 2.0;
/// How long the release check's prediction must stay beyond its bound \[s\]: the prediction
/// is integrated, so that only the measured slip's noise can make it flicker.
pub const HOLD_SUSTAIN_S: f64 = 0.01;

/// What the controller's model predicts for one sample of a shift, for the response and
/// release checks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResponseModel {
    /// The motor's acceleration, `(T_m - T_c)/J_m` with the modelled torques \[rad/s²\].
    pub motor_accel_rad_s2: f64,
    /// Its standard deviation from what the model is unsure of (the clutches' gains while
    /// the estimator learns them) \[rad/s²\]: the response check allows three of it.
    pub motor_accel_sd_rad_s2: f64,
    /// Which clutches the release check watches: the off-going one, once the model has it
    /// open.
    pub open: [bool; 2],
    /// Only the frozen motor reading is checked (the torque phase before the off-going
    /// clutch's slip shows: that clutch may still hold, so the motion is no measure of the
    /// model, but a live reading still changes); the response and release checks wait.
    pub frozen_only: bool,
}

/// A sensor fault the monitor has latched.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fault {
    /// The motor speed sensor is out of range, not finite, or jumps.
    MotorSensor,
    /// The output speed sensor is out of range, not finite, or jumps.
    OutputSensor,
    /// The two speeds disagree with the clamped gear: a sensor stuck, or the clutch slipping.
    Mismatch,
    /// In a shift, the motor speed does not move as the modelled torques make it move: the
    /// motor speed sensor (stuck), or an actuator that does not do what it is told (a clutch
    /// slower, weaker or stuck, a derated motor). Two speeds cannot tell which.
    Response,
    /// In a shift, the clutch of this gear holds although the model has it open: stuck
    /// closed, or dragging. The machine is in that gear whatever the commands.
    ClutchHolds(Gear),
}

/// The monitor's state: its checks and the fault latched.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Monitor {
    fault: Option<Fault>,
    range: range::RangeRate,
    frozen_in_gear: frozen::FrozenInGear,
    cross: cross::CrossCheck,
    frozen_in_shift: frozen::FrozenInShift,
    release: release::Release,
    response: response::Response,
    survivor: survivor::Survivor,
    both_frozen: survivor::BothFrozen,
}

impl Monitor {
    /// A monitor for machine `p`.
    pub fn new(p: &MachineParams) -> Self {
        let ratio = [p.total_ratio(Gear::First), p.total_ratio(Gear::Second)];
        Self {
            fault: None,
            range: range::RangeRate::new(p),
            frozen_in_gear: frozen::FrozenInGear::new(ratio),
            cross: cross::CrossCheck::new(ratio),
            frozen_in_shift: frozen::FrozenInShift::NEW,
            release: release::Release::new(ratio),
            response: response::Response::NEW,
            survivor: survivor::Survivor::NEW,
            both_frozen: survivor::BothFrozen::NEW,
        }
    }

    /// The response and release checks at one sample: `model` is what the controller's model
    /// predicts from the commands in force, `Some` while no clutch is clamped; `None`
    /// re-anchors both checks. Returns the latched fault.
    pub fn check_response(
        &mut self,
        t_s: f64,
        omega_m: f64,
        omega_v: f64,
        model: Option<ResponseModel>,
    ) -> Option<Fault> {
        if self.fault.is_some() || !(t_s.is_finite() && omega_m.is_finite()) {
            return self.fault;
        }
        let Some(model) = model.filter(|x| x.motor_accel_rad_s2.is_finite()) else {
            self.response.anchor(t_s, omega_m);
            self.release = release::Release::new(self.release.ratio());
            self.frozen_in_shift = frozen::FrozenInShift::NEW;
            return None;
        };
        let a = model.motor_accel_rad_s2;
        // The time since the last sample the rate check accepted.
        let dt = (t_s - self.range.last_t_s().unwrap_or(t_s)).max(0.0);
        // (A motor at rest reads zero.)
        let frozen = if model.frozen_only && omega_m == 0.0 {
            self.frozen_in_shift = frozen::FrozenInShift::NEW;
            None
        } else {
            self.frozen_in_shift.check(omega_m, dt, a)
        };
        if let Some(f) = frozen {
            self.fault = Some(f);
            return self.fault;
        }
        if model.frozen_only {
            self.response.anchor(t_s, omega_m);
            // Once the model has the off-going clutch open, the torque phase has let it go as
            // much as any release: one that still holds then is stuck (at its clamp from
            // before the shift, the torque slip waited for a slip that never came while the
            // motor, pushing for it, gave the wheels 1.55 times the demand for 1.9 s).
            if model.open.iter().any(|&o| o) && omega_v.is_finite() {
                self.fault = self.release.check(t_s, omega_m, omega_v, &model);
            } else {
                self.release = release::Release::new(self.release.ratio());
            }
            return self.fault;
        }
        if omega_v.is_finite() {
            self.fault = self.release.check(t_s, omega_m, omega_v, &model);
        }
        if self.fault.is_some() {
            return self.fault;
        }
        let sd = model.motor_accel_sd_rad_s2;
        let sd = if sd.is_finite() { sd.max(0.0) } else { 0.0 };
        self.fault = self.response.check(t_s, omega_m, a, sd, dt);
        self.fault
    }

    /// The largest plausible rate of the output speed \[rad/s²\] (the rate check's bound).
    pub fn output_rate_max(&self) -> f64 {
        self.range.output_rate_max()
    }

    /// Latches `f`, found by a check of the controller's own (the drag check after a shift),
    /// unless a fault is latched already.
    pub fn latch(&mut self, f: Fault) {
        self.fault.get_or_insert(f);
    }

    /// After a speed sensor's fault, whether the other reading is lost too (module doc): the
    /// output's `omega_v` after the motor's, the motor's `omega_m` after the output's; `accel`
    /// is the estimated acceleration of that speed \[rad/s²\], `to_motor` its ratio to the
    /// motor's speed (the limp gear's for the output, 1 for the motor). Latches; `false` for
    /// any other fault.
    pub fn survivor_lost(
        &mut self,
        t_s: f64,
        omega_m: f64,
        omega_v: f64,
        accel: f64,
        to_motor: f64,
    ) -> bool {
        let last = self.range.last();
        let (w, before, rate_max) = match self.fault {
            Some(Fault::MotorSensor) => (
                omega_v,
                last.map(|l| (l.0, l.2)),
                self.range.output_rate_max(),
            ),
            Some(Fault::OutputSensor) => (
                omega_m,
                last.map(|l| (l.0, l.1)),
                self.range.motor_rate_max(),
            ),
            _ => return false,
        };
        self.survivor
            .lost(t_s, w, before, rate_max, accel, to_motor)
    }

    /// In the clamped gear of total ratio `r`, with no fault latched: both readings frozen
    /// together (`survivor::BothFrozen`; `load` the road load estimate and its standard deviation, `wheel_nm` the
    /// modelled drive torque, `j_eq` the inertia at the wheels with the motor's through the
    /// gear). Neither speed can then be trusted: latches [`Fault::MotorSensor`] with the
    /// survivor lost ([`Self::blind`]).
    #[allow(clippy::too_many_arguments)]
    pub fn check_both_frozen(
        &mut self,
        t_s: f64,
        omega_m: f64,
        omega_v: f64,
        load: (f64, f64),
        wheel_nm: f64,
        j_eq: f64,
        r: f64,
    ) -> Option<Fault> {
        if self.fault.is_some() {
            return None;
        }
        if self
            .both_frozen
            .check(t_s, omega_m, omega_v, load, wheel_nm, j_eq, r)
        {
            self.fault = Some(Fault::MotorSensor);
            self.survivor.set_lost();
        }
        self.fault
    }

    /// Both speed readings are lost: a sensor's fault latched, and the survivor lost too
    /// ([`Self::survivor_lost`]). Neither speed can be trusted.
    pub fn blind(&self) -> bool {
        self.survivor.is_lost()
    }

    /// The latched fault, if any.
    pub fn fault(&self) -> Option<Fault> {
        self.fault
    }

    /// Checks one sample; `clamped` is the gear whose clutch is clamped in drive, if one is.
    /// Returns the latched fault (a new one, or the one latched before).
    pub fn check(
        &mut self,
        t_s: f64,
        omega_m: f64,
        omega_v: f64,
        clamped: Option<Gear>,
    ) -> Option<Fault> {
        if self.fault.is_some() {
            return self.fault;
        }
        let mut fault = self.range.check(t_s, omega_m, omega_v);
        if fault.is_none() {
            fault = self.frozen_in_gear.check(t_s, omega_m, omega_v, clamped);
        }
        if fault.is_none() {
            fault = self.cross.check(t_s, omega_m, omega_v, clamped);
        }
        self.fault = fault;
        fault
    }
}
