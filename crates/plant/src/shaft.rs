//! The driveline's torsional compliance between the final drive and the vehicle: where its
//! stiffness, damping and gear-side inertia come from, and its first torsional mode.
//!
//! The compliant model (module `compliant`) puts a torsional spring `k_s` and damper `d_s`,
//! referred to the wheels, between the gear train (rigid, inertia `J_g` at the wheels, plus
//! the motor's `J_m R_k²` through a stuck clutch) and the vehicle (`J_v = m r² + J_wheels`).
//! The shaft torque is `T_s = k_s φ + d_s (w_g - w_v)`, with the twist `φ = ∫ (w_g - w_v) dt`.
//!
//! # Derivation of the presets' values ([`ShaftGeometry`])
//!
//! Every compliance from the final drive to the road is referred to the wheels by the square
//! of the ratio between its speed and the wheels' (a shaft turning `n` times faster than the
//! wheels with stiffness `k` has `k n²` at the wheels), and they add in series:
//!
//! `1/k_s = 1/(n_p k_p i_f²) + 1/(n_h k_h i_hub²) + 1/(n_t k_t)`
//!
//! * propeller shafts (gearbox to each axle), hollow, `k_p = G π (D⁴ - d⁴) / (32 L)`, turning
//!   at `i_f` times the wheels;
//! * half shafts (differential to hub), solid, `k_h = G π d⁴ / (32 L)`, turning at the hub
//!   reduction `i_hub` times the wheels;
//! * tyres, `k_t = c_x r²`, `c_x` the tyre's longitudinal stiffness between rim and contact
//!   patch.
//!
//! The torsion of a circular shaft, `k = G J_p / L` with `J_p = π d⁴ / 32`, and the shear
//! modulus of steel `G = 79.3 GPa` are from Budynas and Nisbett, *Shigley's Mechanical
//! Engineering Design* (torsion, and the table of physical constants of materials). The
//! two-mass structure (inertias connected by a damped shaft flexibility, the lowest mode
//! being the one that matters for control) is Kiencke and Nielsen, *Automotive Control
//! Systems*, chapter "Driveline Control", after Pettersson's measurements on a heavy truck.
//! The geometry of the 10 t wheel loader is an assumption, stated on each field of
//! [`ShaftGeometry::wheel_loader_10t`]; the other presets scale it by geometric similarity
//! ([`ShaftGeometry::scaled`]).

use crate::params::{Gear, MachineParams};
use core::f64::consts::PI;

/// The driveline between the final drive and the road: what its stiffness, damping and
/// gear-side inertia are derived from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShaftGeometry {
    /// Shear modulus of the shafts' steel \[Pa\].
    pub shear_modulus_pa: f64,
    /// Number of propeller shafts (one per driven axle).
    pub prop_shafts: f64,
    /// Propeller shaft tube outer diameter \[m\].
    pub prop_outer_diameter_m: f64,
    /// Propeller shaft tube wall thickness \[m\].
    pub prop_wall_m: f64,
    /// Propeller shaft length \[m\].
    pub prop_length_m: f64,
    /// Ratio of the planetary hub reductions; the differentials' ratio is `i_final / i_hub`.
    pub hub_ratio: f64,
    /// Number of half shafts.
    pub half_shafts: f64,
    /// Half shaft diameter \[m\].
    pub half_diameter_m: f64,
    /// Half shaft length \[m\].
    pub half_length_m: f64,
    /// Number of driven tyres.
    pub tyres: f64,
    /// Longitudinal stiffness of one tyre between rim and contact patch `c_x` \[N/m\].
    pub tyre_longitudinal_n_per_m: f64,
    /// Inertia of the parts turning at the propeller shafts' speed (`i_final` times the
    /// wheels): output gears and shaft, the clutches' driven halves and the input pinions
    /// referred there, propeller shafts, flanges \[kg·m²\].
    pub j_output_kg_m2: f64,
    /// Inertia of the parts turning at the hub reductions' input speed (`i_hub` times the
    /// wheels): crown wheels, differentials, half shafts, sun gears \[kg·m²\].
    pub j_hub_input_kg_m2: f64,
    /// Damping ratio of the first torsional mode in gear 2, from which `d_s` is set.
    pub damping_ratio: f64,
}

