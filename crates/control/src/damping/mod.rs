//! The controller's side of drive-shaft compliance: the shaft in its model, a drive law that
//! does not feed the shuffle, the paper's rate constraint, and active damping through the
//! motor after lock-up.
//!
//! The compliant driveline (`docs/model.md`, "The compliant driveline") has a torsional spring
//! `k_s` and damper `d_s` between the gear train (`J_g`, plus `K_k J_m R_k` through a stuck
//! clutch, `K_k = eta R_k`) and the vehicle `J_v`: with clutch k stuck the twist obeys
//!
//! `φ'' + 2 zeta w_n φ' + w_n² φ = β T_m + T_v / J_v`,  `β = K_k / J_1`, `w_n² = k_s / J_eq`
//!
//! ([`powershift_plant::TorsionalMode`]). Three things change in the controller when its model
//! has a shaft ([`ShaftDamping`] chooses; with a rigid model nothing here runs):
//!
//! * **The drive law's load.** With compliance the drive torque at the wheels is the shaft
//!   torque `T_s`, and the rigid law's inertia term `J_m R_k â_v` (paper eq. cp4_tc1_desired)
//!   feeds the measured output acceleration, which now carries the shuffle, back into the motor:
//!   it cancels most of the gear side's inertia and, with the motor's lag, drives the mode
//!   unstable. The compliant law uses instead the acceleration the machine has when the shaft
//!   carries the demand, `a* = (T_d* - T̂_v)/J_v`, with the road load `T̂_v` from the shaft
//!   observer ([`observer`]); for `T_s = T_d*` in that motion the gear side needs
//!   `K_k T_m = T_d* + J_1 a*`, so
//!
//!   `T* = T_d* / K_k + (J_m R_k + J_g / K_k) a*`.
//!
//!   Nothing measured at the shuffle's frequency enters it.
//! * **Active damping** ([`ShaftDamping::Active`]; Pettersson, *Driveline Modeling and
//!   Principles for Speed Control and Gear-Shift Control*, Linköping licentiate thesis 564,
//!   1996: state feedback of the driveline's twist damps the shuffle). The motor target gets
//!   `- c_v φ̂'`, the observer's twist rate times a gain. The motor follows the drive law's led
//!   command `T_m' = T* + G (T* - T̂_m)` as a first-order lag of bandwidth `a = (1 + G)/theta_m`,
//!   so the loop is third order:
//!
//!   `s³ + (2 zeta w_n + a) s² + (2 zeta w_n a + w_n² + β a c_v) s + w_n² a = 0`.
//!
//!   Its sum of poles is `-(2 zeta w_n + a)` whatever `c_v`: the fastest decay all three
//!   modes can share is `σ = (2 zeta w_n + a)/3`. [`DampingDesign`] places them there, `-σ` and
//!   `-σ ± j ν`: matching the constant term gives `ν² = w_n² a / σ - σ²`, the `s` term
//!   `c_v = (2 σ² + w_n² a / σ - 2 zeta w_n a - w_n²) / (β a)`. For the 10 t machine
//!   (`a = 50 /s`) that is `σ = 18.6 /s` with the shuffle's damping ratio `0.40` in gear 2
//!   (from 0.10), `σ = 17.3 /s` and `0.62` in gear 1 (from 0.058). No twist feedback is
//!   used, so the shaft's stiffness and the static torque are the machine's own.
//! * **The paper's rate constraint** ([`ShaftDamping::RateLimit`], its outlook: "the changing
//!   rate of the control signal is required to be constrained ... to avoid the coincide between
//!   the excitation signal and the characteristic frequency"). A ramp of rate `r` into an
//!   oscillator of frequency `w_n` leaves a vibration of at most `2 r / w_n` (in the units of its
//!   static response) whatever the size of the step: the spectrum of the ramp's rate, a pulse
//!   of height `r` and length `Δ/r`, is `2 r |sin(w Δ/2r)| / w ≤ 2 r / w` at `w`. A bound of
//!   1 % of the demand would need `r = 0.01 w_n |T_d*| / 2`, a ramp of `2/(0.01 w_n)` = 7 s
//!   over the whole demand in gear 2 of the 10 t machine: no shift could use it. The spectrum
//!   has its zeros where the ramp lasts whole periods of the mode, `Δ/r = 2π n / w_n`, so the
//!   constraint is set to carry the whole demand in one period of the mode,
//!   `r = w_n |T_d*| / (2π)` ([`RateLimit`]): a step of the whole demand leaves no vibration in
//!   the undamped mode, a smaller step `Δ` at most `(|T_d*|/π) |sin(π Δ / |T_d*|)|`.
//!
//! [`ShaftDamping::Off`] is the default: the paper's controller as it was, with the rigid law,
//! to show the difference (a scenario selects a variant, `controller.shaft_damping`).

