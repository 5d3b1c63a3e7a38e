//! First-order actuator lags under a zero-order-hold command.
//!
//! The paper models the motor torque and both clutch capacities as first-order lags,
//! `dx/dt = (x' - x)/theta` (its actuator equations, after van Berkel). The controller holds
//! its command `x'` constant over a sample, so within a sample the lag has the closed form
//! `x(t) = x' + (x(t0) - x') exp(-(t - t0)/theta)`: the exact zero-order-hold update.
//! The plant evaluates this closed form wherever the integrator asks, so the actuators carry
//! no integration error at all and their states never need to be integrated.

/// A first-order lag whose command is held constant since `t0_s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FirstOrderLag {
    /// Time constant `theta` \[s\], > 0.
    pub theta_s: f64,
    /// Time at which the present command was applied \[s\].
    pub t0_s: f64,
    /// Output at `t0_s`.
    pub x0: f64,
    /// Held command `x'`.
    pub target: f64,
}

impl FirstOrderLag {
    /// A lag at rest at `x` (its command equal to its output) at time `t_s`.
    pub const fn at_rest(theta_s: f64, t_s: f64, x: f64) -> Self {
        Self {
            theta_s,
            t0_s: t_s,
            x0: x,
            target: x,
        }
    }

    /// Output at time `t_s >= t0_s`.
    #[inline]
    pub fn value(&self, t_s: f64) -> f64 {
        if self.x0 == self.target {
            return self.target;
        }
        self.target + (self.x0 - self.target) * libm::exp(-(t_s - self.t0_s) / self.theta_s)
    }

    /// Time derivative of the output at `t_s`, `(x' - x)/theta`.
    #[inline]
    pub fn rate(&self, t_s: f64) -> f64 {
        (self.target - self.value(t_s)) / self.theta_s
    }

    /// Mean output over `[a_s, b_s]`, both at or after `t0_s`:
    /// `x' + (x(a) - x') (theta / h) (1 - exp(-h/theta))`, `h = b - a` (the output itself for
    /// `h = 0`).
    #[inline]
    pub fn mean(&self, a_s: f64, b_s: f64) -> f64 {
        let h = b_s - a_s;
        let xa = self.value(a_s);
        if xa == self.target || h <= 0.0 {
            return xa;
        }
        self.target + (xa - self.target) * Self::mean_factor(h, self.theta_s)
    }

    /// `(theta / h) (1 - exp(-h/theta))`, the fraction of the initial distance to the command
    /// a lag keeps on average over `h`.
    #[inline]
    pub fn mean_factor(h_s: f64, theta_s: f64) -> f64 {
        theta_s / h_s * -libm::expm1(-h_s / theta_s)
    }

    /// Applies a new command at `t_s`; the output is continuous across the change.
    pub fn command(&mut self, t_s: f64, target: f64) {
        self.x0 = self.value(t_s);
        self.t0_s = t_s;
        self.target = target;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zoh_update_matches_the_ode_to_machine_precision_over_many_samples() {
        // Integrate dx/dt = (u - x)/theta with a fine explicit Euler reference, under a
        // command that changes every 1 ms; the closed form must agree with the ODE.
        let theta = 0.04;
        let mut lag = FirstOrderLag::at_rest(theta, 0.0, 0.0);
        let mut x_ref = 0.0f64;
        let n_fine = 10_000;
        for k in 0..50 {
            let t0 = k as f64 * 1e-3;
            let u = if k % 2 == 0 { 100.0 } else { -30.0 };
            lag.command(t0, u);
            let h = 1e-3 / n_fine as f64;
            for _ in 0..n_fine {
                // Heun's method: second order, error ~ (h/theta)^2 per step.
                let k1 = (u - x_ref) / theta;
                let k2 = (u - (x_ref + h * k1)) / theta;
                x_ref += 0.5 * h * (k1 + k2);
            }
            let t1 = t0 + 1e-3;
            assert!((lag.value(t1) - x_ref).abs() < 1e-9, "k={k}");
        }
    }

    #[test]
    fn output_is_continuous_across_a_command_change() {
        let mut lag = FirstOrderLag::at_rest(0.08, 0.0, 10.0);
        lag.command(0.0, 50.0);
        let before = lag.value(0.013);
        lag.command(0.013, -5.0);
        assert_eq!(lag.value(0.013), before);
        // The rate jumps with the command: (u - x)/theta.
        assert!((lag.rate(0.013) - (-5.0 - before) / 0.08).abs() < 1e-12);
    }

    #[test]
    fn the_mean_over_a_sample_is_the_integral_of_the_closed_form() {
        // Simpson's rule on 2000 panels against the closed-form mean.
        let mut lag = FirstOrderLag::at_rest(0.08, 0.0, 30.0);
        lag.command(0.0, 250.0);
        let (a, b) = (0.004, 0.014);
        let n = 2000;
        let h = (b - a) / n as f64;
        let mut sum = lag.value(a) + lag.value(b);
        for i in 1..n {
            let w = if i % 2 == 1 { 4.0 } else { 2.0 };
            sum += w * lag.value(a + i as f64 * h);
        }
        let simpson = sum * h / 3.0 / (b - a);
        assert!((lag.mean(a, b) - simpson).abs() < 1e-10);
        assert_eq!(lag.mean(a, a), lag.value(a));
    }

    #[test]
    fn one_time_constant_reaches_63_percent() {
        let mut lag = FirstOrderLag::at_rest(0.04, 1.0, 0.0);
        lag.command(1.0, 1.0);
        assert!((lag.value(1.04) - (1.0 - (-1.0f64).exp())).abs() < 1e-15);
    }
}
