//! The `[sensors]` section: the machine's speed pickups ([`crate::sensors`]), a preset and any
//! of its settings overridden, pickup by pickup. Without the section the readings are the true
//! speeds (preset `ideal`).

use crate::error::{ScenarioError, check};
use crate::sensors::{Location, PickupSpec, SensorsSpec};
use powershift_control::estimator::Method;
use powershift_plant::Range;
use serde::Deserialize;

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct SensorsSection {
    preset: Option<String>,
    seed: Option<i64>,
    motor: Option<PickupSection>,
    output: Option<PickupSection>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PickupSection {
    location: Option<String>,
    pulses_per_rev: Option<i64>,
    method: Option<String>,
    timer_resolution_s: Option<f64>,
    noise_rad_s: Option<f64>,
    tooth_error_rel: Option<f64>,
    latency_s: Option<f64>,
}

type Result<T> = std::result::Result<T, ScenarioError>;

impl SensorsSection {
    /// The pickups: the preset's (`ideal` by default) with the given settings.
    pub(super) fn resolve(self) -> Result<SensorsSpec> {
        let name = self.preset.as_deref().unwrap_or("ideal");
        let mut spec = SensorsSpec::PRESETS
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, s)| *s)
            .ok_or_else(|| ScenarioError::Form {
                path: "sensors.preset".into(),
                message: format!(
                    "unknown preset {name:?}; the presets are: {}",
                    SensorsSpec::PRESETS.map(|(n, _)| n).join(", ")
                ),
            })?;
        if let Some(seed) = self.seed {
            check("sensors.", "seed", seed as f64, Range::closed(0.0, 9.0e15))?;
            spec.seed = seed as u64;
        }
        if let Some(m) = self.motor {
            m.apply("motor", &mut spec.motor)?;
        }
        if let Some(o) = self.output {
            o.apply("output", &mut spec.output)?;
        }
        spec.validate()
            .map_err(|e| ScenarioError::out_of_range("sensors.", e))?;
        Ok(spec)
    }
}

impl PickupSection {
    /// Overrides the given settings of pickup `which` (`motor` or `output`).
    fn apply(self, which: &str, p: &mut PickupSpec) -> Result<()> {
        let path = |k: &str| format!("sensors.{which}.{k}");
        if let Some(l) = self.location.as_deref() {
            let allowed: &[Location] = if which == "motor" {
                &[Location::Motor]
            } else {
                &[Location::TransmissionOutput, Location::Wheel]
            };
            p.location =
                *allowed
                    .iter()
                    .find(|a| a.name() == l)
                    .ok_or_else(|| ScenarioError::Form {
                        path: path("location"),
                        message: format!(
                            "unknown location {l:?}; the {which} pickup sits on: {}",
                            allowed
                                .iter()
                                .map(|a| a.name())
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    })?;
        }
        if let Some(n) = self.pulses_per_rev {
            // Checked here as an integer; the range is the estimator's.
            let range = powershift_control::estimator::SensorModel::PULSES_RANGE;
            if !range.contains(n as f64) {
                return Err(ScenarioError::NotAllowed {
                    path: path("pulses_per_rev"),
                    value: n as f64,
                    allowed: format!("{range} (whole teeth; 0 for an ideal reading)"),
                });
            }
            p.pulses_per_rev = n as u32;
        }
        if let Some(m) = self.method.as_deref() {
            p.method = match m {
                "pulse-period" => Method::PulsePeriod,
                "counting" => Method::Counting,
                o => {
                    return Err(ScenarioError::Form {
                        path: path("method"),
                        message: format!(
                            "unknown method {o:?}; the methods are: pulse-period, counting"
                        ),
                    });
                }
            };
        }
        let set = |v: Option<f64>, f: &mut f64| {
            if let Some(v) = v {
                *f = v;
            }
        };
        set(self.timer_resolution_s, &mut p.timer_resolution_s);
        set(self.noise_rad_s, &mut p.noise_rad_s);
        set(self.tooth_error_rel, &mut p.tooth_error_rel);
        set(self.latency_s, &mut p.latency_s);
        Ok(())
    }
}

/// The pickups as JSON (the `sensors` of a resolved scenario).
pub(super) fn to_json(s: &SensorsSpec) -> serde_json::Value {
    let pickup = |p: &PickupSpec| {
        serde_json::json!({
            "location": p.location.name(),
            "pulses_per_rev": p.pulses_per_rev,
            "method": match p.method {
                Method::PulsePeriod => "pulse-period",
                Method::Counting => "counting",
            },
            "timer_resolution_s": p.timer_resolution_s,
            "noise_rad_s": p.noise_rad_s,
            "tooth_error_rel": p.tooth_error_rel,
            "latency_s": p.latency_s,
        })
    };
    serde_json::json!({
        "ideal": s.is_ideal(),
        "seed": s.seed,
        "motor": pickup(&s.motor),
        "output": pickup(&s.output),
    })
}
