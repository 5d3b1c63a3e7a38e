//! Machine parameters of the HST + DCT drivetrain, their units, sources and allowed ranges.
//!
//! Every field carries its SI unit in its name. The table [`FIELDS`] lists each field with its
//! unit, its allowed range and a one-line description; scenario files, `--set` overrides, the
//! run summary and the docs are all driven from it, so a parameter is declared once.
//!
//! The preset [`MachineParams::wheel_loader_10t`] is the paper's 10 t wheel loader (Table
//! "Vehicle model parameters"). The paper gives no motor limits and no clutch clamp capacity;
//! the values chosen here are documented on each field as assumptions.

use core::fmt;

pub use crate::range::{Range, RangeError, ShownValue};

/// Parameters of one machine: motor, clutches, gears, final drive, vehicle.
///
/// Defaults are those of [`MachineParams::wheel_loader_10t`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MachineParams {
    /// Motor and primary shaft inertia `J_m` \[kg·m²\]. Paper: 1.5.
    pub j_m_kg_m2: f64,
    /// Vehicle mass `m_v` \[kg\]. Paper: 9450.
    pub mass_kg: f64,
    /// Dynamic wheel radius `r` \[m\]. Paper: 0.615.
    pub wheel_radius_m: f64,
    /// Rotating inertia referred to the wheels on top of `m r²` \[kg·m²\]. Paper: 0
    /// (its `J_v = 3574.2` equals `m r²`).
    pub j_wheels_kg_m2: f64,
    /// Aerodynamic drag coefficient `c_w` \[-\]. Paper: 0.8.
    pub drag_coefficient: f64,
    /// Aerodynamic reference area `A_v` \[m²\]. Paper: 0.8.
    pub frontal_area_m2: f64,
    /// Air density `rho_air` \[kg/m³\]. Paper: 1.293.
    pub air_density_kg_m3: f64,
    /// Ratio of gear 1 `i_1` \[-\]. Paper: 3.74.
    pub i_1: f64,
    /// Ratio of gear 2 `i_2` \[-\]. Paper: 1.5.
    pub i_2: f64,
    /// Final drive ratio `i_final` \[-\]. Paper: 15.429.
    pub i_final: f64,
    /// Final drive efficiency `eta` \[-\], a constant factor as in the paper's eq. cp4_td. Paper: 0.9.
    pub eta: f64,
    /// Motor torque actuator time constant `theta_m` \[s\]. Paper: 0.08.
    pub theta_m_s: f64,
    /// Clutch 1 capacity actuator time constant `theta_c1` \[s\]. Paper: 0.04.
    pub theta_c1_s: f64,
    /// Clutch 2 capacity actuator time constant `theta_c2` \[s\]. Paper: 0.04.
    pub theta_c2_s: f64,
    /// Motor torque limit \[N·m\]. Assumption: 1000, a 160 cm³ bent-axis motor at 400 bar
    /// gives `160e-6 m³ · 400e5 Pa / 2π ≈ 1019 N·m`.
    pub motor_torque_max_nm: f64,
    /// Motor shaft power limit \[W\]. Assumption: 120 kW, the engine power of a 10 t wheel
    /// loader, which bounds the hydrostatic power (transmission losses upstream of the motor
    /// are not modelled separately; with 0.9 of it, 108 kW, the paper's upshift at 10 kN·m is
    /// power-bounded, which the controller reports).
    pub motor_power_max_w: f64,
    /// Motor speed limit \[rad/s\]. Assumption: 418.9 (4000 rpm), between the maximum-displacement
    /// and the reduced-displacement speed limits of a 160 cm³ bent-axis motor. It gives 4.5 m/s
    /// in gear 1 and 11 m/s (40 km/h) in gear 2. The plant reports overspeed; it does not clip.
    pub motor_speed_max_rad_s: f64,
    /// Clutch clamp capacity, the largest capacity either clutch can be commanded to \[N·m\].
    /// Assumption: 1500, 1.5 times the motor torque limit, a usual safety factor for a wet clutch
    /// on the motor shaft.
    pub clutch_capacity_max_nm: f64,
    /// Static over kinetic friction ratio of both clutches \[-\]; a stuck clutch holds up to this
    /// times its capacity. Default 1 (no stiction peak).
    pub static_kinetic_ratio: f64,
    /// Gain from clutch 1's capacity actuator state to its real capacity \[-\] (friction
    /// coefficient error). Default 1.
    pub clutch1_gain: f64,
    /// Gain from clutch 2's capacity actuator state to its real capacity \[-\]. Default 1.
    pub clutch2_gain: f64,
    /// Gravitational acceleration \[m/s²\]. Default 9.81.
    pub gravity_m_s2: f64,
    /// Service brake capacity, the largest brake torque at the wheels \[N·m\] (all wheels
    /// together). Assumption: 29 000, a deceleration of 5 m/s² (about half a g) of the 10 t
    /// machine on the flat, `m · 5 m/s² · r`. 0 is a machine without a brake the controller
    /// can ask for.
    pub brake_torque_max_nm: f64,
    /// Service brake actuator time constant `theta_b` \[s\]. Assumption: 0.1, a hydraulic
    /// wet multi-disc brake with its accumulator charged.
    pub theta_b_s: f64,
    /// Torsional stiffness `k_s` of the driveline between the final drive and the vehicle,
    /// referred to the wheels, all driven wheels together \[N·m/rad\]: propeller shafts, half
    /// shafts and tyres in series (`shaft::ShaftGeometry` derives it). 0 is the rigid
    /// driveline of the paper, and then the two fields below are not used. Presets: 0; their
    /// compliant variant (`presets::Preset::compliant`) from the derivation.
    pub shaft_stiffness_nm_per_rad: f64,
    /// Viscous damping `d_s` in parallel with the stiffness, referred to the wheels
    /// \[N·m·s/rad\]. Presets: 0; their compliant variant: a damping ratio of 0.1 of the first
    /// torsional mode in gear 2 (an assumption, `shaft::ShaftGeometry::damping_ratio`).
    pub shaft_damping_nm_s_per_rad: f64,
    /// Inertia of the gear train downstream of the clutches (gears, output shaft, propeller
    /// shafts, differentials) referred to the wheels, on the gearbox side of the compliance
    /// `J_g` \[kg·m²\]. The rigid model (the paper's) neglects it; it must be `> 0` when the
    /// driveline is compliant. Presets: 0; their compliant variant from the derivation.
    pub j_gear_kg_m2: f64,
}

