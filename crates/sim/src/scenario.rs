//! Scenario files (TOML): what to simulate, checked once into a [`Scenario`].
//!
//! Loading goes text → TOML table (syntax errors carry line and column) → `--set` overrides
//! applied to the table → typed sections (unknown keys rejected with their path) → physical
//! validation (every value checked against its allowed range, naming field, value and range).
//! The keys are documented in `docs/scenarios.md`.

mod cycle;

pub use cycle::{Axis, DriverSpec, ManagerSpec, Profile};

use crate::signal::Signal;
use powershift_plant::road::{GRADE_RANGE, ROLLING_RANGE};
use powershift_plant::{FIELDS, Gear, MachineParams, Range, Road, preset};
use serde::Deserialize;
use std::path::Path;

/// A scenario that failed to load.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("cannot read scenario {path}: {source}")]
    Io {
        /// The path.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// The text is not valid TOML.
    #[error("{0}")]
    Syntax(String),
    /// A key that the scenario format does not have.
    #[error("unknown key `{path}`{hint}")]
    UnknownKey {
        /// Dotted path of the key.
        path: String,
        /// The keys allowed there, if known.
        hint: String,
    },
    /// A value of the wrong type or form.
    #[error("`{path}`: {message}")]
    Form {
        /// Dotted path of the key.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// A value outside its physical range.
    #[error("`{field}` = {} is outside the allowed range {allowed}", powershift_plant::ShownValue(*.value))]
    OutOfRange {
        /// Dotted path of the key.
        field: String,
        /// The value.
        value: f64,
        /// The allowed range, in interval notation or words.
        allowed: String,
    },
    /// A value that breaks a rule relating it to another value.
    #[error("`{field}` = {} breaks the rule: {rule}", powershift_plant::ShownValue(*.value))]
    Rule {
        /// Dotted path of the key.
        field: String,
        /// The value.
        value: f64,
        /// The rule.
        rule: String,
    },
    /// A required key is missing.
    #[error("missing key `{0}`")]
    Missing(String),
    /// A malformed `--set` argument.
    #[error("--set {arg}: {message}")]
    Set {
        /// The argument as given.
        arg: String,
        /// What is wrong.
        message: String,
    },
    /// A malformed `--grid` argument.
    #[error("--grid {arg}: {message}")]
    Grid {
        /// The argument as given.
        arg: String,
        /// What is wrong.
        message: String,
    },
}

type Result<T> = std::result::Result<T, ScenarioError>;

/// Kinds of controller a scenario can name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ControllerKind {
    /// The paper's power-shift controller ([`powershift_control::paper::PaperController`]).
    Paper,
    /// The conventional open-loop overlapping shift ([`powershift_control::openloop::OpenLoop`]).
    OpenLoop,
    /// Hold the start gear ([`powershift_control::hold::HoldGear`]).
    Hold,
    /// Automatic shifting: the shift manager over the paper's controller and the interrupted
    /// shift ([`powershift_control::auto::AutoShift`]).
    Auto,
}

impl ControllerKind {
    /// The name used in scenario files.
    pub const fn name(self) -> &'static str {
        match self {
            ControllerKind::Paper => "paper",
            ControllerKind::OpenLoop => "open-loop",
            ControllerKind::Hold => "hold",
            ControllerKind::Auto => "auto",
        }
    }
    /// Every kind.
    pub const ALL: [ControllerKind; 4] = [
        ControllerKind::Paper,
        ControllerKind::OpenLoop,
        ControllerKind::Hold,
        ControllerKind::Auto,
    ];

    /// The settings a kind takes besides `kind` and `period_s`.
    pub const fn settings(self) -> &'static [&'static str] {
        match self {
            ControllerKind::Paper => &["gamma_21", "gamma_22"],
            ControllerKind::OpenLoop => &["overlap_s", "overpressure"],
            ControllerKind::Hold => &["inertia_compensation"],
            ControllerKind::Auto => &["gamma_21", "gamma_22"],
        }
    }
}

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

