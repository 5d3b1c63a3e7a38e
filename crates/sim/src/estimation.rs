//! How well the controller's estimator read the machine: its slip and slip-rate errors against
//! the plant's, beside those of what it replaced (issue 17, item 2).
//!
//! The paper's laws close their loops on the slip rates `ds_k/dt` (eq. ddws). Before the
//! estimator the controller differentiated the measured slip `w_m - R_k w_v` through a 20 ms
//! first-order filter ([`powershift_control::estimate::RateEstimator`]); on real pickups that
//! is noisy and late. The tracker compares, over the samples of a shift where a clutch slips
//! (from [`SETTLE_S`] after the shift's first phase, at least [`CLEAR_SAMPLES`] samples away
//! from a stick or break-away of that clutch, where the true rate jumps), the estimator's slip
//! and slip rate and that filtered difference with the plant's true ones. Only the simulator
//! can: the truth is the plant's state, which the controller never sees.

use crate::recorder::TraceRow;
use powershift_control::estimate::RateEstimator;
use serde::Serialize;

/// The filtered difference's time constant, the one the controller used \[s\].
pub const DIFFERENCE_TAU_S: f64 = 0.02;
/// Samples from a shift's first phase before its errors count \[s\]: the filtered difference
/// has settled by then.
pub const SETTLE_S: f64 = 0.05;
/// Samples on either side of a clutch's stick or break-away that do not count.
pub const CLEAR_SAMPLES: usize = 2;

/// An error's root mean square and 95th percentile of its magnitude.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ErrorStats {
    /// Root mean square.
    pub rms: f64,
    /// 95th percentile of the magnitude, to [`P95_RESOLUTION`] of itself (0 when it is below
    /// the histogram's lowest bin, 1e-6). With a heavy tail (a few spikes) it may be below the
    /// RMS.
    pub p95: f64,
    /// Largest magnitude.
    pub max: f64,
}

/// Bins a decade of the magnitudes' histogram has.
const BINS_PER_DECADE: usize = 100;
/// The histogram spans these decades of magnitude, from `10^LOWEST_DECADE`.
const DECADES: usize = 12;
const LOWEST_DECADE: i32 = -6;
/// The p95 is the geometric middle of its bin: within this fraction of the exact order
/// statistic (half a bin, `10^(1/200) - 1`) for magnitudes inside the histogram's span.
pub const P95_RESOLUTION: f64 = 0.0116;

/// One error's running sums and a logarithmic histogram of its magnitudes: fixed memory
/// however long the run (an hour-long cycle shifts hundreds of times).
#[derive(Debug, Clone)]
struct Accumulator {
    n: u64,
    sum_sq: f64,
    max: f64,
    /// Magnitudes below the histogram, in it (by bin) and above it.
    below: u64,
    bins: Vec<u64>,
    above: u64,
}

impl Accumulator {
    fn new() -> Self {
        Self {
            n: 0,
            sum_sq: 0.0,
            max: 0.0,
            below: 0,
            bins: vec![0; BINS_PER_DECADE * DECADES],
            above: 0,
        }
    }

    fn add(&mut self, e: f64) {
        self.n += 1;
        self.sum_sq += e * e;
        let a = e.abs();
        self.max = self.max.max(a);
        let x = (a.log10() - f64::from(LOWEST_DECADE)) * BINS_PER_DECADE as f64;
        if x < 0.0 {
            self.below += 1;
        } else if x >= self.bins.len() as f64 {
            self.above += 1;
        } else {
            self.bins[x as usize] += 1;
        }
    }

    fn stats(&self) -> Option<ErrorStats> {
        if self.n == 0 {
            return None;
        }
        let rms = (self.sum_sq / self.n as f64).sqrt();
        // The order statistic the sorted magnitudes would give at 95 %.
        let rank = (0.95 * (self.n - 1) as f64).round() as u64 + 1;
        let bin_value = |i: usize| {
            10f64.powf(f64::from(LOWEST_DECADE) + (i as f64 + 0.5) / BINS_PER_DECADE as f64)
        };
        let mut seen = self.below;
        let p95 = if seen >= rank {
            0.0
        } else {
            let mut p = f64::INFINITY;
            for (i, c) in self.bins.iter().enumerate() {
                seen += c;
                if seen >= rank {
                    p = bin_value(i);
                    break;
                }
            }
            p
        };
        Some(ErrorStats {
            rms,
            p95,
            max: self.max,
        })
    }
}

/// The estimator's errors over a run's shifts, in `summary.json`'s `estimator`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EstimatorErrors {
    /// Samples (of either clutch) that count.
    pub samples: usize,
    /// The estimated slip's error \[rad/s\].
    pub slip_rad_s: ErrorStats,
    /// The measured slip's error, the pickups' own \[rad/s\].
    pub measured_slip_rad_s: ErrorStats,
    /// The estimated slip rate's error \[rad/s²\].
    pub slip_rate_rad_s2: ErrorStats,
    /// The filtered difference's slip-rate error \[rad/s²\].
    pub difference_slip_rate_rad_s2: ErrorStats,
}