impl Default for MachineParams {
    fn default() -> Self {
        Self::wheel_loader_10t()
    }
}

impl MachineParams {
    /// The paper's 10 t wheel loader (preset `wheel-loader-10t`).
    pub const fn wheel_loader_10t() -> Self {
        Self {
            j_m_kg_m2: 1.5,
            mass_kg: 9450.0,
            wheel_radius_m: 0.615,
            j_wheels_kg_m2: 0.0,
            drag_coefficient: 0.8,
            frontal_area_m2: 0.8,
            air_density_kg_m3: 1.293,
            i_1: 3.74,
            i_2: 1.5,
            i_final: 15.429,
            eta: 0.9,
            theta_m_s: 0.08,
            theta_c1_s: 0.04,
            theta_c2_s: 0.04,
            motor_torque_max_nm: 1000.0,
            motor_power_max_w: 120_000.0,
            motor_speed_max_rad_s: 418.879_020_478_639_1,
            clutch_capacity_max_nm: 1500.0,
            static_kinetic_ratio: 1.0,
            clutch1_gain: 1.0,
            clutch2_gain: 1.0,
            gravity_m_s2: 9.81,
            brake_torque_max_nm: 29_000.0,
            theta_b_s: 0.1,
            shaft_stiffness_nm_per_rad: 0.0,
            shaft_damping_nm_s_per_rad: 0.0,
            j_gear_kg_m2: 0.0,
        }
    }