impl ShaftGeometry {
    /// The 10 t wheel loader's driveline (assumptions; the paper gives none of it):
    ///
    /// * two propeller shafts (front and rear axle), steel tubes 90 mm × 4 mm, 1.0 m long;
    /// * planetary hub reductions of 4.8, so that the paper's `i_final = 15.429` is a
    ///   differential of 3.214 times the hub (wheel-loader axles have hub reductions of 4 to 6);
    /// * four solid half shafts of 50 mm, 0.75 m long (the half track of a 2.3 m wide axle
    ///   less the differential and the hub);
    /// * four 17.5R25 tyres with a longitudinal stiffness of 4e5 N/m between rim and contact
    ///   patch, about half the vertical stiffness of such a tyre at its working pressure;
    /// * 0.4 kg·m² at the propeller shafts' speed (two output gears of about 0.25 m, 0.25 kg·m²;
    ///   the pinions and the clutches' driven halves referred there, 0.1; shafts and flanges,
    ///   0.05) and 0.3 kg·m² at the hub's input (crown wheels, differentials, half shafts, sun
    ///   gears);
    /// * damping ratio 0.1 in gear 2: the shuffle of a heavy driveline is lightly damped
    ///   (Kiencke and Nielsen's measured truck oscillations decay over several periods).
    pub const fn wheel_loader_10t() -> Self {
        Self {
            shear_modulus_pa: 79.3e9,
            prop_shafts: 2.0,
            prop_outer_diameter_m: 0.090,
            prop_wall_m: 0.004,
            prop_length_m: 1.0,
            hub_ratio: 4.8,
            half_shafts: 4.0,
            half_diameter_m: 0.050,
            half_length_m: 0.75,
            tyres: 4.0,
            tyre_longitudinal_n_per_m: 4.0e5,
            j_output_kg_m2: 0.4,
            j_hub_input_kg_m2: 0.3,
            damping_ratio: 0.1,
        }
    }

    /// The 10 t driveline scaled to a machine of `mass_kg` by geometric similarity, with the
    /// length scale `λ = (m / 9450 kg)^(1/3)` of [`MachineParams::scaled`]: every length ×λ
    /// (so each shaft's stiffness `∝ d⁴/L` goes ×λ³), the tyre's longitudinal stiffness ×λ (an
    /// elastic body at the same pressure) and with its radius² its torsional stiffness ×λ³,
    /// inertias at their own speed ×λ⁵; the hub ratio and the damping ratio are kept.
    pub fn scaled(mass_kg: f64) -> Self {
        let b = Self::wheel_loader_10t();
        let l = libm::cbrt(mass_kg / MachineParams::wheel_loader_10t().mass_kg);
        let l5 = l * l * l * l * l;
        Self {
            prop_outer_diameter_m: b.prop_outer_diameter_m * l,
            prop_wall_m: b.prop_wall_m * l,
            prop_length_m: b.prop_length_m * l,
            half_diameter_m: b.half_diameter_m * l,
            half_length_m: b.half_length_m * l,
            tyre_longitudinal_n_per_m: b.tyre_longitudinal_n_per_m * l,
            j_output_kg_m2: b.j_output_kg_m2 * l5,
            j_hub_input_kg_m2: b.j_hub_input_kg_m2 * l5,
            ..b
        }
    }

    /// Stiffness of one propeller shaft at its own speed, `G π (D⁴ - d⁴) / (32 L)` \[N·m/rad\].
    pub fn prop_shaft_nm_per_rad(&self) -> f64 {
        let o = self.prop_outer_diameter_m;
        let i = o - 2.0 * self.prop_wall_m;
        self.shear_modulus_pa * PI * (o * o * o * o - i * i * i * i) / (32.0 * self.prop_length_m)
    }

    /// Stiffness of one half shaft at its own speed, `G π d⁴ / (32 L)` \[N·m/rad\].
    pub fn half_shaft_nm_per_rad(&self) -> f64 {
        let d = self.half_diameter_m;
        self.shear_modulus_pa * PI * d * d * d * d / (32.0 * self.half_length_m)
    }

    /// Torsional stiffness of one tyre, `c_x r²` \[N·m/rad\].
    pub fn tyre_nm_per_rad(&self, wheel_radius_m: f64) -> f64 {
        self.tyre_longitudinal_n_per_m * wheel_radius_m * wheel_radius_m
    }

    /// The three stiffnesses at the wheels, `[propeller shafts, half shafts, tyres]`, each
    /// category in parallel \[N·m/rad\].
    pub fn stiffness_parts_nm_per_rad(&self, p: &MachineParams) -> [f64; 3] {
        [
            self.prop_shafts * self.prop_shaft_nm_per_rad() * p.i_final * p.i_final,
            self.half_shafts * self.half_shaft_nm_per_rad() * self.hub_ratio * self.hub_ratio,
            self.tyres * self.tyre_nm_per_rad(p.wheel_radius_m),
        ]
    }

