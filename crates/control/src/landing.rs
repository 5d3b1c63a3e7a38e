//! The landing engagement's planner: a bang of the motor, then a planned landing that brings the
//! slip to its target and the slip rate to its arrival rate at the same instant.
//!
//! With the motor lag `theta_m` the slip obeys `s'' + s'/theta_m = u` (paper eq. ddws), `u` set
//! through the motor command (eq. torqueDesired). In coordinates that approach zero from above,
//! `x = σ (s - s*) > 0` and `v = σ ṡ` (`σ = ±1` the direction of travel), a constant `u = U`
//! gives `v(t) = y + (v_0 - y) e^{-t/theta_m}` with `y = U theta_m` the rate the slip would
//! settle at. The rate reaches the arrival rate `Γ < 0` at
//!
//! `t_L = theta_m ln((y - v_0) / (y - Γ))`,
//!
//! having travelled `Δx = y t_L + theta_m (v_0 - Γ)`. The landing is the `U` for which
//! `x_0 + Δx = 0`: the slip reaches its target exactly as its rate reaches `Γ`. It is re-solved
//! at every sample from the estimated slip and slip rate, so the plan closes the loop. A constant
//! `U` is a constant motor command: the motor torque rises along its own lag, the fastest
//! shape it has, to `T_h + J_m Γ` at lock-up (`T_h` the torque that holds the slip), so eq.
//! TorqueDrop's step is that of the rate `Γ`.
//!
//! Before it, the bang: the motor at the end of its range that drives the slip toward its
//! target, as long as a landing at a fraction [`HEADROOM`] of the largest `U` the motor still
//! has at lock-up (its range less `T_h + J_m Γ`, over `theta_m J_m`) would not yet reach the
//! target: the landing starts when it would, with that much torque in reserve for what the
//! model does not know.

/// The fraction of the motor's remaining torque range the landing plans with: it starts when a
/// landing at this fraction of the largest `u` reaches the target, so that a landing that finds
/// the slip farther than planned has the rest to correct with.
pub const HEADROOM: f64 = 0.6;

/// Bisection steps of the landing's solution: the interval of `z = t_L/theta_m`, `(0, Z_MAX]`,
/// halves 60 times, to the last bits of an `f64`. A fixed count, so a step's cost does not
/// depend on data.
const BISECTIONS: usize = 60;

/// The longest landing solved for, in motor lags: `e^{-40}` is below an `f64`'s resolution of 1.
const Z_MAX: f64 = 40.0;

/// Which inertia-phase law the paper's controller engages the oncoming clutch with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Engagement {
    /// The paper's: fast phase at zero motor torque, the critically damped smooth phase, the
    /// forced engagement at `Γ2,2`.
    #[default]
    Paper,
    /// A bang of the motor, then the planned landing of this module, arriving at `Γ2,2`
    /// (and at `Γ2,1` at the downshift's cross-shift slip).
    Landing,
}

impl Engagement {
    /// Every variant.
    pub const ALL: [Engagement; 2] = [Engagement::Paper, Engagement::Landing];

    /// The name used in scenario files.
    pub const fn name(self) -> &'static str {
        match self {
            Engagement::Paper => "paper",
            Engagement::Landing => "landing",
        }
    }

    /// The variant named `name`.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|e| e.name() == name)
    }
}

/// A landing's state in the coordinates of the module doc.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Approach {
    /// Distance to the target slip, `σ (s - s*)` \[rad/s\].
    pub x: f64,
    /// Its rate, `σ ṡ` \[rad/s²\].
    pub v: f64,
    /// The arrival rate, `< 0` \[rad/s²\].
    pub gamma: f64,
    /// The motor lag `theta_m` \[s\].
    pub theta_s: f64,
}

impl Approach {
    /// The rate `y` reached by a constant `u` from `v` after `t = -theta_m ln q`, for which `v`
    /// reaches `gamma` at `t`: `y = (Γ - q v)/(1 - q)`.
    fn rate_for(&self, q: f64) -> f64 {
        (self.gamma - q * self.v) / (1.0 - q)
    }

