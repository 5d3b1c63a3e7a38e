//! # powershift-plant
//!
//! The drivetrain of a hydrostatic-mechanical mobile machine with a dual-clutch transmission
//! (HST + DCT), after Xiang et al., "A novel algorithm for hydrostatic-mechanical mobile
//! machines with a dual-clutch transmission" (section "System modelling"):
//! one hydraulic motor, two wet clutches with stick/slip, two gears, a final drive and the
//! vehicle, with first-order actuators.
//!
//! * [`params`]: machine parameters with units, sources and ranges; [`presets`]: the presets;
//! * [`road`]: rolling, grade and aerodynamic resistance;
//! * [`actuator`]: the first-order lags with their exact zero-order-hold update;
//! * [`modes`] and [`dynamics`]: the discrete stick/slip state and the 2-DOF/1-DOF equations;
//! * [`shaft`] and [`compliant`]: the driveline's torsional compliance between the final drive
//!   and the vehicle (its derivation, its first torsional mode) and the equations of the
//!   compliant driveline (`shaft_stiffness_nm_per_rad > 0`; 0 is the paper's rigid one);
//! * [`model`]: the hybrid system with an FMI-shaped face (derivatives, event indicators,
//!   event update, with the mode selection at an event in its own file), which an integrator
//!   with event location drives.
//!
//! The crate is `no_std` (it uses `libm`) and allocates nothing.
//!
//! ```
//! use powershift_plant::{ActuatorCommand, Gear, MachineParams, Plant, Road};
//! use powershift_plant::model::HybridSystem;
//!
//! let road = Road { grade_percent: 10.0, rolling_resistance: 0.02 };
//! let mut plant = Plant::new(MachineParams::wheel_loader_10t(), &road).unwrap();
//! let mut x = plant.initial_state(2.0, Gear::First);
//! let cmd = ActuatorCommand { motor_torque_nm: 200.0, capacity_nm: [1500.0, 0.0], brake_nm: 0.0 };
//! plant.start(0.0, &mut x, &cmd).unwrap();
//! // Gear 1 engaged: clutch 1 sticks, and the wheels feel eta * R_1 times its torque.
//! assert!(plant.modes().clutch[0].is_stuck());
//! let s = plant.solution(0.0, &x);
//! let r1 = 3.74 * 15.429;
//! assert!((s.drive_torque_nm - 0.9 * r1 * s.clutch_torque_nm[0]).abs() < 1e-9);
//! let mut dx = [0.0; powershift_plant::model::N_STATES];
//! plant.derivatives(0.0, &x, &mut dx);
//! assert!((dx[0] - r1 * dx[1]).abs() < 1e-12); // kinematic constraint w_m = R_1 w_v
//! ```
#![cfg_attr(not(test), no_std)]

pub mod actuator;
pub mod compliant;
pub mod dynamics;
pub mod model;
pub mod modes;
pub mod params;
pub mod presets;
pub mod range;
pub mod road;
pub mod shaft;

pub use dynamics::{Driveline, Inputs, Solution};
pub use model::{ActuatorCommand, HybridSystem, Plant, PlantError, State};
pub use modes::{ClutchMode, Dir, Modes, VehicleMode};
pub use params::{FIELDS, Gear, MachineParams, ParamError};
pub use presets::{PRESETS, Preset, preset};
pub use range::{Range, RangeError, ShownValue};
pub use road::{Resistance, Road};
pub use shaft::{ShaftGeometry, TorsionalMode};
