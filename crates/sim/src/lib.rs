//! # powershift-sim
//!
//! The simulator of the powershift toolkit: scenario file → validated [`Scenario`] →
//! simulator loop (plant ⇄ controller at a fixed period, [`run`]) → [`recorder`] →
//! [`metrics`] and output files ([`output`]). Data walks that way and never back: a module
//! imports only modules before it in this list (`scripts/import-cycles` checks that no
//! module imports back).
//!
//! * [`integrator`]: fixed-step RK4 with event location for the hybrid plant;
//! * [`error`]: the errors of loading ([`ScenarioError`]) and of running ([`SimError`]);
//! * [`rng`]: SplitMix64, the random numbers of noise faults and Monte Carlo draws;
//! * [`sensors`]: the speed pickups, toothed wheels read by a timer;
//! * [`signal`]: time signals, a constant or a table;
//! * [`faults`]: what a fault is and how it acts between plant and controller;
//! * [`scenario`]: TOML scenarios, `--set` overrides, validation;
//! * [`controller`]: the controller a scenario names, built;
//! * [`preroll`]: the steady motion the controller settles on before `t = 0`;
//! * [`inputs`]: what varies along a run: the demand or the driver, the grade;
//! * [`events`]: the log of lock-ups, break-aways and stops, with lock-up torque steps;
//! * [`recorder`]: the trace rows, the table of the trace's columns, and the CSV form;
//! * [`mdf`]: the trace as ASAM MDF 4;
//! * [`session`]: one run, one controller period at a time (for the FMU);
//! * [`energy`]: the energy books;
//! * [`invariants`]: the invariants every run is checked against;
//! * [`shift`]: shift-quality figures (duration, tracking, lock-up step, heat, jerk);
//! * [`cycle`]: the figures of a work cycle (shifts, traction interruption, tracking);
//! * [`summary`]: the whole-run figures of `summary.json`;
//! * [`metrics`]: the whole-run figures gathered sample by sample;
//! * [`run`]: the fixed-period loop;
//! * [`output`]: writing `trace.csv`, `summary.json` (and `trace.mf4`) all or nothing;
//! * [`baseline`]: tuning the open-loop baseline;
//! * [`front`]: Pareto fronts, kept as a sweep streams past;
//! * [`sweep`]: parameter sweeps in parallel;
//! * [`robust`]: Monte Carlo robustness studies;
//! * [`shard`]: sweeps and studies cut into shards, and merged.

pub mod baseline;
pub mod controller;
pub mod cycle;
pub mod energy;
pub mod envelope;
pub mod error;
pub mod estimation;
pub mod events;
pub mod faults;
pub mod front;
pub mod inputs;
pub mod integrator;
pub mod invariants;
pub mod mdf;
pub mod metrics;
pub mod output;
pub mod preroll;
pub mod recorder;
pub mod ride;
pub mod rng;
pub mod robust;
pub mod run;
pub mod scenario;
pub mod sensors;
pub mod session;
pub mod shard;
pub mod shift;
pub mod signal;
pub mod summary;
pub mod sweep;

pub use error::{ScenarioError, SimError};
pub use run::{simulate, simulate_with};
pub use scenario::Scenario;
pub use summary::RunSummary;
