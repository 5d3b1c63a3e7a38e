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

    /// Latches it lost (found by another check).
    pub fn set_lost(&mut self) {
        self.lost = true;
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

/// Both readings frozen together in gear (module doc of [`super`]): the in-gear frozen check
/// compares each with the other, so two stuck at once pass it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct BothFrozen {
    /// The readings when they last changed (time, motor, output), and the road load estimate
    /// then with its standard deviation \[N·m\].
    last: Option<(f64, f64, f64, f64, f64)>,
    /// The motor's motion the model has predicted since \[rad/s\].
    moved: f64,
}

impl BothFrozen {
    pub const NEW: BothFrozen = BothFrozen {
        last: None,
        moved: 0.0,
    };

    /// Whether both readings, unchanged to the bit and not zero (a machine at rest reads
    /// zero), have been so while the model has moved the motor by twice the cross-check's
    /// tolerance: in the clamped gear of total ratio `r`, `(J_eq) a_v = wheel_nm - T_L`, with
    /// `wheel_nm` the modelled drive torque at the wheels and `T_L` the road load estimate
    /// `load_nm` from when the readings last changed (the estimate since is corrected by the
    /// frozen readings themselves). Only the net torque beyond three standard deviations
    /// `load_sd_nm` of that load counts: at power-up the road is unknown, and a machine that
    /// cruises steadily, read exactly, reads the same from its first sample on.
    #[allow(clippy::too_many_arguments)]
    pub fn check(
        &mut self,
        t_s: f64,
        omega_m: f64,
        omega_v: f64,
        (load_nm, load_sd_nm): (f64, f64),
        wheel_nm: f64,
        j_eq: f64,
        r: f64,
    ) -> bool {
        let live = |w: f64| w.is_finite() && w != 0.0;
        match self.last {
            Some((t0, wm, wv, load, sd)) if omega_m == wm && omega_v == wv && live(omega_m) => {
                let dt = (t_s - t0).max(0.0);
                let net = (libm::fabs(wheel_nm - load) - 3.0 * sd).max(0.0);
                let a_m = r * net / j_eq;
                if a_m.is_finite() {
                    self.moved += a_m * dt;
                }
                self.last = Some((t_s, wm, wv, load, sd));
                self.moved >= 2.0 * CROSS_TOL_RAD_S
            }
            _ => {
                self.last = Some((t_s, omega_m, omega_v, load_nm, load_sd_nm));
                self.moved = 0.0;
                false
            }
        }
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
    fn both_readings_frozen_in_gear_are_lost_once_the_model_moves_the_machine() {
        // Gear of total ratio 58, 15 000 kg·m² at the wheels: 10 kN·m of drive against the
        // 4 kN·m of road load held from when the readings last changed accelerate the wheels
        // at 0.4 rad/s², the motor at 23.2 rad/s²; both readings frozen at 200 and 3.45 rad/s
        // from 1 ms are lost once that has moved the motor by `2 CROSS_TOL`, not before.
        let (r, j_eq, wheel, load) = (58.0, 15_000.0, 10_000.0, 4_000.0);
        let a_m = r * (wheel - load) / j_eq;
        let mut b = BothFrozen::NEW;
        let found = (1..1000).map(|k| k as f64 * 1e-3).find(|&t| {
            // The estimate after the freeze takes the drive for load: it is not the one used.
            let load_now = if t < 2e-3 { load } else { wheel };
            b.check(t, 200.0, 3.45, (load_now, 0.0), wheel, j_eq, r)
        });
        let moved = 1e-3 + 2.0 * CROSS_TOL_RAD_S / a_m;
        let t = found.unwrap();
        assert!(t >= moved - 1e-12 && t <= moved + 2e-3, "{t} vs {moved}");
        // At rest (both read zero), or balanced by the road, nothing is found.
        let mut b = BothFrozen::NEW;
        assert!(!(1..1000).any(|k| b.check(
            k as f64 * 1e-3,
            0.0,
            0.0,
            (load, 0.0),
            wheel,
            j_eq,
            r
        )));
        let mut b = BothFrozen::NEW;
        assert!(!(1..1000).any(|k| b.check(
            k as f64 * 1e-3,
            200.0,
            3.45,
            (load, 0.0),
            load,
            j_eq,
            r
        )));
        // One reading alive: the in-gear frozen check's matter, not this one's.
        let mut b = BothFrozen::NEW;
        assert!(!(1..1000).any(|k| {
            let t = k as f64 * 1e-3;
            b.check(t, 200.0 + t, 3.45, (load, 0.0), wheel, j_eq, r)
        }));
    }

    #[test]
    fn an_uncertain_road_explains_what_it_can() {
        // The same freeze with the load known only to 1 kN·m (one standard deviation): only the
        // net torque beyond 3 kN·m counts, 3 kN·m of the 6, so the motion takes twice as long.
        let (r, j_eq, wheel, load) = (58.0, 15_000.0, 10_000.0, 4_000.0);
        let a_m = r * (wheel - load - 3_000.0) / j_eq;
        let mut b = BothFrozen::NEW;
        let t = (1..2000)
            .map(|k| k as f64 * 1e-3)
            .find(|&t| b.check(t, 200.0, 3.45, (load, 1_000.0), wheel, j_eq, r))
            .unwrap();
        let moved = 1e-3 + 2.0 * CROSS_TOL_RAD_S / a_m;
        assert!(t >= moved - 1e-12 && t <= moved + 2e-3, "{t} vs {moved}");
        // At power-up the road is unknown (20 kN·m): a steady reading is no fault.
        let mut b = BothFrozen::NEW;
        assert!(
            !(1..5000)
                .any(|k| { b.check(k as f64 * 1e-3, 200.0, 3.45, (0.0, 2.0e4), wheel, j_eq, r) })
        );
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
