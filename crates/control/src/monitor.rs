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
//!   not checked: the motor is brought to its speed on purpose, and may linger there). While the measured slip of that clutch
//!   stays within the cross-check's absolute tolerance, the slip the model predicts is integrated from
//!   it (the motor's predicted acceleration, less the gear's share of the measured wheel
//!   acceleration); the prediction beyond [`HOLD_TOL_FACTOR`] times that tolerance for
//!   [`HOLD_SUSTAIN_S`], while the measured slip stays inside it, latches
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
//! A fault latches for the rest of the run: a real transmission controller clears it at the next
//! key cycle, after a service check, not on its own.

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
    /// Which clutches the release check watches: the off-going one, once the model has it
    /// open.
    pub open: [bool; 2],
}

/// The release check of one clutch: the window's start, the predicted slip, windows missed.
#[derive(Debug, Clone, Copy, PartialEq)]
struct HoldWindow {
    /// Since when the prediction has been out of the band (or the last sample it was in).
    t0_s: f64,
    predicted_slip_rad_s: f64,
    /// The motor reading when the slip entered the band, and whether it has not changed
    /// since, to the bit: a frozen reading is a stuck sensor, not a clutch that holds.
    omega_m0: f64,
    frozen: bool,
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

/// The monitor's state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Monitor {
    ratio: [f64; 2],
    w_max: f64,
    motor_rate_max: f64,
    output_rate_max: f64,
    last: Option<(f64, f64, f64)>,
    mismatch_since_s: Option<f64>,
    fault: Option<Fault>,
    /// Response check: window start (time, measured speed), predicted speed, windows failed.
    anchor: Option<(f64, f64)>,
    predicted_rad_s: f64,
    response_misses: u8,
    /// Release check, per clutch.
    hold: [Option<HoldWindow>; 2],
    /// Last sample of the release check (time, output speed).
    hold_last: Option<(f64, f64)>,
    /// Frozen-reading check in gear: the motor reading and the output speed when it last
    /// changed.
    frozen_in_gear: Option<(f64, f64)>,
    /// ...and the output reading and the motor's when the output's last changed.
    frozen_output: Option<(f64, f64)>,
    /// Frozen-reading check in a shift: the motor reading when it last changed, and the change
    /// the model has predicted since.
    frozen_in_shift: Option<(f64, f64)>,
}

impl Monitor {
    /// A monitor for machine `p`.
    pub fn new(p: &MachineParams) -> Self {
        let r1 = p.total_ratio(Gear::First);
        let c2 = 2.0 * p.clutch_capacity_max_nm;
        let weight = p.mass_kg * p.gravity_m_s2 * p.wheel_radius_m;
        Self {
            ratio: [r1, p.total_ratio(Gear::Second)],
            w_max: 3.0 * p.motor_speed_max_rad_s,
            motor_rate_max: RATE_MARGIN * (p.motor_torque_max_nm + c2) / p.j_m_kg_m2,
            output_rate_max: RATE_MARGIN * (c2 * r1 / p.eta + weight) / p.j_v_kg_m2(),
            last: None,
            mismatch_since_s: None,
            fault: None,
            anchor: None,
            predicted_rad_s: 0.0,
            response_misses: 0,
            hold: [None; 2],
            hold_last: None,
            frozen_in_gear: None,
            frozen_output: None,
            frozen_in_shift: None,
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
            self.anchor = Some((t_s, omega_m));
            self.predicted_rad_s = omega_m;
            self.response_misses = 0;
            self.hold = [None; 2];
            self.hold_last = None;
            self.frozen_in_shift = None;
            return None;
        };
        let a = model.motor_accel_rad_s2;
        let dt = (t_s - self.last.map_or(t_s, |l| l.0)).max(0.0);
        if let Some(f) = self.check_frozen_in_shift(omega_m, dt, a) {
            self.fault = Some(f);
            return self.fault;
        }
        if omega_v.is_finite() {
            self.check_release(t_s, omega_m, omega_v, &model);
        }
        if self.fault.is_some() {
            return self.fault;
        }
        let Some((t0, w0)) = self.anchor else {
            self.anchor = Some((t_s, omega_m));
            self.predicted_rad_s = omega_m;
            return None;
        };
        // The prediction advances with the acceleration of the sample before (zero-order hold).
        self.predicted_rad_s += a * (t_s - self.last.map_or(t_s, |l| l.0)).max(0.0);
        if t_s - t0 >= RESPONSE_WINDOW_S {
            let predicted = self.predicted_rad_s - w0;
            let measured = omega_m - w0;
            let tol = RESPONSE_TOL_REL * libm::fabs(predicted) + RESPONSE_TOL_RAD_S;
            if libm::fabs(measured - predicted) > tol {
                self.response_misses += 1;
            } else {
                self.response_misses = 0;
            }
            if self.response_misses >= 2 {
                self.fault = Some(Fault::Response);
            }
            self.anchor = Some((t_s, omega_m));
            self.predicted_rad_s = omega_m;
        }
        self.fault
    }