/// The controller of a scenario.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerSpec {
    /// Which controller.
    pub kind: ControllerKind,
    /// Its sample period \[s\].
    pub period_s: f64,
    /// Hold controller: add the motor-inertia term to the motor command.
    pub inertia_compensation: bool,
    /// Paper controller: `Γ2,1` \[rad/s²\].
    pub gamma_21: f64,
    /// Paper controller: `Γ2,2` \[rad/s²\].
    pub gamma_22: f64,
    /// Open-loop baseline: overlap time \[s\].
    pub overlap_s: f64,
    /// Open-loop baseline: overpressure factor \[-\].
    pub overpressure: f64,
}

/// Allowed controller period \[s\].
pub const PERIOD_RANGE: Range = Range::closed(1e-4, 0.1);
/// Allowed run length \[s\].
pub const DURATION_RANGE: Range = Range::open_closed(0.0, 86_400.0);
/// Allowed initial speed \[m/s\].
pub const SPEED_RANGE: Range = Range::closed(-20.0, 60.0);
/// Allowed drive-torque demand \[N·m\].
pub const DEMAND_RANGE: Range = Range::closed(-1e7, 1e7);

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    name: Option<String>,
    description: Option<String>,
    #[serde(default)]
    machine: toml::Table,
    #[serde(default)]
    road: RoadSection,
    #[serde(default)]
    start: StartSection,
    demand: Option<DemandSection>,
    shift: Option<ShiftSection>,
    #[serde(default)]
    controller: ControllerSection,
    manager: Option<cycle::ManagerSection>,
    driver: Option<cycle::DriverSection>,
    #[serde(default)]
    faults: Vec<crate::faults::FaultSection>,
    sim: Option<SimSection>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RoadSection {
    #[serde(default = "zero_grade")]
    grade_percent: Signal,
    grade_against: Option<String>,
    #[serde(default = "default_rolling")]
    rolling_resistance: f64,
}

fn default_rolling() -> f64 {
    Road::default().rolling_resistance
}

fn zero_grade() -> Signal {
    Signal::Constant(0.0)
}