    /// The distance left when the rate reaches `gamma` under a constant `u = y/theta_m`:
    /// `x + y t_L + theta_m (v - Γ)`; `None` if the rate never reaches `gamma` that way.
    pub fn miss(&self, y: f64) -> Option<f64> {
        let ratio = (y - self.v) / (y - self.gamma);
        // (Written so that a NaN fails it too.)
        if !(ratio.is_finite() && ratio >= 1.0) {
            return None;
        }
        let t = self.theta_s * libm::log(ratio);
        Some(self.x + y * t + self.theta_s * (self.v - self.gamma))
    }

    /// The landing's time to arrival under `u = y/theta_m`: `theta_m ln((y - v)/(y - Γ))`.
    pub fn time_s(&self, y: f64) -> Option<f64> {
        let ratio = (y - self.v) / (y - self.gamma);
        (ratio >= 1.0 && ratio.is_finite()).then(|| self.theta_s * libm::log(ratio))
    }

    /// Whether a landing at `u = y_max/theta_m` started now would reach the target no earlier
    /// than the rate reaches `gamma`.
    pub fn must_land(&self, y_max: f64) -> bool {
        self.v < self.gamma && self.miss(y_max).is_some_and(|m| m <= 0.0)
    }

    /// Where the bang `u = y_bang/theta_m` held for `period_s` takes this approach (the exact
    /// solution of `x'' + x'/theta_m = u`).
    pub fn after_bang(&self, y_bang: f64, period_s: f64) -> Approach {
        let e = libm::exp(-period_s / self.theta_s);
        Approach {
            x: self.x + y_bang * period_s + (self.v - y_bang) * self.theta_s * (1.0 - e),
            v: y_bang + (self.v - y_bang) * e,
            ..*self
        }
    }

    /// Whether the bang must end at this sample: one more period of it, `u = y_bang/theta_m`
    /// held for `period_s`, would leave a landing at `y_max` too late (the commands are held
    /// over the period, so the switch is decided a period ahead).
    pub fn bang_ends(&self, y_bang: f64, y_max: f64, period_s: f64) -> bool {
        self.must_land(y_max) || self.after_bang(y_bang, period_s).must_land(y_max)
    }

