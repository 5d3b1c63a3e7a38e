//! The shaft observer: the two-mass driveline's speeds, twist and road load from the output
//! speed reading and the modelled torques.
//!
//! States `x = [w_g, w_v, φ, T_v]`: the gear side of the shaft and the vehicle (both at the
//! wheels), the twist and the road load on the vehicle (a random walk). With the gear-side
//! torque `u_g` and inertia `J_a` of the present coupling (the modes of `docs/model.md`,
//! "The compliant driveline"):
//!
//! * clutch k stuck: `J_a = J_g + K_k J_m R_k`, `u_g = K_k T_m + (K_j - K_k) T_cj`;
//! * both slipping: `J_a = J_g`, `u_g = K_1 T_c1 + K_2 T_c2`;
//!
//! `J_a w_g' = u_g - T_s`, `J_v w_v' = T_s - T_v - B`, `φ' = w_g - w_v`, `T_v' = 0`, with
//! `T_s = k_s φ + d_s (w_g - w_v)` and `B` the modelled brake against the motion. The
//! measurement is the output speed, `y = w_g` (a transmission-output pickup), corrected for
//! the pickup's delay like the estimator's (`y + δ w_g'`); the motor's reading through a stuck
//! clutch, `w_m / R_k`, stands in when the output reading is not trusted.
//!
//! The prediction integrates the model over the sample with the mean modelled torques (RK4 on
//! a fixed number of sub-steps, fixed when the observer is built); the correction is the
//! current estimate `x̂ = x̄ + l (y - x̄_0)`. Its gain `l`, one per coupling and flow
//! direction, is designed by Ackermann's formula on the model's exact sampled transition
//! (`linalg::observer_gain`) so that the estimation error decays like a fourth-order
//! Butterworth filter of radius [`OBSERVER_BANDWIDTH_FACTOR`] times that coupling's torsional
//! mode `sqrt(k_s (1/J_a + 1/J_v))`: the error's slowest part decays at
//! `0.38 × 4 w_n`, faster than the damped closed loop it serves (`crate::damping`).

use super::linalg::{self, M4, N, V4};
use crate::Gear;
use crate::estimator::{Coupling, SensorModel};
use crate::limits::wheel_gain;
use powershift_plant::MachineParams;

/// The observer's error poles lie on a circle of this many times the coupling's torsional
/// mode frequency (a fourth-order Butterworth pattern): its slowest error decays at
/// `cos(3π/8) × 4 = 1.53` times the mode's frequency, about twice the damped closed loop's
/// decay rate, and its fastest pole stays at `0.92 × 4 w h` = 0.4 rad per sample at 1 ms for
/// the 10 t machine's slipping mode (74 rad/s), well resolved.
pub const OBSERVER_BANDWIDTH_FACTOR: f64 = 4.0;

/// Below this vehicle speed the modelled brake is taken as holding, not as a moving friction
/// \[rad/s\] (the estimator's rest speed): the road load state then takes what holds the machine.
pub const REST_RAD_S: f64 = 0.05;

/// Longest RK4 sub-step of the prediction, in radians of the fastest torsional mode \[-\]:
/// 0.2 keeps RK4's phase error below `1e-6` per step.
const SUBSTEP_PHASE: f64 = 0.2;
/// At most this many sub-steps per sample.
const MAX_SUBSTEPS: u32 = 64;

const W_G: usize = 0;
const W_V: usize = 1;
const PHI: usize = 2;
const LOAD: usize = 3;

/// Which model the observer runs: one per coupling and, through a stuck clutch, per flow
/// direction (the motor's inertia reflected with `eta` forward, `1/eta` back).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ShaftMode {
    /// Both clutches slip: the gear train alone on the gear side.
    Slipping,
    /// The clutch of this gear is stuck, power flowing to the wheels (`true`) or back.
    Locked(Gear, bool),
}

