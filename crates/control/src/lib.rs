//! # powershift-control
//!
//! Power-shift controllers for an HST + DCT drivetrain. A controller is a plain state machine
//! stepped once per sample: [`Controller::step`] takes what a machine measures
//! ([`Measurement`]: time, motor speed, output speed) and what the driver or the shift
//! management wants ([`Demand`]), and returns actuator commands ([`Command`]) and
//! [`Telemetry`]. Time passes in explicitly; there is no clock, no I/O and no heap, so the same
//! code runs in simulation, in replay and on a transmission control unit.
//!
//! Configurations are validated once into a runtime form (see [`hold::HoldConfig::build`]).
//!
//! Controllers here:
//! * [`hold::HoldGear`]: holds the engaged gear and tracks the drive-torque demand.
#![cfg_attr(not(test), no_std)]

pub mod estimate;
pub mod hold;

pub use powershift_plant::{ActuatorCommand as Command, Gear};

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

/// What is asked of the drivetrain at one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Demand {
    /// Drive-torque demand at the wheels `T_d*` \[N·m\].
    pub drive_torque_nm: f64,
    /// The gear wanted; `None` keeps the present one.
    pub target_gear: Option<Gear>,
}

/// Phase of a controller, as the phase selector names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Phase {
    /// Driving in gear, one clutch clamped.
    Drive,
    /// Inputs implausible: the controller holds a safe output.
    Safe,
}

impl Phase {
    /// Short name used in traces and reports.
    pub const fn name(self) -> &'static str {
        match self {
            Phase::Drive => "drive",
            Phase::Safe => "safe",
        }
    }
}

/// Why the controller did what it did, when that is worth saying.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Reason {
    /// Nothing to report.
    None,
    /// A shift was requested but this controller does not shift.
    ShiftNotSupported,
    /// A measurement was not finite; the last command is held.
    MeasurementNotFinite,
    /// The demand was not finite; the last command is held.
    DemandNotFinite,
}

impl Reason {
    /// Short name used in traces and reports.
    pub const fn name(self) -> &'static str {
        match self {
            Reason::None => "",
            Reason::ShiftNotSupported => "shift-not-supported",
            Reason::MeasurementNotFinite => "measurement-not-finite",
            Reason::DemandNotFinite => "demand-not-finite",
        }
    }
}

/// What the controller reports besides its commands.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Telemetry {
    /// Present phase.
    pub phase: Phase,
    /// Gear the controller considers engaged.
    pub gear: Gear,
    /// Why, if anything is worth saying.
    pub reason: Reason,
    /// The controller's own estimate of the wheel acceleration \[rad/s²\].
    pub accel_v_est_rad_s2: f64,
}

/// A controller stepped at a fixed period.
pub trait Controller {
    /// One sample: measurements and demand in, commands and telemetry out.
    fn step(&mut self, m: &Measurement, d: &Demand) -> (Command, Telemetry);
}
