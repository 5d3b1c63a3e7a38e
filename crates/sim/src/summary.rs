//! What a run writes to `summary.json`: the whole-run figures, with the shift's and the work
//! cycle's when the run has them.

use crate::cycle::CycleMetrics;
use crate::energy::EnergyBooks;
use crate::estimation::EstimatorErrors;
use crate::events::{LockTransitions, ModeEvent};
use crate::invariants::Invariants;
use crate::invariants::drive::DriveChecks;
use crate::invariants::fault::FaultResponse;
use crate::shift::ShiftMetrics;
use serde::Serialize;

/// Whole-run figures, written to `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunSummary {
    /// Relative energy balance error (see the module docs).
    pub energy_balance_rel_error: f64,
    /// Total clutch heat \[J\].
    pub friction_energy_j: f64,
    /// Lock transitions per clutch.
    pub lock_transitions: LockTransitions,
    /// The energy books.
    pub energy: EnergyBooks,
    /// Samples written (including `t = 0`).
    pub samples: usize,
    /// Events handled by the integrator, including those that left every mode as it was.
    pub event_count: u64,
    /// Every change of a contact's mode, in time order.
    pub events: Vec<ModeEvent>,
    /// RK4 steps taken, event location included.
    pub rk4_steps: u64,
    /// Time of the last sample \[s\].
    pub final_time_s: f64,
    /// Vehicle speed at the end \[m/s\].
    pub final_speed_m_s: f64,
    /// Gear at the end.
    pub final_gear: u8,
    /// Highest motor speed over the samples \[rad/s\].
    pub max_motor_speed_rad_s: f64,
    /// Samples at which the motor turned faster than its limit.
    pub overspeed_samples: usize,
    /// Highest motor power over the samples \[W\].
    pub max_motor_power_w: f64,
    /// Samples with both clutches stuck.
    pub tie_up_samples: usize,
    /// The invariants every run is checked against.
    pub invariants: Invariants,
    /// The drive checks: surges, peak acceleration and jerk, losses of tracking no reason
    /// explains ([`crate::invariants::drive`]).
    pub drive_checks: DriveChecks,
    /// How the run answered its injected faults, if it has any ([`crate::invariants::fault`]).
    pub fault_response: Option<FaultResponse>,
    /// What the controller said, reason by reason: refusals, bounds, implausible inputs.
    pub reasons: Vec<ReasonEntry>,
    /// Shift-quality figures, if the scenario requests a shift ([`crate::shift`]).
    pub shift: Option<ShiftMetrics>,
    /// Work-cycle figures, for runs with a driver or automatic shifting ([`crate::cycle`]).
    pub cycle: Option<CycleMetrics>,
    /// The estimator's errors against the plant in the run's shifts, for a controller that
    /// reports estimates ([`crate::estimation`]).
    pub estimator: Option<EstimatorErrors>,
}

/// One reason the controller gave, with when it first gave it and how often.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReasonEntry {
    /// The reason's name.
    pub reason: &'static str,
    /// First sample that gave it \[s\].
    pub first_t_s: f64,
    /// Samples that gave it.
    pub samples: usize,
}
