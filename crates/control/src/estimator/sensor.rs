//! What the estimator knows of a speed sensor: its measurement equation's delay and variance.
//!
//! A toothed wheel read by **pulse-period** measurement gives one pitch over the time between
//! the last two edges: the mean speed over the last pitch, late by half a pulse interval,
//! `π / (N |ω|)` (project notes, section 6; 0.26 ms at 60 ppr and 200 rad/s, 2.6 ms at
//! 20 rad/s). A timer of resolution `τ` quantises the interval: a relative error up to
//! `τ N |ω| / 2π`, uniform. Read by **counting**, the reading is the pulses of the last window
//! `T_w` times the pitch: the mean over the window, late by `T_w / 2`, quantised to one pitch
//! per window. Tooth-spacing errors repeat every revolution: a periodic error, here taken as
//! noise of the stated relative size. A fixed latency (filtering, bus) adds to the delay.
//!
//! The measurement equation is `y = ω(t - δ) + v ≈ ω(t) - δ ω'(t) + v`, with `ω'` the model's
//! acceleration: the estimator corrects the reading by `δ ω'` and weighs it by the variance of
//! `v` plus that of the correction (half of it).

use powershift_plant::Range;

/// How the pulses become a speed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// One pitch over the time between the last two edges.
    PulsePeriod,
    /// Pulses counted over the sample window, times the pitch.
    Counting,
}

/// One speed sensor as the controller knows it (defaults: [`SensorModel::IDEAL`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorModel {
    /// Pulses per revolution of the measured speed (for the output sensor, per wheel
    /// revolution); 0 for an ideal, unquantised reading.
    pub pulses_per_rev: u32,
    /// How the pulses become a speed.
    pub method: Method,
    /// Timer resolution of the edge times \[s\] (pulse period), 0 for exact.
    pub timer_resolution_s: f64,
    /// White noise, one standard deviation \[rad/s\].
    pub noise_rad_s: f64,
    /// Tooth-spacing error, one standard deviation relative to the speed \[-\].
    pub tooth_error_rel: f64,
    /// Latency of the reading \[s\].
    pub latency_s: f64,
}

impl SensorModel {
    /// A perfect reading of the true speed now.
    pub const IDEAL: SensorModel = SensorModel {
        pulses_per_rev: 0,
        method: Method::PulsePeriod,
        timer_resolution_s: 0.0,
        noise_rad_s: 0.0,
        tooth_error_rel: 0.0,
        latency_s: 0.0,
    };

    /// Allowed pulses per revolution \[-\].
    pub const PULSES_RANGE: Range = Range::closed(0.0, 100_000.0);
    /// Allowed timer resolution \[s\].
    pub const TIMER_RANGE: Range = Range::closed(0.0, 1e-3);
    /// Allowed noise, one standard deviation \[rad/s\].
    pub const NOISE_RANGE: Range = Range::closed(0.0, 100.0);
    /// Allowed tooth-spacing error, relative \[-\].
    pub const TOOTH_ERROR_RANGE: Range = Range::closed(0.0, 0.1);
    /// Allowed latency \[s\]: up to the longest delay the correction assumes.
    pub const LATENCY_RANGE: Range = Range::closed(0.0, Self::DELAY_MAX_S);

    /// Each setting with its range, named `names` (the five fields in declaration order, bar
    /// `method`), for [`crate::check_config`].
    pub fn settings(&self, names: &[&'static str; 5]) -> [(&'static str, f64, Range); 5] {
        [
            (names[0], self.pulses_per_rev as f64, Self::PULSES_RANGE),
            (names[1], self.timer_resolution_s, Self::TIMER_RANGE),
            (names[2], self.noise_rad_s, Self::NOISE_RANGE),
            (names[3], self.tooth_error_rel, Self::TOOTH_ERROR_RANGE),
            (names[4], self.latency_s, Self::LATENCY_RANGE),
        ]
    }

    /// Longest delay the correction assumes \[s\]: below the speed where a pulse-period
    /// reading would be this late, the reading is taken as it is and weighed accordingly.
    pub const DELAY_MAX_S: f64 = 0.05;

    /// The reading's delay at speed `omega` for a controller sampling every `period_s` \[s\].
    pub fn delay_s(&self, omega_rad_s: f64, period_s: f64) -> f64 {
        let quant = if self.pulses_per_rev == 0 {
            0.0
        } else {
            match self.method {
                Method::PulsePeriod => {
                    let w = libm::fabs(omega_rad_s);
                    let half_pitch_s = core::f64::consts::PI / (self.pulses_per_rev as f64 * w);
                    if half_pitch_s.is_finite() {
                        half_pitch_s.min(Self::DELAY_MAX_S)
                    } else {
                        Self::DELAY_MAX_S
                    }
                }
                Method::Counting => 0.5 * period_s,
            }
        };
        self.latency_s + quant
    }

    /// The variance of the reading at speed `omega` \[(rad/s)²\], besides the delay's
    /// correction.
    pub fn variance(&self, omega_rad_s: f64, period_s: f64) -> f64 {
        let w = libm::fabs(omega_rad_s);
        let mut v = self.noise_rad_s * self.noise_rad_s;
        let tooth = self.tooth_error_rel * w;
        v += tooth * tooth;
        if self.pulses_per_rev > 0 {
            let n = self.pulses_per_rev as f64;
            let q = match self.method {
                // Relative error of the interval, uniform: `τ N ω / 2π`.
                Method::PulsePeriod => w * self.timer_resolution_s * n * w / core::f64::consts::TAU,
                // One pitch per window.
                Method::Counting => core::f64::consts::TAU / (n * period_s),
            };
            v += q * q / 12.0;
        }
        v
    }
}
