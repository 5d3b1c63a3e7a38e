//! Whether a drive-torque demand can be tracked: in each gear, and through each power shift.
//!
//! [`feasibility`] takes a machine model, the present state (wheel speed `ω_v`, gear) and a
//! drive-torque demand at the wheels `T_d*`, and says for staying in each gear and for each power
//! shift (upshift 1 → 2, downshift 2 → 1) whether the demand can be tracked, what bounds it if not,
//! and the largest demand of the same sign that can ([`Feasibility`]). [`of`] answers for one
//! [`Manoeuvre`]. Both are pure: no state, no heap, no panic.
//!
//! # The power balance
//!
//! Quasi-static and rigid: the motor's own acceleration `J_m ω̇_m` is left out (at a request the
//! function knows neither the road nor the acceleration), so every bound below is a *necessary*
//! condition: a demand it calls untrackable cannot be tracked by any controller at that speed; one
//! it calls trackable still needs the motor's acceleration power on top, which the controller
//! budgets itself (its 3 % margin, docs/controller.md).
//!
//! Notation: `R_k = i_k · i_final` the total ratio of gear `k`
//! ([`MachineParams::total_ratio`]); `g_k` the torque gain from clutch `k` to the wheels,
//! `g_k = η R_k` while the gearbox drives the wheels and `R_k / η` while the wheels drive it
//! ([`wheel_gain`], as the plant's final drive has it); `T_max`, `P_max`, `ω_max` the motor's
//! torque, power and speed limits ([`MotorLimits`]); `C_max` the clutch clamp capacity, `c_k`
//! clutch `k`'s gain and `σ` the static over kinetic friction ratio.
//!
//! **In gear `k`** (clutch `k` locked, the other one open), the motor turns at `ω_m = R_k ω_v`
//! and carries the clutch's torque, `T_m = T_ck`, and `T_d = g_k T_ck`. So:
//!
//! * motor speed ([`Bound::MotorSpeed`]): `R_k |ω_v| ≤ ω_max`; past it the gear cannot be
//!   engaged and no demand is trackable (largest demand 0);
//! * the gear's static capacity ([`Bound::MotorTorque`]):
//!   `|T_m| = |T_d*| / g_k ≤ T_max`, i.e. `|T_d*| ≤ g_k T_max = η R_k T_max`;
//! * motor power ([`Bound::MotorPower`]): `|T_m ω_m| = |T_d*| R_k |ω_v| / g_k ≤ P_max`, i.e.
//!   `|T_d*| ≤ g_k P_max / (R_k |ω_v|) = η P_max / |ω_v|` (driving: `T_d* ω_v ≤ η P_max`, the
//!   same in both gears);
//! * clutch capacity ([`Bound::ClutchCapacity`]): a locked clutch holds up to `σ c_k C_max`, so
//!   `|T_d*| ≤ g_k σ c_k C_max`.
//!
//! **Through a power shift** the machine passes through both gears and, in between, through the
//! torque phase: the motor still turns at gear 1's speed `ω_m = R_1 ω_v` while clutch 2, slipping
//! at `s_2 = (R_1 - R_2) ω_v`, carries the drive: `T_d = g_2 T_c2`, and at the end of the handover
//! (clutch 1 empty) the motor carries all of it, `T_m = T_c2 = T_d* / g_2`. In the upshift that is
//! the torque phase before the inertia phase brings the motor down to gear 2's speed; in the
//! downshift it is the end of the inertia phase (the motor brought up to gear 1's speed with
//! clutch 2 still carrying the drive) and the start of the handover to clutch 1. Its power balance
//! ([`Bound::TorquePhasePower`]):
//!
//! ```text
//! |T_m ω_m| = |T_d*| R_1 |ω_v| / g_2 ≤ P_max   ⇔   |T_d*| ≤ g_2 P_max / (R_1 |ω_v|)
//!                                                       = η R_2 P_max / (R_1 |ω_v|)  (driving)
//! ```
//!
//! The motor gives `R_1 / (η R_2)` times the wheel power `T_d* ω_v` (2.77 on the preset
//! `wheel_loader_10t`); of it, `|T_c2| s_2 = |T_d*| (R_1 - R_2) |ω_v| / g_2` is the clutch's heat.
//! Since `R_2 < R_1` this bound is always below either gear's own power bound. The slipping clutch
//! 2 holds only its kinetic capacity, `|T_d*| ≤ g_2 c_2 C_max`; the oncoming clutch 1 of the
//! downshift likewise `g_1 c_1 C_max`, the upshift's off-going clutch 1 (locked until the
//! handover) `g_1 σ c_1 C_max`. The motor speed must be within the limit in gear 1,
//! `R_1 |ω_v| ≤ ω_max`. Both shifts pass through the same operating points, so at the same state
//! they have the same bounds but for clutch 1's friction (static or kinetic).
//!
//! The largest trackable demand is the smallest of these bounds; [`Feasibility::limit`] names it
//! (on a tie, the first in the order speed, torque, clutch, power, torque-phase power). A demand
//! is trackable when `|T_d*|` is at most that, the limit itself included (to [`ROUNDING_REL`]). The bounds depend on the
//! demand only through its sign (the gain `g_k`), so feasibility is monotonic in `|T_d*|`.
//!
//! Inputs that are not finite, and a model that fails [`MachineParams::validate`], give
//! [`Feasibility::UNKNOWN`]: not trackable, [`Bound::Unknown`], no largest demand.

