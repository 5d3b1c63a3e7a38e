//! Scenario files (TOML): what to simulate, checked once into a [`Scenario`].
//!
//! Loading goes text → TOML table (syntax errors carry line and column) → `--set` overrides
//! applied to the table → typed sections (unknown keys rejected with their path) → physical
//! validation, section by section (every value checked against its allowed range, naming
//! field, value and range). The machine's ranges are the machine parameters' own, and the
//! controllers' settings are checked by the controllers' configurations; a value out of range
//! is named with its scenario path. The keys are documented in `docs/scenarios.md`.
//!
//! The files of this module:
//! * `text.rs`: text → table, the `--set` overrides, the sections' errors with their paths;
//! * `file.rs`: the sections as typed tables, resolved one by one into a [`Scenario`];
//! * `machine.rs`: `[machine]`, a preset and its overrides;
//! * `controller.rs`: `[controller]`, the kind and its settings, and the controller
//!   configurations they give ([`ControllerSpec::paper`] and its siblings);
//! * `cycle.rs`: `[manager]`, `[driver]` and the grade's table;
//! * `sensors.rs`: `[sensors]`, the speed pickups;
//! * `faults.rs`: the `[[faults]]` entries;
//! * `json.rs`: the resolved scenario as JSON ([`Scenario::to_json`]).

mod controller;
mod cycle;
mod faults;
mod file;
mod json;
mod machine;
mod map;
mod sensors;
mod text;

pub use crate::error::ScenarioError;
pub use controller::{ControllerKind, ControllerSpec, controller_model};
pub use cycle::{Axis, DriverSpec, ManagerSpec, Profile};
pub use map::map_json;

use crate::signal::Signal;
use file::File;
use powershift_plant::{Gear, MachineParams, Range, Road};
use std::path::Path;

type Result<T> = std::result::Result<T, ScenarioError>;

/// A validated scenario, every value resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Name (from `name`, or the file stem).
    pub name: String,
    /// Free text.
    pub description: String,
    /// Name of the machine preset the parameters started from.
    pub machine_preset: String,
    /// Machine parameters after the overrides.
    pub machine: MachineParams,
    /// Road at the start.
    pub road: Road,
    /// The grade as a table against time or distance, if it is not constant.
    pub grade_profile: Option<Profile>,
    /// Initial vehicle speed \[m/s\].
    pub start_speed_m_s: f64,
    /// Initially engaged gear.
    pub start_gear: Gear,
    /// Drive-torque demand at the wheels \[N·m\] over time; with a driver, the constant
    /// demand of the steady motion at the start (the driver's initial state).
    pub demand: Signal,
    /// The driver model, if the scenario gives a target speed instead of a demand.
    pub driver: Option<DriverSpec>,
    /// The shift manager (used by controller kind `auto`).
    pub manager: ManagerSpec,
    /// The speed pickups the controller reads the machine through ([`crate::sensors`]).
    pub sensors: crate::sensors::SensorsSpec,
    /// Injected faults ([`crate::faults`]).
    pub faults: Vec<crate::faults::FaultSpec>,
    /// Shift request, if any.
    pub shift: Option<ShiftRequest>,
    /// Controller and its settings.
    pub controller: ControllerSpec,
    /// Length of the run \[s\].
    pub duration_s: f64,
    /// Longest integration step \[s\].
    pub max_step_s: f64,
}

/// A request to change gear at a given time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShiftRequest {
    /// When \[s\].
    pub at_s: f64,
    /// To which gear.
    pub to_gear: Gear,
}

/// Allowed controller period \[s\]: the controllers' own (every kind needs one).
pub const PERIOD_RANGE: Range = powershift_control::paper::PERIOD_RANGE;
/// Allowed run length \[s\].
pub const DURATION_RANGE: Range = Range::open_closed(0.0, 86_400.0);
/// Allowed initial speed \[m/s\].
pub const SPEED_RANGE: Range = Range::closed(-20.0, 60.0);
/// Allowed drive-torque demand \[N·m\].
pub const DEMAND_RANGE: Range = Range::closed(-1e7, 1e7);

/// Default preset when `[machine] preset` is absent.
pub const DEFAULT_PRESET: &str = "wheel-loader-10t";
/// Default longest integration step \[s\] (capped at the controller period).
pub const DEFAULT_MAX_STEP_S: f64 = 1e-3;

impl Scenario {
    /// Loads a scenario file and applies `--set key=value` overrides.
    pub fn load(path: &Path, sets: &[String]) -> Result<Scenario> {
        Self::load_noted(path, sets).map(|(sc, _)| sc)
    }

    /// Loads a scenario file and applies `--set key=value` overrides, with notes of what the
    /// overrides did beside setting their key (a switch of the controller's kind drops the
    /// file's settings of the other kinds).
    pub fn load_noted(path: &Path, sets: &[String]) -> Result<(Scenario, Vec<String>)> {
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io {
            path: path.display().to_string(),
            source,
        })?;
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        Self::from_toml_str_noted(&text, &stem, sets)
    }

    /// Parses scenario text; `default_name` names it when the file has no `name`.
    pub fn from_toml_str(text: &str, default_name: &str, sets: &[String]) -> Result<Scenario> {
        Self::from_toml_str_noted(text, default_name, sets).map(|(sc, _)| sc)
    }

    /// Parses scenario text as [`Scenario::from_toml_str`] does, with the notes of
    /// [`Scenario::load_noted`].
    pub fn from_toml_str_noted(
        text: &str,
        default_name: &str,
        sets: &[String],
    ) -> Result<(Scenario, Vec<String>)> {
        let (table, notes) = Self::table(text, sets)?;
        let file: File = serde_path_to_error::deserialize(toml::Value::Table(table))
            .map_err(text::classify_serde_error)?;
        Ok((file.resolve(default_name)?, notes))
    }

    /// The table of `text` with `sets` applied, a switch of the controller's kind included.
    fn table(text: &str, sets: &[String]) -> Result<(toml::Table, Vec<String>)> {
        let (mut table, keys) = text::table(text, sets)?;
        let file = text::table(text, &[])?.0;
        let notes = controller::switch_kind(&mut table, &file, &keys)
            .into_iter()
            .collect();
        Ok((table, notes))
    }

    /// Scenario text with `sets` applied and `name` filled in from `default_name` when it
    /// has none: one file that loads on its own to the same scenario (after checking that it
    /// does).
    pub fn resolved_text(text: &str, default_name: &str, sets: &[String]) -> Result<String> {
        Self::from_toml_str(text, default_name, sets)?;
        let mut table = Self::table(text, sets)?.0;
        table
            .entry("name")
            .or_insert_with(|| toml::Value::String(default_name.to_string()));
        toml::to_string(&table).map_err(ScenarioError::Serialize)
    }
}