impl Default for RoadSection {
    fn default() -> Self {
        Self {
            grade_percent: zero_grade(),
            grade_against: None,
            rolling_resistance: default_rolling(),
        }
    }
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct StartSection {
    #[serde(default)]
    speed_m_s: f64,
    gear: Option<i64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct DemandSection {
    drive_torque_nm: Signal,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ShiftSection {
    at_s: f64,
    to_gear: i64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ControllerSection {
    #[serde(default = "default_kind")]
    kind: String,
    #[serde(default = "default_period")]
    period_s: f64,
    inertia_compensation: Option<bool>,
    gamma_21: Option<f64>,
    gamma_22: Option<f64>,
    overlap_s: Option<f64>,
    overpressure: Option<f64>,
}

fn default_kind() -> String {
    ControllerKind::Paper.name().to_string()
}
fn default_period() -> f64 {
    1e-3
}

impl Default for ControllerSection {
    fn default() -> Self {
        Self {
            kind: default_kind(),
            period_s: default_period(),
            inertia_compensation: None,
            gamma_21: None,
            gamma_22: None,
            overlap_s: None,
            overpressure: None,
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SimSection {
    duration_s: f64,
    max_step_s: Option<f64>,
}

/// Default preset when `[machine] preset` is absent.
pub const DEFAULT_PRESET: &str = "wheel-loader-10t";
/// Default longest integration step \[s\] (capped at the controller period).
pub const DEFAULT_MAX_STEP_S: f64 = 1e-3;

impl Scenario {
    /// Loads a scenario file and applies `--set key=value` overrides.
    pub fn load(path: &Path, sets: &[String]) -> Result<Scenario> {
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io {
            path: path.display().to_string(),
            source,
        })?;
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        Self::from_toml_str(&text, &stem, sets)
    }

    /// Parses scenario text; `default_name` names it when the file has no `name`.
    pub fn from_toml_str(text: &str, default_name: &str, sets: &[String]) -> Result<Scenario> {
        let mut table: toml::Table = toml::from_str(text)
            .map_err(|e| ScenarioError::Syntax(e.to_string().trim_end().to_string()))?;
        for s in sets {
            apply_set(&mut table, s)?;
        }
        let file: File = serde_path_to_error::deserialize(toml::Value::Table(table))
            .map_err(classify_serde_error)?;
        file.resolve(default_name)
    }

    /// Scenario text with `sets` applied and `name` filled in from `default_name` when it
    /// has none: one file that loads on its own to the same scenario (after checking that it
    /// does).
    pub fn resolved_text(text: &str, default_name: &str, sets: &[String]) -> Result<String> {
        Self::from_toml_str(text, default_name, sets)?;
        let mut table: toml::Table = toml::from_str(text)
            .map_err(|e| ScenarioError::Syntax(e.to_string().trim_end().to_string()))?;
        for s in sets {
            apply_set(&mut table, s)?;
        }
        table
            .entry("name")
            .or_insert_with(|| toml::Value::String(default_name.to_string()));
        toml::to_string(&table).map_err(|e| ScenarioError::Syntax(e.to_string()))
    }
}

impl File {
    fn resolve(self, default_name: &str) -> Result<Scenario> {
        let (machine_preset, machine) = resolve_machine(&self.machine)?;
        let (grade0, grade_profile) =
            cycle::grade_profile(self.road.grade_percent, &self.road.grade_against)?;
        check("road.grade_percent", grade0, GRADE_RANGE)?;
        check(
            "road.rolling_resistance",
            self.road.rolling_resistance,
            ROLLING_RANGE,
        )?;
        let road = Road {
            grade_percent: grade0,
            rolling_resistance: self.road.rolling_resistance,
        };
        check("start.speed_m_s", self.start.speed_m_s, SPEED_RANGE)?;
        let start_gear = gear("start.gear", self.start.gear.unwrap_or(1))?;
        let omega_m =
            machine.total_ratio(start_gear) * self.start.speed_m_s / machine.wheel_radius_m;
        if omega_m.abs() > machine.motor_speed_max_rad_s {
            return Err(ScenarioError::OutOfRange {
                field: "start.speed_m_s".into(),
                value: self.start.speed_m_s,
                allowed: format!(
                    "[{:.3}, {:.3}] in gear {} (the motor would turn at {omega_m:.1} rad/s, above machine.motor_speed_max_rad_s = {})",
                    -machine.motor_speed_max_rad_s * machine.wheel_radius_m
                        / machine.total_ratio(start_gear),
                    machine.motor_speed_max_rad_s * machine.wheel_radius_m
                        / machine.total_ratio(start_gear),
                    start_gear.number(),
                    machine.motor_speed_max_rad_s
                ),
            });
        }
        let driver = match (self.driver, &self.demand) {
            (Some(_), Some(_)) => {
                return Err(ScenarioError::Form {
                    path: "driver".into(),
                    message: "give either [demand] (the drive torque) or [driver] (a target speed the driver model follows), not both".into(),
                });
            }
            (Some(d), None) => Some(d.resolve(machine)?),
            (None, _) => None,
        };
        let demand = match (&driver, self.demand) {
            // The driver starts from the steady motion: the demand that holds the start speed.
            (Some(_), _) => {
                let res = powershift_plant::road::Resistance::new(&machine, &road);
                Signal::Constant(res.steady_nm(self.start.speed_m_s / machine.wheel_radius_m))
            }
            (None, d) => {
                let d = d.ok_or_else(|| ScenarioError::Missing("demand.drive_torque_nm".into()))?;
                d.drive_torque_nm
                    .validate("demand.drive_torque_nm", DEMAND_RANGE)?;
                d.drive_torque_nm
            }
        };
        let sim = self
            .sim
            .ok_or_else(|| ScenarioError::Missing("sim.duration_s".into()))?;
        check("sim.duration_s", sim.duration_s, DURATION_RANGE)?;
        let c = self.controller;
        let kind = ControllerKind::ALL
            .into_iter()
            .find(|k| k.name() == c.kind)
            .ok_or_else(|| ScenarioError::Form {
                path: "controller.kind".into(),
                message: format!(
                    "unknown controller {:?}; the kinds are: {}",
                    c.kind,
                    ControllerKind::ALL.map(|k| k.name()).join(", ")
                ),
            })?;
        check("controller.period_s", c.period_s, PERIOD_RANGE)?;
        let given: [(&str, bool); 5] = [
            ("inertia_compensation", c.inertia_compensation.is_some()),
            ("gamma_21", c.gamma_21.is_some()),
            ("gamma_22", c.gamma_22.is_some()),
            ("overlap_s", c.overlap_s.is_some()),
            ("overpressure", c.overpressure.is_some()),
        ];
        for (key, present) in given {
            if present && !kind.settings().contains(&key) {
                let owner = ControllerKind::ALL
                    .into_iter()
                    .find(|k| k.settings().contains(&key));
                return Err(ScenarioError::Form {
                    path: format!("controller.{key}"),
                    message: format!(
                        "a setting of controller kind {:?}, not of {:?}",
                        owner.map(|k| k.name()).unwrap_or(""),
                        kind.name()
                    ),
                });
            }
        }
        let gamma_21 = c
            .gamma_21
            .unwrap_or(powershift_control::paper::DEFAULT_GAMMA_21);
        check(
            "controller.gamma_21",
            gamma_21,
            powershift_control::paper::GAMMA_21_RANGE,
        )?;
        let gamma_22 = c
            .gamma_22
            .unwrap_or(powershift_control::paper::DEFAULT_GAMMA_22);
        check(
            "controller.gamma_22",
            gamma_22,
            powershift_control::paper::GAMMA_22_RANGE,
        )?;
        let overlap_s = c
            .overlap_s
            .unwrap_or(powershift_control::openloop::DEFAULT_OVERLAP_S);
        check(
            "controller.overlap_s",
            overlap_s,
            powershift_control::openloop::OVERLAP_RANGE,
        )?;
        let overpressure = c
            .overpressure
            .unwrap_or(powershift_control::openloop::DEFAULT_OVERPRESSURE);
        check(
            "controller.overpressure",
            overpressure,
            powershift_control::openloop::OVERPRESSURE_RANGE,
        )?;
        let max_step_s = sim.max_step_s.unwrap_or(DEFAULT_MAX_STEP_S.min(c.period_s));
        check(
            "sim.max_step_s",
            max_step_s,
            Range::closed(1e-7, c.period_s),
        )?;
        if self.manager.is_some() && kind != ControllerKind::Auto {
            return Err(ScenarioError::Form {
                path: "manager".into(),
                message: format!(
                    "a section of controller kind \"auto\", not of {:?}",
                    kind.name()
                ),
            });
        }
        let manager = self.manager.unwrap_or_default().resolve(machine)?;
        let shift = match self.shift {
            None => None,
            Some(s) => {
                check("shift.at_s", s.at_s, Range::closed(0.0, sim.duration_s))?;
                Some(ShiftRequest {
                    at_s: s.at_s,
                    to_gear: gear("shift.to_gear", s.to_gear)?,
                })
            }
        };
        let faults = self
            .faults
            .into_iter()
            .enumerate()
            .map(|(i, f)| f.resolve(i, sim.duration_s))
            .collect::<Result<Vec<_>>>()?;
        Ok(Scenario {
            name: self.name.unwrap_or_else(|| default_name.to_string()),
            description: self.description.unwrap_or_default(),
            machine_preset,
            machine,
            road,
            start_speed_m_s: self.start.speed_m_s,
            start_gear,
            grade_profile,
            demand,
            driver,
            manager,
            faults,
            shift,
            controller: ControllerSpec {
                kind,
                period_s: c.period_s,
                inertia_compensation: c.inertia_compensation.unwrap_or(true),
                gamma_21,
                gamma_22,
                overlap_s,
                overpressure,
            },
            duration_s: sim.duration_s,
            max_step_s,
        })
    }
}

fn resolve_machine(t: &toml::Table) -> Result<(String, MachineParams)> {
    let name = match t.get("preset") {
        None => DEFAULT_PRESET.to_string(),
        Some(toml::Value::String(s)) => s.clone(),
        Some(v) => {
            return Err(ScenarioError::Form {
                path: "machine.preset".into(),
                message: format!("expected a preset name (a string), found {v}"),
            });
        }
    };
    let mut p = preset(&name)
        .ok_or_else(|| ScenarioError::Form {
            path: "machine.preset".into(),
            message: format!(
                "unknown preset {name:?}; the presets are: {}",
                powershift_plant::PRESETS
                    .iter()
                    .map(|p| p.name)
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        })?
        .params();
    for (key, value) in t {
        if key == "preset" {
            continue;
        }
        let field = MachineParams::field(key).ok_or_else(|| ScenarioError::UnknownKey {
            path: format!("machine.{key}"),
            hint: format!(
                "; the machine keys are: preset, {}",
                FIELDS.iter().map(|f| f.name).collect::<Vec<_>>().join(", ")
            ),
        })?;
        let v = match value {
            toml::Value::Float(f) => *f,
            toml::Value::Integer(i) => *i as f64,
            other => {
                return Err(ScenarioError::Form {
                    path: format!("machine.{key}"),
                    message: format!("expected a number (unit {}), found {other}", field.unit),
                });
            }
        };
        (field.set)(&mut p, v);
    }
    p.validate().map_err(|e| match e {
        powershift_plant::ParamError::OutOfRange(e) => ScenarioError::OutOfRange {
            field: format!("machine.{}", e.field),
            value: e.value,
            allowed: e.range.to_string(),
        },
        powershift_plant::ParamError::Relation { field, value, rule } => ScenarioError::Rule {
            field: format!("machine.{field}"),
            value,
            rule: rule.to_string(),
        },
    })?;
    Ok((name, p))
}

/// Checks `value` against `range`, naming `field` in the error.
pub(crate) fn check(field: &str, value: f64, range: Range) -> Result<()> {
    if range.contains(value) {
        Ok(())
    } else {
        Err(ScenarioError::OutOfRange {
            field: field.into(),
            value,
            allowed: range.to_string(),
        })
    }
}

fn gear(field: &str, n: i64) -> Result<Gear> {
    Gear::from_number(n).ok_or_else(|| ScenarioError::OutOfRange {
        field: field.into(),
        value: n as f64,
        allowed: "{1, 2} (the transmission has gears 1 and 2)".into(),
    })
}

fn classify_serde_error(e: serde_path_to_error::Error<toml::de::Error>) -> ScenarioError {
    let path = e.path().to_string();
    let inner = e.into_inner();
    let msg = inner.message().to_string();
    if let Some(rest) = msg.strip_prefix("unknown field `") {
        let (key, hint) = rest.split_once('`').unwrap_or((rest, ""));
        let parent = path.rsplit_once('.').map(|(p, _)| p).unwrap_or("");
        let full = if path.ends_with(key) {
            path.clone()
        } else if path == "." || path.is_empty() {
            key.to_string()
        } else {
            format!("{path}.{key}")
        };
        let _ = parent;
        let hint = hint.trim_start_matches(',').trim();
        let hint = if hint.is_empty() {
            String::new()
        } else {
            format!("; {hint}")
        };
        return ScenarioError::UnknownKey { path: full, hint };
    }
    if let Some(rest) = msg.strip_prefix("missing field `") {
        let key = rest.split('`').next().unwrap_or(rest);
        let full = if path == "." || path.is_empty() {
            key.to_string()
        } else {
            format!("{path}.{key}")
        };
        return ScenarioError::Missing(full);
    }
    // Say it in the words of the file, not of Rust's types.
    let mut message = msg
        .replace("expected f64", "expected a number")
        .replace("expected i64", "expected a whole number");
    if let Some(i) = message.find("expected struct ") {
        message.truncate(i);
        message.push_str("expected a table");
    }
    ScenarioError::Form { path, message }
}

/// Applies one `--set key.path=value` to the table. The value is read as a TOML value
/// (`3.5`, `true`, `"text"`, `[[0, 1], [2, 3]]`); a bare word is taken as a string.
fn apply_set(table: &mut toml::Table, arg: &str) -> Result<()> {
    let err = |message: String| ScenarioError::Set {
        arg: arg.to_string(),
        message,
    };
    let (key, raw) = arg
        .split_once('=')
        .ok_or_else(|| err("expected key=value".into()))?;
    let key = key.trim();
    if key.is_empty() || key.split('.').any(|p| p.trim().is_empty()) {
        return Err(err("the key is empty or has an empty part".into()));
    }
    let value = match toml::from_str::<toml::Table>(&format!("v = {raw}")) {
        Ok(mut t) => t.remove("v").ok_or_else(|| err("no value".into()))?,
        // A bare word (not a number) is a string: `--set controller.kind=hold`.
        Err(_)
            if raw.trim().chars().next().is_some_and(|c| c.is_alphabetic())
                && raw
                    .trim()
                    .chars()
                    .all(|c| c.is_alphanumeric() || "-_".contains(c)) =>
        {
            toml::Value::String(raw.trim().to_string())
        }
        Err(e) => {
            return Err(err(format!(
                "the value is not a TOML value: {}",
                e.message()
            )));
        }
    };
    let parts: Vec<&str> = key.split('.').map(str::trim).collect();
    let mut cur = table;
    for (i, part) in parts.iter().enumerate() {
        if i + 1 == parts.len() {
            cur.insert(part.to_string(), value);
            return Ok(());
        }
        let entry = cur
            .entry(part.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        cur = match entry {
            toml::Value::Table(t) => t,
            _ => return Err(err(format!("`{}` is not a table", parts[..=i].join(".")))),
        };
    }
    Ok(())
}

impl Scenario {
    /// Every value the run used, machine parameters included, as JSON (keys in a fixed order).
    pub fn to_json(&self) -> serde_json::Value {
        let mut machine = serde_json::Map::new();
        machine.insert("preset".into(), self.machine_preset.clone().into());
        for f in FIELDS {
            machine.insert(f.name.into(), (f.get)(&self.machine).into());
        }
        machine.insert("derived_j_v_kg_m2".into(), self.machine.j_v_kg_m2().into());
        let shift = match &self.shift {
            None => serde_json::Value::Null,
            Some(s) => serde_json::json!({ "at_s": s.at_s, "to_gear": s.to_gear.number() }),
        };
        serde_json::json!({
            "name": self.name,
            "description": self.description,
            "machine": machine,
            "road": {
                "grade_percent": match &self.grade_profile {
                    None => serde_json::json!(self.road.grade_percent),
                    Some(p) => p.signal.to_json(),
                },
                "grade_against": self.grade_profile.as_ref().map_or("time", |p| p.against.name()),
                "rolling_resistance": self.road.rolling_resistance,
            },
            "driver": self.driver.as_ref().map(|d| d.to_json()),
            "faults": self.faults.iter().map(crate::faults::FaultSpec::to_json).collect::<Vec<_>>(),
            "start": { "speed_m_s": self.start_speed_m_s, "gear": self.start_gear.number() },
            "demand": match &self.driver {
                None => serde_json::json!({ "drive_torque_nm": self.demand.to_json() }),
                // The driver model makes the demand; this is its value at the start.
                Some(_) => serde_json::json!({ "from_driver": true, "initial_drive_torque_nm": self.demand.to_json() }),
            },
            "shift": shift,
            "controller": self.controller_json(),
            "sim": { "duration_s": self.duration_s, "max_step_s": self.max_step_s },
        })
    }
}

impl Scenario {
    fn controller_json(&self) -> serde_json::Value {
        let c = &self.controller;
        let mut m = serde_json::Map::new();
        m.insert("kind".into(), c.kind.name().into());
        m.insert("period_s".into(), c.period_s.into());
        match c.kind {
            ControllerKind::Paper => {
                m.insert("gamma_21".into(), c.gamma_21.into());
                m.insert("gamma_22".into(), c.gamma_22.into());
            }
            ControllerKind::OpenLoop => {
                m.insert("overlap_s".into(), c.overlap_s.into());
                m.insert("overpressure".into(), c.overpressure.into());
            }
            ControllerKind::Hold => {
                m.insert("inertia_compensation".into(), c.inertia_compensation.into());
            }
            ControllerKind::Auto => {
                m.insert("gamma_21".into(), c.gamma_21.into());
                m.insert("gamma_22".into(), c.gamma_22.into());
                m.insert("manager".into(), self.manager.to_json());
            }
        }
        serde_json::Value::Object(m)
    }
}
