//! Whole-run figures: the energy books, friction heat, lock transitions, motor limits.
//!
//! Energy balance (notes section 2): the motor's work goes into the kinetic energy of motor
//! and vehicle, clutch heat, final-drive loss, resistance work and service brake heat. All terms are integrated
//! by the same RK4 as the speeds, so
//!
//! `energy_balance_rel_error = |W_motor - ΔE_kin - Q_c1 - Q_c2 - W_final - W_res - Q_b| / E_through`
//!
//! with the throughput `E_through = ∫ (|T_m w_m| + |T_v w_v| + b |w_v|) dt`, measures how well the
//! plant conserves energy across modes, events and projections.

use crate::events::ModeEvent;
use crate::integrator::Stats;
use crate::recorder::TraceRow;
use powershift_control::Reason;
use powershift_control::limits::GOVERNOR_BAND;
use powershift_plant::model::{
    IDX_E_BRAKE, IDX_E_FINAL_DRIVE, IDX_E_FRICTION1, IDX_E_FRICTION2, IDX_E_MOTOR,
    IDX_E_RESISTANCE, IDX_E_THROUGHPUT,
};
use powershift_plant::{Plant, State};
use serde::Serialize;

/// Running figures gathered sample by sample.
#[derive(Debug, Clone)]
pub struct Metrics {
    kinetic0_j: f64,
    max_motor_speed_rad_s: f64,
    overspeed_samples: usize,
    motor_speed_limit: f64,
    max_motor_power_w: f64,
    tie_up_samples: usize,
    inv: Invariants,
    torque_max_nm: f64,
    last_locked: [bool; 2],
    last_lockup_t_s: f64,
    /// Last sample at which the controller reported its speed governor at work.
    last_governed_t_s: f64,
    /// Motor speed per vehicle speed in each gear \[rad/s per m/s\], for the governor's lead.
    gear_rate: [f64; 2],
    /// The motor's time constant \[s\].
    theta_m_s: f64,
    /// Last sample at which the wheels changed direction.
    last_turn_t_s: f64,
    /// How long after that a reversal is not counted \[s\].
    turn_transient_s: f64,
    lockup_transient_s: f64,
    last_t_s: f64,
    last_gear: u8,
    last_speed_m_s: f64,
    reasons: Vec<ReasonEntry>,
}

/// The energy books of a run \[J\].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EnergyBooks {
    /// Motor work `∫ T_m w_m dt`.
    pub motor_work_j: f64,
    /// Change of the kinetic energy of motor and vehicle.
    pub kinetic_energy_change_j: f64,
    /// Heat of clutch 1.
    pub clutch1_friction_j: f64,
    /// Heat of clutch 2.
    pub clutch2_friction_j: f64,
    /// Final drive loss.
    pub final_drive_loss_j: f64,
    /// Work against the driving resistance.
    pub resistance_work_j: f64,
    /// Heat of the service brake.
    pub brake_heat_j: f64,
    /// Throughput, the scale of the balance.
    pub throughput_j: f64,
    /// What the books fail to account for.
    pub residual_j: f64,
}

/// Lock transitions (stick↔slip changes) per clutch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct LockTransitions {
    /// Clutch 1.
    pub clutch1: u32,
    /// Clutch 2.
    pub clutch2: u32,
}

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
    /// What the controller said, reason by reason: refusals, bounds, implausible inputs.
    pub reasons: Vec<ReasonEntry>,
    /// Shift-quality figures, if the scenario requests a shift ([`crate::shift`]).
    pub shift: Option<crate::shift::ShiftMetrics>,
    /// Work-cycle figures, for runs with a driver or automatic shifting ([`crate::cycle`]).
    pub cycle: Option<crate::cycle::CycleMetrics>,
}

/// Speed above which both clutches stuck count as a tie-up \[m/s\].
pub const TIE_UP_SPEED_M_S: f64 = 0.01;

