//! The `[controller]` section: which controller, its period and its settings, and the
//! controller configurations they give.
//!
//! The settings' ranges are the controllers' own: the loader fills each kind's configuration
//! and asks it to [validate](powershift_control::paper::PaperConfig::validate) itself, naming a
//! setting out of range under `controller.`. The run builds the controller from the same
//! configuration ([`ControllerSpec::paper`] and its siblings; kind `auto` puts the paper's under
//! the scenario's shift manager, `ManagerSpec::auto`).

use super::PERIOD_RANGE;
use super::map::MapSection;
use crate::error::{ScenarioError, check};
use crate::sensors::SensorsSpec;
use powershift_control::ConfigError;
use powershift_control::calibration::CalibrationMap;
use powershift_control::damping::ShaftDamping;
use powershift_control::hold::HoldConfig;
use powershift_control::landing::Engagement;
use powershift_control::openloop::OpenLoopConfig;
use powershift_control::paper::{
    GAMMA_21_MAP_FIELDS, GAMMA_21_RANGE, GAMMA_22_MAP_FIELDS, GAMMA_22_RANGE, PaperConfig,
};
use powershift_plant::{Gear, MachineParams};
use serde::Deserialize;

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
            ControllerKind::Paper => &[
                "gamma_21",
                "gamma_22",
                "gamma_21_map",
                "gamma_22_map",
                "gain_error",
                "shaft_damping",
                "engagement",
            ],
            ControllerKind::OpenLoop => &["overlap_s", "overpressure"],
            ControllerKind::Hold => &["inertia_compensation"],
            ControllerKind::Auto => &[
                "gamma_21",
                "gamma_22",
                "gamma_21_map",
                "gamma_22_map",
                "gain_error",
                "shaft_damping",
                "engagement",
            ],
        }
    }
}

/// The controller of a scenario.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerSpec {
    /// Which controller.
    pub kind: ControllerKind,
    /// Its sample period \[s\].
    pub period_s: f64,
    /// The task's jitter \[s\]: each command acts a random time, uniform on `[0, jitter_s)`,
    /// after its sample (as a TCU's task computes and writes its outputs late by a varying
    /// time); 0 acts at the sample. Not a setting of the control law, which never knows it.
    pub jitter_s: f64,
    /// Hold controller: add the motor-inertia term to the motor command.
    pub inertia_compensation: bool,
    /// Paper controller: `Γ2,1` \[rad/s²\].
    pub gamma_21: f64,
    /// Paper controller: `Γ2,2` \[rad/s²\].
    pub gamma_22: f64,
    /// Paper controller: `Γ2,1` as a map over the demand and the vehicle speed at the
    /// request (`[controller.gamma_21_map]`); `None`: the flat map of `gamma_21`.
    pub gamma_21_map: Option<CalibrationMap>,
    /// Paper controller: `Γ2,2` as a map (`[controller.gamma_22_map]`); `None`: flat.
    pub gamma_22_map: Option<CalibrationMap>,
    /// Paper controller: each clutch's adapted friction-gain error at power-up \[-\], what
    /// a TCU keeps in non-volatile memory ([`powershift_control::adaptation`]).
    pub gain_error: [f64; 2],
    /// Paper controller: how it treats a compliant drive shaft in its model
    /// ([`powershift_control::damping`]); `"off"` (default), `"rate-limit"` or `"active"`.
    pub shaft_damping: ShaftDamping,
    /// Paper controller: the inertia phases' law ([`powershift_control::landing`]); `"paper"`
    /// (default) or `"landing"`.
    pub engagement: Engagement,
    /// Open-loop baseline: overlap time \[s\].
    pub overlap_s: f64,
    /// Open-loop baseline: overpressure factor \[-\].
    pub overpressure: f64,
}

/// The controller's model of `machine`: the machine with the clutch friction gains at their
/// nominal 1, since those gains describe a friction error the controller does not know.
pub fn controller_model(machine: &MachineParams) -> MachineParams {
    MachineParams {
        clutch1_gain: 1.0,
        clutch2_gain: 1.0,
        ..*machine
    }
}

impl ControllerSpec {
    /// The paper's controller with these settings, for `model` starting in `gear` and reading
    /// the machine through `sensors` (also the power-shift part of kind `auto`).
    pub fn paper(&self, model: MachineParams, gear: Gear, sensors: &SensorsSpec) -> PaperConfig {
        PaperConfig {
            gamma_21: self.gamma_21,
            gamma_22: self.gamma_22,
            gamma_21_map: self.gamma_21_map,
            gamma_22_map: self.gamma_22_map,
            estimator: sensors.estimator_config(&model),
            gain_error: self.gain_error,
            shaft_damping: self.shaft_damping,
            engagement: self.engagement,
            ..PaperConfig::new(model, gear, self.period_s)
        }
    }

