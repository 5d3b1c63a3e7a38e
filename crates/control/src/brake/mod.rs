//! The service brake request: what the motor cannot hold, the brake does.
//!
//! The paper's controller has only the motor to brake with, and a hydraulic motor brakes at
//! its speed limit with at most `P_max / w_max` (its power limit): on a steep downhill, or
//! with the motor derated or a clutch slipping, the machine can run faster than the motor's
//! speed limit, or roll back against the demand and away. The plant has a service brake at the
//! wheels (a Coulomb friction of capacity `b`, see `powershift_plant::dynamics`); this module
//! asks for it in three cases, and in no other:
//!
//! * **Speed governor, second stage.** The motor's governor
//!   ([`crate::limits::governor_fade`]) fades the driving torque over the top
//!   [`GOVERNOR_BAND`](crate::limits::GOVERNOR_BAND) of the speed limit and brakes with all the motor has at the limit.
//!   Beyond three quarters of that band the brake is asked for, linearly from 0 at
//!   `w_max (1 - band/4)` to its capacity at `w_max (1 - band/8)`, on the governed speed
//!   predicted one brake lag ahead, `w + theta_b dw/dt` (the lead damps the loop; it is bounded
//!   by half the band). The governed speed is the larger of the motor's reading and the speed
//!   the output implies through the gear that carries, or takes, the drive, as for the motor's
//!   governor: a motor turning free (its clutches open) does not hide a machine running away. Below
//!   `w_max (1 - band/4)` the motor alone governs, so a run the motor can hold never brakes.
//! * **Roll-back stop.** A machine that rolls back under a forward demand faster than
//!   [`ROLL_BACK_STOP_M_S`] and still gains speed backward is losing against the grade: the
//!   drive cannot hold it (a derated motor, a clutch that slips, a fault reaction that took
//!   the torque off). The brake is applied fully; once the machine stands it is held for
//!   [`HOLD_S`], then released over [`RELEASE_S`] in case the drive can hold it after all
//!   (the roll-back was a transient). If it rolls back again under the same demand, the brake
//!   holds it for [`LATCH_HOLD_S`] before it tries again, or until the demand is no longer
//!   forward (the driver's call). Whenever the drive moves the held machine forward against the
//!   brake ([`DRIVING_M_S`]), the brake is let go at once. A machine moving
//!   backward while the demand slows it down (a change of direction) is not rolling away and
//!   is left alone. A negative demand is a braking demand, not a direction of travel (the
//!   machine drives forward; reverse travel is not modelled), so it never starts a stop, but
//!   with a fault latched the machine limps forward only, and a roll-back is stopped whatever
//!   the demand (a driver model may read the faulty sensor).
//! * **Safe stop.** A fault reaction that takes the drive torque away (`fault-torque-off`,
//!   `fault-neutral`) leaves the machine to the grade: the brake is ramped to its capacity
//!   over the reaction's own ramp ([`crate::paper::fault::FAULT_RAMP_S`]), so that the machine
//!   comes to a stop and is held there instead of rolling away.
//!
//! The brake never acts against the demand's direction of travel: it only opposes a motion
//! the demand does not want (roll-back) or one the speed limit does not allow.
//!
//! [`law`] holds the law ([`ServiceBrake`]); [`model`] the controller's model of the brake it
//! commands ([`BrakeModel`]), for the drive law's feed-forward.

pub mod law;
pub mod model;

pub use law::{
    BRAKE_OFF_NM, BrakeCause, BrakeInputs, DRIVING_M_S, GOVERNOR_LEAD_BAND_FRACTION, HOLD_S,
    LATCH_HOLD_S, LOSING_ACCEL_M_S2, RELEASE_S, ROLL_BACK_STOP_M_S, STANDING_M_S, STOP_RAMP_S,
    ServiceBrake,
};
pub use model::BrakeModel;
