//! What makes an envelope point a success: issue 19's shift targets, the step relative to the
//! demand.

use crate::shift::ShiftMetrics;

/// The shift targets every trackable point of the envelope is held to (issue 19).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Targets {
    /// Largest tracking RMS, of the mean demand \[-\].
    pub tracking_rms_rel: f64,
    /// Largest tracking error, of the mean demand, the lock-up instant aside \[-\].
    pub tracking_max_rel: f64,
    /// Largest |lock-up step|, of the demand \[-\].
    pub lockup_step_rel: f64,
    /// Longest shift \[s\].
    pub shift_duration_s: f64,
}

impl Targets {
    /// Issue 19's: RMS ≤ 1.5 %, max ≤ 5 %, |step| ≤ 3 % of the demand, ≤ 1.5 s, and (always)
    /// a completed shift with no slip reversal of a loaded clutch.
    pub const ISSUE_19: Targets = Targets {
        tracking_rms_rel: 0.015,
        tracking_max_rel: 0.05,
        lockup_step_rel: 0.03,
        shift_duration_s: 1.5,
    };

    /// Why the shift `m` at demand `demand_nm` misses the targets, or `None` when it meets
    /// them all; the first missed target is named, with its value and limit.
    pub fn verdict(&self, m: &ShiftMetrics, demand_nm: f64) -> Option<String> {
        if !m.completed {
            return Some(format!(
                "shift not completed: {}",
                m.incomplete_reason.as_deref().unwrap_or("?")
            ));
        }
        if m.slip_reversals > 0 {
            return Some(format!(
                "{} slip reversal(s) of a loaded clutch",
                m.slip_reversals
            ));
        }
        let step_rel = m
            .lockup_torque_step_nm
            .map_or(f64::NAN, |s| s.abs() / demand_nm.abs());
        let checks = [
            (
                "tracking RMS",
                m.tracking_rms_rel,
                self.tracking_rms_rel,
                100.0,
                "%",
            ),
            (
                "tracking max",
                m.tracking_max_rel,
                self.tracking_max_rel,
                100.0,
                "%",
            ),
            (
                "abs(lock-up step) of the demand",
                step_rel,
                self.lockup_step_rel,
                100.0,
                "%",
            ),
            (
                "shift duration",
                m.shift_duration_s.unwrap_or(f64::NAN),
                self.shift_duration_s,
                1.0,
                " s",
            ),
        ];
        checks.iter().find_map(|&(name, v, lim, scale, unit)| {
            (v.is_nan() || v > lim)
                .then(|| format!("{name} {:.2}{unit} > {:.2}{unit}", v * scale, lim * scale))
        })
    }

    /// How far the shift `m` is from the targets: the largest of each figure over its limit
    /// (below 1 when every target is met), infinite for a shift that did not complete or
    /// reversed a loaded clutch's slip. The worst point of a study is the one with the largest.
    pub fn excess(&self, m: &ShiftMetrics, demand_nm: f64) -> f64 {
        if !m.completed || m.slip_reversals > 0 {
            return f64::INFINITY;
        }
        let step_rel = m
            .lockup_torque_step_nm
            .map_or(f64::INFINITY, |s| s.abs() / demand_nm.abs());
        [
            m.tracking_rms_rel / self.tracking_rms_rel,
            m.tracking_max_rel / self.tracking_max_rel,
            step_rel / self.lockup_step_rel,
            m.shift_duration_s.unwrap_or(f64::INFINITY) / self.shift_duration_s,
        ]
        .into_iter()
        .fold(
            0.0,
            |a: f64, b| if b.is_nan() { f64::INFINITY } else { a.max(b) },
        )
    }
}
