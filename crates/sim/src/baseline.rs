//! Tuning of the open-loop baseline, so that comparisons against it are fair.
//!
//! The baseline's two settings, the overlap time and the overpressure factor, are searched
//! over [`OVERLAP_GRID_S`] × [`OVERPRESSURE_GRID`] on the shipped shift scenarios with one
//! metric: the paper's goal integral normalised by the demand,
//! `Σ ISE / mean(|T_d*|)²` over the scenarios (seconds), with a shift that does not complete
//! counting as infinitely bad. The best pair is shipped as the defaults of
//! [`powershift_control::openloop`]; a test checks that it still is the best.

use crate::recorder::NullRecorder;
use crate::run::simulate;
use crate::scenario::{ControllerKind, Scenario};

/// Overlap times searched \[s\].
pub const OVERLAP_GRID_S: [f64; 9] = [0.05, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5, 0.7, 1.0];
/// Overpressure factors searched \[-\].
pub const OVERPRESSURE_GRID: [f64; 9] = [1.0, 1.1, 1.2, 1.3, 1.5, 1.75, 2.0, 2.5, 3.0];

/// One point of the grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridPoint {
    /// Overlap time \[s\].
    pub overlap_s: f64,
    /// Overpressure factor \[-\].
    pub overpressure: f64,
    /// Normalised ISE summed over the scenarios \[s\]; infinite if a shift did not complete.
    pub metric_s: f64,
}

/// The normalised ISE of one run of `sc` (infinite if its shift does not complete).
pub fn normalised_ise(sc: &Scenario) -> f64 {
    match simulate(sc, &mut NullRecorder) {
        Ok(r) => match r.shift {
            Some(m) if m.completed => {
                let demand = sc.demand.value(m.shift_start_s).abs().max(1.0);
                m.tracking_ise_n2m2s / (demand * demand)
            }
            _ => f64::INFINITY,
        },
        Err(_) => f64::INFINITY,
    }
}

/// Runs the whole grid on `scenarios` (each run with the open-loop baseline).
pub fn open_loop_grid(scenarios: &[Scenario]) -> Vec<GridPoint> {
    let mut out = Vec::new();
    for &overlap_s in &OVERLAP_GRID_S {
        for &overpressure in &OVERPRESSURE_GRID {
            let metric_s = scenarios
                .iter()
                .map(|sc| {
                    let mut sc = sc.clone();
                    sc.controller.kind = ControllerKind::OpenLoop;
                    sc.controller.overlap_s = overlap_s;
                    sc.controller.overpressure = overpressure;
                    normalised_ise(&sc)
                })
                .sum();
            out.push(GridPoint {
                overlap_s,
                overpressure,
                metric_s,
            });
        }
    }
    out
}

/// The best point of a grid (the first of equals, in grid order).
pub fn best(grid: &[GridPoint]) -> Option<GridPoint> {
    grid.iter()
        .copied()
        .fold(None, |b: Option<GridPoint>, p| match b {
            Some(b) if b.metric_s <= p.metric_s => Some(b),
            _ => Some(p),
        })
}