    /// Whether the driveline is compliant (`shaft_stiffness_nm_per_rad > 0`); 0 is the rigid
    /// model of the paper.
    #[inline]
    pub fn is_compliant(&self) -> bool {
        self.shaft_stiffness_nm_per_rad > 0.0
    }

    /// Whether field `name` takes part in this machine's model: the shaft's fields
    /// ([`SHAFT_FIELDS`]) only in a compliant driveline. The resolved scenario lists only these.
    pub fn uses_field(&self, name: &str) -> bool {
        self.is_compliant() || !SHAFT_FIELDS.contains(&name)
    }

    /// A machine of mass `mass_kg` scaled from the paper's 10 t wheel loader by documented laws:
    ///
    /// * wheel radius `∝ m^(1/3)` (geometric similarity), frontal area `∝ m^(2/3)`;
    /// * motor torque limit from its displacement `V` at 400 bar, `V Δp / 2π` (rounded down to
    ///   the nearest 10 N·m), motor speed limit as given (smaller motors turn faster), motor
    ///   inertia `∝ V^(5/3)` (a bent-axis motor's rotating group, similar in shape);
    /// * motor power limit: the engine power given;
    /// * clutch clamp capacity 1.5 times the motor torque limit, as for the 10 t machine;
    /// * gear ratios and final drive efficiency kept; final drive ratio chosen so that the
    ///   motor's speed limit gives 11 m/s (40 km/h) in gear 2, as in the 10 t machine;
    /// * actuator time constants kept (the paper's, which its algorithm claims not to need
    ///   faster);
    /// * service brake capacity `∝ m r`, the same deceleration as the 10 t machine's.
    pub fn scaled(mass_kg: f64, power_w: f64, displacement_cm3: f64, speed_max_rpm: f64) -> Self {
        let base = Self::wheel_loader_10t();
        let ratio_m = mass_kg / base.mass_kg;
        let r = base.wheel_radius_m * libm::cbrt(ratio_m);
        let torque =
            libm::floor(displacement_cm3 * 1e-6 * 400e5 / core::f64::consts::TAU / 10.0) * 10.0;
        let w_max = speed_max_rpm * core::f64::consts::TAU / 60.0;
        Self {
            j_m_kg_m2: base.j_m_kg_m2 * libm::pow(displacement_cm3 / 160.0, 5.0 / 3.0),
            mass_kg,
            wheel_radius_m: r,
            frontal_area_m2: base.frontal_area_m2 * libm::pow(ratio_m, 2.0 / 3.0),
            i_final: w_max * r / (base.i_2 * 11.0),
            motor_torque_max_nm: torque,
            motor_power_max_w: power_w,
            motor_speed_max_rad_s: w_max,
            clutch_capacity_max_nm: 1.5 * torque,
            brake_torque_max_nm: base.brake_torque_max_nm * ratio_m * r / base.wheel_radius_m,
            ..base
        }
    }

    /// Equivalent vehicle inertia at the wheels `J_v = m r² + J_wheels` \[kg·m²\].
    pub fn j_v_kg_m2(&self) -> f64 {
        self.mass_kg * self.wheel_radius_m * self.wheel_radius_m + self.j_wheels_kg_m2
    }

    /// Total ratio of gear `k` (1 or 2) from motor to wheels, `R_k = i_k · i_final`.
    pub fn total_ratio(&self, gear: Gear) -> f64 {
        self.gear_ratio(gear) * self.i_final
    }

    /// Ratio `i_k` of gear `k`.
    pub fn gear_ratio(&self, gear: Gear) -> f64 {
        match gear {
            Gear::First => self.i_1,
            Gear::Second => self.i_2,
        }
    }

    /// Time constant of clutch `k`'s capacity actuator.
    pub fn theta_c_s(&self, gear: Gear) -> f64 {
        match gear {
            Gear::First => self.theta_c1_s,
            Gear::Second => self.theta_c2_s,
        }
    }