    /// The frozen-reading checks in gear (module doc): the motor's reading has not changed, to
    /// the bit, while the clamped gear's speed has moved by the cross-check's tolerance; or the
    /// output's reading, not zero (a machine at rest reads zero, and a drop to it is the rate
    /// check's), has not changed while the motor has moved by that much.
    fn check_frozen_in_gear(
        &mut self,
        t_s: f64,
        omega_m: f64,
        omega_v: f64,
        clamped: Option<Gear>,
    ) -> Option<Fault> {
        let Some(g) = clamped.filter(|_| t_s.is_finite()) else {
            self.frozen_in_gear = None;
            self.frozen_output = None;
            return None;
        };
        let r = self.ratio[g.index()];
        let motor = match self.frozen_in_gear {
            Some((wm0, wv0)) if omega_m == wm0 => {
                (r * libm::fabs(omega_v - wv0) >= CROSS_TOL_RAD_S).then_some(Fault::MotorSensor)
            }
            _ => {
                self.frozen_in_gear = Some((omega_m, omega_v));
                None
            }
        };
        let output = match self.frozen_output {
            Some((wv0, wm0)) if omega_v == wv0 && omega_v != 0.0 => {
                (libm::fabs(omega_m - wm0) >= CROSS_TOL_RAD_S).then_some(Fault::OutputSensor)
            }
            _ => {
                self.frozen_output = Some((omega_v, omega_m));
                None
            }
        };
        motor.or(output)
    }

    /// The frozen-reading check in a shift: the motor's reading has not changed, to the bit,
    /// while the model has it move by twice the cross-check's tolerance.
    fn check_frozen_in_shift(&mut self, omega_m: f64, dt_s: f64, accel: f64) -> Option<Fault> {
        match self.frozen_in_shift.as_mut() {
            Some((wm0, predicted)) if omega_m == *wm0 => {
                *predicted += accel * dt_s;
                (libm::fabs(*predicted) >= 2.0 * CROSS_TOL_RAD_S).then_some(Fault::MotorSensor)
            }
            _ => {
                self.frozen_in_shift = Some((omega_m, 0.0));
                None
            }
        }
    }

