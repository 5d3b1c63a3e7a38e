//! The scenario sections of work cycles: `[manager]` (the shift manager of controller kind
//! `auto`), `[driver]` (a target speed followed by the PI driver model) and the road's grade
//! as a table against time or distance.

use super::controller::{ControllerKind, ControllerSpec, controller_model};
use crate::error::ScenarioError;
use crate::signal::Signal;
use powershift_control::auto::AutoConfig;
use powershift_control::driver::DriverConfig;
use powershift_control::manager::{KindRule, ManagerConfig};
use powershift_control::paper::PaperConfig;
use powershift_plant::{Gear, MachineParams};
use serde::Deserialize;

type Result<T> = std::result::Result<T, ScenarioError>;

/// What a table's first column is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axis {
    /// Time since the start \[s\].
    Time,
    /// Distance driven since the start \[m\].
    Distance,
}

impl Axis {
    /// The name used in scenario files.
    pub const fn name(self) -> &'static str {
        match self {
            Axis::Time => "time",
            Axis::Distance => "distance",
        }
    }

    /// The name of a table's first column on this axis, for error messages.
    pub const fn column(self) -> &'static str {
        match self {
            Axis::Time => "t_s",
            Axis::Distance => "x_m",
        }
    }

    fn parse(field: &str, s: &Option<String>) -> Result<Axis> {
        match s.as_deref() {
            None | Some("time") => Ok(Axis::Time),
            Some("distance") => Ok(Axis::Distance),
            Some(other) => Err(ScenarioError::Form {
                path: field.into(),
                message: format!("unknown axis {other:?}; the axes are: time, distance"),
            }),
        }
    }
}

/// A signal against time or distance.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    /// The values.
    pub signal: Signal,
    /// What its first column is.
    pub against: Axis,
}

impl Profile {
    /// The value at time `t_s` and distance `x_m`.
    pub fn value(&self, t_s: f64, x_m: f64) -> f64 {
        match self.against {
            Axis::Time => self.signal.value(t_s),
            Axis::Distance => self.signal.value(x_m),
        }
    }
}

/// The driver model of a scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct DriverSpec {
    /// Target speed \[m/s\].
    pub target_speed: Profile,
    /// The PI's settings ([`powershift_control::driver`]).
    pub config: DriverConfig,
}

