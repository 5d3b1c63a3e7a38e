//! What the motor can carry during a shift: the bounds on the tracked drive torque, and the
//! downshift's speed check.
//!
//! * Upshift torque phase: the motor carries the oncoming clutch's torque `T_d*/(eta R_2)`
//!   while it still turns at gear 1's speed, and keeps accelerating with the machine
//!   (`J_m R_1 â_v`): `T_d* <= eta R_2 (m T_max(w_m) - J_m R_1 max(â_v, 0))`, `m` the
//!   [`c::MOTOR_MARGIN`]; the estimated disturbance of the motor's acceleration `d_m`
//!   ([`crate::estimator`]: what the motor and clutch models get wrong) is taken off what the
//!   motor has, `J_m d_m`.
//! * Downshift while clutch 2 holds its capacity: the motor carries it at the low gear's speed,
//!   follows the machine there and still raises the oncoming slip at
//!   [`c::DOWNSHIFT_MIN_SYNC_RATE_RAD_S2`].

use super::sample::Sample;
use super::{Constants, constants as c};

/// Whether the low gear would put the motor above [`c::DOWNSHIFT_SPEED_FRACTION`] of its limit.
pub(super) fn downshift_overspeeds(k: &Constants, s: &Sample) -> bool {
    k.ratio[0] * s.omega_v + c::CROSS_SHIFT_SLIP_RAD_S
        > c::DOWNSHIFT_SPEED_FRACTION * k.limits.speed_max_rad_s
}

/// The largest drive torque a downshift can track while clutch 2 holds it (module doc).
pub(super) fn downshift_bound(k: &Constants, s: &Sample) -> f64 {
    let w_low = k.ratio[0] * s.omega_v + c::CROSS_SHIFT_SLIP_RAD_S;
    let avail = c::MOTOR_MARGIN * k.limits.torque_max_at(w_low)
        - k.j_m
            * (k.ratio[0] * s.accel_v.max(0.0) + c::DOWNSHIFT_MIN_SYNC_RATE_RAD_S2 - s.motor_dist);
    avail * k.eta * k.ratio[1]
}

/// The largest drive torque the upshift's torque phase can track (module doc).
pub(super) fn upshift_torque_phase_bound(k: &Constants, s: &Sample) -> f64 {
    let avail =
        c::MOTOR_MARGIN * s.motor_max_nm - k.j_m * (k.ratio[0] * s.accel_v.max(0.0) - s.motor_dist);
    avail * k.eta * k.ratio[1]
}