    /// The release check (module doc) at one sample.
    fn check_release(&mut self, t_s: f64, omega_m: f64, omega_v: f64, model: &ResponseModel) {
        let last = self.hold_last.replace((t_s, omega_v));
        // A clutch that holds has no slip but the sensors' noise: the band is the
        // cross-check's absolute tolerance only (its relative part is for a wrong pulse count,
        // which the cross-check in gear finds).
        let tol = CROSS_TOL_RAD_S;
        for k in 0..2 {
            let slip = omega_m - self.ratio[k] * omega_v;
            if !model.open[k] || libm::fabs(slip) > tol {
                self.hold[k] = None;
                continue;
            }
            let Some(w) = self.hold[k].as_mut() else {
                self.hold[k] = Some(HoldWindow {
                    t0_s: t_s,
                    predicted_slip_rad_s: slip,
                    omega_m0: omega_m,
                    frozen: true,
                });
                continue;
            };
            w.frozen &= omega_m == w.omega_m0;
            if let Some((t_last, wv_last)) = last {
                let dt = (t_s - t_last).max(0.0);
                w.predicted_slip_rad_s +=
                    model.motor_accel_rad_s2 * dt - self.ratio[k] * (omega_v - wv_last);
            }
            // Out of the band by the prediction while the measurement stays in it, for a
            // whole window: the clutch holds.
            if libm::fabs(w.predicted_slip_rad_s) <= HOLD_TOL_FACTOR * tol {
                w.t0_s = t_s;
            } else if t_s - w.t0_s >= HOLD_SUSTAIN_S {
                self.fault = Some(if w.frozen {
                    // The motor's reading has not moved at all: its sensor is stuck (the
                    // wheels' speed, and with it a held gear's, always moves a little).
                    Fault::MotorSensor
                } else if k == 0 {
                    Fault::ClutchHolds(Gear::First)
                } else {
                    Fault::ClutchHolds(Gear::Second)
                });
                return;
            }
        }
    }

    /// The largest plausible rate of the output speed \[rad/s²\] (the rate check's bound).
    pub fn output_rate_max(&self) -> f64 {
        self.output_rate_max
    }

