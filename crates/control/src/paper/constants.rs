//! The documented constants of the paper's controller. None of them is a calibration
//! parameter: the trade-off between rapidity and smoothness is set by `Γ2,1` and `Γ2,2` alone.

/// Slip the motor holds on the off-going clutch during the upshift torque phase, `Ω_tp`
/// \[rad/s\]. Small, so that the off-going clutch's heat stays small, and large enough that the
/// slip never crosses zero while that clutch still carries torque (the notes' weak spot).
pub const TORQUE_PHASE_SLIP_RAD_S: f64 = 4.0;

/// The torque phase regulates the off-going slip with a critically damped law this many
/// times faster than the smooth phases' `1/(2 theta_m)`, using the slip-rate estimate, so
/// that the off-going clutch slips within a few tens of milliseconds.
pub const TORQUE_PHASE_BANDWIDTH_FACTOR: f64 = 4.0;

/// The handover starts once the off-going slip reaches this fraction of the torque-phase
/// slip target: the clutch then surely slips, and the slip bank is built.
pub const HANDOVER_START_FRACTION: f64 = 0.6;

/// Slip of the oncoming clutch at which the downshift cross-shift starts, `Ω2,1` \[rad/s\].
pub const CROSS_SHIFT_SLIP_RAD_S: f64 = 2.0;

/// Slip below which the second smooth phase gives way to the forced engagement, `Ω_f`
/// \[rad/s\]. It is below `2 theta_m |Γ2,2|` for every allowed `Γ2,2` with the paper's
/// `theta_m`, so the smooth trajectory itself would cross zero at `Γ2,2`.
pub const FORCED_SLIP_RAD_S: f64 = 0.15;

/// The slip the landing engagement lands at before its forced phase, `Ω_L` \[rad/s\]: a third
/// of `Ω_f`, since the landing arrives at the lock-up rate `Γ2,2` itself (the paper's smooth
/// phase needs `Ω_f` to settle on it); at `Γ2,2 = -3` the forced phase lasts 17 ms.
pub const LANDING_SLIP_RAD_S: f64 = 0.05;

/// Duration of a torque handover in clutch time constants: `3 theta_c` lets the capacity
/// actuators follow the linear ramps closely.
pub const HANDOVER_THETA_C: f64 = 3.0;

/// The upshift's motor-led handover ends within this many clutch time constants at the
/// latest: the off-going target falls at least along a ramp that reaches zero then.
pub const HANDOVER_DEADLINE_THETA_C: f64 = 6.0;

/// A release is done when the capacity is within this fraction of its target: the last part
/// of a release approaches its target at the actuator's own pace (the generator's
/// `release`), and the torque phase that follows lets the motor break the clutch away.
pub const RELEASE_TOLERANCE: f64 = 0.1;

/// A release goes as fast as the actuator allows down to this many times its target, then
/// approaches the target at the actuator's own pace: an actuator up to `1 - 1/2^(1/1.43)`
/// ≈ 38 % faster than modelled reaches the target from above.
pub const RELEASE_FAST_FACTOR: f64 = 2.0;

/// A handover is done when the off-going capacity is below this \[N·m\]: a reversal of its slip
/// afterwards moves the drive torque by at most `2 eta R_1` times this, 52 N m in gear 1 of the
/// paper's machine.
pub const EMPTY_NM: f64 = 0.5;

/// The clamp phase ends when the oncoming capacity reaches this fraction of the clamp value.
pub const CLAMP_DONE_FRACTION: f64 = 0.9;
/// For this long after lock-up is taken as seen \[s\], the oncoming capacity rises at only
/// [`CLAMP_SOFT_RATE_NM_S`]: with real sensors the lock-up is seen within the slip estimate's
/// doubt (a few tenths of a rad/s at 60 pulses per motor revolution), and a clutch that still
/// slips that much under a capacity raised at once to the clamp locks at a slip rate of
/// `ΔC / J_m`, tens of rad/s², and jolts the machine by eq. TorqueDrop. Raised at rate `r`, a
/// residual slip `s0` closes in `√(2 J_m s0 / r)` at `√(2 s0 r / J_m)`: 0.2 rad/s on the
/// paper's motor (1.5 kg·m²) at 1000 N·m/s locks within 25 ms at 16 rad/s², near the forced
/// phase's own rate, and any slip up to `r t² / 2 J_m` = 2 rad/s closes within the soft time.
/// Short, since the soft clamp slows the drag check of a stuck off-going clutch.
pub const CLAMP_SOFT_S: f64 = 0.08;
/// A slip estimate beyond this during [`CLAMP_SOFT_S`] \[rad/s\] is no residual slip closing
/// but the clutch breaking away (a stuck off-going clutch drags against it): the clamp is
/// raised at once.
pub const CLAMP_SOFT_SLIP_MAX_RAD_S: f64 = 1.0;
/// The oncoming capacity's rate of rise during [`CLAMP_SOFT_S`] \[N·m/s\].
pub const CLAMP_SOFT_RATE_NM_S: f64 = 1000.0;
/// During [`CLAMP_SOFT_S`] the oncoming clutch has at least this margin over the capacity the
/// demand needs, whatever the ramp \[-\].
pub const CLAMP_SOFT_MARGIN: f64 = 0.05;