    /// Checks every field against its range in [`FIELDS`] and the cross-field rules
    /// (gear 1 is the lower gear: `i_1 > i_2`).
    pub fn validate(&self) -> Result<(), ParamError> {
        for f in FIELDS {
            let v = (f.get)(self);
            if !f.range.contains(v) {
                return Err(ParamError::OutOfRange(RangeError {
                    field: f.name,
                    value: v,
                    range: f.range,
                }));
            }
        }
        if !self.is_compliant() && self.shaft_damping_nm_s_per_rad > 0.0 {
            return Err(ParamError::Relation {
                field: "shaft_damping_nm_s_per_rad",
                value: self.shaft_damping_nm_s_per_rad,
                rule: "a shaft damping needs a shaft stiffness: shaft_stiffness_nm_per_rad = 0 is \
                       the rigid driveline",
            });
        }
        if self.is_compliant() && self.j_gear_kg_m2 <= 0.0 {
            return Err(ParamError::Relation {
                field: "j_gear_kg_m2",
                value: self.j_gear_kg_m2,
                rule: "a compliant driveline (shaft_stiffness_nm_per_rad > 0) needs the gear-side \
                       inertia j_gear_kg_m2 > 0",
            });
        }
        if self.i_1 <= self.i_2 {
            return Err(ParamError::Relation {
                field: "i_2",
                value: self.i_2,
                rule: "gear 2 must be the higher gear: i_2 < i_1",
            });
        }
        Ok(())
    }

    /// Looks a field up by name in [`FIELDS`].
    pub fn field(name: &str) -> Option<&'static Field> {
        FIELDS.iter().find(|f| f.name == name)
    }
}

/// One of the two gears of the dual-clutch transmission. Clutch `k` engages gear `k`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Gear {
    /// Gear 1, the low gear, engaged by clutch 1.
    First,
    /// Gear 2, the high gear, engaged by clutch 2.
    Second,
}

impl Gear {
    /// Both gears in order.
    pub const ALL: [Gear; 2] = [Gear::First, Gear::Second];

    /// Gear from its number (1 or 2).
    pub const fn from_number(n: i64) -> Option<Gear> {
        match n {
            1 => Some(Gear::First),
            2 => Some(Gear::Second),
            _ => None,
        }
    }

    /// The gear's number, 1 or 2.
    pub const fn number(self) -> u8 {
        match self {
            Gear::First => 1,
            Gear::Second => 2,
        }
    }

    /// Index of the gear and of its clutch in two-element arrays (0 or 1).
    pub const fn index(self) -> usize {
        match self {
            Gear::First => 0,
            Gear::Second => 1,
        }
    }

    /// The other gear.
    pub const fn other(self) -> Gear {
        match self {
            Gear::First => Gear::Second,
            Gear::Second => Gear::First,
        }
    }
}

/// A parameter that failed validation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ParamError {
    /// A value outside its allowed range, or not finite (the field named as in [`FIELDS`]).
    OutOfRange(RangeError),
    /// A value that breaks a rule relating two fields.
    Relation {
        /// Field name as in [`FIELDS`].
        field: &'static str,
        /// The rejected value.
        value: f64,
        /// The rule.
        rule: &'static str,
    },
}

impl core::error::Error for ParamError {
    fn source(&self) -> Option<&(dyn core::error::Error + 'static)> {
        match self {
            ParamError::OutOfRange(e) => Some(e),
            ParamError::Relation { .. } => None,
        }
    }
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ParamError::OutOfRange(e) => e.fmt(f),
            ParamError::Relation { field, value, rule } => {
                let value = ShownValue(*value);
                write!(f, "{field} = {value} breaks the rule: {rule}")
            }
        }
    }
}

