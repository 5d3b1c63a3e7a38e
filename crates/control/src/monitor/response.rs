//! The response check (module doc of [`super`]): in a shift the measured motor speed must move
//! as the modelled torques make it move, `J_m w_m' = T_m - T_c`, within [`RESPONSE_TOL_REL`] of
//! the predicted change plus [`RESPONSE_TOL_RAD_S`] over each window of [`RESPONSE_WINDOW_S`];
//! two windows in a row outside latch [`Fault::Response`].

use super::{Fault, RESPONSE_TOL_RAD_S, RESPONSE_TOL_REL, RESPONSE_WINDOW_S};

/// The response check's window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Response {
    /// The window's start (time, measured motor speed).
    anchor: Option<(f64, f64)>,
    /// The motor speed the model predicts now, from the window's start \[rad/s\].
    predicted_rad_s: f64,
    /// Windows missed in a row.
    misses: u8,
    /// The prediction's own uncertainty accumulated over the window \[rad/s\].
    doubt_rad_s: f64,
}

impl Response {
    pub const NEW: Response = Response {
        anchor: None,
        predicted_rad_s: 0.0,
        misses: 0,
        doubt_rad_s: 0.0,
    };

    /// Starts a window at `t_s` at the measured `omega_m` (no clutch slips by design: nothing
    /// to predict).
    pub fn anchor(&mut self, t_s: f64, omega_m: f64) {
        self.anchor = Some((t_s, omega_m));
        self.predicted_rad_s = omega_m;
        self.misses = 0;
        self.doubt_rad_s = 0.0;
    }

    /// One sample with the predicted motor acceleration `accel`, uncertain by `accel_sd`, of
    /// the sample `dt_s` before (a zero-order hold).
    pub fn check(
        &mut self,
        t_s: f64,
        omega_m: f64,
        accel: f64,
        accel_sd: f64,
        dt_s: f64,
    ) -> Option<Fault> {
        let Some((t0, w0)) = self.anchor else {
            self.anchor = Some((t_s, omega_m));
            self.predicted_rad_s = omega_m;
            return None;
        };
        self.predicted_rad_s += accel * dt_s;
        // A gain error persists through the window: its share adds up, not in quadrature.
        self.doubt_rad_s += 3.0 * accel_sd * dt_s;
        let mut fault = None;
        if t_s - t0 >= RESPONSE_WINDOW_S {
            let predicted = self.predicted_rad_s - w0;
            let measured = omega_m - w0;
            let tol =
                RESPONSE_TOL_REL * libm::fabs(predicted) + RESPONSE_TOL_RAD_S + self.doubt_rad_s;
            if libm::fabs(measured - predicted) > tol {
                self.misses += 1;
            } else {
                self.misses = 0;
            }
            if self.misses >= 2 {
                fault = Some(Fault::Response);
            }
            self.anchor = Some((t_s, omega_m));
            self.predicted_rad_s = omega_m;
            self.doubt_rad_s = 0.0;
        }
        fault
    }
}