use crate::limits::{MotorLimits, wheel_gain};
use powershift_plant::{Gear, MachineParams};

/// A demand within this fraction above the largest trackable one counts as at it, and so as
/// trackable \[-\]: the bounds are computed in floating point, and the same limit written another
/// way (`η P_max / ω_v` or `η R_k P_max / (R_k ω_v)`) differs in its last digits. 1 N·m above a
/// limit of 1 MN·m is still outside it.
pub const ROUNDING_REL: f64 = 1e-12;

/// What bounds a demand, named after the physics (see the module docs for each equation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Bound {
    /// Nothing: the demand can be tracked.
    None,
    /// The motor's torque limit through the gear: `|T_d*| ≤ g_k T_max`.
    MotorTorque,
    /// The motor's power at the gear's motor speed: `|T_d*| ≤ g_k P_max / (R_k |ω_v|)`.
    MotorPower,
    /// The motor's speed limit: `R_k |ω_v| ≤ ω_max`; past it nothing is trackable.
    MotorSpeed,
    /// A clutch's capacity: `|T_d*| ≤ g_k σ c_k C_max` (locked) or `g_k c_k C_max` (slipping).
    ClutchCapacity,
    /// The motor's power in a shift's torque phase, at gear 1's speed with clutch 2 carrying
    /// the drive: `|T_d*| ≤ g_2 P_max / (R_1 |ω_v|)`.
    TorquePhasePower,
    /// The inputs are not finite, or the model is not valid: nothing can be said.
    Unknown,
}

impl Bound {
    /// The name used in `summary.json`.
    pub const fn name(self) -> &'static str {
        match self {
            Bound::None => "none",
            Bound::MotorTorque => "motor-torque",
            Bound::MotorPower => "motor-power",
            Bound::MotorSpeed => "motor-speed",
            Bound::ClutchCapacity => "clutch-capacity",
            Bound::TorquePhasePower => "torque-phase-power",
            Bound::Unknown => "unknown",
        }
    }
}

impl core::fmt::Display for Bound {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.name())
    }
}

