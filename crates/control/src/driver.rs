//! A driver model: a PI controller on vehicle speed that produces the drive-torque demand.
//!
//! The vehicle's speed obeys, to first order, `J v̇ / r = T_d - T_v` with `J = J_v` (the
//! vehicle's equivalent inertia at the wheels; the driver does not know the gear, and gear 1's
//! rotating parts make the machine heavier, which only slows the loop). A PI
//!
//! `T_d* = K_p (b v* - v) + I`, `İ = K_i (v* - v) + (T_applied - T_unsat) / T_t`
//!
//! with `K_p = 2 ζ ω_c J / r`, `K_i = ω_c² J / r` (`ζ = 1`) places both closed-loop poles at
//! `-ω_c`, so a resistance is rejected without overshoot. The set-point weight `b = 1/2`
//! moves the PI's zero onto one of those poles: the speed follows its target as the
//! first-order lag `ω_c / (s + ω_c)`, as a driver would, instead of overshooting a step by
//! 13.5 %. Anti-windup is back-calculation with tracking time `T_t = K_p / K_i = 2/ω_c`: the
//! demand is bounded to `[T_min, T_max]`, and `T_applied` is the smaller of that bound and
//! the drive torque the transmission controller reported it tracks (its telemetry's
//! `demand_tracked_nm` one sample before), so the integrator stops winding up while a shift
//! or a motor limit holds the torque back. The model drives forward only: while the machine
//! rolls back, its demand is not below zero (it never pushes the machine further back).

use crate::ConfigError;
use powershift_plant::{Gear, MachineParams, Range};

/// Allowed closed-loop bandwidth \[rad/s\].
pub const BANDWIDTH_RANGE: Range = Range::closed(0.01, 10.0);
/// Set-point weight `b` of the proportional term \[-\].
pub const SETPOINT_WEIGHT: f64 = 0.5;
/// Default closed-loop bandwidth \[rad/s\].
pub const DEFAULT_BANDWIDTH_RAD_S: f64 = 0.8;

/// Settings of [`SpeedDriver`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriverConfig {
    /// The machine (mass, wheel radius, limits).
    pub model: MachineParams,
    /// Closed-loop bandwidth `ω_c` \[rad/s\]. Default [`DEFAULT_BANDWIDTH_RAD_S`].
    pub bandwidth_rad_s: f64,
    /// Largest demand \[N·m\]. Default: gear 1 at the motor's torque limit, `eta R_1 T_max`.
    pub demand_max_nm: f64,
    /// Smallest (most braking) demand \[N·m\]. Default `-demand_max_nm`.
    pub demand_min_nm: f64,
}

impl DriverConfig {
    /// Defaults for `model`.
    pub fn new(model: MachineParams) -> Self {
        let max = model.eta * model.total_ratio(Gear::First) * model.motor_torque_max_nm;
        Self {
            model,
            bandwidth_rad_s: DEFAULT_BANDWIDTH_RAD_S,
            demand_max_nm: max,
            demand_min_nm: -max,
        }
    }

    /// Checks every setting against its range, and the model.
    pub fn validate(&self) -> Result<(), ConfigError> {
        crate::check_config(
            &self.model,
            &[
                ("bandwidth_rad_s", self.bandwidth_rad_s, BANDWIDTH_RANGE),
                ("demand_max_nm", self.demand_max_nm, Range::open(0.0, 1e7)),
                (
                    "demand_min_nm",
                    self.demand_min_nm,
                    Range::open_closed(-1e7, 0.0),
                ),
            ],
        )
    }

    /// Validates the settings.
    pub fn build(&self) -> Result<SpeedDriver, ConfigError> {
        self.validate()?;
        let j_over_r = self.model.j_v_kg_m2() / self.model.wheel_radius_m;
        let w = self.bandwidth_rad_s;
        Ok(SpeedDriver {
            kp: 2.0 * w * j_over_r,
            ki: w * w * j_over_r,
            t_track_s: 2.0 / w,
            max: self.demand_max_nm,
            min: self.demand_min_nm,
            integral: 0.0,
            last_t_s: 0.0,
            last_error: 0.0,
            last_unsat: 0.0,
            last_out: 0.0,
            primed: false,
        })
    }
}

/// Runtime form of the driver model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedDriver {
    kp: f64,
    ki: f64,
    t_track_s: f64,
    max: f64,
    min: f64,
    integral: f64,
    last_t_s: f64,
    last_error: f64,
    last_unsat: f64,
    last_out: f64,
    primed: bool,
}

impl SpeedDriver {
    /// Starts the integrator so that the demand is `demand_nm` at target `target_m_s` and speed
    /// `speed_m_s`: the state of a machine already delivering it.
    pub fn preset(&mut self, demand_nm: f64, target_m_s: f64, speed_m_s: f64) {
        let p = self.kp * (SETPOINT_WEIGHT * target_m_s - speed_m_s);
        if (demand_nm - p).is_finite() {
            self.integral = demand_nm.clamp(self.min, self.max) - p;
        }
    }