pub mod linalg;
pub mod observer;

use crate::Gear;
use crate::estimator::{Coupling, SensorModel};
pub use observer::{ShaftConstants, ShaftInputs, ShaftMode, ShaftObserver};
use powershift_plant::{MachineParams, TorsionalMode};

/// How the controller treats the drive shaft's compliance (when its model has one).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ShaftDamping {
    /// The paper's controller as it is: its rigid law, with its inertia term on the measured
    /// acceleration.
    #[default]
    Off,
    /// The compliant drive law, and the paper's rate constraint on the drive torque in gear.
    RateLimit,
    /// The compliant drive law with active damping of the shuffle through the motor.
    Active,
}

impl ShaftDamping {
    /// Every variant.
    pub const ALL: [ShaftDamping; 3] = [
        ShaftDamping::Off,
        ShaftDamping::RateLimit,
        ShaftDamping::Active,
    ];

    /// The name used in scenario files.
    pub const fn name(self) -> &'static str {
        match self {
            ShaftDamping::Off => "off",
            ShaftDamping::RateLimit => "rate-limit",
            ShaftDamping::Active => "active",
        }
    }

    /// The variant named `name`.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|d| d.name() == name)
    }
}

/// The active damping law in one gear (module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DampingDesign {
    /// Gain on the twist rate, motor torque per shaft twist rate `c_v` \[N·m·s/rad\].
    pub gain_nm_s_per_rad: f64,
    /// The closed loop's common decay rate `σ` \[1/s\].
    pub decay_per_s: f64,
    /// The closed-loop shuffle's damped frequency `ν` \[rad/s\].
    pub omega_d_rad_s: f64,
}

impl DampingDesign {
    /// The law for `mode` with the wheel gain `k_gain = eta R_k` and the led motor's
    /// bandwidth `a` \[1/s\]. Where `ν² ≤ 0` (a motor more than about five times faster than the
    /// mode) equal decay rates cannot be had without twist feedback; the gain then gives the
    /// shuffle a damping ratio of `1/√2` as if the motor had no lag,
    /// `c_v = 2 (1/√2 - zeta) w_n J_eq / (β J_eq) = 2 (1/√2 - zeta) w_n / β`.
    pub fn of(mode: &TorsionalMode, k_gain: f64, a: f64) -> Self {
        let (w, z) = (mode.omega_n_rad_s, mode.damping_ratio);
        let beta = k_gain / mode.j_gear_side_kg_m2;
        let sigma = (2.0 * z * w + a) / 3.0;
        let nu2 = w * w * a / sigma - sigma * sigma;
        if nu2 > 0.0 {
            let gain =
                (2.0 * sigma * sigma + w * w * a / sigma - 2.0 * z * w * a - w * w) / (beta * a);
            Self {
                gain_nm_s_per_rad: gain.max(0.0),
                decay_per_s: sigma,
                omega_d_rad_s: libm::sqrt(nu2),
            }
        } else {
            let zd = core::f64::consts::FRAC_1_SQRT_2;
            Self {
                gain_nm_s_per_rad: (2.0 * (zd - z) * w / beta).max(0.0),
                decay_per_s: zd * w,
                omega_d_rad_s: w * zd,
            }
        }
    }

    /// The closed-loop shuffle's damping ratio `σ / sqrt(σ² + ν²)`.
    pub fn damping_ratio(&self) -> f64 {
        self.decay_per_s / libm::hypot(self.decay_per_s, self.omega_d_rad_s)
    }

    /// The closed loop's characteristic polynomial `s³ + c0 s² + c1 s + c2` for `mode` with
    /// this gain (module doc), for checking the design.
    pub fn closed_loop_poly(&self, mode: &TorsionalMode, k_gain: f64, a: f64) -> [f64; 3] {
        let (w, z) = (mode.omega_n_rad_s, mode.damping_ratio);
        let beta = k_gain / mode.j_gear_side_kg_m2;
        [
            2.0 * z * w + a,
            2.0 * z * w * a + w * w + beta * a * self.gain_nm_s_per_rad,
            w * w * a,
        ]
    }
}