/// Whether one demand can be tracked, and how far.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Feasibility {
    /// Whether `|T_d*| ≤ max_demand_nm` (to [`ROUNDING_REL`]).
    pub trackable: bool,
    /// What bounds the demand: [`Bound::None`] when it is trackable, else the same as `limit`.
    pub bound: Bound,
    /// What sets `max_demand_nm`, whether or not the demand reaches it ([`Bound::Unknown`] for
    /// unknown inputs; never [`Bound::None`] otherwise, since the motor's torque always bounds).
    pub limit: Bound,
    /// The largest magnitude of a demand of the same sign that can be tracked \[N·m\], `>= 0`;
    /// NaN only with [`Bound::Unknown`].
    pub max_demand_nm: f64,
}

impl Feasibility {
    /// The answer for inputs that are not finite or a model that is not valid.
    pub const UNKNOWN: Feasibility = Feasibility {
        trackable: false,
        bound: Bound::Unknown,
        limit: Bound::Unknown,
        max_demand_nm: f64::NAN,
    };

    /// Whether anything could be said ([`Bound::Unknown`] otherwise).
    pub fn is_known(&self) -> bool {
        self.limit != Bound::Unknown
    }
}

/// What the machine is asked to do with the demand.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Manoeuvre {
    /// Stay in (or be in) this gear.
    Stay(Gear),
    /// Power upshift 1 → 2.
    Upshift,
    /// Power downshift 2 → 1.
    Downshift,
}

/// The present state: wheel speed and engaged gear.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State {
    /// Wheel speed `ω_v` \[rad/s\].
    pub omega_v_rad_s: f64,
    /// The engaged gear.
    pub gear: Gear,
}

/// Feasibility of one demand for every manoeuvre at one state ([`feasibility`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Feasibilities {
    /// The engaged gear of the state.
    pub gear: Gear,
    /// Staying in gear 1 and in gear 2 (indexed by [`Gear::index`]).
    pub stay: [Feasibility; 2],
    /// The power upshift 1 → 2.
    pub upshift: Feasibility,
    /// The power downshift 2 → 1.
    pub downshift: Feasibility,
}

impl Feasibilities {
    /// The power shift possible from the engaged gear: the upshift from gear 1, the downshift
    /// from gear 2.
    pub fn shift(&self) -> Feasibility {
        match self.gear {
            Gear::First => self.upshift,
            Gear::Second => self.downshift,
        }
    }

    /// Staying in the engaged gear.
    pub fn present(&self) -> Feasibility {
        self.stay[self.gear.index()]
    }
}

/// Feasibility of the demand `demand_nm` \[N·m\] at the wheels for machine `p` at `state`, for
/// staying in each gear and for each power shift (module docs for the equations).
pub fn feasibility(p: &MachineParams, state: State, demand_nm: f64) -> Feasibilities {
    let w = state.omega_v_rad_s;
    Feasibilities {
        gear: state.gear,
        stay: [
            of(p, w, Manoeuvre::Stay(Gear::First), demand_nm),
            of(p, w, Manoeuvre::Stay(Gear::Second), demand_nm),
        ],
        upshift: of(p, w, Manoeuvre::Upshift, demand_nm),
        downshift: of(p, w, Manoeuvre::Downshift, demand_nm),
    }
}

