//! Estimates a controller forms from its speed sensors.
//!
//! The controller never reads the plant's accelerations. It differentiates the measured
//! output speed and smooths the result with a first-order low-pass filter of time constant
//! `tau`, updated with the exact discretisation `alpha = 1 - exp(-Ts/tau)`.

/// Filtered derivative of a measured speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateEstimator {
    tau_s: f64,
    last_t_s: f64,
    last_value: f64,
    rate: f64,
    primed: bool,
    /// The last step and its filter gain: at a fixed period the step repeats bit for bit, and
    /// the exponential need not be taken again.
    last_dt_s: f64,
    last_alpha: f64,
}

impl RateEstimator {
    /// An estimator with filter time constant `tau_s > 0`.
    pub const fn new(tau_s: f64) -> Self {
        Self {
            tau_s,
            last_t_s: 0.0,
            last_value: 0.0,
            rate: 0.0,
            primed: false,
            last_dt_s: f64::NAN,
            last_alpha: 0.0,
        }
    }

    /// Feeds the sample `value` taken at `t_s` and returns the rate estimate. The first sample
    /// only primes the estimator (rate 0); samples that do not advance time are ignored.
    pub fn update(&mut self, t_s: f64, value: f64) -> f64 {
        if !self.primed {
            self.primed = true;
        } else {
            let dt = t_s - self.last_t_s;
            if dt <= 0.0 {
                return self.rate;
            }
            let raw = (value - self.last_value) / dt;
            if dt != self.last_dt_s {
                self.last_dt_s = dt;
                self.last_alpha = 1.0 - libm::exp(-dt / self.tau_s);
            }
            let alpha = self.last_alpha;
            self.rate += alpha * (raw - self.rate);
        }
        self.last_t_s = t_s;
        self.last_value = value;
        self.rate
    }

    /// Present estimate.
    pub fn rate(&self) -> f64 {
        self.rate
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn converges_to_the_slope_of_a_ramp() {
        let mut e = RateEstimator::new(0.02);
        let mut r = 0.0;
        for k in 0..1000 {
            let t = k as f64 * 1e-3;
            r = e.update(t, 3.0 + 2.5 * t);
        }
        assert!((r - 2.5).abs() < 1e-9);
    }

    #[test]
    fn lags_a_step_in_slope_by_its_time_constant() {
        // A slope step from 0 to 1 at t = 0: after one time constant the estimate is 1 - 1/e
        // (the filter's exact step response, sampled).
        let mut e = RateEstimator::new(0.02);
        e.update(0.0, 0.0);
        let mut r = 0.0;
        for k in 1..=20 {
            let t = k as f64 * 1e-3;
            r = e.update(t, t);
        }
        assert!((r - (1.0 - (-1.0f64).exp())).abs() < 1e-12);
    }
}
