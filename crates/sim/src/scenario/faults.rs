//! The `[[faults]]` entries of a scenario: each checked into a [`FaultSpec`] (the kinds and
//! their keys are tabled in [`crate::faults`]).

use crate::error::{ScenarioError, check};
use crate::faults::{Actuator, FaultKind, FaultSpec, KINDS, Sensor};
use powershift_plant::Range;
use serde::Deserialize;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct FaultSection {
    kind: String,
    start_s: f64,
    end_s: Option<f64>,
    sensor: Option<String>,
    value: Option<f64>,
    reading: Option<String>,
    std_rad_s: Option<f64>,
    seed: Option<i64>,
    offset_rad_s: Option<f64>,
    factor: Option<f64>,
    clutch: Option<i64>,
    fraction: Option<f64>,
    actuator: Option<String>,
}

impl FaultSection {
    /// Checks entry `i` of a run of `duration_s`.
    pub(super) fn resolve(self, i: usize, duration_s: f64) -> Result<FaultSpec, ScenarioError> {
        let prefix = format!("faults[{i}].");
        let path = |k: &str| format!("{prefix}{k}");
        let form = |k: &str, message: String| ScenarioError::Form {
            path: path(k),
            message,
        };
        check(
            &prefix,
            "start_s",
            self.start_s,
            Range::closed(0.0, duration_s),
        )?;
        if let Some(e) = self.end_s {
            check(&prefix, "end_s", e, Range::closed(self.start_s, 1e9))?;
        }
        let given: [(&str, bool); 10] = [
            ("sensor", self.sensor.is_some()),
            ("value", self.value.is_some()),
            ("reading", self.reading.is_some()),
            ("std_rad_s", self.std_rad_s.is_some()),
            ("seed", self.seed.is_some()),
            ("offset_rad_s", self.offset_rad_s.is_some()),
            ("factor", self.factor.is_some()),
            ("clutch", self.clutch.is_some()),
            ("fraction", self.fraction.is_some()),
            ("actuator", self.actuator.is_some()),
        ];
        let takes: &[&str] = match self.kind.as_str() {
            "sensor-stuck" => &["sensor", "value"],
            "sensor-dropout" => &["sensor", "reading"],
            "sensor-noise" => &["sensor", "std_rad_s", "seed"],
            "sensor-offset" => &["sensor", "offset_rad_s"],
            "sensor-scale" => &["sensor", "factor"],
            "clutch-capacity" => &["clutch", "fraction"],
            "clutch-stuck" => &["clutch"],
            "motor-derate" => &["fraction"],
            "slow-actuator" => &["actuator", "factor"],
            other => {
                return Err(form(
                    "kind",
                    format!(
                        "unknown fault kind {other:?}; the kinds are: {}",
                        KINDS.join(", ")
                    ),
                ));
            }
        };
        for (k, present) in given {
            if present && !takes.contains(&k) {
                return Err(form(
                    k,
                    format!(
                        "not a setting of fault kind {:?}, which takes: {}",
                        self.kind,
                        takes.join(", ")
                    ),
                ));
            }
        }
        let need = |k: &str, v: Option<f64>| v.ok_or_else(|| ScenarioError::Missing(path(k)));
        let sensor = || match self.sensor.as_deref() {
            Some("motor") => Ok(Sensor::Motor),
            Some("output") => Ok(Sensor::Output),
            Some(o) => Err(form(
                "sensor",
                format!("unknown sensor {o:?}; the sensors are: motor, output"),
            )),
            None => Err(ScenarioError::Missing(path("sensor"))),
        };
        let clutch = || match self.clutch {
            Some(c @ 1..=2) => Ok(c as usize - 1),
            Some(c) => Err(ScenarioError::NotAllowed {
                path: path("clutch"),
                value: c as f64,
                allowed: "{1, 2}".into(),
            }),
            None => Err(ScenarioError::Missing(path("clutch"))),
        };
        let speed = Range::closed(-1e4, 1e4);
        let kind = match self.kind.as_str() {
            "sensor-stuck" => {
                if let Some(v) = self.value {
                    check(&prefix, "value", v, speed)?;
                }
                FaultKind::SensorStuck(sensor()?, self.value)
            }
            "sensor-dropout" => {
                let nan = match self.reading.as_deref() {
                    None | Some("zero") => false,
                    Some("nan") => true,
                    Some(o) => {
                        return Err(form(
                            "reading",
                            format!("unknown reading {o:?}; the readings are: zero, nan"),
                        ));
                    }
                };
                FaultKind::SensorDropout(sensor()?, nan)
            }
            "sensor-noise" => {
                let std = need("std_rad_s", self.std_rad_s)?;
                check(&prefix, "std_rad_s", std, Range::closed(0.0, 1e3))?;
                let seed = self.seed.unwrap_or(1);
                check(&prefix, "seed", seed as f64, Range::closed(0.0, 9.0e15))?;
                FaultKind::SensorNoise(sensor()?, std, seed as u64)
            }
            "sensor-offset" => {
                let o = need("offset_rad_s", self.offset_rad_s)?;
                check(&prefix, "offset_rad_s", o, speed)?;
                FaultKind::SensorOffset(sensor()?, o)
            }
            "sensor-scale" => {
                let f = need("factor", self.factor)?;
                check(&prefix, "factor", f, Range::closed(0.0, 10.0))?;
                FaultKind::SensorScale(sensor()?, f)
            }
            "clutch-capacity" => {
                let f = need("fraction", self.fraction)?;
                check(&prefix, "fraction", f, Range::closed(0.0, 1.0))?;
                FaultKind::ClutchCapacity(clutch()?, f)
            }
            "clutch-stuck" => FaultKind::ClutchStuck(clutch()?),
            "motor-derate" => {
                let f = need("fraction", self.fraction)?;
                check(&prefix, "fraction", f, Range::closed(0.0, 1.0))?;
                FaultKind::MotorDerate(f)
            }
            _ => {
                let f = need("factor", self.factor)?;
                check(&prefix, "factor", f, Range::closed(1.0, 100.0))?;
                let a = match self.actuator.as_deref() {
                    Some("motor") => Actuator::Motor,
                    Some("clutch1") => Actuator::Clutch(0),
                    Some("clutch2") => Actuator::Clutch(1),
                    Some(o) => {
                        return Err(form(
                            "actuator",
                            format!(
                                "unknown actuator {o:?}; the actuators are: motor, clutch1, clutch2"
                            ),
                        ));
                    }
                    None => return Err(ScenarioError::Missing(path("actuator"))),
                };
                FaultKind::SlowActuator(a, f)
            }
        };
        Ok(FaultSpec {
            kind,
            start_s: self.start_s,
            end_s: self.end_s,
        })
    }
}
