//! The frozen-reading checks (module doc of [`super`]): a live reading always moves a little
//! (noise, quantisation, the motion itself); one that has not changed at all, to the bit, while
//! the machine has moved, is a stuck sensor.

use super::{CROSS_TOL_RAD_S, Fault};
use powershift_plant::Gear;

/// In gear: the motor's reading against the clamped gear's speed, the output's against the
/// motor's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct FrozenInGear {
    ratio: [f64; 2],
    /// The motor reading and the output speed when the motor's reading last changed.
    motor: Option<(f64, f64)>,
    /// The output reading and the motor's when the output's last changed.
    output: Option<(f64, f64)>,
}

impl FrozenInGear {
    pub const fn new(ratio: [f64; 2]) -> Self {
        Self {
            ratio,
            motor: None,
            output: None,
        }
    }

    /// The motor's reading has not changed while the clamped gear's speed has moved by the
    /// cross-check's tolerance; or the output's reading, not zero (a machine at rest reads
    /// zero, and a drop to it is the rate check's), has not changed while the motor has moved
    /// by that much.
    pub fn check(
        &mut self,
        t_s: f64,
        omega_m: f64,
        omega_v: f64,
        clamped: Option<Gear>,
    ) -> Option<Fault> {
        let Some(g) = clamped.filter(|_| t_s.is_finite()) else {
            self.motor = None;
            self.output = None;
            return None;
        };
        let r = self.ratio[g.index()];
        let motor = match self.motor {
            Some((wm0, wv0)) if omega_m == wm0 => {
                (r * libm::fabs(omega_v - wv0) >= CROSS_TOL_RAD_S).then_some(Fault::MotorSensor)
            }
            _ => {
                self.motor = Some((omega_m, omega_v));
                None
            }
        };
        let output = match self.output {
            Some((wv0, wm0)) if omega_v == wv0 && omega_v != 0.0 => {
                (libm::fabs(omega_m - wm0) >= CROSS_TOL_RAD_S).then_some(Fault::OutputSensor)
            }
            _ => {
                self.output = Some((omega_v, omega_m));
                None
            }
        };
        motor.or(output)
    }
}

/// In a shift: the motor's reading against the motion the model predicts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct FrozenInShift {
    /// The motor reading when it last changed, and the change the model has predicted since.
    since: Option<(f64, f64)>,
}

impl FrozenInShift {
    pub const NEW: FrozenInShift = FrozenInShift { since: None };

    /// The motor's reading has not changed while the model has it move by twice the
    /// cross-check's tolerance; `accel` is the predicted acceleration over the last `dt_s`.
    pub fn check(&mut self, omega_m: f64, dt_s: f64, accel: f64) -> Option<Fault> {
        match self.since.as_mut() {
            Some((wm0, predicted)) if omega_m == *wm0 => {
                *predicted += accel * dt_s;
                (libm::fabs(*predicted) >= 2.0 * CROSS_TOL_RAD_S).then_some(Fault::MotorSensor)
            }
            _ => {
                self.since = Some((omega_m, 0.0));
                None
            }
        }
    }
}
