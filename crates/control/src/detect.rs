//! Lock-up detection from the two speed sensors.

/// Slip below which a clutch whose slip has stopped changing is taken as locked \[rad/s\].
pub const LOCK_SLIP_RAD_S: f64 = 0.05;

/// Whether a clutch whose slip was `last` one sample ago and is `now` has locked up: its slip
/// is exactly zero, has changed sign, or is below [`LOCK_SLIP_RAD_S`] and changed by less than
/// `rate_tol` over the sample.
#[inline]
pub fn lock_seen(now: f64, last: f64, rate_tol: f64) -> bool {
    now == 0.0
        || now * last < 0.0
        || (libm::fabs(now) < LOCK_SLIP_RAD_S && libm::fabs(now - last) < rate_tol)
}

/// Whether a slip that was `last` one sample ago and is `now` has settled at zero: below
/// [`LOCK_SLIP_RAD_S`] and changed by less than `rate_tol` over the sample (a sign change alone
/// is no lock-up where the slip is an estimate with noise: see the paper controller's
/// `LOCK_SIGMAS`).
#[inline]
pub fn lock_steady(now: f64, last: f64, rate_tol: f64) -> bool {
    libm::fabs(now) < LOCK_SLIP_RAD_S && libm::fabs(now - last) < rate_tol
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_slip_still_falling_is_not_a_lock_up() {
        // 10 rad/s^2 at 1 ms: 0.01 rad/s per sample.
        assert!(!lock_seen(0.03, 0.04, 0.003));
        assert!(lock_seen(0.0, 0.01, 0.003));
        assert!(lock_seen(-0.001, 0.009, 0.003));
        assert!(lock_seen(0.02, 0.0205, 0.003));
    }
}