    /// The open-loop baseline with these settings.
    pub fn open_loop(&self, model: MachineParams, gear: Gear) -> OpenLoopConfig {
        OpenLoopConfig {
            overlap_s: self.overlap_s,
            overpressure: self.overpressure,
            ..OpenLoopConfig::new(model, gear, self.period_s)
        }
    }

    /// The hold controller with these settings.
    pub fn hold(&self, model: MachineParams, gear: Gear) -> HoldConfig {
        HoldConfig {
            model,
            gear,
            inertia_compensation: self.inertia_compensation,
        }
    }

    /// Checks the settings of this kind's controller for `model` in `gear`; kind `auto`'s
    /// manager and ramp are checked with the `[manager]` section.
    fn validate(
        &self,
        model: MachineParams,
        gear: Gear,
        sensors: &SensorsSpec,
    ) -> Result<(), ConfigError> {
        match self.kind {
            ControllerKind::Paper | ControllerKind::Auto => {
                self.paper(model, gear, sensors).validate()
            }
            ControllerKind::OpenLoop => self.open_loop(model, gear).validate(),
            ControllerKind::Hold => self.hold(model, gear).validate(),
        }
    }
}

/// When `--set controller.kind=KIND` switched the kind, drops the settings the file gives
/// under `[controller]` that are not KIND's (unless the command line set them too, which is then
/// refused as in a file); returns a note of what was dropped.
pub(super) fn switch_kind(
    table: &mut toml::Table,
    file: &toml::Table,
    set_keys: &[String],
) -> Option<String> {
    if !set_keys.iter().any(|k| k == "controller.kind") {
        return None;
    }
    let controller = table.get_mut("controller")?.as_table_mut()?;
    let name = controller.get("kind")?.as_str()?.to_string();
    let kind = ControllerKind::ALL.into_iter().find(|k| k.name() == name)?;
    let from_file = file.get("controller").and_then(toml::Value::as_table)?;
    let mut dropped = Vec::new();
    for (key, value) in from_file {
        let a_setting = ControllerKind::ALL
            .iter()
            .any(|k| k.settings().contains(&key.as_str()));
        let set_here = set_keys.iter().any(|k| *k == format!("controller.{key}"));
        if a_setting && !kind.settings().contains(&key.as_str()) && !set_here {
            controller.remove(key);
            dropped.push(format!("controller.{key} = {value}"));
        }
    }
    (!dropped.is_empty()).then(|| {
        format!(
            "--set controller.kind={name}: the file's {} dropped (not a setting of kind {name:?})",
            dropped.join(", ")
        )
    })
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ControllerSection {
    #[serde(default = "default_kind")]
    kind: String,
    #[serde(default = "default_period")]
    period_s: f64,
    #[serde(default)]
    jitter_s: f64,
    inertia_compensation: Option<bool>,
    gamma_21: Option<f64>,
    gamma_22: Option<f64>,
    gamma_21_map: Option<MapSection>,
    gamma_22_map: Option<MapSection>,
    gain_error: Option<[f64; 2]>,
    shaft_damping: Option<String>,
    engagement: Option<String>,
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
            jitter_s: 0.0,
            inertia_compensation: None,
            gamma_21: None,
            gamma_22: None,
            gamma_21_map: None,
            gamma_22_map: None,
            gain_error: None,
            shaft_damping: None,
            engagement: None,
            overlap_s: None,
            overpressure: None,
        }
    }
}