impl ShaftMode {
    fn index(self) -> usize {
        match self {
            ShaftMode::Slipping => 0,
            ShaftMode::Locked(g, fwd) => 1 + 2 * g.index() + usize::from(!fwd),
        }
    }
}

/// The shaft's constants as the controller's model has them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShaftConstants {
    /// Stiffness `k_s` \[N·m/rad\].
    pub k_s: f64,
    /// Damping `d_s` \[N·m·s/rad\].
    pub d_s: f64,
    /// Gear train's inertia at the wheels `J_g` \[kg·m²\].
    pub j_g: f64,
    /// Vehicle's inertia at the wheels `J_v` \[kg·m²\].
    pub j_v: f64,
    /// Motor inertia `J_m` \[kg·m²\].
    pub j_m: f64,
    /// Total ratios `R_1, R_2`.
    pub ratio: [f64; 2],
    /// Final drive efficiency.
    pub eta: f64,
}

impl ShaftConstants {
    /// The constants of model `p`; `None` for a rigid one.
    pub fn of(p: &MachineParams) -> Option<Self> {
        p.is_compliant().then(|| Self {
            k_s: p.shaft_stiffness_nm_per_rad,
            d_s: p.shaft_damping_nm_s_per_rad,
            j_g: p.j_gear_kg_m2,
            j_v: p.j_v_kg_m2(),
            j_m: p.j_m_kg_m2,
            ratio: [p.total_ratio(Gear::First), p.total_ratio(Gear::Second)],
            eta: p.eta,
        })
    }

    /// The gear side's inertia in `mode` \[kg·m²\].
    pub fn j_gear_side(&self, mode: ShaftMode) -> f64 {
        match mode {
            ShaftMode::Slipping => self.j_g,
            ShaftMode::Locked(g, fwd) => {
                let r = self.ratio[g.index()];
                let k = if fwd { self.eta * r } else { r / self.eta };
                self.j_g + k * self.j_m * r
            }
        }
    }

    /// The torsional mode of `mode`, `sqrt(k_s (1/J_a + 1/J_v))` \[rad/s\].
    pub fn mode_rad_s(&self, mode: ShaftMode) -> f64 {
        libm::sqrt(self.k_s * (1.0 / self.j_gear_side(mode) + 1.0 / self.j_v))
    }

    /// The continuous model's matrix `A` in `mode` (states `[w_g, w_v, φ, T_v]`).
    pub fn a_matrix(&self, mode: ShaftMode) -> M4 {
        let (ja, jv, k, d) = (self.j_gear_side(mode), self.j_v, self.k_s, self.d_s);
        [
            [-d / ja, d / ja, -k / ja, 0.0],
            [d / jv, -d / jv, k / jv, -1.0 / jv],
            [1.0, -1.0, 0.0, 0.0],
            [0.0, 0.0, 0.0, 0.0],
        ]
    }
}

/// The torques that drove the drivetrain over a sample, as the controller models them.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ShaftInputs {
    /// Motor torque \[N·m\].
    pub motor_nm: f64,
    /// What each clutch transmits while it slips, signed by its slip (gain included) \[N·m\].
    pub clutch_nm: [f64; 2],
    /// Service brake's magnitude \[N·m\].
    pub brake_nm: f64,
}

/// The observer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShaftObserver {
    c: ShaftConstants,
    /// Gains by [`ShaftMode::index`].
    gains: [V4; 5],
    x: V4,
    substeps: u32,
    period_s: f64,
    sensor: SensorModel,
    /// The model's gear-side acceleration at the last prediction, for the delay correction.
    accel_g: f64,
    primed: bool,
}

