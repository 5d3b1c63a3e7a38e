//! The invariants every run is checked against, whatever the scenario and its faults: no
//! tie-up, no overspeed, no NaN, the drive torque within its bound, never reversed against
//! the demand, never one clutch braking the other ([`Invariants`]); and their count, sample by
//! sample ([`InvariantTracker`]). Beside them, what every run is measured by: the drive torque
//! above the demand, the vehicle's peak acceleration and jerk, losses of tracking no reason
//! explains ([`drive`]), and for a run with injected faults, how it answered them ([`fault`]).

pub mod drive;
pub mod fault;

use crate::recorder::TraceRow;
use powershift_control::Reason;
use powershift_control::limits::GOVERNOR_BAND;
use powershift_plant::Plant;
use serde::Serialize;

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

/// Counts the samples that break the [`Invariants`], with the transients the drive-torque
/// reversal leaves out.
#[derive(Debug, Clone)]
pub struct InvariantTracker {
    inv: Invariants,
    motor_speed_limit: f64,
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
    last_speed_m_s: f64,
}

impl InvariantTracker {
    /// Starts counting for `plant`.
    pub fn new(plant: &Plant) -> Self {
        Self {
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
            motor_speed_limit: plant.params().motor_speed_max_rad_s,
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
            turn_transient_s: drive::response_time_s(plant.params().theta_m_s),
            last_speed_m_s: 0.0,
        }
    }

    /// Takes one sample.
    pub fn observe(&mut self, row: &TraceRow) {
        let w = row.omega_m_rad_s.abs();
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
        // The readings are what the pickups (and an injected sensor fault) give: a NaN there is
        // the fault under test, not the simulation's.
        let simulated = TraceRow {
            measured_rad_s: [0.0; 2],
            measured_slip_rad_s: [0.0; 2],
            ..*row
        };
        if !simulated.numbers().iter().all(|v| v.is_finite()) {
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
        let governed = matches!(
            row.reason,
            Reason::MotorSpeedGoverned | Reason::BrakeSpeedGovernor
        );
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
        self.last_speed_m_s = row.vehicle_speed_m_s;
    }

    /// The counts so far.
    pub fn invariants(&self) -> Invariants {
        self.inv
    }
}