/// Description of one field of [`MachineParams`].
#[derive(Clone, Copy)]
pub struct Field {
    /// Field name, also the scenario key under `[machine]`.
    pub name: &'static str,
    /// SI unit.
    pub unit: &'static str,
    /// Allowed values.
    pub range: Range,
    /// What it is and where its value comes from.
    pub doc: &'static str,
    /// Reads the field.
    pub get: fn(&MachineParams) -> f64,
    /// Writes the field.
    pub set: fn(&mut MachineParams, f64),
}

impl fmt::Debug for Field {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Field")
            .field("name", &self.name)
            .field("unit", &self.unit)
            .finish()
    }
}

macro_rules! fields {
    ($( $name:ident, $unit:literal, $range:expr, $doc:literal; )*) => {
        /// Every field of [`MachineParams`] with its unit, range and description, in a fixed order.
        pub const FIELDS: &[Field] = &[
            $( Field {
                name: stringify!($name),
                unit: $unit,
                range: $range,
                doc: $doc,
                get: |p| p.$name,
                set: |p, v| p.$name = v,
            }, )*
        ];
    };
}

fields! {
    j_m_kg_m2, "kg m^2", Range::open_closed(0.0, 1e3), "motor and primary shaft inertia J_m";
    mass_kg, "kg", Range::open_closed(0.0, 1e6), "vehicle mass m_v";
    wheel_radius_m, "m", Range::open_closed(0.0, 5.0), "dynamic wheel radius r";
    j_wheels_kg_m2, "kg m^2", Range::closed(0.0, 1e6), "rotating inertia at the wheels on top of m r^2";
    drag_coefficient, "-", Range::closed(0.0, 5.0), "aerodynamic drag coefficient c_w";
    frontal_area_m2, "m^2", Range::closed(0.0, 100.0), "aerodynamic reference area A_v";
    air_density_kg_m3, "kg/m^3", Range::closed(0.0, 5.0), "air density rho_air";
    i_1, "-", Range::open_closed(0.0, 100.0), "ratio of gear 1";
    i_2, "-", Range::open_closed(0.0, 100.0), "ratio of gear 2";
    i_final, "-", Range::open_closed(0.0, 200.0), "final drive ratio";
    eta, "-", Range::open_closed(0.0, 1.0), "final drive efficiency, a constant factor";
    theta_m_s, "s", Range::open_closed(0.0, 10.0), "motor torque actuator time constant theta_m";
    theta_c1_s, "s", Range::open_closed(0.0, 10.0), "clutch 1 capacity actuator time constant theta_c1";
    theta_c2_s, "s", Range::open_closed(0.0, 10.0), "clutch 2 capacity actuator time constant theta_c2";
    motor_torque_max_nm, "N m", Range::open_closed(0.0, 1e6), "motor torque limit (assumption)";
    motor_power_max_w, "W", Range::open_closed(0.0, 1e8), "motor shaft power limit (assumption)";
    motor_speed_max_rad_s, "rad/s", Range::open_closed(0.0, 1e4), "motor speed limit (assumption; reported, not clipped)";
    clutch_capacity_max_nm, "N m", Range::open_closed(0.0, 1e6), "clutch clamp capacity (assumption)";
    static_kinetic_ratio, "-", Range::closed(1.0, 3.0), "static over kinetic clutch friction ratio";
    clutch1_gain, "-", Range::open_closed(0.0, 3.0), "clutch 1 capacity gain (friction coefficient error)";
    clutch2_gain, "-", Range::open_closed(0.0, 3.0), "clutch 2 capacity gain (friction coefficient error)";
    gravity_m_s2, "m/s^2", Range::closed(0.0, 30.0), "gravitational acceleration";
    brake_torque_max_nm, "N m", Range::closed(0.0, 1e7), "service brake capacity at the wheels (assumption)";
    theta_b_s, "s", Range::open_closed(0.0, 10.0), "service brake actuator time constant theta_b (assumption)";
    shaft_stiffness_nm_per_rad, "N m/rad", Range::closed(0.0, 1e9), "driveline torsional stiffness k_s at the wheels, final drive to vehicle; 0 = rigid (derived: shaft::ShaftGeometry)";
    shaft_damping_nm_s_per_rad, "N m s/rad", Range::closed(0.0, 1e8), "driveline torsional damping d_s at the wheels (assumption: damping ratio 0.1 in gear 2)";
    j_gear_kg_m2, "kg m^2", Range::closed(0.0, 1e6), "gear-train inertia at the wheels, gearbox side of k_s (derived: shaft::ShaftGeometry)";
}

