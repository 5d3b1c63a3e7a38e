//! # powershift-control
//!
//! Power-shift controllers for an HST + DCT drivetrain. A controller is a plain state machine
//! stepped once per sample: [`Controller::step`] takes what a machine measures
//! ([`Measurement`]: time, motor speed, output speed) and what the driver or the shift
//! management wants ([`Demand`]), and returns actuator commands ([`Command`]) and
//! [`Telemetry`]. Time passes in explicitly; there is no clock, no I/O and no heap, so the same
//! code runs in simulation, in replay and on a transmission control unit.
//!
//! Configurations are validated once into a runtime form (for example
//! [`paper::PaperConfig::build`]).
//!
//! Controllers here:
//! * [`paper::PaperController`]: the paper's power-shift controller (phase selector and torque
//!   generator, upshift torque and inertia phases, downshift phases P0–P4);
//! * [`openloop::OpenLoop`]: a conventional open-loop overlapping shift, the baseline;
//! * [`hold::HoldGear`]: holds the engaged gear and tracks the drive-torque demand;
//! * [`auto::AutoShift`]: the paper's controller under a shift manager ([`manager`]) that
//!   chooses the gear and the kind of shift, power or interrupted ([`interrupted`]).
//!
//! [`driver::SpeedDriver`] is a driver model: a PI on vehicle speed that produces the
//! drive-torque demand.
#![cfg_attr(not(test), no_std)]

pub mod actuators;
pub mod adaptation;
pub mod auto;
pub mod brake;
pub mod calibration;
pub mod damping;
pub mod detect;
pub mod driver;
pub mod estimate;
pub mod estimator;
pub mod feasibility;
pub mod guard;
pub mod hold;
pub mod interrupted;
pub mod landing;
pub mod laws;
pub mod limits;
pub mod manager;
pub mod monitor;
pub mod openloop;
pub mod paper;
pub mod telemetry;

pub use telemetry::{
    Decision, Estimated, KindReason, Phase, Reason, ShiftInfo, ShiftKind, Telemetry,
};

pub use powershift_plant::{ActuatorCommand as Command, Gear};
use powershift_plant::{ParamError, Range, RangeError};

/// A controller setting outside its range.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum ConfigError {
    /// A machine parameter of the controller's model.
    Model(ParamError),
    /// A setting of the controller (its field named as in the config struct).
    OutOfRange(RangeError),
    /// A calibration map of the controller ([`calibration`]).
    Map(calibration::MapError),
}

impl core::fmt::Display for ConfigError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ConfigError::Model(e) => write!(f, "model: {e}"),
            ConfigError::OutOfRange(e) => e.fmt(f),
            ConfigError::Map(e) => e.fmt(f),
        }
    }
}

impl core::error::Error for ConfigError {
    fn source(&self) -> Option<&(dyn core::error::Error + 'static)> {
        match self {
            ConfigError::Model(e) => Some(e),
            ConfigError::OutOfRange(e) => Some(e),
            ConfigError::Map(e) => Some(e),
        }
    }
}

impl From<RangeError> for ConfigError {
    fn from(e: RangeError) -> Self {
        ConfigError::OutOfRange(e)
    }
}

impl From<calibration::MapError> for ConfigError {
    fn from(e: calibration::MapError) -> Self {
        ConfigError::Map(e)
    }
}

impl From<ParamError> for ConfigError {
    fn from(e: ParamError) -> Self {
        ConfigError::Model(e)
    }
}

/// Checks `model` and each `(field, value, range)` of a configuration.
pub fn check_config(
    model: &powershift_plant::MachineParams,
    settings: &[(&'static str, f64, Range)],
) -> Result<(), ConfigError> {
    model.validate()?;
    for &(field, value, range) in settings {
        RangeError::check(field, value, range)?;
    }
    Ok(())
}

/// What the machine measures at one sample.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Measurement {
    /// Sample time \[s\].
    pub t_s: f64,
    /// Motor speed `w_m` \[rad/s\] (motor speed sensor).
    pub omega_m_rad_s: f64,
    /// Output speed referred to the wheels, `w_v` \[rad/s\] (the transmission output speed
    /// sensor divided by the final drive ratio).
    pub omega_v_rad_s: f64,
}

impl Measurement {
    /// Whether time and both speeds are finite numbers.
    pub fn is_finite(&self) -> bool {
        self.t_s.is_finite() && self.omega_m_rad_s.is_finite() && self.omega_v_rad_s.is_finite()
    }
}

/// What is asked of the drivetrain at one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Demand {
    /// Drive-torque demand at the wheels `T_d*` \[N·m\].
    pub drive_torque_nm: f64,
    /// The gear wanted; `None` keeps the present one.
    pub target_gear: Option<Gear>,
}

impl Demand {
    /// Whether the demand is a finite number.
    pub fn is_finite(&self) -> bool {
        self.drive_torque_nm.is_finite()
    }
}

/// A controller stepped at a fixed period.
pub trait Controller {
    /// One sample: measurements and demand in, commands and telemetry out.
    fn step(&mut self, m: &Measurement, d: &Demand) -> (Command, Telemetry);
}

/// A borrowed controller steps the one it borrows, so that a simulator generic over its
/// controller also takes `&mut dyn Controller`.
impl<T: Controller + ?Sized> Controller for &mut T {
    fn step(&mut self, m: &Measurement, d: &Demand) -> (Command, Telemetry) {
        (**self).step(m, d)
    }
}
