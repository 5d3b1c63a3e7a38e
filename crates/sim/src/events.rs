//! The event log: every change of a friction contact's mode, with what a lock-up did to the
//! drive torque.
//!
//! For a clutch lock-up the log keeps the drive torque just before and just after the event
//! (the same state evaluated in the old and the new mode) and the slip rate just before it,
//! from which the paper's eq. TorqueDrop predicts the step:
//! `T_d(+) - T_d(-) = R eta J_m J_v ṡ(-) / (J_v + J_m R² eta)`.

use powershift_plant::{ClutchMode, Modes, Plant, State, VehicleMode};
use serde::Serialize;

/// Capacity above which a clutch counts as carrying torque \[N·m\]. A reversal of a clutch
/// below it moves the drive torque by at most `2 eta R_k` times this: 104 N m in gear 1 of the
/// paper's machine, about 1 % of the shipped shifts' demands. The decaying residual of an
/// emptied clutch (its actuator never reaches exactly zero) stays below it.
pub const LOADED_CAPACITY_NM: f64 = 1.0;

/// Lock transitions (stick↔slip changes) per clutch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct LockTransitions {
    /// Clutch 1.
    pub clutch1: u32,
    /// Clutch 2.
    pub clutch2: u32,
}

/// A change of one contact's mode at an event.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModeEvent {
    /// Event time \[s\].
    pub t_s: f64,
    /// `clutch1`, `clutch2` or `vehicle`.
    pub contact: &'static str,
    /// `lock-up`, `break-away`, `slip-reversal` for a clutch; `stop`, `start`, `reversal`
    /// for the vehicle.
    pub change: &'static str,
    /// For a lock-up: what it did to the drive torque.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lockup: Option<Lockup>,
}

/// The drive-torque step of a lock-up.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Lockup {
    /// Drive torque just before \[N·m\].
    pub drive_torque_before_nm: f64,
    /// Drive torque just after \[N·m\].
    pub drive_torque_after_nm: f64,
    /// `after - before` \[N·m\].
    pub step_nm: f64,
    /// Slip rate of the locking clutch just before \[rad/s²\].
    pub slip_rate_before_rad_s2: f64,
    /// The step eq. TorqueDrop predicts from that slip rate \[N·m\].
    pub step_predicted_nm: f64,
}

/// Collects [`ModeEvent`]s by comparing the modes before and after each event.
#[derive(Debug, Clone, Default)]
pub struct EventLog {
    last: Option<Modes>,
    loaded_nm: f64,
    /// The events so far.
    pub events: Vec<ModeEvent>,
}

/// The paper's eq. TorqueDrop for clutch `k` of `plant` at slip rate `slip_rate`. Behind a
/// compliant shaft the step is taken by the gear side alone (the shaft's torque cannot jump),
/// so `J_v` becomes `J_g`.
pub fn torque_drop_nm(plant: &Plant, k: usize, slip_rate_rad_s2: f64) -> f64 {
    let d = plant.driveline();
    let r = d.ratio[k];
    let j = if plant.is_compliant() { d.j_g } else { d.j_v };
    r * d.eta * d.j_m * j * slip_rate_rad_s2 / (j + d.j_m * r * r * d.eta)
}

impl EventLog {
    /// A log for `plant`, starting from its present modes.
    pub fn new(plant: &Plant) -> Self {
        Self {
            last: Some(plant.modes()),
            loaded_nm: LOADED_CAPACITY_NM,
            events: Vec::new(),
        }
    }

    /// Records what changed at an event at `t_s`; `plant` is already in its new mode, `x` is
    /// the state at the event.
    pub fn observe(&mut self, t_s: f64, plant: &Plant, x: &State) {
        let m = plant.modes();
        let Some(old) = self.last.replace(m) else {
            return;
        };
        let capacity = plant.inputs(t_s, x).capacity_nm;
        for (k, contact) in ["clutch1", "clutch2"].into_iter().enumerate() {
            let change = match (old.clutch[k], m.clutch[k]) {
                (ClutchMode::Slipping(_), ClutchMode::Stuck) => "lock-up",
                (ClutchMode::Stuck, ClutchMode::Slipping(_)) => "break-away",
                // A reversal of an emptied clutch (open, or the decaying residual of one)
                // transmits next to nothing either way and is not recorded.
                (ClutchMode::Slipping(a), ClutchMode::Slipping(b))
                    if a != b && capacity[k] > self.loaded_nm =>
                {
                    "slip-reversal"
                }
                _ => continue,
            };
            let lockup = (change == "lock-up").then(|| {
                let before = plant.solution_in(&old, t_s, x);
                let after = plant.solution(t_s, x);
                let ratio = plant.driveline().ratio[k];
                let slip_rate = before.accel_m - ratio * before.accel_g;
                Lockup {
                    drive_torque_before_nm: before.drive_torque_nm,
                    drive_torque_after_nm: after.drive_torque_nm,
                    step_nm: after.drive_torque_nm - before.drive_torque_nm,
                    slip_rate_before_rad_s2: slip_rate,
                    step_predicted_nm: torque_drop_nm(plant, k, slip_rate),
                }
            });
            self.events.push(ModeEvent {
                t_s,
                contact,
                change,
                lockup,
            });
        }
        let change = match (old.vehicle, m.vehicle) {
            (VehicleMode::Rolling(_), VehicleMode::Held) => "stop",
            (VehicleMode::Held, VehicleMode::Rolling(_)) => "start",
            (VehicleMode::Rolling(a), VehicleMode::Rolling(b)) if a != b => "reversal",
            _ => return,
        };
        self.events.push(ModeEvent {
            t_s,
            contact: "vehicle",
            change,
            lockup: None,
        });
    }
}
