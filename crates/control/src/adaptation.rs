//! Adaptation of the clutches' friction gains from shift to shift: what a transmission control
//! unit learns and keeps in non-volatile memory.
//!
//! Within a shift the estimator ([`crate::estimator`]) learns each slipping clutch's gain error
//! `g_k` (it transmits `(1 + g_k) c_k` at modelled capacity `c_k`). After a shift that ended
//! in a clean lock-up, the adapted value moves toward the estimator's, as production
//! controllers adapt (the 722.6 firmware adapts fill time and pressure, Ford's DPS6 the
//! friction coefficient):
//!
//! * **gated**: only after a shift with no fault reaction, no abort and no watchdog, and by
//!   how certain the estimate is at the shift's end: fully when its standard deviation is
//!   below [`AdaptationConfig::trusted_sd`], not at all beyond
//!   [`AdaptationConfig::untrusted_sd`], in proportion between (an off-going clutch slips
//!   only briefly, and its estimate is seldom fully certain);
//! * **bounded per shift**: by [`AdaptationConfig::step_max`];
//! * **bounded in total**: within [`GAIN_ERROR_RANGE`].
//!
//! The adapted state ([`Adapted`]) is read after a run and given back at power-up
//! (`PaperConfig::gain_error` of the paper controller); the estimator then starts its gains there.

use crate::Range;
use crate::estimator::{GAIN_TRUSTED_SD, GAIN_UNTRUSTED_SD};

/// Allowed adapted friction-gain error \[-\] (at power-up, and as learnt): a clutch whose
/// capacity is off by more than half its command is a fault, not a calibration.
pub const GAIN_ERROR_RANGE: Range = Range::closed(-0.5, 0.5);

/// Settings of the adaptation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptationConfig {
    /// Largest change of an adapted gain error in one shift \[-\]. Default 0.1: a clutch 30 %
    /// off its model is learnt within three clean shifts.
    pub step_max: f64,
    /// Adapt fully from an estimate this certain, one standard deviation \[-\]. Default the
    /// estimator's [`GAIN_TRUSTED_SD`]...
    pub trusted_sd: f64,
    /// ...and not at all from one this uncertain \[-\]. Default the estimator's
    /// [`GAIN_UNTRUSTED_SD`].
    pub untrusted_sd: f64,
}

impl AdaptationConfig {
    /// The defaults.
    pub const DEFAULT: AdaptationConfig = AdaptationConfig {
        step_max: 0.1,
        trusted_sd: GAIN_TRUSTED_SD,
        untrusted_sd: GAIN_UNTRUSTED_SD,
    };
}

/// The adapted state, as a TCU keeps it between power cycles.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Adapted {
    /// Each clutch's adapted friction-gain error `g_k` \[-\].
    pub gain_error: [f64; 2],
    /// How many shifts have adapted each clutch.
    pub shifts: [u32; 2],
}

impl Adapted {
    /// Starts from `gain_error` (the stored values), no shift counted.
    pub const fn new(gain_error: [f64; 2]) -> Self {
        Self {
            gain_error,
            shifts: [0; 2],
        }
    }

    /// Learns clutch `k`'s estimate `(gain, sd)` (the gain, not its error) at the end of a clean
    /// shift, by how certain it is; returns whether it adapted.
    pub fn learn(&mut self, cfg: &AdaptationConfig, k: usize, (gain, sd): (f64, f64)) -> bool {
        let Some(g) = self.gain_error.get_mut(k) else {
            return false;
        };
        let target = gain - 1.0;
        if !(target.is_finite() && sd.is_finite()) || sd >= cfg.untrusted_sd {
            return false;
        }
        let span = cfg.untrusted_sd - cfg.trusted_sd;
        let weight = if span > 0.0 {
            ((cfg.untrusted_sd - sd) / span).clamp(0.0, 1.0)
        } else {
            1.0
        };
        let step = (weight * (target - *g)).clamp(-cfg.step_max, cfg.step_max);
        *g = (*g + step).clamp(GAIN_ERROR_RANGE.lo, GAIN_ERROR_RANGE.hi);
        self.shifts[k] = self.shifts[k].saturating_add(1);
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_certain_estimate_is_approached_by_at_most_the_step_and_kept_in_range() {
        let cfg = AdaptationConfig::DEFAULT;
        let mut a = Adapted::new([0.0; 2]);
        // A clutch 30 % strong: 0.1, 0.2, 0.3, then it stays.
        for want in [0.1, 0.2, 0.3, 0.3] {
            assert!(a.learn(&cfg, 1, (1.3, 0.01)));
            assert!((a.gain_error[1] - want).abs() < 1e-12, "{a:?}");
        }
        assert_eq!(a.shifts, [0, 4]);
        // An uncertain one, or a non-finite one, is not learnt; one between, in proportion.
        assert!(!a.learn(&cfg, 0, (1.2, 0.07)));
        assert!(a.learn(&cfg, 0, (1.05, 0.045)));
        assert!((a.gain_error[0] - 0.025).abs() < 1e-12, "{a:?}");
        a.gain_error[0] = 0.0;
        assert!(!a.learn(&cfg, 0, (f64::NAN, 0.01)));
        assert_eq!(a.gain_error[0], 0.0);
        // Never beyond the allowed range, whatever the estimate.
        let mut b = Adapted::new([0.45, 0.0]);
        b.learn(&cfg, 0, (3.0, 0.0));
        assert_eq!(b.gain_error[0], GAIN_ERROR_RANGE.hi);
        assert!(!b.learn(&cfg, 2, (1.0, 0.0)));
    }
}