    /// The driveline's stiffness at the wheels, the three parts in series \[N·m/rad\].
    pub fn stiffness_nm_per_rad(&self, p: &MachineParams) -> f64 {
        let [a, b, c] = self.stiffness_parts_nm_per_rad(p);
        1.0 / (1.0 / a + 1.0 / b + 1.0 / c)
    }

    /// The gear train's inertia at the wheels, `j_output i_f² + j_hub_input i_hub²` \[kg·m²\].
    pub fn j_gear_kg_m2(&self, p: &MachineParams) -> f64 {
        self.j_output_kg_m2 * p.i_final * p.i_final
            + self.j_hub_input_kg_m2 * self.hub_ratio * self.hub_ratio
    }

    /// `p` with this compliant driveline: `k_s` and `J_g` from the geometry, and `d_s` such
    /// that the first torsional mode in gear 2 has [`Self::damping_ratio`].
    pub fn apply(&self, p: &MachineParams) -> MachineParams {
        let mut q = MachineParams {
            shaft_stiffness_nm_per_rad: self.stiffness_nm_per_rad(p),
            j_gear_kg_m2: self.j_gear_kg_m2(p),
            shaft_damping_nm_s_per_rad: 0.0,
            ..*p
        };
        let j_eq = TorsionalMode::of(&q, Gear::Second).map_or(0.0, |m| m.j_eq_kg_m2);
        q.shaft_damping_nm_s_per_rad =
            2.0 * self.damping_ratio * libm::sqrt(q.shaft_stiffness_nm_per_rad * j_eq);
        q
    }
}

/// The first torsional mode of the driveline with gear `k`'s clutch stuck: the two-mass
/// oscillator of the gear side `J_1 = J_g + eta J_m R_k²` (power flowing to the wheels) and
/// the vehicle `J_2 = J_v` on the shaft `k_s, d_s`.
///
/// The twist obeys `J_eq φ'' + d_s φ' + k_s φ = J_eq (eta R_k T_m / J_1 + T_v / J_2)` with
/// `J_eq = J_1 J_2 / (J_1 + J_2)`, so `w_n = sqrt(k_s / J_eq)`, `zeta = d_s / (2 sqrt(k_s
/// J_eq))`, `w_d = w_n sqrt(1 - zeta²)`. With the power flowing back from the wheels `eta`
/// becomes `1/eta` ([`TorsionalMode::with_efficiency`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TorsionalMode {
    /// Gear-side inertia at the wheels `J_1` \[kg·m²\].
    pub j_gear_side_kg_m2: f64,
    /// Vehicle-side inertia at the wheels `J_2` \[kg·m²\].
    pub j_vehicle_kg_m2: f64,
    /// Reduced inertia `J_eq` \[kg·m²\].
    pub j_eq_kg_m2: f64,
    /// `k_s` \[N·m/rad\].
    pub stiffness_nm_per_rad: f64,
    /// `d_s` \[N·m·s/rad\].
    pub damping_nm_s_per_rad: f64,
    /// Undamped natural frequency `w_n` \[rad/s\].
    pub omega_n_rad_s: f64,
    /// Damping ratio `zeta`.
    pub damping_ratio: f64,
}

impl TorsionalMode {
    /// The mode of machine `p` in `gear` with power flowing to the wheels; `None` for a rigid
    /// driveline.
    pub fn of(p: &MachineParams, gear: Gear) -> Option<Self> {
        Self::with_efficiency(p, gear, p.eta)
    }

    /// The mode with the torque ratio's efficiency `e` in the reflected motor inertia (`eta`
    /// forward, `1/eta` backward); `None` for a rigid driveline.
    pub fn with_efficiency(p: &MachineParams, gear: Gear, e: f64) -> Option<Self> {
        if !p.is_compliant() {
            return None;
        }
        let r = p.total_ratio(gear);
        let j1 = p.j_gear_kg_m2 + e * p.j_m_kg_m2 * r * r;
        let j2 = p.j_v_kg_m2();
        let j_eq = j1 * j2 / (j1 + j2);
        let k = p.shaft_stiffness_nm_per_rad;
        let d = p.shaft_damping_nm_s_per_rad;
        Some(Self {
            j_gear_side_kg_m2: j1,
            j_vehicle_kg_m2: j2,
            j_eq_kg_m2: j_eq,
            stiffness_nm_per_rad: k,
            damping_nm_s_per_rad: d,
            omega_n_rad_s: libm::sqrt(k / j_eq),
            damping_ratio: d / (2.0 * libm::sqrt(k * j_eq)),
        })
    }