    /// Latches `f`, found by a check of the controller's own (the drag check after a shift),
    /// unless a fault is latched already.
    pub fn latch(&mut self, f: Fault) {
        self.fault.get_or_insert(f);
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
        let motor_ok = omega_m.is_finite() && libm::fabs(omega_m) <= self.w_max;
        let output_ok = omega_v.is_finite() && libm::fabs(omega_v * self.ratio[1]) <= self.w_max;
        let mut fault = match (motor_ok, output_ok) {
            (false, _) => Some(Fault::MotorSensor),
            (true, false) => Some(Fault::OutputSensor),
            _ => None,
        };
        if fault.is_none() && t_s.is_finite() {
            if let Some((t0, wm0, wv0)) = self.last {
                let dt = t_s - t0;
                if dt > 0.0 {
                    if libm::fabs(omega_m - wm0) > self.motor_rate_max * dt + RATE_FLOOR_RAD_S {
                        fault = Some(Fault::MotorSensor);
                    } else if libm::fabs(omega_v - wv0)
                        > self.output_rate_max * dt + RATE_FLOOR_RAD_S / self.ratio[1]
                    {
                        fault = Some(Fault::OutputSensor);
                    }
                }
            }
            if fault.is_none() {
                self.last = Some((t_s, omega_m, omega_v));
            }
        }
        if fault.is_none() {
            fault = self.check_frozen_in_gear(t_s, omega_m, omega_v, clamped);
        }
        if fault.is_none() {
            match clamped {
                Some(g) => {
                    let err = libm::fabs(omega_m - self.ratio[g.index()] * omega_v);
                    if err > cross_tol(omega_m) {
                        let since = *self.mismatch_since_s.get_or_insert(t_s);
                        if t_s - since >= CROSS_HOLD_S {
                            fault = Some(Fault::Mismatch);
                        }
                    } else {
                        self.mismatch_since_s = None;
                    }
                }
                None => self.mismatch_since_s = None,
            }
        }
        self.fault = fault;
        fault
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mon() -> Monitor {
        Monitor::new(&MachineParams::wheel_loader_10t())
    }

    #[test]
    fn a_physically_possible_motion_passes() {
        // The motor at its fastest: full torque and both clutches pulling, 1 kHz.
        let p = MachineParams::wheel_loader_10t();
        let a_m = (p.motor_torque_max_nm + 2.0 * p.clutch_capacity_max_nm) / p.j_m_kg_m2;
        let mut m = mon();
        for k in 0..100 {
            let t = k as f64 * 1e-3;
            assert_eq!(m.check(t, 100.0 + a_m * t, 2.0, None), None, "k = {k}");
        }
    }

    #[test]
    fn a_dropout_names_its_sensor() {
        let mut m = mon();
        m.check(0.0, 150.0, 2.6, None);
        assert_eq!(m.check(0.001, 150.1, 0.0, None), Some(Fault::OutputSensor));
        let mut m = mon();
        m.check(0.0, 150.0, 2.6, None);
        assert_eq!(
            m.check(0.001, f64::NAN, 2.6, None),
            Some(Fault::MotorSensor)
        );
        // Latched.
        assert_eq!(m.check(0.002, 150.0, 2.6, None), Some(Fault::MotorSensor));
    }

    #[test]
    fn a_stuck_sensor_shows_in_the_cross_check_after_its_hold_time() {
        let p = MachineParams::wheel_loader_10t();
        let r1 = p.total_ratio(Gear::First);
        let mut m = mon();
        let mut latched_at = None;
        // The output speed rises at 1 rad/s^2; its sensor is stuck near 2.0 rad/s (it flickers
        // in its last digits: a reading frozen to the bit is the frozen-reading check's, found
        // earlier, as the output sensor).
        for k in 0..2000 {
            let t = k as f64 * 1e-3;
            let wv = 2.0 + 1.0 * t;
            let stuck = 2.0 + 1e-12 * (k % 2) as f64;
            if m.check(t, r1 * wv, stuck, Some(Gear::First)).is_some() {
                latched_at = Some(t);
                break;
            }
        }
        // |w_m - R1 * 2.0| = R1 t exceeds max(3, 0.03 w_m) at t = 3/R1 + ..., then 30 ms.
        let t = latched_at.expect("the stuck sensor is caught");
        let w = |t: f64| r1 * (2.0 + t);
        let first = (0..2000)
            .map(|k| k as f64 * 1e-3)
            .find(|&t| r1 * t > CROSS_TOL_RAD_S.max(CROSS_TOL_REL * w(t)))
            .unwrap();
        assert!(
            (t - (first + CROSS_HOLD_S)).abs() < 1.5e-3,
            "{t} vs {first}"
        );
    }

    /// Feeds `n` samples at 1 kHz of a shift in which the model predicts the motor to leave
    /// gear 1's speed at `predicted` rad/s² (clutch 1 released), while the measured motor
    /// speed does `measured(t)` and the wheels turn at a constant 3.5 rad/s; returns the fault
    /// and when.
    fn release_case(
        predicted: f64,
        measured: impl Fn(f64) -> f64,
        n: usize,
    ) -> Option<(Fault, f64)> {
        let p = MachineParams::wheel_loader_10t();
        let r1 = p.total_ratio(Gear::First);
        let mut m = mon();
        let model = ResponseModel {
            motor_accel_rad_s2: predicted,
            open: [true, false],
        };
        for k in 0..n {
            let t = k as f64 * 1e-3;
            let w_v = 3.5 + 1e-4 * t;
            let w_m = measured(t) + r1 * w_v;
            // As the controllers call them: the response checks, then the others.
            let f = m
                .check_response(t, w_m, w_v, Some(model))
                .or(m.check(t, w_m, w_v, None));
            if let Some(f) = f {
                return Some((f, t));
            }
        }
        None
    }

    #[test]
    fn a_released_clutch_that_holds_is_found_within_the_time_the_prediction_needs() {
        // Predicted: the motor's slip leaves at 300 rad/s²; measured: it stays at gear 1's
        // speed. The predicted slip passes twice the 3 rad/s band after 6/300 = 20 ms, and the
        // fault needs the sustain time more.
        let (f, t) = release_case(-300.0, |_| 0.0, 500).unwrap();
        assert_eq!(f, Fault::ClutchHolds(Gear::First));
        let expected = HOLD_TOL_FACTOR * CROSS_TOL_RAD_S / 300.0 + HOLD_SUSTAIN_S;
        assert!((t - expected).abs() <= 2e-3, "{t} vs {expected}");
    }

    #[test]
    fn a_motor_that_moves_slower_than_modelled_is_no_hold() {
        // Half the predicted acceleration (a 50 % model error): the measured slip leaves the
        // band before the prediction has been out of twice the band for the sustain time.
        assert_eq!(release_case(-300.0, |t| -150.0 * t, 500), None);
    }

    #[test]
    fn a_frozen_motor_reading_is_a_stuck_sensor_not_a_clutch_that_holds() {
        let p = MachineParams::wheel_loader_10t();
        let r1 = p.total_ratio(Gear::First);
        let w0 = r1 * 3.5;
        let mut m = mon();
        let model = ResponseModel {
            motor_accel_rad_s2: -300.0,
            open: [true, false],
        };
        let mut found = None;
        for k in 0..500 {
            let t = k as f64 * 1e-3;
            let w_v = 3.5 + 0.01 * t;
            let f = m
                .check_response(t, w0, w_v, Some(model))
                .or(m.check(t, w0, w_v, None));
            if let Some(f) = f {
                found = Some((f, t));
                break;
            }
        }
        // Found as the motor's sensor by the frozen-reading check once the model has the motor
        // move by twice the cross-check's tolerance (6 rad/s at 300 rad/s²: 20 ms), before the
        // release check's sustain and the response check's first window have ended.
        let (f, t) = found.unwrap();
        assert_eq!(f, Fault::MotorSensor);
        let expected = 2.0 * CROSS_TOL_RAD_S / 300.0;
        assert!((t - expected).abs() <= 2e-3, "{t} vs {expected}");
    }

    #[test]
    fn a_frozen_motor_reading_in_gear_is_found_once_the_gear_has_moved_and_not_at_rest() {
        let p = MachineParams::wheel_loader_10t();
        let r1 = p.total_ratio(Gear::First);
        // The wheels speed up at 0.5 rad/s² while the motor's reading stays put: the gear's
        // speed has moved 3 rad/s after 3 / (0.5 R_1) s.
        let mut m = mon();
        let mut found = None;
        for k in 0..1000 {
            let t = k as f64 * 1e-3;
            let w_v = 3.0 + 0.5 * t;
            if let Some(f) = m.check(t, r1 * 3.0, w_v, Some(Gear::First)) {
                found = Some((f, t));
                break;
            }
        }
        let (f, t) = found.unwrap();
        assert_eq!(f, Fault::MotorSensor);
        let expected = CROSS_TOL_RAD_S / (0.5 * r1);
        assert!((t - expected).abs() <= 2e-3, "{t} vs {expected}");
        // The output's reading frozen while the motor speeds up at 50 rad/s²: found once the
        // motor has moved 3 rad/s, 60 ms.
        let mut m = mon();
        let mut found = None;
        for k in 0..1000 {
            let t = k as f64 * 1e-3;
            if let Some(f) = m.check(t, r1 * 3.0 + 50.0 * t, 3.0, Some(Gear::First)) {
                found = Some((f, t));
                break;
            }
        }
        let (f, t) = found.unwrap();
        assert_eq!(f, Fault::OutputSensor);
        assert!((t - CROSS_TOL_RAD_S / 50.0).abs() <= 2e-3, "{t}");
        // At rest nothing moves, and an unchanged reading is no fault.
        let mut m = mon();
        for k in 0..1000 {
            let t = k as f64 * 1e-3;
            assert_eq!(m.check(t, 0.0, 0.0, Some(Gear::First)), None);
        }
    }
}
