//! The landing engagement's laws in the paper controller's inertia phases
//! ([`crate::landing::Engagement::Landing`]): the bang, the moment it ends and the planned
//! landing of [`crate::landing`], for the slip of the oncoming clutch (or, in the downshift's
//! first inertia phase, for clutch 1's slip rising to the cross-shift slip `Ω2,1`).
//!
//! The slip is held, `ṡ = 0`, by the motor torque `T_h = T_c + J_m (R â_v - d_m)` (eq. ddws with
//! `T_c` the slipping clutches' modelled torque, `d_m` the estimator's disturbance). A constant
//! `u = y/theta_m` is the motor command `T_h + J_m y` (eq. torqueDesired with `T_c'` added by
//! the generator's `slip_motor`), so the largest `y` the motor still has in the landing's
//! direction is `(T_max - T_h)/J_m` for a falling slip and `(T_h - T_min)/J_m` for a rising one,
//! at the limits of the present sample's speed. The bang is the other end of the range.

use super::sample::Sample;
use super::state::Normal;
use super::{Constants, constants as c};
use crate::Gear;
use crate::landing::{Approach, HEADROOM};

/// A slip's travel to its target: `sigma = +1` falling toward it, `-1` rising; fixed by the
/// phase, so that a slip just past its target is driven on through it, not back.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Travel {
    /// The clutch whose slip travels.
    pub on: Gear,
    /// Its target slip \[rad/s\].
    pub target: f64,
    /// `+1` falling, `-1` rising.
    pub sigma: f64,
    /// The rate's magnitude at arrival \[rad/s²\].
    pub arrival: f64,
}

impl Travel {
    /// The target, moved away from zero by [`c::LOCK_SIGMAS`] standard deviations of the slip
    /// estimate when it lands at a slip that small: a landing at a slip the estimate cannot
    /// resolve would arrive, in truth, short of it or past it.
    pub fn target(&self, s: &Sample) -> f64 {
        let doubt = c::LOCK_SIGMAS * s.slip_sd[self.on.index()];
        if self.sigma > 0.0 {
            self.target.max(doubt)
        } else {
            self.target
        }
    }

    /// The approach in the landing's coordinates ([`crate::landing`]).
    fn approach(&self, k: &Constants, s: &Sample) -> Approach {
        Approach {
            x: self.sigma * (s.slip[self.on.index()] - self.target(s)),
            v: self.sigma * s.slip_rate[self.on.index()],
            gamma: -libm::fabs(self.arrival),
            theta_s: k.theta_m,
        }
    }

    /// The landing's planning rate: [`HEADROOM`] of the largest `y` the motor has in the
    /// landing's direction (module doc), never below zero.
    fn planned_rate(&self, k: &Constants, s: &Sample) -> f64 {
        let t_h = hold_torque(k, s, self.on);
        let room = if self.sigma > 0.0 {
            s.motor_max_nm - t_h
        } else {
            t_h - s.motor_min_nm
        };
        HEADROOM * (room / k.j_m).max(0.0)
    }

    /// The bang's motor command: the end of the motor's range that drives the slip toward its
    /// target.
    pub fn bang_motor(&self, s: &Sample) -> f64 {
        if self.sigma > 0.0 {
            s.motor_min_nm
        } else {
            s.motor_max_nm
        }
    }

    /// Whether the bang ends at this sample: after one more period of it a landing at the
    /// planned rate would arrive late.
    pub fn must_land(&self, k: &Constants, s: &Sample) -> bool {
        let t_h = hold_torque(k, s, self.on);
        let y_bang = self.sigma * (self.bang_motor(s) - t_h) / k.j_m;
        self.approach(k, s)
            .bang_ends(y_bang, self.planned_rate(k, s), k.period_s)
    }

    /// The landing's `u` (eq. ddws; the generator's `slip_motor` makes it a motor command): the
    /// constant `u` that brings the slip to its target as its rate reaches the arrival rate,
    /// re-planned from this sample's estimates; at or past the target the rate is held at the
    /// arrival rate (`u = Γ/theta_m`).
    pub fn landing_u(&self, k: &Constants, s: &Sample) -> f64 {
        let a = self.approach(k, s);
        let y = a.landing_rate().unwrap_or(a.gamma);
        self.sigma * y / k.theta_m
    }
}

/// The motor torque that holds the slip of `on` (module doc) \[N·m\].
fn hold_torque(k: &Constants, s: &Sample, on: Gear) -> f64 {
    s.clutch_torque() + k.j_m * (k.ratio[on.index()] * s.accel_v - s.motor_dist)
}

/// The slip travel of the landing engagement in `state`, `on` the oncoming gear: the oncoming
/// slip falling to [`c::LANDING_SLIP_RAD_S`] at `Γ2,2` in the bang and the landing after a
/// handover (the forced phase then holds `Γ2,2` through zero, so that a lock-up the estimator
/// is not yet sure of holds a command that keeps the rate, as in the paper); clutch 1's slip
/// rising to `Ω2,1` at `Γ2,1` in the downshift's P0 fast phase and P1. `None` in the states the
/// landing leaves to the paper's laws (the forced phase included: a stalled landing falls back
/// on its loop).
pub(super) fn travel(k: &Constants, state: &Normal, on: Gear) -> Option<Travel> {
    match state {
        Normal::InertiaFast | Normal::InertiaSmooth | Normal::P2Fast | Normal::P3SecondSmooth => {
            Some(Travel {
                on,
                target: c::LANDING_SLIP_RAD_S,
                sigma: 1.0,
                arrival: k.gamma_22,
            })
        }
        Normal::P0Fast | Normal::P1FirstSmooth => Some(Travel {
            on,
            target: c::CROSS_SHIFT_SLIP_RAD_S,
            sigma: -1.0,
            arrival: k.gamma_21,
        }),
        _ => None,
    }
}