impl ControllerSection {
    /// The controller of a scenario whose machine is `machine` and start gear `gear`.
    pub(super) fn resolve(
        self,
        machine: &MachineParams,
        gear: Gear,
        sensors: &SensorsSpec,
    ) -> Result<ControllerSpec, ScenarioError> {
        let kind = ControllerKind::ALL
            .into_iter()
            .find(|k| k.name() == self.kind)
            .ok_or_else(|| ScenarioError::Form {
                path: "controller.kind".into(),
                message: format!(
                    "unknown controller {:?}; the kinds are: {}",
                    self.kind,
                    ControllerKind::ALL.map(|k| k.name()).join(", ")
                ),
            })?;
        // Every kind needs its period, the hold controller too (the run's sample period).
        check("controller.", "period_s", self.period_s, PERIOD_RANGE)?;
        check(
            "controller.",
            "jitter_s",
            self.jitter_s,
            powershift_plant::Range::closed(0.0, self.period_s),
        )?;
        let given: [(&str, bool); 10] = [
            ("gamma_21_map", self.gamma_21_map.is_some()),
            ("gamma_22_map", self.gamma_22_map.is_some()),
            ("engagement", self.engagement.is_some()),
            ("gain_error", self.gain_error.is_some()),
            ("inertia_compensation", self.inertia_compensation.is_some()),
            ("gamma_21", self.gamma_21.is_some()),
            ("gamma_22", self.gamma_22.is_some()),
            ("shaft_damping", self.shaft_damping.is_some()),
            ("overlap_s", self.overlap_s.is_some()),
            ("overpressure", self.overpressure.is_some()),
        ];
        for (key, present) in given {
            if present && !kind.settings().contains(&key) {
                let owner = ControllerKind::ALL
                    .into_iter()
                    .find(|k| k.settings().contains(&key));
                return Err(ScenarioError::Form {
                    path: format!("controller.{key}"),
                    message: format!(
                        "a setting of controller kind {:?}, not of {:?}; remove it from the file, \
                         or unset it with --set controller.{key}= (switching kinds with \
                         --set controller.kind={} drops the file's settings of other kinds)",
                        owner.map(|k| k.name()).unwrap_or(""),
                        kind.name(),
                        kind.name()
                    ),
                });
            }
        }
        let shaft_damping = variant(
            "controller.shaft_damping",
            "shaft damping",
            self.shaft_damping.as_deref(),
            &ShaftDamping::ALL,
            ShaftDamping::name,
            ShaftDamping::from_name,
        )?;
        let engagement = variant(
            "controller.engagement",
            "engagement",
            self.engagement.as_deref(),
            &Engagement::ALL,
            Engagement::name,
            Engagement::from_name,
        )?;
        for (scalar, map, given_both) in [
            (
                "gamma_21",
                "gamma_21_map",
                self.gamma_21.is_some() && self.gamma_21_map.is_some(),
            ),
            (
                "gamma_22",
                "gamma_22_map",
                self.gamma_22.is_some() && self.gamma_22_map.is_some(),
            ),
        ] {
            if given_both {
                return Err(ScenarioError::Form {
                    path: format!("controller.{map}"),
                    message: format!(
                        "both controller.{scalar} and controller.{map} are given; give one (a \
                         scalar is a flat map), or unset the scalar with --set controller.{scalar}="
                    ),
                });
            }
        }
        let gamma_21_map = self
            .gamma_21_map
            .as_ref()
            .map(|m| m.resolve("gamma_21_map", GAMMA_21_RANGE, GAMMA_21_MAP_FIELDS))
            .transpose()?;
        let gamma_22_map = self
            .gamma_22_map
            .as_ref()
            .map(|m| m.resolve("gamma_22_map", GAMMA_22_RANGE, GAMMA_22_MAP_FIELDS))
            .transpose()?;
        let spec = ControllerSpec {
            gamma_21_map,
            gamma_22_map,
            kind,
            period_s: self.period_s,
            jitter_s: self.jitter_s,
            inertia_compensation: self.inertia_compensation.unwrap_or(true),
            gamma_21: self
                .gamma_21
                .unwrap_or(powershift_control::paper::DEFAULT_GAMMA_21),
            gamma_22: self
                .gamma_22
                .unwrap_or(powershift_control::paper::DEFAULT_GAMMA_22),
            gain_error: self.gain_error.unwrap_or([0.0; 2]),
            shaft_damping,
            engagement,
            overlap_s: self
                .overlap_s
                .unwrap_or(powershift_control::openloop::DEFAULT_OVERLAP_S),
            overpressure: self
                .overpressure
                .unwrap_or(powershift_control::openloop::DEFAULT_OVERPRESSURE),
        };
        spec.validate(controller_model(machine), gear, sensors)
            .map_err(|e| ScenarioError::of_config("controller.", e))?;
        Ok(spec)
    }
}

/// The variant named `given` at `path` (the default when not given), or an error naming the
/// unknown name and every variant.
fn variant<T: Copy + Default>(
    path: &str,
    what: &str,
    given: Option<&str>,
    all: &[T],
    name: fn(T) -> &'static str,
    from_name: fn(&str) -> Option<T>,
) -> Result<T, ScenarioError> {
    let Some(given) = given else {
        return Ok(T::default());
    };
    from_name(given).ok_or_else(|| ScenarioError::Form {
        path: path.into(),
        message: format!(
            "unknown {what} {given:?}; the variants are: {}",
            all.iter().map(|v| name(*v)).collect::<Vec<_>>().join(", ")
        ),
    })
}
