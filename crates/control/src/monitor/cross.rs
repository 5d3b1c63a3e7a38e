//! The cross-check (module doc of [`super`]): while a clutch is clamped in drive,
//! `w_m = R_k w_v` within [`cross_tol`], for at most [`CROSS_HOLD_S`].

use super::{CROSS_HOLD_S, Fault, cross_tol};
use powershift_plant::Gear;

/// The cross-check's state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct CrossCheck {
    ratio: [f64; 2],
    /// Since when the speeds have disagreed with the clamped gear.
    since_s: Option<f64>,
}

impl CrossCheck {
    pub const fn new(ratio: [f64; 2]) -> Self {
        Self {
            ratio,
            since_s: None,
        }
    }

    /// Checks one sample with the clutch of `clamped` clamped (none: nothing to check).
    pub fn check(
        &mut self,
        t_s: f64,
        omega_m: f64,
        omega_v: f64,
        clamped: Option<Gear>,
    ) -> Option<Fault> {
        let Some(g) = clamped else {
            self.since_s = None;
            return None;
        };
        let err = libm::fabs(omega_m - self.ratio[g.index()] * omega_v);
        if err > cross_tol(omega_m) {
            let since = *self.since_s.get_or_insert(t_s);
            if t_s - since >= CROSS_HOLD_S {
                return Some(Fault::Mismatch);
            }
        } else {
            self.since_s = None;
        }
        None
    }
}
