//! The energy books of a run.
//!
//! Energy balance (notes section 2): the motor's work goes into the kinetic energy of motor
//! and vehicle, clutch heat, final-drive loss, resistance work and service brake heat. All terms are integrated
//! by the same RK4 as the speeds, so
//!
//! `energy_balance_rel_error = |W_motor - ΔE_kin - Q_c1 - Q_c2 - W_final - W_res - Q_b| / E_through`
//!
//! with the throughput `E_through = ∫ (|T_m w_m| + |T_v w_v| + b |w_v|) dt`, measures how well the
//! plant conserves energy across modes, events and projections.

use powershift_plant::model::{
    IDX_E_BRAKE, IDX_E_FINAL_DRIVE, IDX_E_FRICTION1, IDX_E_FRICTION2, IDX_E_MOTOR,
    IDX_E_RESISTANCE, IDX_E_THROUGHPUT,
};
use powershift_plant::{Plant, State};
use serde::Serialize;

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