impl ShaftObserver {
    /// An observer of the shaft with constants `c`, sampled every `period_s`, reading the
    /// output speed through `sensor`. `None` if a mode is not observable (it always is with
    /// `k_s > 0`).
    pub fn new(c: ShaftConstants, period_s: f64, sensor: SensorModel) -> Option<Self> {
        let modes = [
            ShaftMode::Slipping,
            ShaftMode::Locked(Gear::First, true),
            ShaftMode::Locked(Gear::First, false),
            ShaftMode::Locked(Gear::Second, true),
            ShaftMode::Locked(Gear::Second, false),
        ];
        let mut gains = [[0.0; N]; 5];
        for m in modes {
            gains[m.index()] = Self::design(&c, m, period_s)?;
        }
        let fastest = c.mode_rad_s(ShaftMode::Slipping);
        let n = libm::ceil(fastest * period_s / SUBSTEP_PHASE).clamp(1.0, MAX_SUBSTEPS as f64);
        Some(Self {
            c,
            gains,
            x: [0.0; N],
            substeps: n as u32,
            period_s,
            sensor,
            accel_g: 0.0,
            primed: false,
        })
    }

    /// The gain of `mode`: the error polynomial of the Butterworth poles of radius
    /// `OBSERVER_BANDWIDTH_FACTOR` times the mode, mapped by `z = exp(λ T)`.
    pub fn design(c: &ShaftConstants, mode: ShaftMode, period_s: f64) -> Option<V4> {
        let phi = linalg::expm(&c.a_matrix(mode), period_s);
        let poly = Self::error_poly(c.mode_rad_s(mode) * OBSERVER_BANDWIDTH_FACTOR, period_s);
        linalg::observer_gain(&phi, &[1.0, 0.0, 0.0, 0.0], &poly)
    }

    /// `z⁴ + c0 z³ + ...` with the roots `exp(λ T)`, `λ` the fourth-order Butterworth poles of
    /// radius `w`: `w e^(±j 5π/8)`, `w e^(±j 7π/8)`.
    pub fn error_poly(w: f64, period_s: f64) -> [f64; N] {
        let quad = |angle: f64| {
            let (re, im) = (w * libm::cos(angle), w * libm::sin(angle));
            let r = libm::exp(re * period_s);
            (-2.0 * r * libm::cos(im * period_s), r * r)
        };
        let (b1, c1) = quad(5.0 * core::f64::consts::PI / 8.0);
        let (b2, c2) = quad(7.0 * core::f64::consts::PI / 8.0);
        // (z² + b1 z + c1)(z² + b2 z + c2)
        [b1 + b2, c1 + c2 + b1 * b2, b1 * c2 + b2 * c1, c1 * c2]
    }

    /// The gain in `mode`.
    pub fn gain(&self, mode: ShaftMode) -> V4 {
        self.gains[mode.index()]
    }

    /// The mode of `coupling` with the torques `u` (flow direction from the motor's torque
    /// and the gear side's speed).
    pub fn mode(&self, coupling: Coupling, u: &ShaftInputs) -> ShaftMode {
        match coupling {
            Coupling::Slipping => ShaftMode::Slipping,
            Coupling::Locked(g) => ShaftMode::Locked(g, u.motor_nm * self.x[W_G] >= 0.0),
        }
    }

    /// The gear-side torque and inertia in `mode` under `u`.
    fn gear_side(&self, mode: ShaftMode, u: &ShaftInputs) -> (f64, f64) {
        let c = &self.c;
        let wg = self.x[W_G];
        match mode {
            ShaftMode::Slipping => {
                let mut t = 0.0;
                for k in 0..2 {
                    t += wheel_gain(c.eta, c.ratio[k], u.clutch_nm[k], wg) * u.clutch_nm[k];
                }
                (t, c.j_g)
            }
            ShaftMode::Locked(g, _) => {
                let (l, o) = (g.index(), g.other().index());
                let kl = wheel_gain(c.eta, c.ratio[l], u.motor_nm, wg);
                let ko = wheel_gain(c.eta, c.ratio[o], u.clutch_nm[o], wg);
                let t = kl * u.motor_nm + (ko - kl) * u.clutch_nm[o];
                (t, c.j_g + kl * c.j_m * c.ratio[l])
            }
        }
    }