/// The fields of the compliant driveline, used only when `shaft_stiffness_nm_per_rad > 0`.
pub const SHAFT_FIELDS: [&str; 3] = [
    "shaft_stiffness_nm_per_rad",
    "shaft_damping_nm_s_per_rad",
    "j_gear_kg_m2",
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_vehicle_inertia_is_m_r_squared() {
        // The paper's table lists J_v = 3574.2 kg m^2 beside m = 9450 kg and r = 615 mm.
        let p = MachineParams::wheel_loader_10t();
        assert!((p.j_v_kg_m2() - 3574.2).abs() < 0.1);
    }

    #[test]
    fn paper_total_ratios() {
        // Notes: R1 = 57.70, R2 = 23.14, ratio step 2.49.
        let p = MachineParams::wheel_loader_10t();
        assert!((p.total_ratio(Gear::First) - 57.70).abs() < 0.01);
        assert!((p.total_ratio(Gear::Second) - 23.14).abs() < 0.01);
    }

    #[test]
    fn preset_is_valid_and_every_field_round_trips() {
        let mut p = MachineParams::wheel_loader_10t();
        p.validate().unwrap();
        for (k, f) in FIELDS.iter().enumerate() {
            (f.set)(&mut p, 0.5 + k as f64);
            assert_eq!((f.get)(&p), 0.5 + k as f64, "{}", f.name);
        }
    }

    #[test]
    fn the_scaling_keeps_the_10t_machine() {
        // Scaling the 10 t machine to itself gives back its geometry and its top speed.
        let s = MachineParams::scaled(9450.0, 120_000.0, 160.0, 4000.0);
        let b = MachineParams::wheel_loader_10t();
        assert!((s.wheel_radius_m - b.wheel_radius_m).abs() < 1e-12);
        assert!((s.j_m_kg_m2 - b.j_m_kg_m2).abs() < 1e-12);
        // 160 cm3 at 400 bar is 1019 N m, which the 10 t preset rounds to 1000.
        assert!(
            (s.motor_torque_max_nm - b.motor_torque_max_nm).abs() <= 0.02 * b.motor_torque_max_nm
        );
        let top =
            |m: &MachineParams| m.motor_speed_max_rad_s * m.wheel_radius_m / (m.i_2 * m.i_final);
        assert!((top(&s) - 11.0).abs() < 1e-9 && (top(&b) - 11.0).abs() < 0.2);
    }

    #[test]
    fn out_of_range_names_field_value_and_range() {
        let mut p = MachineParams::wheel_loader_10t();
        p.eta = 1.2;
        let e = p.validate().unwrap_err();
        let msg = format!("{e}");
        assert_eq!(msg, "eta = 1.2 is outside the allowed range (0, 1]");
        // Far out of range, the value is shown in scientific notation, not in 301 digits.
        let far = MachineParams {
            eta: 1e300,
            ..MachineParams::wheel_loader_10t()
        };
        let msg = far.validate().unwrap_err().to_string();
        assert_eq!(msg, "eta = 1e300 is outside the allowed range (0, 1]");
        assert_eq!(ShownValue(-1e-9).to_string(), "-1e-9");
        assert_eq!(ShownValue(0.0).to_string(), "0");
        assert_eq!(ShownValue(0.02).to_string(), "0.02");
        p.eta = f64::NAN;
        assert!(p.validate().is_err());
    }
}