/// Collects the errors of a run, row by row.
#[derive(Debug, Clone)]
pub struct EstimatorTracker {
    filters: [RateEstimator; 2],
    /// The last rows, the one judged in the middle (its neighbours decide whether it counts).
    window: std::collections::VecDeque<(TraceRow, [f64; 2])>,
    shift_start_s: Option<f64>,
    errors: [Accumulator; 4],
    seen_estimate: bool,
}

impl Default for EstimatorTracker {
    fn default() -> Self {
        Self::new()
    }
}

impl EstimatorTracker {
    /// A tracker before the first row.
    pub fn new() -> Self {
        Self {
            filters: [RateEstimator::new(DIFFERENCE_TAU_S); 2],
            window: std::collections::VecDeque::with_capacity(2 * CLEAR_SAMPLES + 1),
            shift_start_s: None,
            errors: [
                Accumulator::new(),
                Accumulator::new(),
                Accumulator::new(),
                Accumulator::new(),
            ],
            seen_estimate: false,
        }
    }

    /// Takes the next row.
    pub fn observe(&mut self, row: &TraceRow) {
        let rates = [0, 1].map(|c| self.filters[c].update(row.t_s, row.measured_slip_rad_s[c]));
        self.seen_estimate |= row.estimate.is_some();
        if self.window.len() == 2 * CLEAR_SAMPLES + 1 {
            self.window.pop_front();
        }
        self.window.push_back((*row, rates));
        if self.window.len() == 2 * CLEAR_SAMPLES + 1 {
            self.judge();
        }
    }

    /// The middle row of the window.
    fn judge(&mut self) {
        let (r, rates) = self.window[CLEAR_SAMPLES];
        let in_shift = r.phase.name() != "drive";
        if !in_shift {
            self.shift_start_s = None;
            return;
        }
        let t0 = *self.shift_start_s.get_or_insert(r.t_s);
        let Some(e) = r.estimate else { return };
        if r.t_s < t0 + SETTLE_S {
            return;
        }
        for c in 0..2 {
            if self.window.iter().any(|(w, _)| w.locked[c]) {
                continue;
            }
            let values = [
                e.slip_rad_s[c] - r.slip_rad_s[c],
                r.measured_slip_rad_s[c] - r.slip_rad_s[c],
                e.slip_rate_rad_s2[c] - r.slip_rate_rad_s2[c],
                rates[c] - r.slip_rate_rad_s2[c],
            ];
            // A reading lost to a fault has no error to count.
            if values.iter().all(|v| v.is_finite()) {
                for (acc, v) in self.errors.iter_mut().zip(values) {
                    acc.add(v);
                }
            }
        }
    }

    /// The errors, if the controller reported estimates and a clutch slipped in a shift.
    pub fn finish(self) -> Option<EstimatorErrors> {
        if !self.seen_estimate {
            return None;
        }
        let [a, b, c, d] = &self.errors;
        Some(EstimatorErrors {
            samples: a.n as usize,
            slip_rad_s: a.stats()?,
            measured_slip_rad_s: b.stats()?,
            slip_rate_rad_s2: c.stats()?,
            difference_slip_rate_rad_s2: d.stats()?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_p95_is_the_order_statistic_to_its_resolution() {
        // Magnitudes 1, 2, ..., 1000 (signs alternating): the 95 % order statistic is 950, the
        // RMS sqrt((n + 1)(2n + 1) / 6).
        let mut a = Accumulator::new();
        for k in 1..=1000 {
            a.add(if k % 2 == 0 { k as f64 } else { -(k as f64) });
        }
        let s = a.stats().unwrap();
        assert!((s.p95 / 950.0 - 1.0).abs() <= P95_RESOLUTION, "{}", s.p95);
        let rms = (1001.0 * 2001.0 / 6.0_f64).sqrt();
        assert!((s.rms - rms).abs() < 1e-9 * rms);
        assert_eq!(s.max, 1000.0);
        // A constant error: both are it.
        let mut a = Accumulator::new();
        (0..10).for_each(|_| a.add(0.5));
        let s = a.stats().unwrap();
        assert!((s.p95 / 0.5 - 1.0).abs() <= P95_RESOLUTION && (s.rms - 0.5).abs() < 1e-12);
        // Zero errors sit below the histogram; nothing is lost.
        let mut a = Accumulator::new();
        (0..10).for_each(|_| a.add(0.0));
        assert_eq!(a.stats().unwrap().rms, 0.0);
        assert_eq!(a.stats().unwrap().p95, 0.0);
        assert_eq!(a.stats().unwrap().max, 0.0);
    }
}