/// The shift manager of a scenario with controller kind `auto`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ManagerSpec {
    /// The manager's settings.
    pub config: ManagerConfig,
    /// Torque ramp time of the interrupted shift \[s\].
    pub ramp_s: f64,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct ManagerSection {
    upshift_speed_m_s: Option<f64>,
    downshift_speed_m_s: Option<f64>,
    dwell_s: Option<f64>,
    upshift_torque_fraction: Option<f64>,
    kickdown_torque_fraction: Option<f64>,
    motor_speed_fraction: Option<f64>,
    kind: Option<String>,
    power_grade_min_percent: Option<f64>,
    power_speed_max_m_s: Option<f64>,
    ramp_s: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct DriverSection {
    target_speed_m_s: Signal,
    against: Option<String>,
    bandwidth_rad_s: Option<f64>,
    demand_max_nm: Option<f64>,
    demand_min_nm: Option<f64>,
}

impl ManagerSection {
    /// The shift manager of a scenario on `model` whose controller is `controller`, starting
    /// in `gear`.
    pub(super) fn resolve(
        self,
        model: MachineParams,
        controller: &ControllerSpec,
        gear: Gear,
        sensors: &crate::sensors::SensorsSpec,
    ) -> Result<ManagerSpec> {
        let d = ManagerConfig::new(model);
        let kind_rule = match self.kind.as_deref() {
            None | Some("auto") => KindRule::Auto,
            Some("power") => KindRule::Power,
            Some("interrupted") => KindRule::Interrupted,
            Some(other) => {
                return Err(ScenarioError::Form {
                    path: "manager.kind".into(),
                    message: format!(
                        "unknown kind rule {other:?}; the rules are: auto, power, interrupted"
                    ),
                });
            }
        };
        let config = ManagerConfig {
            model,
            upshift_speed_m_s: self.upshift_speed_m_s.unwrap_or(d.upshift_speed_m_s),
            downshift_speed_m_s: self.downshift_speed_m_s.unwrap_or(d.downshift_speed_m_s),
            dwell_s: self.dwell_s.unwrap_or(d.dwell_s),
            upshift_torque_fraction: self
                .upshift_torque_fraction
                .unwrap_or(d.upshift_torque_fraction),
            kickdown_torque_fraction: self
                .kickdown_torque_fraction
                .unwrap_or(d.kickdown_torque_fraction),
            motor_speed_fraction: self.motor_speed_fraction.unwrap_or(d.motor_speed_fraction),
            kind_rule,
            power_grade_min_percent: self
                .power_grade_min_percent
                .unwrap_or(d.power_grade_min_percent),
            power_speed_max_m_s: self.power_speed_max_m_s.unwrap_or(d.power_speed_max_m_s),
        };
        config
            .validate()
            .map_err(|e| ScenarioError::of_config("manager.", e))?;
        let spec = ManagerSpec {
            config,
            ramp_s: self
                .ramp_s
                .unwrap_or(powershift_control::interrupted::DEFAULT_RAMP_S),
        };
        if controller.kind == ControllerKind::Auto {
            // The power-shift settings and the manager's have passed: what the whole automatic
            // controller adds is the interrupted shift's ramp, which the scenario keeps here.
            spec.auto(controller.paper(controller_model(&model), gear, sensors))
                .validate()
                .map_err(|e| ScenarioError::of_config("manager.", e))?;
        }
        Ok(spec)
    }
}

impl DriverSection {
    pub(super) fn resolve(self, model: MachineParams) -> Result<DriverSpec> {
        let against = Axis::parse("driver.against", &self.against)?;
        self.target_speed_m_s.validate_against(
            "driver.",
            "target_speed_m_s",
            powershift_plant::Range::closed(0.0, 60.0),
            against.column(),
        )?;
        let d = DriverConfig::new(model);
        let config = DriverConfig {
            model,
            bandwidth_rad_s: self.bandwidth_rad_s.unwrap_or(d.bandwidth_rad_s),
            demand_max_nm: self.demand_max_nm.unwrap_or(d.demand_max_nm),
            demand_min_nm: self.demand_min_nm.unwrap_or(d.demand_min_nm),
        };
        config
            .validate()
            .map_err(|e| ScenarioError::of_config("driver.", e))?;
        Ok(DriverSpec {
            target_speed: Profile {
                signal: self.target_speed_m_s,
                against,
            },
            config,
        })
    }
}

/// The road's grade: a constant, or a table against time or distance.
pub(super) fn grade_profile(
    grade: Signal,
    against: &Option<String>,
) -> Result<(f64, Option<Profile>)> {
    let against = Axis::parse("road.grade_against", against)?;
    grade.validate_against(
        "road.",
        "grade_percent",
        powershift_plant::road::GRADE_RANGE,
        against.column(),
    )?;
    match grade {
        Signal::Constant(g) => Ok((g, None)),
        table => Ok((
            table.value(0.0),
            Some(Profile {
                signal: table,
                against,
            }),
        )),
    }
}

impl ManagerSpec {
    /// Automatic shifting: the power-shift controller `paper` under this shift manager, with
    /// this ramp for the interrupted shift; the manager's model is the paper's.
    pub fn auto(&self, paper: PaperConfig) -> AutoConfig {
        AutoConfig {
            paper,
            manager: ManagerConfig {
                model: paper.model,
                ..self.config
            },
            ramp_s: self.ramp_s,
        }
    }

    /// As JSON, keys in a fixed order.
    pub fn to_json(&self) -> serde_json::Value {
        let c = &self.config;
        serde_json::json!({
            "upshift_speed_m_s": c.upshift_speed_m_s,
            "downshift_speed_m_s": c.downshift_speed_m_s,
            "dwell_s": c.dwell_s,
            "upshift_torque_fraction": c.upshift_torque_fraction,
            "kickdown_torque_fraction": c.kickdown_torque_fraction,
            "motor_speed_fraction": c.motor_speed_fraction,
            "kind": match c.kind_rule {
                KindRule::Auto => "auto",
                KindRule::Power => "power",
                KindRule::Interrupted => "interrupted",
            },
            "power_grade_min_percent": c.power_grade_min_percent,
            "power_speed_max_m_s": c.power_speed_max_m_s,
            "ramp_s": self.ramp_s,
        })
    }
}

impl DriverSpec {
    /// As JSON, keys in a fixed order.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "target_speed_m_s": self.target_speed.signal.to_json(),
            "against": self.target_speed.against.name(),
            "bandwidth_rad_s": self.config.bandwidth_rad_s,
            "demand_max_nm": self.config.demand_max_nm,
            "demand_min_nm": self.config.demand_min_nm,
        })
    }
}
