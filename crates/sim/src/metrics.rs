//! Whole-run figures gathered sample by sample: the motor's speed and power, tie-ups, the
//! controller's reasons, the [invariants](crate::invariants), the
//! [drive checks](crate::invariants::drive) and the answer to injected
//! [faults](crate::invariants::fault), closed at the end into the [`RunSummary`] with the energy
//! books ([`crate::energy`]).

pub use crate::energy::{EnergyBooks, ShaftBooks, energy_books, stored_energy_j};
pub use crate::events::LockTransitions;
pub use crate::invariants::drive::{DriveChecks, Episodes, Surge};
pub use crate::invariants::fault::FaultResponse;
pub use crate::invariants::{
    Invariants, LOCKUP_TRANSIENT_S, OPPOSED_FRACTION, REVERSAL_DEMAND_MIN_NM, REVERSAL_FRACTION,
    TIE_UP_SPEED_M_S,
};
pub use crate::summary::{ReasonEntry, RunSummary};

use crate::events::ModeEvent;
use crate::faults::FaultSpec;
use crate::integrator::Stats;
use crate::invariants::InvariantTracker;
use crate::invariants::drive::DriveTracker;
use crate::invariants::fault::FaultTracker;
use crate::recorder::TraceRow;
use powershift_plant::{Plant, State};

/// Running figures gathered sample by sample.
#[derive(Debug, Clone)]
pub struct Metrics {
    stored0_j: [f64; 2],
    max_motor_speed_rad_s: f64,
    overspeed_samples: usize,
    motor_speed_limit: f64,
    max_motor_power_w: f64,
    tie_up_samples: usize,
    invariants: InvariantTracker,
    drive: DriveTracker,
    fault: Option<FaultTracker>,
    last_t_s: f64,
    last_gear: u8,
    last_speed_m_s: f64,
    reasons: Vec<ReasonEntry>,
}

impl Metrics {
    /// Starts the books for `plant` in its initial state `x0`, with the injected `faults`.
    pub fn new(plant: &Plant, x0: &State, faults: &[FaultSpec]) -> Self {
        Self {
            stored0_j: stored_energy_j(plant, x0),
            max_motor_speed_rad_s: 0.0,
            overspeed_samples: 0,
            motor_speed_limit: plant.params().motor_speed_max_rad_s,
            max_motor_power_w: 0.0,
            tie_up_samples: 0,
            invariants: InvariantTracker::new(plant),
            drive: DriveTracker::new(plant),
            fault: FaultTracker::new(plant, faults),
            last_t_s: 0.0,
            last_gear: 0,
            last_speed_m_s: 0.0,
            reasons: Vec::new(),
        }
    }

    /// Takes one sample.
    pub fn observe(&mut self, row: &TraceRow) {
        let w = row.omega_m_rad_s.abs();
        self.max_motor_speed_rad_s = self.max_motor_speed_rad_s.max(w);
        if w > self.motor_speed_limit {
            self.overspeed_samples += 1;
        }
        self.max_motor_power_w = self
            .max_motor_power_w
            .max((row.motor_torque_nm * row.omega_m_rad_s).abs());
        if row.locked[0] && row.locked[1] {
            self.tie_up_samples += 1;
        }
        self.invariants.observe(row);
        self.drive.observe(row);
        if let Some(f) = self.fault.as_mut() {
            f.observe(row);
        }
        let reason = row.reason.name();
        if !reason.is_empty() {
            match self.reasons.iter_mut().find(|r| r.reason == reason) {
                Some(r) => r.samples += 1,
                None => self.reasons.push(ReasonEntry {
                    reason,
                    first_t_s: row.t_s,
                    samples: 1,
                }),
            }
        }
        self.last_t_s = row.t_s;
        self.last_gear = row.gear;
        self.last_speed_m_s = row.vehicle_speed_m_s;
    }

    /// Closes the books on the final state `x`.
    pub fn finish(
        &self,
        plant: &Plant,
        x: &State,
        stats: &Stats,
        n: usize,
        events: Vec<ModeEvent>,
    ) -> RunSummary {
        let books = energy_books(plant, x, self.stored0_j);
        let lt = plant.lock_transitions();
        RunSummary {
            energy_balance_rel_error: if books.throughput_j > 0.0 {
                books.residual_j.abs() / books.throughput_j
            } else {
                0.0
            },
            friction_energy_j: books.clutch1_friction_j + books.clutch2_friction_j,
            lock_transitions: LockTransitions {
                clutch1: lt[0],
                clutch2: lt[1],
            },
            energy: books,
            samples: n + 1,
            event_count: stats.events,
            events,
            rk4_steps: stats.rk4_steps,
            final_time_s: self.last_t_s,
            final_speed_m_s: self.last_speed_m_s,
            final_gear: self.last_gear,
            max_motor_speed_rad_s: self.max_motor_speed_rad_s,
            overspeed_samples: self.overspeed_samples,
            max_motor_power_w: self.max_motor_power_w,
            tie_up_samples: self.tie_up_samples,
            invariants: self.invariants.invariants(),
            drive_checks: self.drive.checks(),
            fault_response: self.fault.as_ref().map(FaultTracker::response),
            reasons: self.reasons.clone(),
            shift: None,
            cycle: None,
            estimator: None,
        }
    }
}