/// Feasibility of the demand `demand_nm` \[N·m\] at the wheels for machine `p` at wheel speed
/// `omega_v_rad_s`, for manoeuvre `m` (module docs for the equations).
pub fn of(p: &MachineParams, omega_v_rad_s: f64, m: Manoeuvre, demand_nm: f64) -> Feasibility {
    if !demand_nm.is_finite() || !omega_v_rad_s.is_finite() || p.validate().is_err() {
        return Feasibility::UNKNOWN;
    }
    let limits = MotorLimits::of(p);
    let w = libm::fabs(omega_v_rad_s);
    let gain = |gear: Gear| wheel_gain(p.eta, p.total_ratio(gear), demand_nm, omega_v_rad_s);
    let capacity = |gear: Gear| {
        let c = match gear {
            Gear::First => p.clutch1_gain,
            Gear::Second => p.clutch2_gain,
        };
        c * p.clutch_capacity_max_nm
    };
    let sigma = p.static_kinetic_ratio;
    let mut t = Tightest::default();
    // The gears the machine is in, with whether each gear's clutch is locked (static friction)
    // or slipping (kinetic) while it carries the drive.
    let one;
    let (gears, locked): (&[Gear], [bool; 2]) = match m {
        Manoeuvre::Stay(g) => {
            one = [g];
            (&one, [true, true])
        }
        Manoeuvre::Upshift => (&Gear::ALL, [true, false]),
        Manoeuvre::Downshift => (&Gear::ALL, [false, false]),
    };
    for &g in gears {
        let r = p.total_ratio(g);
        if r * w > limits.speed_max_rad_s {
            return Feasibility {
                trackable: false,
                bound: Bound::MotorSpeed,
                limit: Bound::MotorSpeed,
                max_demand_nm: 0.0,
            };
        }
    }
    for &g in gears {
        t.take(Bound::MotorTorque, gain(g) * limits.torque_max_nm);
    }
    for &g in gears {
        let friction = if locked[g.index()] { sigma } else { 1.0 };
        t.take(Bound::ClutchCapacity, gain(g) * friction * capacity(g));
    }
    for &g in gears {
        t.take(
            Bound::MotorPower,
            gain(g) * limits.power_max_w / (p.total_ratio(g) * w),
        );
    }
    if !matches!(m, Manoeuvre::Stay(_)) {
        // The torque phase: clutch 2 carries the drive, the motor turns at gear 1's speed.
        let g2 = gain(Gear::Second);
        t.take(
            Bound::TorquePhasePower,
            g2 * limits.power_max_w / (p.total_ratio(Gear::First) * w),
        );
    }
    let trackable = libm::fabs(demand_nm) <= t.max * (1.0 + ROUNDING_REL);
    Feasibility {
        trackable,
        bound: if trackable { Bound::None } else { t.limit },
        limit: t.limit,
        max_demand_nm: t.max,
    }
}

/// The smallest bound so far and what set it; a later equal bound does not replace it.
struct Tightest {
    max: f64,
    limit: Bound,
}

impl Default for Tightest {
    fn default() -> Self {
        Self {
            max: f64::INFINITY,
            limit: Bound::None,
        }
    }
}

impl Tightest {
    fn take(&mut self, bound: Bound, value: f64) {
        // A bound that is infinite (no power bound at standstill) never binds.
        if value < self.max {
            self.max = value;
            self.limit = bound;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn preset() -> MachineParams {
        MachineParams::wheel_loader_10t()
    }

    #[test]
    fn non_finite_inputs_and_invalid_models_are_unknown() {
        let p = preset();
        for (w, d) in [
            (f64::NAN, 1000.0),
            (3.0, f64::NAN),
            (f64::INFINITY, 1000.0),
            (3.0, f64::NEG_INFINITY),
        ] {
            let f = feasibility(
                &p,
                State {
                    omega_v_rad_s: w,
                    gear: Gear::First,
                },
                d,
            );
            for x in [f.stay[0], f.stay[1], f.upshift, f.downshift] {
                assert_eq!(x.bound, Bound::Unknown);
                assert!(!x.trackable && !x.is_known());
            }
        }
        let bad = MachineParams {
            eta: f64::NAN,
            ..preset()
        };
        let f = of(&bad, 3.0, Manoeuvre::Upshift, 1000.0);
        assert_eq!(f.bound, Bound::Unknown);
        assert!(!f.trackable && f.max_demand_nm.is_nan());
    }

    #[test]
    fn at_standstill_only_the_motor_torque_bounds() {
        // No power bound at ω_v = 0: the largest demand is gear k's η R_k T_max.
        let p = preset();
        let f = of(&p, 0.0, Manoeuvre::Stay(Gear::First), 30_000.0);
        assert_eq!(f.limit, Bound::MotorTorque);
        assert_eq!(
            f.max_demand_nm,
            p.eta * (p.i_1 * p.i_final) * p.motor_torque_max_nm
        );
    }
}
