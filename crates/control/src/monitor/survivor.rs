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

#[cfg(test)]
mod tests {
    use super::*;

    /// 1 ms samples of a reading `w(t)`, with the model's acceleration `accel` (referred to the
    /// motor: `to_motor` 1), from the last accepted sample `(0, w(0))`; the first time it is
    /// found lost.
    fn first_lost(w: impl Fn(f64) -> f64, accel: f64, rate_max: f64) -> Option<f64> {
        let mut s = Survivor::NEW;
        let before = Some((0.0, w(0.0)));
        (1..1000)
            .map(|k| k as f64 * 1e-3)
            .find(|&t| s.lost(t, w(t), before, rate_max, accel, 1.0))
    }

    #[test]
    fn a_live_reading_that_moves_with_the_model_is_kept() {
        // The motor accelerating at 20 rad/s² and read so, within the rate bound.
        assert_eq!(first_lost(|t| 200.0 + 20.0 * t, 20.0, 100.0), None);
        // A machine at rest reads zero, whatever the model says.
        assert_eq!(first_lost(|_| 0.0, 20.0, 100.0), None);
    }

    #[test]
    fn a_frozen_reading_is_lost_once_the_model_has_moved_it_by_twice_the_tolerance() {
        // Stuck at 200 rad/s from the first sample (1 ms) while the model has the motor at
        // 20 rad/s²: lost once the model has moved it by `2 CROSS_TOL` since, never earlier,
        // and within two samples of it (the sum of the steps' rounding).
        let t = first_lost(|_| 200.0, 20.0, 100.0).unwrap();
        let moved = 1e-3 + 2.0 * CROSS_TOL_RAD_S / 20.0;
        assert!(t >= moved - 1e-12 && t <= moved + 2e-3, "{t} vs {moved}");
    }

    #[test]
    fn a_jump_or_a_lost_reading_is_lost_at_once_and_latches() {
        // From 200 rad/s to 0 in one sample: faster than 100 rad/s² allows.
        assert_eq!(
            first_lost(|t| if t < 0.01 { 200.0 } else { 0.0 }, 0.0, 100.0),
            Some(0.01)
        );
        assert_eq!(first_lost(|_| f64::NAN, 0.0, 100.0), Some(1e-3));
        let mut s = Survivor::NEW;
        assert!(s.lost(0.1, f64::NAN, None, 100.0, 0.0, 1.0));
        assert!(s.lost(0.2, 200.0, None, 100.0, 0.0, 1.0) && s.is_lost());
    }
}