    fn brake_on_vehicle(&self, brake_nm: f64) -> f64 {
        let wv = self.x[W_V];
        if libm::fabs(wv) < REST_RAD_S {
            0.0
        } else {
            libm::copysign(brake_nm, wv)
        }
    }

    fn derivative(&self, x: &V4, t_g: f64, j_a: f64, brake: f64) -> V4 {
        let c = &self.c;
        let rel = x[W_G] - x[W_V];
        let t_s = c.k_s * x[PHI] + c.d_s * rel;
        [(t_g - t_s) / j_a, (t_s - x[LOAD] - brake) / c.j_v, rel, 0.0]
    }

    /// One sample at `t_s`: the model driven by the mean torques `u` of the sample just ended
    /// in `coupling`, then corrected by the output speed reading `output` (rad/s at the
    /// wheels; `None` if not trusted) or, through a stuck clutch, the motor's `motor`.
    pub fn step(
        &mut self,
        coupling: Coupling,
        u: &ShaftInputs,
        output: Option<f64>,
        motor: Option<f64>,
    ) {
        let mode = self.mode(coupling, u);
        let ratio = match coupling {
            Coupling::Locked(g) => Some(self.c.ratio[g.index()]),
            Coupling::Slipping => None,
        };
        let y = output
            .filter(|y| y.is_finite())
            .or_else(|| ratio.and_then(|r| motor.filter(|w| w.is_finite()).map(|w| w / r)));
        if !self.primed {
            if let Some(y) = y {
                self.x = [y, y, 0.0, 0.0];
                self.primed = true;
            }
            return;
        }
        let (t_g, j_a) = self.gear_side(mode, u);
        let brake = self.brake_on_vehicle(u.brake_nm);
        let h = self.period_s / self.substeps as f64;
        let mut x = self.x;
        for _ in 0..self.substeps {
            let k1 = self.derivative(&x, t_g, j_a, brake);
            let k2 = self.derivative(&axpy(&x, 0.5 * h, &k1), t_g, j_a, brake);
            let k3 = self.derivative(&axpy(&x, 0.5 * h, &k2), t_g, j_a, brake);
            let k4 = self.derivative(&axpy(&x, h, &k3), t_g, j_a, brake);
            for i in 0..N {
                x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
        self.accel_g = self.derivative(&x, t_g, j_a, brake)[W_G];
        if let Some(y) = y {
            let delay = if output.is_some_and(|o| o.is_finite()) {
                self.sensor.delay_s(x[W_G], self.period_s)
            } else {
                0.0
            };
            let innovation = y + delay * self.accel_g - x[W_G];
            let l = self.gains[mode.index()];
            for i in 0..N {
                x[i] += l[i] * innovation;
            }
        }
        if x.iter().all(|v| v.is_finite()) {
            self.x = x;
        }
    }

    /// Sets the state to the steady motion at wheel speed `omega` \[rad/s\] and acceleration
    /// `accel` \[rad/s²\] against the road load `load_nm`: both sides at one speed, the shaft
    /// twisted to carry the load and the vehicle's acceleration, `k_s φ = T_v + J_v a`. What a
    /// controller knows at power-up from its rigid estimate, before its readings have told the
    /// observer more (without it the observer's first transient, from a twist and a load of
    /// zero, peaks at many times the true load).
    pub fn settle(&mut self, omega: f64, accel: f64, load_nm: f64) {
        let x = [
            omega,
            omega,
            (load_nm + self.c.j_v * accel) / self.c.k_s,
            load_nm,
        ];
        if x.iter().all(|v| v.is_finite()) {
            self.x = x;
            self.primed = true;
        }
    }

    /// The acceleration of the driveline's centre of mass in `coupling` under the torques
    /// `u`, `(u_g - T̂_v - B) / (J_a + J_v)` \[rad/s²\]: the momentum balance of both sides, in
    /// which the shaft's torque cancels, so that it carries no shuffle (`J_a w_g' + J_v w_v'`
    /// is the sum of the external torques).
    pub fn rigid_accel(&self, coupling: Coupling, u: &ShaftInputs) -> f64 {
        let mode = self.mode(coupling, u);
        let (t_g, j_a) = self.gear_side(mode, u);
        (t_g - self.x[LOAD] - self.brake_on_vehicle(u.brake_nm)) / (j_a + self.c.j_v)
    }

    /// How far the gear side turns from the driveline's centre of mass in `coupling`,
    /// `J_v (ŵ_g - ŵ_v) / (J_a + J_v)` \[rad/s\] (forward flow's `J_a`): the shaft's
    /// oscillation in the output reading, which a rigid model of `J_a + J_v` lacks.
    pub fn gear_side_swing(&self, coupling: Coupling) -> f64 {
        let mode = match coupling {
            Coupling::Slipping => ShaftMode::Slipping,
            Coupling::Locked(g) => ShaftMode::Locked(g, true),
        };
        let (j_a, j_v) = (self.c.j_gear_side(mode), self.c.j_v);
        j_v * self.twist_rate() / (j_a + j_v)
    }

    /// Gear-side speed `ŵ_g` \[rad/s\].
    pub fn omega_g(&self) -> f64 {
        self.x[W_G]
    }

    /// Vehicle speed `ŵ_v` \[rad/s\].
    pub fn omega_v(&self) -> f64 {
        self.x[W_V]
    }

    /// Twist rate `ŵ_g - ŵ_v` \[rad/s\].
    pub fn twist_rate(&self) -> f64 {
        self.x[W_G] - self.x[W_V]
    }

    /// Twist `φ̂` \[rad\].
    pub fn twist(&self) -> f64 {
        self.x[PHI]
    }

    /// Shaft torque `k_s φ̂ + d_s (ŵ_g - ŵ_v)` \[N·m\].
    pub fn shaft_torque(&self) -> f64 {
        self.c.k_s * self.x[PHI] + self.c.d_s * self.twist_rate()
    }

    /// Road load on the vehicle `T̂_v` \[N·m\].
    pub fn load(&self) -> f64 {
        self.x[LOAD]
    }

    /// Whether a reading has been taken.
    pub fn primed(&self) -> bool {
        self.primed
    }

    /// The constants.
    pub fn constants(&self) -> &ShaftConstants {
        &self.c
    }
}

fn axpy(x: &V4, a: f64, y: &V4) -> V4 {
    let mut z = *x;
    for i in 0..N {
        z[i] += a * y[i];
    }
    z
}

#[cfg(test)]
mod tests {
    use super::*;
    use powershift_plant::ShaftGeometry;

    fn constants() -> ShaftConstants {
        let p = ShaftGeometry::wheel_loader_10t().apply(&MachineParams::wheel_loader_10t());
        ShaftConstants::of(&p).unwrap()
    }

    #[test]
    fn the_error_of_each_mode_has_the_designed_poles() {
        let c = constants();
        let t = 1e-3;
        for mode in [
            ShaftMode::Slipping,
            ShaftMode::Locked(Gear::First, true),
            ShaftMode::Locked(Gear::Second, false),
        ] {
            let phi = linalg::expm(&c.a_matrix(mode), t);
            let l = ShaftObserver::design(&c, mode, t).unwrap();
            // Φ - l h Φ
            let mut m = phi;
            for i in 0..N {
                for j in 0..N {
                    m[i][j] -= l[i] * phi[0][j];
                }
            }
            let got = linalg::char_poly(&m);
            let want = ShaftObserver::error_poly(OBSERVER_BANDWIDTH_FACTOR * c.mode_rad_s(mode), t);
            for i in 0..N {
                assert!(
                    (got[i] - want[i]).abs() < 1e-9,
                    "{mode:?} {i}: {got:?} {want:?}"
                );
            }
        }
    }
}
