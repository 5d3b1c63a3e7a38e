//! The drive torque the controller tracks: the demand, bounded during a shift by what the motor
//! can carry, and brought back to the demand along a ramp when a bound is lifted.
//!
//! During a shift the demand is held at zero or above (a power shift carries positive torque)
//! and bounded ([`super::bounds`]): while the downshift's off-going clutch holds its capacity
//! by [`super::bounds::downshift_bound`], in the upshift's torque phase by
//! [`super::bounds::upshift_torque_phase_bound`], otherwise by the motor's torque through the
//! oncoming gear. Once bounded, the tracked torque comes back at
//! [`c::BOUND_RECOVERY_PER_S`] of the demand per second while the slip falls fast, and is held
//! while it approaches zero (raising it then would speed the slip through zero and enlarge
//! the lock-up step).

use super::sample::Sample;
use super::state::Normal;
use super::{Constants, bounds, constants as c};
use crate::{Gear, Reason, Telemetry};

/// The tracked drive torque's memory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Tracking {
    /// Drive torque tracked at the last sample \[N·m\].
    pub last_nm: f64,
    /// A bound has held the tracked torque below the demand, and it has not caught up yet.
    pub recovering: bool,
    /// The bound, low-passed over [`c::BOUND_FILTER_S`] \[N·m\]: it is computed from
    /// estimates (the wheels' acceleration, the motor's disturbance), whose noise would
    /// otherwise pass through the tracked torque to the clutch commands, which the deadbeat
    /// inverse of their lag amplifies.
    pub bound_nm: Option<f64>,
}

impl Tracking {
    /// Nothing bounded yet.
    pub const NEW: Tracking = Tracking {
        last_nm: 0.0,
        recovering: false,
        bound_nm: None,
    };

    /// The drive torque to track at this sample in `state`, the oncoming gear `on`, for the
    /// demand `demand_nm`; names a bound in `tel`.
    pub fn track(
        &mut self,
        state: &Normal,
        k: &Constants,
        s: &Sample,
        on: Gear,
        demand_nm: f64,
        tel: &mut Telemetry,
    ) -> f64 {
        let tracked = if state.in_shift() {
            let mut demand = demand_nm;
            if demand < 0.0 {
                tel.reason = Reason::ShiftDemandHeldAtZero;
                demand = 0.0;
            }
            let bound = match state {
                // The downshift's off-going clutch holds its capacity up to the low gear's speed.
                Normal::P0Release
                | Normal::P0Fast
                | Normal::P1FirstSmooth
                | Normal::P2CrossShift(_) => bounds::downshift_bound(k, s),
                // The upshift's motor carries the oncoming clutch at gear 1's speed, and keeps
                // accelerating with the machine.
                Normal::TorqueRelease | Normal::TorqueSlip | Normal::TorqueHandover(_) => {
                    bounds::upshift_torque_phase_bound(k, s)
                }
                _ => c::MOTOR_MARGIN * s.motor_max_nm * k.eta * k.ratio[on.index()],
            };
            let alpha = (k.period_s / c::BOUND_FILTER_S).min(1.0);
            let bound = match self.bound_nm {
                Some(b) if bound.is_finite() => b + alpha * (bound - b),
                _ => bound,
            };
            self.bound_nm = bound.is_finite().then_some(bound);
            let mut t = demand.min(bound.max(0.0));
            if t < demand {
                tel.reason = Reason::DemandBoundedByMotor;
            }
            let fast_after_handover = matches!(state, Normal::InertiaFast | Normal::P2Fast);
            let smooth_or_forced = matches!(
                state,
                Normal::InertiaSmooth
                    | Normal::InertiaForced(_)
                    | Normal::P3SecondSmooth
                    | Normal::P4Forced(_)
            );
            let ramp = self.last_nm + c::BOUND_RECOVERY_PER_S * demand * k.period_s;
            if self.recovering && fast_after_handover {
                // After a bounded handover the torque comes back along a ramp while the slip
                // falls fast...
                t = t.min(ramp);
            } else if self.recovering && smooth_or_forced {
                // ...but not while it approaches zero.
                t = t.min(self.last_nm);
            }
            self.recovering |= t < demand;
            if t < demand && tel.reason == Reason::None {
                tel.reason = Reason::DemandReturningAfterBound;
            }
            t
        } else if self.recovering {
            self.bound_nm = None;
            // After a bounded shift the drive torque returns to the demand along a ramp.
            let ramp = self.last_nm + c::BOUND_RECOVERY_PER_S * libm::fabs(demand_nm) * k.period_s;
            let t = demand_nm.min(ramp);
            self.recovering = t < demand_nm;
            if self.recovering && tel.reason == Reason::None {
                tel.reason = Reason::DemandReturningAfterBound;
            }
            t
        } else {
            self.bound_nm = None;
            demand_nm
        };
        self.last_nm = tracked;
        tel.demand_tracked_nm = tracked;
        tracked
    }
}
