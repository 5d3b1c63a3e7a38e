//! The release check (module doc of [`super`]): in a shift, the off-going clutch, once the
//! model has it open, must let the motor move away from its gear's speed as the modelled
//! torques make it move; a predicted slip beyond [`HOLD_TOL_FACTOR`] times the band for
//! [`HOLD_SUSTAIN_S`], while the measured slip stays in it, latches [`Fault::ClutchHolds`] (or
//! [`Fault::MotorSensor`] if the motor's reading has not changed at all).

use super::{CROSS_TOL_RAD_S, Fault, HOLD_SUSTAIN_S, HOLD_TOL_FACTOR, ResponseModel};
use powershift_plant::Gear;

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

/// The release check of both clutches.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Release {
    ratio: [f64; 2],
    /// Per clutch.
    hold: [Option<HoldWindow>; 2],
    /// The last sample (time, output speed).
    last: Option<(f64, f64)>,
}

impl Release {
    pub const fn new(ratio: [f64; 2]) -> Self {
        Self {
            ratio,
            hold: [None; 2],
            last: None,
        }
    }

    /// The total ratios it was made with.
    pub const fn ratio(&self) -> [f64; 2] {
        self.ratio
    }

    /// One sample, with what the model predicts.
    pub fn check(
        &mut self,
        t_s: f64,
        omega_m: f64,
        omega_v: f64,
        model: &ResponseModel,
    ) -> Option<Fault> {
        let last = self.last.replace((t_s, omega_v));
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
                return Some(if w.frozen {
                    // The motor's reading has not moved at all: its sensor is stuck (the
                    // wheels' speed, and with it a held gear's, always moves a little).
                    Fault::MotorSensor
                } else if k == 0 {
                    Fault::ClutchHolds(Gear::First)
                } else {
                    Fault::ClutchHolds(Gear::Second)
                });
            }
        }
        None
    }
}