/// The paper's rate constraint on the drive torque in gear (module doc): the motor's target,
/// referred to the wheels, moves at most at `w_n |T_d*| / (2π)`: the whole demand in one
/// period of the mode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateLimit {
    /// The mode's natural frequency in each gear \[rad/s\].
    omega_n_rad_s: [f64; 2],
    /// The last limited target at the motor \[N·m\], if any.
    last_nm: Option<f64>,
    period_s: f64,
}

impl RateLimit {
    /// The constraint for the modes `w_n` of both gears at `period_s`.
    pub fn new(omega_n_rad_s: [f64; 2], period_s: f64) -> Self {
        Self {
            omega_n_rad_s,
            last_nm: None,
            period_s,
        }
    }

    /// The largest rate of the drive torque at the wheels in `gear` for a demand of
    /// `demand_nm` \[N·m/s\].
    pub fn rate_nm_s(&self, gear: Gear, demand_nm: f64) -> f64 {
        self.omega_n_rad_s[gear.index()] * libm::fabs(demand_nm) / (2.0 * core::f64::consts::PI)
    }

    /// `target_nm` at the motor, moved from the last limited target (at first from
    /// `from_nm`, the motor's modelled torque) by at most one sample's rate at the wheels over
    /// `k_gain`.
    pub fn limit(
        &mut self,
        gear: Gear,
        k_gain: f64,
        demand_nm: f64,
        from_nm: f64,
        target_nm: f64,
    ) -> f64 {
        let step = self.rate_nm_s(gear, demand_nm) * self.period_s / libm::fabs(k_gain);
        let last = self.last_nm.unwrap_or(from_nm);
        let out = if step.is_finite() && last.is_finite() {
            target_nm.clamp(last - step, last + step)
        } else {
            target_nm
        };
        self.last_nm = out.is_finite().then_some(out);
        out
    }

    /// Forgets the last target: the next one passes as it is (a law that is not the drive law
    /// took over in between).
    pub fn reset(&mut self) {
        self.last_nm = None;
    }
}

/// The controller's drive shaft: the observer, the laws' designs, the variant chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriveShaft {
    damping: ShaftDamping,
    observer: ShaftObserver,
    design: [DampingDesign; 2],
    rate: RateLimit,
}

/// What the drive laws take of the shaft at one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShaftFeed {
    /// The driveline's centre-of-mass acceleration ([`ShaftObserver::rigid_accel`]) \[rad/s²\].
    pub accel_rad_s2: f64,
    /// Observed twist rate `ŵ_g - ŵ_v` \[rad/s\].
    pub twist_rate_rad_s: f64,
    /// `J_g` \[kg·m²\].
    pub j_g: f64,
    /// Damping gain in each gear \[N·m·s/rad\] (0 without active damping).
    pub gain: [f64; 2],
    /// What the brake will add to the wheels' acceleration over the drive law's settling time
    /// \[rad/s²\] (the controller's brake model; 0 unless set).
    pub accel_corr: f64,
}

impl ShaftFeed {
    /// The compliant drive law's motor target in `gear` (module doc): the demand `demand_nm`
    /// through the wheel gain `k_gain`, the inertia of the gear side (motor `j_m` through the
    /// ratio `r`, and `J_g`) at the driveline's centre-of-mass acceleration, plus the brake's
    /// lead, less the damping term.
    pub fn drive_target(&self, gear: Gear, k_gain: f64, j_m: f64, r: f64, demand_nm: f64) -> f64 {
        let a = self.accel_rad_s2 + self.accel_corr;
        demand_nm / k_gain + (j_m * r + self.j_g / k_gain) * a
            - self.gain[gear.index()] * self.twist_rate_rad_s
    }
}

