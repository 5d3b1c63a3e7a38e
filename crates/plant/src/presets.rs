//! The named machine presets: each one's parameters (a rigid driveline, as in the paper) and
//! the geometry of its driveline from the final drive to the road, from which its compliant
//! variant is derived.

use crate::params::MachineParams;
use crate::shaft::ShaftGeometry;

/// A named machine preset.
#[derive(Debug, Clone, Copy)]
pub struct Preset {
    /// Name used in scenario files (`[machine] preset`).
    pub name: &'static str,
    /// What machine it is and where its values come from.
    pub description: &'static str,
    /// Makes its parameters.
    pub build: fn() -> MachineParams,
    /// The geometry of its driveline from the final drive to the road, from which its
    /// compliant variant is derived.
    pub shaft: fn() -> ShaftGeometry,
}

impl Preset {
    /// Its parameters (a rigid driveline, as in the paper).
    pub fn params(&self) -> MachineParams {
        (self.build)()
    }

    /// Its parameters with the compliant driveline derived from its geometry
    /// ([`ShaftGeometry::apply`]): stiffness, damping and gear-side inertia.
    pub fn compliant(&self) -> MachineParams {
        (self.shaft)().apply(&self.params())
    }
}

/// All machine presets.
pub const PRESETS: &[Preset] = &[
    Preset {
        name: "wheel-loader-10t",
        description: "the paper's 10 t wheel loader (its Table of vehicle parameters); motor limits \
                      and clutch clamp capacity are documented assumptions",
        build: MachineParams::wheel_loader_10t,
        shaft: ShaftGeometry::wheel_loader_10t,
    },
    Preset {
        name: "wheel-loader-5t",
        description: "a 5 t compact wheel loader, scaled from the 10 t one (see MachineParams::scaled): \
                      65 kW, 110 cm3 motor (700 N m, 4500 rpm)",
        build: || MachineParams::scaled(5000.0, 65_000.0, 110.0, 4500.0),
        shaft: || ShaftGeometry::scaled(5000.0),
    },
    Preset {
        name: "wheel-loader-18t",
        description: "an 18 t wheel loader, scaled from the 10 t one (see MachineParams::scaled): \
                      180 kW, 250 cm3 motor (1590 N m, 3500 rpm)",
        build: || MachineParams::scaled(18_000.0, 180_000.0, 250.0, 3500.0),
        shaft: || ShaftGeometry::scaled(18_000.0),
    },
    Preset {
        name: "telehandler-8t",
        description: "an 8 t telehandler, scaled from the 10 t wheel loader (see MachineParams::scaled): \
                      90 kW, 125 cm3 motor (790 N m, 4200 rpm)",
        build: || MachineParams::scaled(8000.0, 90_000.0, 125.0, 4200.0),
        shaft: || ShaftGeometry::scaled(8000.0),
    },
];

/// Finds a preset by name.
pub fn preset(name: &str) -> Option<&'static Preset> {
    PRESETS.iter().find(|p| p.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_preset_is_valid_rigid_and_compliant() {
        for p in PRESETS {
            p.params()
                .validate()
                .unwrap_or_else(|e| panic!("{}: {e}", p.name));
            let c = p.compliant();
            c.validate()
                .unwrap_or_else(|e| panic!("{} compliant: {e}", p.name));
            assert!(!p.params().is_compliant() && c.is_compliant());
        }
    }
}
