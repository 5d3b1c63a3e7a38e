//! A scenario file's sections as typed tables, and their resolution, one section at a time,
//! into a [`Scenario`].
//!
//! The sections are resolved in the order a later one needs an earlier one: the machine, the
//! road and the start first, then the demand (a driver's starts from the steady motion on that
//! road), the run's length, the sensors, the controller (its estimator knows the sensors; its period
//! bounds the integration step) and its
//! manager, the shift request and the faults (both bounded by the run's length).

use super::controller::ControllerSection;
use super::cycle::{self, DriverSection, ManagerSection};
use super::faults::FaultSection;
use super::sensors::SensorsSection;
use super::{
    DEFAULT_MAX_STEP_S, DEMAND_RANGE, DURATION_RANGE, DriverSpec, Profile, SPEED_RANGE, Scenario,
    ShiftRequest, machine,
};
use crate::error::{ScenarioError, check};
use crate::signal::Signal;
use powershift_plant::road::{GRADE_RANGE, ROLLING_RANGE, Resistance};
use powershift_plant::{Gear, MachineParams, Range, Road};
use serde::Deserialize;

type Result<T> = std::result::Result<T, ScenarioError>;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct File {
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
    manager: Option<ManagerSection>,
    driver: Option<DriverSection>,
    #[serde(default)]
    sensors: SensorsSection,
    #[serde(default)]
    faults: Vec<FaultSection>,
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
struct SimSection {
    duration_s: f64,
    max_step_s: Option<f64>,
}

impl File {
    /// The scenario of this file; `default_name` names it when the file has no `name`.
    pub(super) fn resolve(self, default_name: &str) -> Result<Scenario> {
        let (machine_preset, machine) = machine::resolve(&self.machine)?;
        let (road, grade_profile) = self.road.resolve()?;
        let start_gear = self.start.resolve(&machine)?;
        let (demand, driver) = demand(
            self.demand,
            self.driver,
            &machine,
            &road,
            self.start.speed_m_s,
        )?;
        let sim = self
            .sim
            .ok_or_else(|| ScenarioError::Missing("sim.duration_s".into()))?;
        check("sim.", "duration_s", sim.duration_s, DURATION_RANGE)?;
        let sensors = self.sensors.resolve()?;
        let controller = self.controller.resolve(&machine, start_gear, &sensors)?;
        let max_step_s = sim.max_step_s(controller.period_s)?;
        if self.manager.is_some() && controller.kind != super::ControllerKind::Auto {
            return Err(ScenarioError::Form {
                path: "manager".into(),
                message: format!(
                    "a section of controller kind \"auto\", not of {:?}",
                    controller.kind.name()
                ),
            });
        }
        let manager =
            self.manager
                .unwrap_or_default()
                .resolve(machine, &controller, start_gear, &sensors)?;
        let shift = self.shift.map(|s| s.resolve(sim.duration_s)).transpose()?;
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
            sensors,
            faults,
            shift,
            controller,
            duration_s: sim.duration_s,
            max_step_s,
        })
    }
}

impl RoadSection {
    /// The road at the start, and the grade's table if it is not constant.
    fn resolve(self) -> Result<(Road, Option<Profile>)> {
        let (grade0, profile) = cycle::grade_profile(self.grade_percent, &self.grade_against)?;
        check("road.", "grade_percent", grade0, GRADE_RANGE)?;
        check(
            "road.",
            "rolling_resistance",
            self.rolling_resistance,
            ROLLING_RANGE,
        )?;
        let road = Road {
            grade_percent: grade0,
            rolling_resistance: self.rolling_resistance,
        };
        Ok((road, profile))
    }
}

impl StartSection {
    /// The start gear, once the start speed is checked: within its range, and slow enough
    /// for the motor in that gear.
    fn resolve(&self, machine: &MachineParams) -> Result<Gear> {
        check("start.", "speed_m_s", self.speed_m_s, SPEED_RANGE)?;
        let start_gear = gear("start.gear", self.gear.unwrap_or(1))?;
        let ratio = machine.total_ratio(start_gear);
        let omega_m = ratio * self.speed_m_s / machine.wheel_radius_m;
        if omega_m.abs() > machine.motor_speed_max_rad_s {
            let top = machine.motor_speed_max_rad_s * machine.wheel_radius_m / ratio;
            return Err(ScenarioError::NotAllowed {
                path: "start.speed_m_s".into(),
                value: self.speed_m_s,
                allowed: format!(
                    "[{:.3}, {:.3}] in gear {} (the motor would turn at {omega_m:.1} rad/s, above machine.motor_speed_max_rad_s = {})",
                    -top,
                    top,
                    start_gear.number(),
                    machine.motor_speed_max_rad_s
                ),
            });
        }
        Ok(start_gear)
    }
}

/// The demand and the driver: either `[demand]` (a drive torque against time) or `[driver]`
/// (a target speed the driver model follows, its demand starting from the steady motion at
/// `start_speed_m_s` on `road`).
fn demand(
    demand: Option<DemandSection>,
    driver: Option<DriverSection>,
    machine: &MachineParams,
    road: &Road,
    start_speed_m_s: f64,
) -> Result<(Signal, Option<DriverSpec>)> {
    match (driver, demand) {
        (Some(_), Some(_)) => Err(ScenarioError::Form {
            path: "driver".into(),
            message: "give either [demand] (the drive torque) or [driver] (a target speed the driver model follows), not both".into(),
        }),
        (Some(d), None) => {
            let driver = d.resolve(*machine)?;
            // The driver starts from the steady motion: the demand that holds the start speed.
            let res = Resistance::new(machine, road);
            let d0 = res.steady_nm(start_speed_m_s / machine.wheel_radius_m);
            Ok((Signal::Constant(d0), Some(driver)))
        }
        (None, d) => {
            let d = d.ok_or_else(|| ScenarioError::Missing("demand.drive_torque_nm".into()))?;
            d.drive_torque_nm
                .validate("demand.", "drive_torque_nm", DEMAND_RANGE)?;
            Ok((d.drive_torque_nm, None))
        }
    }
}

impl SimSection {
    /// The longest integration step: as given, or the default capped at the controller's
    /// `period_s`; never longer than that period.
    fn max_step_s(&self, period_s: f64) -> Result<f64> {
        let max_step_s = self.max_step_s.unwrap_or(DEFAULT_MAX_STEP_S.min(period_s));
        check(
            "sim.",
            "max_step_s",
            max_step_s,
            Range::closed(1e-7, period_s),
        )?;
        Ok(max_step_s)
    }
}

impl ShiftSection {
    /// The shift request of a run of `duration_s`.
    fn resolve(self, duration_s: f64) -> Result<ShiftRequest> {
        check("shift.", "at_s", self.at_s, Range::closed(0.0, duration_s))?;
        Ok(ShiftRequest {
            at_s: self.at_s,
            to_gear: gear("shift.to_gear", self.to_gear)?,
        })
    }
}

/// Gear number `n` of key `path`.
fn gear(path: &str, n: i64) -> Result<Gear> {
    Gear::from_number(n).ok_or_else(|| ScenarioError::NotAllowed {
        path: path.into(),
        value: n as f64,
        allowed: "{1, 2} (the transmission has gears 1 and 2)".into(),
    })
}
