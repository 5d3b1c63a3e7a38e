//! # powershift-sim
//!
//! The simulator of the powershift toolkit: scenario file → validated [`Scenario`] →
//! simulator loop (plant ⇄ controller at a fixed period, [`run`]) → [`recorder`] →
//! [`metrics`] and output files ([`output`]).
//!
//! * [`integrator`]: fixed-step RK4 with event location for the hybrid plant;
//! * [`scenario`] and [`signal`]: TOML scenarios, `--set` overrides, validation;
//! * [`run`]: the fixed-period loop;
//! * [`recorder`]: the trace rows and their CSV form;
//! * [`events`]: the log of lock-ups, break-aways and stops, with lock-up torque steps;
//! * [`metrics`]: energy books and whole-run figures;
//! * [`shift`]: shift-quality figures (duration, tracking, lock-up step, heat, jerk);
//! * [`sweep`]: parameter sweeps in parallel, and their Pareto fronts;
//! * [`output`]: writing `trace.csv` and `summary.json` all or nothing.

pub mod baseline;
pub mod cycle;
pub mod events;
pub mod faults;
pub mod front;
pub mod integrator;
pub mod metrics;
pub mod output;
pub mod recorder;
pub mod robust;
pub mod run;
pub mod scenario;
pub mod session;
pub mod shard;
pub mod shift;
pub mod signal;
pub mod sweep;

pub use metrics::RunSummary;
pub use run::{SimError, simulate, simulate_with};
pub use scenario::{Scenario, ScenarioError};
