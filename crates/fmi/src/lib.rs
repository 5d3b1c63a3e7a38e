//! The safe core of powershift's FMI 2.0 co-simulation FMUs.
//!
//! Two FMUs share one library and are told apart by their GUID ([`vars::Variant`]):
//! - **closed loop** (`powershift_closed_loop`): the drivetrain of [`powershift_plant`] and the
//!   paper's controller, stepped by [`powershift_sim::session::Session`], the loop of
//!   `powershift run`; inputs drive-torque demand, target gear and grade, outputs every
//!   `trace.csv` signal;
//! - **controller only** (`powershift_controller`): the controller of [`powershift_control`];
//!   inputs the measured speeds, the demand and the target gear, outputs the commands and the
//!   phase code.
//!
//! [`vars`] is the variable table both `modelDescription.xml` ([`xml`]) and the instance
//! ([`instance`]) are made from; [`engine`] steps at the controller period whatever the
//! communication step. The C ABI is in the `powershift-fmu` crate, the only place with
//! `unsafe`.

pub mod engine;
pub mod instance;
pub mod map_vars;
pub mod vars;
pub mod xml;

pub use instance::{Instance, Mode, Refused};
pub use vars::Variant;
