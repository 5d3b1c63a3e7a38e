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
    /// 95th percentile of the magnitude.
    pub p95: f64,
}

impl ErrorStats {
    fn of(e: &mut [f64]) -> Option<ErrorStats> {
        if e.is_empty() {
            return None;
        }
        let rms = (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt();
        e.iter_mut().for_each(|x| *x = x.abs());
        e.sort_by(f64::total_cmp);
        let p95 = e[(0.95 * (e.len() - 1) as f64).round() as usize];
        Some(ErrorStats { rms, p95 })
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
    window: Vec<(TraceRow, [f64; 2])>,
    shift_start_s: Option<f64>,
    errors: [Vec<f64>; 4],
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
            window: Vec::with_capacity(2 * CLEAR_SAMPLES + 1),
            shift_start_s: None,
            errors: Default::default(),
            seen_estimate: false,
        }
    }

    /// Takes the next row.
    pub fn observe(&mut self, row: &TraceRow) {
        let rates = [0, 1].map(|c| self.filters[c].update(row.t_s, row.measured_slip_rad_s[c]));
        self.seen_estimate |= row.estimate.is_some();
        if self.window.len() == 2 * CLEAR_SAMPLES + 1 {
            self.window.remove(0);
        }
        self.window.push((*row, rates));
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
                for (list, v) in self.errors.iter_mut().zip(values) {
                    list.push(v);
                }
            }
        }
    }

    /// The errors, if the controller reported estimates and a clutch slipped in a shift.
    pub fn finish(mut self) -> Option<EstimatorErrors> {
        if !self.seen_estimate {
            return None;
        }
        let samples = self.errors[0].len();
        let [a, b, c, d] = &mut self.errors;
        Some(EstimatorErrors {
            samples,
            slip_rad_s: ErrorStats::of(a)?,
            measured_slip_rad_s: ErrorStats::of(b)?,
            slip_rate_rad_s2: ErrorStats::of(c)?,
            difference_slip_rate_rad_s2: ErrorStats::of(d)?,
        })
    }
}