/// The invariants every run is checked against (`summary.json`, `"invariants"`), whatever the
/// scenario, its faults included:
///
/// * no tie-up: never both clutches stuck, and never both *commanded* closed (each command
///   above the motor's torque limit, enough to carry the whole motor torque), while the machine
///   moves faster than [`TIE_UP_SPEED_M_S`];
/// * no motor overspeed;
/// * no NaN or infinity in any number of the trace;
/// * the drive torque within what the clutches can transmit at their clamp capacity through
///   the final drive, `c_max (R_1 + R_2) / eta`;
/// * the drive torque never reversed against the demand: for `|T_d*| >= 1 kN·m`, never more
///   than 10 % of it the other way, but for `max(50 ms, 2 theta_m)` after a lock-up, whose step
///   (eq. TorqueDrop) the calibration sets and the motor's lag takes that long to recover from,
///   nor while the governor acts (the controller reports it, or the motor runs in its band,
///   above 95 % of its limit) and as long after: at the
///   motor's speed limit the governor brakes against any demand (downhill under throttle),
///   because the speed limit comes first; nor after the wheels leave standstill or change
///   direction, where the road's rolling resistance steps at once, for that time plus three
///   of the controller's acceleration-estimate time constants (it can only see the step
///   through that estimate);
/// * never one clutch braking what the other drives while moving (clutch torques of opposite
///   signs, both above 5 % of the motor's torque limit).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Invariants {
    /// Samples with both clutches stuck while moving.
    pub tie_up_moving_samples: usize,
    /// Samples with both clutches commanded closed while moving.
    pub both_commanded_closed_moving_samples: usize,
    /// Samples with the motor above its speed limit.
    pub overspeed_samples: usize,
    /// Samples with a non-finite number.
    pub non_finite_samples: usize,
    /// The drive-torque bound \[N·m\].
    pub drive_torque_bound_nm: f64,
    /// Samples with `|T_d|` above the bound.
    pub drive_torque_out_of_bound_samples: usize,
    /// Samples with the drive torque reversed against a demand of at least
    /// [`REVERSAL_DEMAND_MIN_NM`]: `T_d sign(T_d*) < -REVERSAL_FRACTION |T_d*|`.
    pub drive_torque_reversal_samples: usize,
    /// Samples, while moving, with the two clutches' torques of opposite signs and both above
    /// [`OPPOSED_FRACTION`] of the motor's torque limit: one clutch braking what the other
    /// drives, a tie-up through a slipping clutch.
    pub opposed_clutches_moving_samples: usize,
}

/// Smallest demand whose sign the drive torque must keep \[N·m\].
pub const REVERSAL_DEMAND_MIN_NM: f64 = 1000.0;
/// Largest drive torque against the demand's sign, as a fraction of the demand \[-\]: the
/// shipped runs stay below 3 % (lock-up steps, the driver's demand crossing zero).
pub const REVERSAL_FRACTION: f64 = 0.1;
/// After a lock-up, the least time the drive torque's step (eq. TorqueDrop) is not counted as
/// a reversal \[s\]; it is twice the motor's time constant when that is longer (the motor
/// torque, which the inertia phase drove toward braking, recovers with that lag).
pub const LOCKUP_TRANSIENT_S: f64 = 0.05;
/// Opposing clutch torques count from this fraction of the motor's torque limit \[-\].
pub const OPPOSED_FRACTION: f64 = 0.05;

impl Invariants {
    /// Whether the strict invariants held: no tie-up (stuck or commanded), no overspeed, no
    /// non-finite number, the drive torque within the clutches' bound. The drive-torque
    /// invariants (no reversal, no opposed clutches) have known gaps (docs/faults.md).
    pub fn strict_hold(&self) -> bool {
        self.tie_up_moving_samples == 0
            && self.both_commanded_closed_moving_samples == 0
            && self.overspeed_samples == 0
            && self.non_finite_samples == 0
            && self.drive_torque_out_of_bound_samples == 0
    }