impl DriveShaft {
    /// The shaft of model `p` for a controller sampled every `period_s` that reads the
    /// output speed through `sensor` and leads its motor to the bandwidth `motor_bandwidth`
    /// \[1/s\]; `None` for a rigid model or with [`ShaftDamping::Off`].
    pub fn new(
        p: &MachineParams,
        period_s: f64,
        sensor: SensorModel,
        damping: ShaftDamping,
        motor_bandwidth: f64,
    ) -> Option<Self> {
        if damping == ShaftDamping::Off {
            return None;
        }
        let c = ShaftConstants::of(p)?;
        let observer = ShaftObserver::new(c, period_s, sensor)?;
        let mut design = [DampingDesign {
            gain_nm_s_per_rad: 0.0,
            decay_per_s: 0.0,
            omega_d_rad_s: 0.0,
        }; 2];
        let mut wn = [0.0; 2];
        for g in [Gear::First, Gear::Second] {
            let m = TorsionalMode::of(p, g)?;
            wn[g.index()] = m.omega_n_rad_s;
            design[g.index()] = DampingDesign::of(&m, p.eta * p.total_ratio(g), motor_bandwidth);
        }
        Some(Self {
            damping,
            observer,
            design,
            rate: RateLimit::new(wn, period_s),
        })
    }

    /// The variant.
    pub fn damping(&self) -> ShaftDamping {
        self.damping
    }

    /// The damping law of `gear`.
    pub fn design(&self, gear: Gear) -> &DampingDesign {
        &self.design[gear.index()]
    }

    /// The observer.
    pub fn observer(&self) -> &ShaftObserver {
        &self.observer
    }

    /// One sample of the observer ([`ShaftObserver::step`]).
    pub fn observe(
        &mut self,
        coupling: Coupling,
        u: &ShaftInputs,
        output: Option<f64>,
        motor: Option<f64>,
    ) {
        self.observer.step(coupling, u, output, motor);
    }

    /// The observer set to the steady motion of the rigid estimate ([`ShaftObserver::settle`]).
    pub fn settle(&mut self, omega: f64, accel: f64, load_nm: f64) {
        self.observer.settle(omega, accel, load_nm);
    }

    /// What the drive laws take of the shaft now, in `coupling` with the present modelled
    /// torques `now`.
    pub fn feed(&self, coupling: Coupling, now: &ShaftInputs) -> ShaftFeed {
        let c = self.observer.constants();
        let active = self.damping == ShaftDamping::Active;
        ShaftFeed {
            accel_rad_s2: self.observer.rigid_accel(coupling, now),
            twist_rate_rad_s: self.observer.twist_rate(),
            j_g: c.j_g,
            gain: if active {
                [
                    self.design[0].gain_nm_s_per_rad,
                    self.design[1].gain_nm_s_per_rad,
                ]
            } else {
                [0.0; 2]
            },
            accel_corr: 0.0,
        }
    }

    /// The drive law's motor target `target_nm` in `gear` under the rate constraint, from the
    /// modelled motor torque `from_nm` when it starts, if that is the variant; as it is
    /// otherwise.
    pub fn constrain(
        &mut self,
        gear: Gear,
        k_gain: f64,
        demand_nm: f64,
        from_nm: f64,
        target_nm: f64,
    ) -> f64 {
        if self.damping == ShaftDamping::RateLimit {
            self.rate.limit(gear, k_gain, demand_nm, from_nm, target_nm)
        } else {
            target_nm
        }
    }

    /// A law other than the drive law commands the motor: the rate constraint starts afresh
    /// when the drive law takes over again.
    pub fn release(&mut self) {
        self.rate.reset();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use powershift_plant::ShaftGeometry;

    #[test]
    fn the_damping_design_places_three_poles_at_one_decay_rate() {
        let p = ShaftGeometry::wheel_loader_10t().apply(&MachineParams::wheel_loader_10t());
        let a = 4.0 / p.theta_m_s;
        for g in [Gear::First, Gear::Second] {
            let m = TorsionalMode::of(&p, g).unwrap();
            let k = p.eta * p.total_ratio(g);
            let d = DampingDesign::of(&m, k, a);
            // (s + σ)((s + σ)² + ν²)
            let (s, n) = (d.decay_per_s, d.omega_d_rad_s);
            let want = [3.0 * s, 3.0 * s * s + n * n, s * (s * s + n * n)];
            let got = d.closed_loop_poly(&m, k, a);
            for i in 0..3 {
                assert!((got[i] - want[i]).abs() < 1e-9 * want[i], "{g:?} {i}");
            }
            assert!(d.damping_ratio() > 3.0 * m.damping_ratio);
        }
    }
}

#[cfg(test)]
mod physics_tests;