    /// The `y = U theta_m` of the landing from here (module doc), by bisection on its duration;
    /// `None` if the slip is at or past its target.
    pub fn landing_rate(&self) -> Option<f64> {
        let valid = self.x > 0.0 && self.gamma < 0.0 && self.v.is_finite();
        if !valid {
            return None;
        }
        // Bisection on z = t_L/theta_m in (0, Z_MAX]: the distance left falls from x at z = 0
        // (an instant landing) to -∞ (a long one, at the arrival rate all along).
        let (mut lo, mut hi) = (0.0_f64, Z_MAX);
        for _ in 0..BISECTIONS {
            let z = 0.5 * (lo + hi);
            let y = self.rate_for(libm::exp(-z));
            let left = self.x + y * self.theta_s * z + self.theta_s * (self.v - self.gamma);
            if left < 0.0 {
                hi = z;
            } else {
                lo = z;
            }
        }
        let y = self.rate_for(libm::exp(-0.5 * (lo + hi)));
        y.is_finite().then_some(y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Integrates `x'' + x'/theta = u` exactly over `dt` with `u` constant.
    fn step(theta: f64, x: f64, v: f64, u: f64, dt: f64) -> (f64, f64) {
        let y = u * theta;
        let e = (-dt / theta).exp();
        let v1 = y + (v - y) * e;
        let x1 = x + y * dt + (v - y) * theta * (1.0 - e);
        (x1, v1)
    }

    #[test]
    fn the_landing_reaches_the_target_at_the_arrival_rate_at_the_planned_time() {
        let theta = 0.08;
        for (x0, v0, gamma) in [
            (30.0, -600.0, -3.0),
            (2.0, -150.0, -10.0),
            (5.0, -50.0, -2.0),
        ] {
            let a = Approach {
                x: x0,
                v: v0,
                gamma,
                theta_s: theta,
            };
            let y = a.landing_rate().expect("a landing");
            let t_l = a.time_s(y).expect("it arrives");
            assert!(
                a.miss(y).unwrap().abs() < 1e-9 * x0,
                "{:?} {a:?} {y}",
                a.miss(y)
            );
            // Integrate with the constant u to the planned time: x = 0 and v = Γ there.
            let n = 100_000;
            let (mut x, mut v) = (x0, v0);
            for _ in 0..n {
                (x, v) = step(theta, x, v, y / theta, t_l / n as f64);
            }
            assert!(x.abs() < 1e-9 * x0.max(1.0), "x = {x} at t_L for {a:?}");
            assert!(
                (v - gamma).abs() < 1e-9 * gamma.abs(),
                "v = {v} at t_L for {a:?}"
            );
        }
    }

    #[test]
    fn a_bang_then_the_landing_takes_the_time_of_the_formulas() {
        // From rest at x0 the bang holds u = -B (v -> -B theta), the landing starts where a
        // landing at y_max just reaches the target, and the whole engagement's time is the
        // bang's (from the exponential) plus t_L, the arrival rate Γ.
        let (theta, b, y_max, gamma, x0) = (0.08, 9000.0, 500.0, -3.0, 120.0);
        let dt = 1e-5;
        let (mut x, mut v, mut t) = (x0, 0.0, 0.0);
        let mut switched = None;
        while x > 0.0 && t < 2.0 {
            let a = Approach {
                x,
                v,
                gamma,
                theta_s: theta,
            };
            let u = if switched.is_none() && !a.must_land(y_max) {
                -b
            } else {
                if switched.is_none() {
                    switched = Some((t, v));
                }
                a.landing_rate().unwrap_or(gamma) / theta
            };
            (x, v) = step(theta, x, v, u, dt);
            t += dt;
        }
        let (t_switch, v_switch) = switched.expect("the bang ends");
        // The bang's own formula: v(t) = -B theta (1 - e^{-t/theta}), x(t) = x0 - B theta
        // (t - theta (1 - e^{-t/theta})); the switch where a landing at y_max from (x, v)
        // misses by nothing.
        let v_bang = -b * theta * (1.0 - (-t_switch / theta).exp());
        assert!(
            (v_bang - v_switch).abs() < 1e-6 * v_bang.abs() + 1.0,
            "{v_bang} vs {v_switch}"
        );
        let x_switch = x0 - b * theta * (t_switch - theta * (1.0 - (-t_switch / theta).exp()));
        let at = Approach {
            x: x_switch,
            v: v_bang,
            gamma,
            theta_s: theta,
        };
        let t_l = at.time_s(y_max).unwrap();
        // The switch falls within one step of where the miss at y_max changes sign.
        assert!(
            at.miss(y_max).unwrap().abs() < 2.0 * v_bang.abs() * dt,
            "{:?}",
            at.miss(y_max)
        );
        assert!(
            (t - (t_switch + t_l)).abs() < 1e-3,
            "t = {t}, formula {}",
            t_switch + t_l
        );
        assert!((v - gamma).abs() < 0.05 * gamma.abs(), "arrival rate {v}");
    }

    #[test]
    fn no_landing_from_the_target_or_past_it() {
        let a = Approach {
            x: 0.0,
            v: -5.0,
            gamma: -3.0,
            theta_s: 0.08,
        };
        assert_eq!(a.landing_rate(), None);
        let nan = Approach {
            v: f64::NAN,
            x: 1.0,
            ..a
        };
        assert_eq!(nan.landing_rate(), None);
        assert!(!nan.must_land(100.0));
    }
}