/// Motor torque commanded in the fast phases \[N·m\]: zero, the paper keeps the power flow
/// positive. The slip laws of the other phases may brake with the motor when they need to.
pub const SHIFT_MOTOR_TORQUE_MIN_NM: f64 = 0.0;

/// Fraction of the motor torque available that a held clutch capacity, together with the
/// motor's own acceleration, may take during a shift; the rest is the motor's margin for slip
/// control.
pub const MOTOR_MARGIN: f64 = 0.97;

/// A downshift is refused if the low gear would put the motor above this fraction of its
/// speed limit.
pub const DOWNSHIFT_SPEED_FRACTION: f64 = 0.95;

/// Time constant of the wheel-acceleration estimate \[s\]
/// ([`crate::estimate::RateEstimator`]).
pub const ACCEL_FILTER_TAU_S: f64 = 0.02;

/// During the upshift handover, the off-going clutch is opened at once if its slip falls to
/// this fraction of `Ω_tp`.
pub const HANDOVER_GUARD_FRACTION: f64 = 0.1;

/// Lead of the drive law over the motor lag: `T_m' = T* + G (T* - T̂_m)`, which shortens the
/// motor's settling from `theta_m` to `theta_m / (1 + G)`.
pub const DRIVE_LEAD_GAIN: f64 = 3.0;

/// Time constant of the measured slip-rate estimate \[s\] (the measured slips differentiated
/// and low-passed).
pub const SLIP_RATE_FILTER_TAU_S: f64 = 0.01;

/// A fast or smooth phase whose slip has stopped approaching its target for this many motor
/// time constants moves on (a stall: an error in the controller's clutch model, a demand
/// that fell): fast to smooth, smooth to forced.
pub const STALL_THETA_M: f64 = 2.0;

/// The forced phase closes a loop on the measured slip rate (proportional-integral), with a
/// critically damped error response this many times faster than `1/(2 theta_m)`.
pub const FORCED_BANDWIDTH_FACTOR: f64 = 4.0;

/// Lock-up is taken as seen when the slip is below the detector's threshold and changed by
/// less than this fraction of `|Γ2,2| T` over the last sample.
pub const LOCK_RATE_FRACTION: f64 = 0.3;

/// Lock-up is taken as seen once the estimated slip is past zero by this many of its standard
/// deviations: raising the clamp on a clutch that still slips would push extra torque to the
/// wheels, and a stuck clutch's slip estimate keeps falling past zero until its model follows.
pub const LOCK_SIGMAS: f64 = 3.0;

/// Absolute allowance on the release test \[N·m\]: it keeps a release that converges
/// exponentially from waiting for its last fraction of a newton metre.
pub const RELEASE_ALLOWANCE_NM: f64 = 1.0;

/// While a downshift's off-going clutch holds its capacity, the tracked demand is bounded so
/// that the motor keeps at least this rate of slip reduction on the oncoming clutch
/// \[rad/s²\].
pub const DOWNSHIFT_MIN_SYNC_RATE_RAD_S2: f64 = 20.0;

/// Time constant of the filter on the tracked torque's bound during a shift \[s\]: the clutch
/// lag's own, so that the bound moves no faster than a clutch can follow.
pub const BOUND_FILTER_S: f64 = 0.04;

/// Once bounded, a shift goes on at the bounded torque until lock-up; then the tracked drive
/// torque returns to the demand at this fraction of the demand per second (a ramp over 0.2 s
/// instead of a step).
pub const BOUND_RECOVERY_PER_S: f64 = 5.0;

/// A shift that has not locked up this long after its request is ended by the watchdog:
/// before the handover it goes back to the off-going gear; after it, the oncoming clutch is
/// clamped \[s\].
pub const SHIFT_WATCHDOG_S: f64 = 3.0;

/// The fast phase after the handover ends by this time after the request \[s\], half the
/// watchdog's, the motor helping the oncoming clutch when that alone would be later (the
/// shipped shifts end their fast phase about 1.25 s after the request without help).
pub const FAST_PHASE_DEADLINE_S: f64 = 0.5 * SHIFT_WATCHDOG_S;

/// After a shift the watchdog or the overspeed guard aborted, the time the gear is held before
/// the shift is tried again \[s\]: long enough for the speed cross-check in gear
/// ([`crate::monitor::CROSS_HOLD_S`]) to see a sensor that misled the shift.
pub const RETRY_HOLD_S: f64 = 0.5;

/// After power-up a shift waits this long, until the estimator has learnt the road load the
/// handover's clutch torques are judged against \[s\] (the simulator's pre-roll is 0.2 s).
pub const ESTIMATOR_SETTLE_S: f64 = 0.1;

/// Wheel speed backwards above which a power shift is refused, or aborted before its
/// handover \[rad/s\] (about 1 cm/s at the wheel's rim): the shift's phases assume the
/// machine moves with the demand.
pub const ROLLBACK_RAD_S: f64 = 0.02;