    /// Whether every invariant held.
    pub fn hold(&self) -> bool {
        self.drive_torque_reversal_samples == 0
            && self.opposed_clutches_moving_samples == 0
            && self.tie_up_moving_samples == 0
            && self.both_commanded_closed_moving_samples == 0
            && self.overspeed_samples == 0
            && self.non_finite_samples == 0
            && self.drive_torque_out_of_bound_samples == 0
    }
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

impl Metrics {
    /// Starts the books for `plant` in its initial state `x0`.
    pub fn new(plant: &Plant, x0: &State) -> Self {
        Self {
            kinetic0_j: plant.kinetic_energy_j(x0),
            max_motor_speed_rad_s: 0.0,
            overspeed_samples: 0,
            motor_speed_limit: plant.params().motor_speed_max_rad_s,
            max_motor_power_w: 0.0,
            tie_up_samples: 0,
            inv: Invariants {
                tie_up_moving_samples: 0,
                both_commanded_closed_moving_samples: 0,
                overspeed_samples: 0,
                non_finite_samples: 0,
                drive_torque_bound_nm: plant.params().clutch_capacity_max_nm
                    * (plant.driveline().ratio[0] + plant.driveline().ratio[1])
                    / plant.params().eta,
                drive_torque_out_of_bound_samples: 0,
                drive_torque_reversal_samples: 0,
                opposed_clutches_moving_samples: 0,
            },
            torque_max_nm: plant.params().motor_torque_max_nm,
            gear_rate: [
                plant.driveline().ratio[0] / plant.params().wheel_radius_m,
                plant.driveline().ratio[1] / plant.params().wheel_radius_m,
            ],
            theta_m_s: plant.params().theta_m_s,
            last_locked: [true; 2],
            last_lockup_t_s: f64::NEG_INFINITY,
            last_governed_t_s: f64::NEG_INFINITY,
            // The run's start is such a step too: its initial state need not be steady.
            last_turn_t_s: 0.0,
            lockup_transient_s: LOCKUP_TRANSIENT_S.max(2.0 * plant.params().theta_m_s),
            // The step comes from the road, unannounced: the controller sees it only through
            // its acceleration estimate (three of its time constants), then the motor's lag.
            turn_transient_s: LOCKUP_TRANSIENT_S.max(2.0 * plant.params().theta_m_s)
                + 3.0 * powershift_control::paper::constants::ACCEL_FILTER_TAU_S,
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
        let moving = row.vehicle_speed_m_s.abs() > TIE_UP_SPEED_M_S;
        let inv = &mut self.inv;
        if moving && row.locked[0] && row.locked[1] {
            inv.tie_up_moving_samples += 1;
        }
        // A clutch is closed when its command could carry the motor's whole torque.
        if moving && row.capacity_cmd_nm.iter().all(|c| *c >= self.torque_max_nm) {
            inv.both_commanded_closed_moving_samples += 1;
        }
        if w > self.motor_speed_limit {
            inv.overspeed_samples += 1;
        }
        if !row.numbers().iter().all(|v| v.is_finite()) {
            inv.non_finite_samples += 1;
        }
        if row.drive_torque_nm.abs() > inv.drive_torque_bound_nm {
            inv.drive_torque_out_of_bound_samples += 1;
        }
        // A lock-up steps the drive torque by eq. TorqueDrop, which the calibration (Γ2,2)
        // sets: the samples just after one are left out.
        if (row.locked[0] && !self.last_locked[0]) || (row.locked[1] && !self.last_locked[1]) {
            self.last_lockup_t_s = row.t_s;
        }
        self.last_locked = row.locked;
        // At the motor's speed limit the governor brakes whatever the demand (downhill under
        // throttle): the speed limit comes first, and the motor's lag after it is left out too.
        // (The governor acts over its band, whatever reason the controller gives: a fault
        // reaction names its fault; it leads by twice the motor's lag when the motor speeds up
        // into it, as the controller does.)
        let braking_from = (1.0 - GOVERNOR_BAND) * self.motor_speed_limit;
        let r = self.gear_rate[usize::from(row.gear == 2)];
        let lead = 2.0
            * self.theta_m_s
            * (r * row.vehicle_accel_m_s2 * row.vehicle_speed_m_s.signum()).max(0.0);
        // The service brake's governor stage is the governor too (it brakes the wheels where the
        // motor's braking is not enough), and so is any brake the controller asks for near the
        // limit.
        let governed = row.reason == Reason::MotorSpeedGoverned.name()
            || row.reason == Reason::BrakeSpeedGovernor.name();
        if governed || w + lead >= braking_from {
            self.last_governed_t_s = row.t_s;
        }
        // Where the wheels change direction the road's rolling resistance (Coulomb friction)
        // flips at once, a step in the clutch's torque as large as `2 f_r m g r` times the
        // motor's share of the inertia, which the motor's lag takes as long to absorb as a
        // lock-up step.
        // (Leaving standstill counts too: the friction steps there as well.)
        if row.vehicle_speed_m_s * self.last_speed_m_s <= 0.0
            && row.vehicle_speed_m_s != self.last_speed_m_s
        {
            self.last_turn_t_s = row.t_s;
        }
        let d = row.drive_torque_demand_nm;
        if d.abs() >= REVERSAL_DEMAND_MIN_NM
            && row.drive_torque_nm * d.signum() < -REVERSAL_FRACTION * d.abs()
            && row.t_s - self.last_lockup_t_s > self.lockup_transient_s
            && row.t_s - self.last_governed_t_s > self.lockup_transient_s
            && row.t_s - self.last_turn_t_s > self.turn_transient_s
        {
            inv.drive_torque_reversal_samples += 1;
        }
        let [c1, c2] = row.clutch_torque_nm;
        if moving && c1 * c2 < 0.0 && c1.abs().min(c2.abs()) > OPPOSED_FRACTION * self.torque_max_nm
        {
            inv.opposed_clutches_moving_samples += 1;
        }
        if !row.reason.is_empty() {
            match self.reasons.iter_mut().find(|r| r.reason == row.reason) {
                Some(r) => r.samples += 1,
                None => self.reasons.push(ReasonEntry {
                    reason: row.reason,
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
        let books = energy_books(plant, x, self.kinetic0_j);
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
            invariants: self.inv,
            reasons: self.reasons.clone(),
            shift: None,
            cycle: None,
        }
    }
}

/// The energy books of `plant` in state `x`, with `kinetic0_j` the initial kinetic energy.
pub fn energy_books(plant: &Plant, x: &State, kinetic0_j: f64) -> EnergyBooks {
    let dk = plant.kinetic_energy_j(x) - kinetic0_j;
    let b = EnergyBooks {
        motor_work_j: x[IDX_E_MOTOR],
        kinetic_energy_change_j: dk,
        clutch1_friction_j: x[IDX_E_FRICTION1],
        clutch2_friction_j: x[IDX_E_FRICTION2],
        final_drive_loss_j: x[IDX_E_FINAL_DRIVE],
        resistance_work_j: x[IDX_E_RESISTANCE],
        brake_heat_j: x[IDX_E_BRAKE],
        throughput_j: x[IDX_E_THROUGHPUT],
        residual_j: 0.0,
    };
    EnergyBooks {
        residual_j: b.motor_work_j
            - b.kinetic_energy_change_j
            - b.clutch1_friction_j
            - b.clutch2_friction_j
            - b.final_drive_loss_j
            - b.resistance_work_j
            - b.brake_heat_j,
        ..b
    }
}
