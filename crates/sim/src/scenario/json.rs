//! A resolved scenario as JSON: every value the run used, machine parameters included (the
//! `scenario` of `summary.json`, and `powershift check`).

use super::{ControllerKind, Scenario};
use powershift_plant::FIELDS;

impl Scenario {
    /// Every value the run used, machine parameters included, as JSON (keys in a fixed order).
    pub fn to_json(&self) -> serde_json::Value {
        let mut machine = serde_json::Map::new();
        machine.insert("preset".into(), self.machine_preset.clone().into());
        if self.machine.is_compliant() {
            machine.insert("driveline".into(), "compliant".into());
        }
        // The shaft's fields only where the driveline is compliant (the rigid model has none).
        for f in FIELDS.iter().filter(|f| self.machine.uses_field(f.name)) {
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
            "sensors": super::sensors::to_json(&self.sensors),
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

    fn controller_json(&self) -> serde_json::Value {
        let c = &self.controller;
        let mut m = serde_json::Map::new();
        m.insert("kind".into(), c.kind.name().into());
        m.insert("period_s".into(), c.period_s.into());
        m.insert("jitter_s".into(), c.jitter_s.into());
        match c.kind {
            ControllerKind::Paper => {
                c.insert_gammas(&mut m);
                m.insert("gain_error".into(), serde_json::json!(c.gain_error));
                if c.shaft_damping != Default::default() {
                    m.insert("shaft_damping".into(), c.shaft_damping.name().into());
                }
                if c.engagement != Default::default() {
                    m.insert("engagement".into(), c.engagement.name().into());
                }
            }
            ControllerKind::OpenLoop => {
                m.insert("overlap_s".into(), c.overlap_s.into());
                m.insert("overpressure".into(), c.overpressure.into());
            }
            ControllerKind::Hold => {
                m.insert("inertia_compensation".into(), c.inertia_compensation.into());
            }
            ControllerKind::Auto => {
                c.insert_gammas(&mut m);
                m.insert("gain_error".into(), serde_json::json!(c.gain_error));
                if c.shaft_damping != Default::default() {
                    m.insert("shaft_damping".into(), c.shaft_damping.name().into());
                }
                if c.engagement != Default::default() {
                    m.insert("engagement".into(), c.engagement.name().into());
                }
                m.insert("manager".into(), self.manager.to_json());
            }
        }
        serde_json::Value::Object(m)
    }
}

impl crate::scenario::ControllerSpec {
    /// `Γ2,1` and `Γ2,2` as the scenario resolves them: each scalar, or its map.
    fn insert_gammas(&self, m: &mut serde_json::Map<String, serde_json::Value>) {
        for (key, scalar, map) in [
            ("gamma_21", self.gamma_21, &self.gamma_21_map),
            ("gamma_22", self.gamma_22, &self.gamma_22_map),
        ] {
            match map {
                None => {
                    m.insert(key.into(), scalar.into());
                }
                Some(map) => {
                    m.insert(format!("{key}_map"), super::map::map_json(map));
                }
            }
        }
    }
}