    /// Gains `(K_p [N·m s/m], K_i [N·m/m])`.
    pub fn gains(&self) -> (f64, f64) {
        (self.kp, self.ki)
    }

    /// The demand at `t_s` for target speed `target_m_s` at measured speed `speed_m_s`;
    /// `tracked_nm` is the drive torque the transmission controller tracked at the last
    /// sample (`None` before the first). Non-finite inputs keep the last demand.
    pub fn step(
        &mut self,
        t_s: f64,
        target_m_s: f64,
        speed_m_s: f64,
        tracked_nm: Option<f64>,
    ) -> f64 {
        let e = target_m_s - speed_m_s;
        let e_p = SETPOINT_WEIGHT * target_m_s - speed_m_s;
        if !e.is_finite() || !e_p.is_finite() || !t_s.is_finite() {
            return self.last_out;
        }
        if self.primed {
            let dt = t_s - self.last_t_s;
            if dt > 0.0 {
                // The torque the last demand really produced: bounded, and what the
                // transmission then tracked.
                let applied = tracked_nm
                    .filter(|x| x.is_finite())
                    .map_or(self.last_out, |x| x.min(self.last_out).max(self.min));
                let back = (applied - self.last_unsat) / self.t_track_s;
                self.integral += (self.ki * self.last_error + back) * dt;
            }
        }
        self.primed = true;
        self.last_t_s = t_s;
        self.last_error = e;
        let unsat = self.kp * e_p + self.integral;
        self.last_unsat = unsat;
        // The machine drives forward only: rolling back, the driver never pushes it further
        // back (a real one would brake); the back-calculation sees this bound too.
        let min = if speed_m_s < 0.0 { 0.0 } else { self.min };
        self.last_out = unsat.clamp(min, self.max);
        self.last_out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn driver() -> SpeedDriver {
        DriverConfig::new(MachineParams::wheel_loader_10t())
            .build()
            .unwrap()
    }

    /// The loop of the PI with the pure inertia `J v̇ / r = T_d - T_v`: a step of the target
    /// is followed as `v = v0 + Δv (1 - exp(-ω_c t))` (the set-point weight cancels one pole)
    /// and a constant resistance is rejected (zero steady error).
    #[test]
    fn follows_a_target_step_as_a_first_order_lag() {
        let p = MachineParams::wheel_loader_10t();
        let j_over_r = p.j_v_kg_m2() / p.wheel_radius_m;
        let mut d = driver();
        let t_v = 5000.0;
        let (v0, dv, dt) = (2.0, 0.5, 1e-4);
        d.preset(t_v, v0, v0);
        let mut v = v0;
        let mut worst: f64 = 0.0;
        for k in 0..200_000 {
            let t = k as f64 * dt;
            let u = d.step(t, v0 + dv, v, None);
            v += (u - t_v) / j_over_r * dt;
            let exact = v0 + dv * (1.0 - libm::exp(-DEFAULT_BANDWIDTH_RAD_S * (t + dt)));
            worst = worst.max((v - exact).abs());
        }
        // Explicit Euler at 0.1 ms against a 1.25 s time constant: the error is O(dt).
        assert!(worst < 1e-3 * dv, "{worst}");
        assert!((v - (v0 + dv)).abs() < 1e-6, "{v}");
    }

    /// Back-calculation's fixed point: with the error `e` held and the torque held back to
    /// `T_applied`, `İ = 0` at `I = T_applied + T_t K_i e - K_p (b v* - v)`, with `T_t K_i = K_p`:
    /// the integrator settles instead of winding up without bound.
    #[test]
    fn back_calculation_settles_the_integrator_when_the_torque_is_held_back() {
        let mut a = driver();
        let mut b = driver();
        let (kp, _) = a.gains();
        let max = DriverConfig::new(MachineParams::wheel_loader_10t()).demand_max_nm;
        let target = 5.0;
        // a's transmission delivers nothing (a shift); b's delivers what the bound allows.
        for k in 0..30_000 {
            let t = k as f64 * 1e-3;
            a.step(t, target, 0.0, Some(0.0));
            b.step(t, target, 0.0, None);
        }
        let fixed = |applied: f64| applied + kp * target - kp * SETPOINT_WEIGHT * target;
        // At zero error the demand is the integrator alone.
        let ia = a.step(30.0, 0.0, 0.0, Some(0.0));
        let ib = b.step(30.0, 0.0, 0.0, None);
        assert!(
            (ia - fixed(0.0)).abs() < 1e-3 * kp,
            "{ia} vs {}",
            fixed(0.0)
        );
        assert!((ib - fixed(max).min(max)).abs() < 1e-3 * kp, "{ib}");
    }
}
