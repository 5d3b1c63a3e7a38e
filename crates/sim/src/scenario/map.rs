//! The `[controller.gamma_21_map]` and `[controller.gamma_22_map]` tables: the paper
//! controller's `Γ2,1` and `Γ2,2` as calibration maps over the demand and the vehicle speed at
//! a shift's request ([`powershift_control::calibration`]).

use crate::error::ScenarioError;
use powershift_control::calibration::{CalibrationMap, MapFields};
use powershift_plant::Range;
use serde::Deserialize;

/// A map as the file gives it: `values[i][j]` at `demand_nm[i]` and `speed_m_s[j]`.
#[derive(Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub(super) struct MapSection {
    demand_nm: Vec<f64>,
    speed_m_s: Vec<f64>,
    values: Vec<Vec<f64>>,
}

impl MapSection {
    /// The map at `controller.{key}` with its values in `range`, named under `fields`.
    pub(super) fn resolve(
        &self,
        key: &str,
        range: Range,
        fields: MapFields,
    ) -> Result<CalibrationMap, ScenarioError> {
        let n = self.speed_m_s.len();
        if self.values.len() != self.demand_nm.len() {
            return Err(ScenarioError::Form {
                path: format!("controller.{key}.values"),
                message: format!(
                    "{} rows; the table needs one row per demand breakpoint, and demand_nm has {}",
                    self.values.len(),
                    self.demand_nm.len()
                ),
            });
        }
        if let Some((i, row)) = self.values.iter().enumerate().find(|(_, r)| r.len() != n) {
            return Err(ScenarioError::Form {
                path: format!("controller.{key}.values[{i}]"),
                message: format!(
                    "{} values; a row needs one value per speed breakpoint, and speed_m_s has {n}",
                    row.len()
                ),
            });
        }
        let flat: Vec<f64> = self.values.concat();
        CalibrationMap::new(&self.demand_nm, &self.speed_m_s, &flat, range, fields).map_err(|e| {
            ScenarioError::Form {
                path: format!("controller.{}", e.field),
                message: e.to_string(),
            }
        })
    }
}

/// The map as a scenario file writes it (`powershift check`, the summary).
pub fn map_json(m: &CalibrationMap) -> serde_json::Value {
    let rows: Vec<Vec<f64>> = (0..m.demand_nm().len())
        .map(|i| m.row(i).to_vec())
        .collect();
    serde_json::json!({
        "demand_nm": m.demand_nm(),
        "speed_m_s": m.speed_m_s(),
        "values": rows,
    })
}