    /// Undamped natural frequency \[Hz\].
    pub fn frequency_hz(&self) -> f64 {
        self.omega_n_rad_s / (2.0 * PI)
    }

    /// Damped natural frequency `w_d = w_n sqrt(1 - zeta²)` \[rad/s\] (0 when overdamped).
    pub fn omega_d_rad_s(&self) -> f64 {
        self.omega_n_rad_s * libm::sqrt((1.0 - self.damping_ratio * self.damping_ratio).max(0.0))
    }

    /// Decay rate of the envelope `zeta w_n` \[1/s\].
    pub fn decay_rate_per_s(&self) -> f64 {
        self.damping_ratio * self.omega_n_rad_s
    }
}

/// The local mode of the gear train alone on the shaft while both clutches slip: `J_g`
/// against `J_v`, `w = sqrt(k_s (1/J_g + 1/J_v))` \[rad/s\]; the highest frequency of the
/// compliant model, which the integration step must resolve. `None` for a rigid driveline.
pub fn slipping_mode_rad_s(p: &MachineParams) -> Option<f64> {
    p.is_compliant().then(|| {
        libm::sqrt(p.shaft_stiffness_nm_per_rad * (1.0 / p.j_gear_kg_m2 + 1.0 / p.j_v_kg_m2()))
    })
}

/// Shaft torque `T_s = k_s φ + d_s (w_g - w_v)` of machine `p` at twist `twist_rad` with the
/// gear side at `omega_g` and the vehicle at `omega_v` (both at the wheels) \[N·m\].
#[inline]
pub fn shaft_torque_nm(p: &MachineParams, twist_rad: f64, omega_g: f64, omega_v: f64) -> f64 {
    p.shaft_stiffness_nm_per_rad * twist_rad + p.shaft_damping_nm_s_per_rad * (omega_g - omega_v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shaft_formulas_against_hand_values() {
        let g = ShaftGeometry::wheel_loader_10t();
        // 50 mm solid, 0.75 m: J_p = pi 0.05^4 / 32 = 6.136e-7 m^4, k = 79.3e9 J_p / 0.75.
        let jp = PI * 0.05f64.powi(4) / 32.0;
        assert!((jp - 6.1359e-7).abs() < 1e-10);
        assert!((g.half_shaft_nm_per_rad() - 79.3e9 * jp / 0.75).abs() < 1e-6);
        // Tube 90 x 4: inner 82 mm.
        let jt = PI * (0.09f64.powi(4) - 0.082f64.powi(4)) / 32.0;
        assert!((g.prop_shaft_nm_per_rad() - 79.3e9 * jt / 1.0).abs() < 1e-6);
        // Series of the three at the wheels is below the smallest.
        let p = MachineParams::wheel_loader_10t();
        let parts = g.stiffness_parts_nm_per_rad(&p);
        let k = g.stiffness_nm_per_rad(&p);
        assert!(k < parts.iter().cloned().fold(f64::INFINITY, f64::min));
        let inv: f64 = parts.iter().map(|c| 1.0 / c).sum();
        assert!((k * inv - 1.0).abs() < 1e-12);
    }

    #[test]
    fn scaling_to_the_same_mass_is_the_identity_and_stiffness_goes_with_mass() {
        let b = ShaftGeometry::wheel_loader_10t();
        let s = ShaftGeometry::scaled(9450.0);
        assert!((s.half_diameter_m - b.half_diameter_m).abs() < 1e-15);
        // Each shaft's d^4/L and the tyre's c_x r^2 scale with l^3 = m / m0.
        let s2 = ShaftGeometry::scaled(2.0 * 9450.0);
        let ratio = s2.half_shaft_nm_per_rad() / b.half_shaft_nm_per_rad();
        assert!((ratio - 2.0).abs() < 1e-12);
    }

    #[test]
    fn applied_damping_gives_the_stated_ratio_in_gear_2() {
        let g = ShaftGeometry::wheel_loader_10t();
        let q = g.apply(&MachineParams::wheel_loader_10t());
        q.validate().unwrap();
        let m = TorsionalMode::of(&q, Gear::Second).unwrap();
        assert!((m.damping_ratio - 0.1).abs() < 1e-12);
        // Gear 1 reflects more motor inertia: lower frequency, lower damping ratio.
        let m1 = TorsionalMode::of(&q, Gear::First).unwrap();
        assert!(m1.omega_n_rad_s < m.omega_n_rad_s && m1.damping_ratio < m.damping_ratio);
        assert!(TorsionalMode::of(&MachineParams::wheel_loader_10t(), Gear::First).is_none());
    }
}
