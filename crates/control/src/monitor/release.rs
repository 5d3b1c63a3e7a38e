//! The release check (module doc of [`super`]): in a shift, the off-going clutch, once the
//! model has it open, must let the motor move away from its gear's speed as the modelled
//! torques make it move; a predicted slip beyond [`HOLD_TOL_FACTOR`] times the band, plus the
//! prediction's own accumulated doubt, for [`HOLD_SUSTAIN_S`] from its first sample out, while
//! the measured slip stays in it, latches [`Fault::ClutchHolds`] (or [`Fault::MotorSensor`] if
//! the motor's reading has not changed at all).

use super::{CROSS_TOL_RAD_S, Fault, HOLD_SUSTAIN_S, HOLD_TOL_FACTOR, ResponseModel};
use powershift_plant::Gear;

/// The release check of one clutch: the window's start, the predicted slip, windows missed.
#[derive(Debug, Clone, Copy, PartialEq)]
struct HoldWindow {
    /// The first sample of the prediction's present stretch out of the band, if it is out:
    /// the stretch is timed from its own first sample, so that at a long period one sample out
    /// is not yet a held clutch.
    out_since_s: Option<f64>,
    predicted_slip_rad_s: f64,
    /// The motor reading when the slip entered the band, and whether it has not changed
    /// since, to the bit: a frozen reading is a stuck sensor, not a clutch that holds.
    omega_m0: f64,
    frozen: bool,
    /// The prediction's own uncertainty accumulated since the slip entered the band, three of
    /// the model's standard deviation (the clutches' gains while the estimator learns them),
    /// as the response check has it \[rad/s\].
    doubt_rad_s: f64,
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
                    out_since_s: None,
                    predicted_slip_rad_s: slip,
                    omega_m0: omega_m,
                    frozen: true,
                    doubt_rad_s: 0.0,
                });
                continue;
            };
            w.frozen &= omega_m == w.omega_m0;
            if let Some((t_last, wv_last)) = last {
                let dt = (t_s - t_last).max(0.0);
                w.predicted_slip_rad_s +=
                    model.motor_accel_rad_s2 * dt - self.ratio[k] * (omega_v - wv_last);
                // A gain error persists: its share adds up, not in quadrature.
                w.doubt_rad_s += 3.0 * model.motor_accel_sd_rad_s2 * dt;
            }
            // Out of the band by the prediction while the measurement stays in it, for a
            // whole window: the clutch holds.
            if libm::fabs(w.predicted_slip_rad_s) <= HOLD_TOL_FACTOR * tol + w.doubt_rad_s {
                w.out_since_s = None;
            } else if t_s - *w.out_since_s.get_or_insert(t_s) >= HOLD_SUSTAIN_S {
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
