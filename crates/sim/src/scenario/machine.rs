//! The `[machine]` section: a preset, its driveline (`driveline = "rigid"`, the default and
//! the paper's, or `"compliant"`, the preset's shaft derived from its geometry,
//! [`powershift_plant::Preset::compliant`]), then any of its parameters overridden by name,
//! checked by the parameters' own validation ([`MachineParams::validate`]).

use super::DEFAULT_PRESET;
use crate::error::ScenarioError;
use powershift_plant::{FIELDS, MachineParams, PRESETS, preset};

/// The preset's name and the machine of the `[machine]` table `t`.
pub(super) fn resolve(t: &toml::Table) -> Result<(String, MachineParams), ScenarioError> {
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
    let found = preset(&name).ok_or_else(|| ScenarioError::Form {
        path: "machine.preset".into(),
        message: format!(
            "unknown preset {name:?}; the presets are: {}",
            PRESETS
                .iter()
                .map(|p| p.name)
                .collect::<Vec<_>>()
                .join(", ")
        ),
    })?;
    let mut p = match t.get("driveline") {
        None => found.params(),
        Some(toml::Value::String(s)) if s == "rigid" => found.params(),
        Some(toml::Value::String(s)) if s == "compliant" => found.compliant(),
        Some(v) => {
            return Err(ScenarioError::Form {
                path: "machine.driveline".into(),
                message: format!(
                    "expected \"rigid\" (the paper's model) or \"compliant\" (the preset's \
                     shaft stiffness, damping and gear-side inertia), found {v}"
                ),
            });
        }
    };
    for (key, value) in t {
        if key == "preset" || key == "driveline" {
            continue;
        }
        let field = MachineParams::field(key).ok_or_else(|| ScenarioError::UnknownKey {
            path: format!("machine.{key}"),
            hint: format!(
                "; the machine keys are: preset, driveline, {}",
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
    p.validate().map_err(ScenarioError::of_machine)?;
    Ok((name, p))
}
