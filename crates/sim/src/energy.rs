//! The energy books of a run.
//!
//! Energy balance (notes section 2): the motor's work goes into the kinetic energy of motor
//! and vehicle, clutch heat, final-drive loss, resistance work and service brake heat, and in
//! a compliant driveline also into the shaft's spring and its damper's heat. All terms are
//! integrated by the same RK4 as the speeds, so
//!
//! `energy_balance_rel_error = |W_motor - ΔE_kin - Q_c1 - Q_c2 - W_final - W_res - Q_b
//! - ΔE_spring - Q_d| / E_through`
//!
//! where `ΔE_kin` counts the gear side's `½ J_g w_g²` and `ΔE_spring` the change of
//! `½ k_s φ²` (both zero in the rigid driveline, whose books have no shaft entry)
//!
//! with the throughput `E_through = ∫ (|T_m w_m| + |T_v w_v| + b |w_v|) dt`, measures how well the
//! plant conserves energy across modes, events and projections.

use powershift_plant::model::{
    IDX_E_BRAKE, IDX_E_DAMPER, IDX_E_FINAL_DRIVE, IDX_E_FRICTION1, IDX_E_FRICTION2, IDX_E_MOTOR,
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
    /// The compliant shaft's books (absent for the rigid driveline).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shaft: Option<ShaftBooks>,
}

/// The energy of a compliant shaft \[J\].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ShaftBooks {
    /// Change of the spring's potential energy `½ k_s φ²`.
    pub spring_energy_change_j: f64,
    /// Heat of the shaft's damper `∫ d_s (w_g - w_v)² dt`.
    pub damper_heat_j: f64,
}

/// The energy stored in `plant` at state `x`: kinetic, and the spring's \[J\].
pub fn stored_energy_j(plant: &Plant, x: &State) -> [f64; 2] {
    [plant.kinetic_energy_j(x), plant.spring_energy_j(x)]
}

/// The energy books of `plant` in state `x`, with `stored0_j` the initial kinetic and spring
/// energies ([`stored_energy_j`]).
pub fn energy_books(plant: &Plant, x: &State, stored0_j: [f64; 2]) -> EnergyBooks {
    let dk = plant.kinetic_energy_j(x) - stored0_j[0];
    let shaft = plant.is_compliant().then(|| ShaftBooks {
        spring_energy_change_j: plant.spring_energy_j(x) - stored0_j[1],
        damper_heat_j: x[IDX_E_DAMPER],
    });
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
        shaft,
    };
    let shaft_j = shaft.map_or(0.0, |s| s.spring_energy_change_j + s.damper_heat_j);
    EnergyBooks {
        residual_j: b.motor_work_j
            - b.kinetic_energy_change_j
            - b.clutch1_friction_j
            - b.clutch2_friction_j
            - b.final_drive_loss_j
            - b.resistance_work_j
            - b.brake_heat_j
            - shaft_j,
        ..b
    }
}
