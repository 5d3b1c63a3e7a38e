//! The reading left after one speed sensor's fault (module doc of [`super`]): the limp drives
//! on it alone, so it is watched as the lost one was, and for the freeze that the other sensor
//! can no longer show.

use super::{CROSS_TOL_RAD_S, RATE_FLOOR_RAD_S};

/// The surviving reading's checks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Survivor {
    /// The last reading accepted (time, value).
    last: Option<(f64, f64)>,
    /// The reading when it last changed, and the change of the motor's speed the estimated
    /// motion has predicted since \[rad/s\].
    frozen: Option<(f64, f64)>,
    /// Lost: latched.
    lost: bool,
}

impl Survivor {
    pub const NEW: Survivor = Survivor {
        last: None,
        frozen: None,
        lost: false,
    };

    /// Latched as lost.
    pub fn is_lost(&self) -> bool {
        self.lost
    }

    /// Whether the surviving reading `w` at `t_s` is lost: not finite, changing since the last
    /// accepted one (at first, the last sample the rate check accepted, `before`) faster than
    /// `rate_max` allows, or unchanged to the bit, not zero (a machine at rest reads zero),
    /// while the estimated motion, `accel` referred to the motor's speed through `to_motor`,
    /// has moved it by twice the cross-check's tolerance. Latches.
    pub fn lost(
        &mut self,
        t_s: f64,
        w: f64,
        before: Option<(f64, f64)>,
        rate_max: f64,
        accel: f64,
        to_motor: f64,
    ) -> bool {
        if self.lost {
            return true;
        }
        if !(t_s.is_finite() && w.is_finite()) {
            self.lost = true;
            return true;
        }
        if let Some((t0, w0)) = self.last.or(before) {
            let dt = t_s - t0;
            if dt > 0.0 && libm::fabs(w - w0) > rate_max * dt + RATE_FLOOR_RAD_S / to_motor {
                self.lost = true;
                return true;
            }
            let predicted = match self.frozen {
                Some((f0, moved)) if w == f0 && w != 0.0 => {
                    moved + libm::fabs(accel * to_motor) * dt.max(0.0)
                }
                _ => 0.0,
            };
            self.frozen = Some((w, predicted));
            if predicted >= 2.0 * CROSS_TOL_RAD_S {
                self.lost = true;
                return true;
            }
        }
        self.last = Some((t_s, w));
        false
    }
}
