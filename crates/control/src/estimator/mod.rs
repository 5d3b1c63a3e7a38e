//! The drivetrain estimator: a Kalman filter over the drivetrain's modes, driven by the
//! commands through the controller's actuator model and by the two measured speeds.
//!
//! It replaces differentiated speeds wherever the controller needs a rate (project notes,
//! section 6): the slip rate is a function of the states and the modelled torques, so its noise
//! is set by the model's trust in those torques, not by `noise / T`.
//!
//! ## Model
//!
//! States `x = [w_m, w_v, d_m, T_L, g_1, g_2]`: the motor and wheel speeds, a disturbance on the
//! motor's acceleration `d_m` (what the motor's model gets wrong: its lag, its inertia), the
//! road load at the wheels `T_L` (resistance, grade, everything the controller does not model),
//! and each clutch's friction-gain error `g_k` (it transmits `(1 + g_k) c_k` while it slips at
//! modelled capacity `c_k`).
//!
//! *Both clutches slipping* (2 DOF), with `T_ck = sign(s_k) (1 + g_k) c_k` and `K_k` the
//! flow-dependent gain of gear k to the wheels ([`crate::limits::wheel_gain`]):
//!
//! `J_m w_m' = T_m - T_c1 - T_c2 + J_m d_m`,  `J_v w_v' = K_1 T_c1 + K_2 T_c2 - T_L - B`,
//!
//! `B` the modelled service brake. *Clutch k stuck* (1 DOF, `w_m = R_k w_v`; notes, section 1):
//!
//! `(J_v + K_k J_m R_k) w_v' = K_k T_m + (K_j - K_k) T_cj - T_L - B`,
//!
//! and the stuck clutch's torque `T_ck = T_m - T_cj - J_m R_k w_v'` is an output, not a state.
//! A switch of mode is a switch of the model, not a jump of the state: entering a stuck mode
//! only projects the states onto `w_m = R_k w_v`. `d_m` and the stuck clutch's `g_k` are not
//! observable while a clutch is stuck and are held; `T_L` is, from the same balance, and that is
//! where it is learnt before a shift. `d_m`, `T_L` and `g_k` are random walks
//! ([`Tuning`]); the road load walks faster in gear than in a shift, so that in a shift a
//! change in the wheels' acceleration is put down to the clutches, whose gains are observable
//! while they slip with capacity.
//!
//! The speeds are integrated exactly over the sample with the mean modelled torques of the
//! sample ([`Inputs`]); the covariance with `F = I + A T`, `Q = q T`.
//!
//! ## Measurements
//!
//! `y_m = w_m(t - δ_m)`, `y_v = w_v(t - δ_v)`, each with the delay and variance of its sensor
//! ([`SensorModel`]), processed one after the other as scalar updates. A reading the monitor no
//! longer trusts is left out; the model then carries that speed (dead reckoning).

mod matrix;
pub mod sensor;
#[cfg(test)]
mod tests;

use crate::Gear;
use crate::limits::wheel_gain;
use matrix::{Matrix, N, Transition, Vector, update_scalar};
use powershift_plant::MachineParams;
pub use sensor::{Method, SensorModel};

const W_M: usize = 0;
const W_V: usize = 1;
const D_M: usize = 2;
const LOAD: usize = 3;
const G: [usize; 2] = [4, 5];

/// Process-noise densities and bounds of the filter (defaults in [`Tuning::DEFAULT`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tuning {
    /// Speeds \[(rad/s)²/s\]: what neither the model nor its disturbances explain. 0.01.
    pub speed: f64,
    /// Motor acceleration disturbance `d_m` \[(rad/s²)²/s\]: `20²`, a random walk that follows
    /// a motor torque error in some 20 ms at 1 kHz with 0.2 rad/s of sensor noise.
    pub motor_disturbance: f64,
    /// Road load in gear \[(N·m)²/s\]: `300²`, which learns a 3 kN·m step in about 0.2 s.
    pub load_in_gear: f64,
    /// Road load while a clutch slips \[(N·m)²/s\]: `100²`: the road hardly changes within a
    /// shift, so the wheels' balance is put down to the clutches.
    pub load_in_shift: f64,
    /// Road load at (near) standstill \[(N·m)²/s\]: `20000²`. Rolling resistance is a Coulomb
    /// friction: standing, it holds whatever the drive and the grade leave, up to its static
    /// value, and the load follows the drive at once.
    pub load_at_rest: f64,
    /// Friction-gain error \[1/s\]: `1e-4` (0.1 in a quarter of an hour). The gain is a
    /// property of the clutch, which changes slowly (oil temperature, wear); its uncertainty at
    /// a shift's start is the prior's.
    pub gain: f64,
    /// Standard deviation of a gain error at power-up \[-\]: 0.17, that of a gain anywhere
    /// within ±30 % of its model (uniform: `0.3/√3`), the spread the adaptation is specified
    /// for.
    pub gain_sd_prior: f64,
    /// Largest standard deviation of a gain error \[-\]: 0.3.
    pub gain_sd_max: f64,
    /// A clutch's gain is learnt only while it slips by more than this \[rad/s\]: 0.5. Near zero
    /// slip it may still be stuck, and carry less than its capacity.
    pub gain_slip_min_rad_s: f64,
    /// ...and with more than this modelled capacity \[N·m\]: 50...
    pub gain_capacity_min_nm: f64,
    /// ...changing by less than this fraction of itself per second \[1/s\]: 10. While a
    /// capacity changes fast, what its actuator's lag gets wrong (the model's lag against the
    /// true one, `Δtheta ċ`) would be learnt as a gain; at 10/s a lag 30 % off a 40 ms model
    /// errs by 12 % of the capacity at most, and the off-going clutch's torque phase and the
    /// oncoming one's engagement stay observable.
    pub gain_steady_per_s: f64,
}

impl Tuning {
    /// The defaults.
    pub const DEFAULT: Tuning = Tuning {
        speed: 0.01,
        motor_disturbance: 400.0,
        load_in_gear: 9.0e4,
        load_in_shift: 1.0e4,
        load_at_rest: 4.0e8,
        gain: 1e-4,
        gain_sd_prior: 0.17,
        gain_sd_max: 0.3,
        gain_slip_min_rad_s: 0.5,
        gain_capacity_min_nm: 50.0,
        gain_steady_per_s: 10.0,
    };

    /// The defaults for a model with a compliant drive shaft whose compliance the controller
    /// treats: the gains start surer (0.1) and are learnt only while a capacity changes by
    /// less than 2/s. The output reading is the gear side, which swings at the shaft's mode
    /// through every change of torque; learnt as fast as on a rigid driveline, that swing
    /// reads as friction (the compliant downshift then locks up half a second early, with a
    /// step of 5 kN·m).
    pub const COMPLIANT: Tuning = Tuning {
        gain_sd_prior: 0.1,
        gain_steady_per_s: 2.0,
        ..Tuning::DEFAULT
    };
}

/// A gain estimate this certain (one standard deviation) is used as it is \[-\]...
pub const GAIN_TRUSTED_SD: f64 = 0.03;
/// ...and one this uncertain not at all \[-\] ([`Estimate::gain`]).
pub const GAIN_UNTRUSTED_SD: f64 = 0.06;

/// Gain errors are kept within this range \[-\]: a clutch transmits between half and twice its
/// modelled capacity.
pub const GAIN_ERROR_RANGE: (f64, f64) = (-0.5, 1.0);

/// The first reading's speed is trusted to this \[rad/s\]; the load is unknown to this \[N·m\].
const PRIOR_SPEED_SD: f64 = 1.0;
const PRIOR_LOAD_SD: f64 = 2.0e4;
const PRIOR_DISTURBANCE_SD: f64 = 50.0;
/// A reading is never trusted beyond this \[rad/s\] (an ideal sensor): the filter stays a filter.
const VARIANCE_FLOOR: f64 = 1e-12;

/// Time constant of the break-away test's mean of the measured slip \[s\].
pub const BREAKAWAY_TAU_S: f64 = 0.02;
/// A stuck clutch's measured slip, averaged, beyond this many of its standard deviations...
pub const BREAKAWAY_SIGMAS: f64 = 5.0;
/// ...and beyond this \[rad/s\], is a clutch that has broken away.
pub const BREAKAWAY_SLIP_RAD_S: f64 = 0.5;
/// A reading unchanged to the bit for this long is no evidence of a break-away \[s\].
pub const FROZEN_READING_S: f64 = 0.05;

/// A lock-up the estimate finds is in doubt for as long as this many of its slip's standard
/// deviations take to close at the slip's rate.
pub const LOCK_DOUBT_SIGMAS: f64 = 3.0;
/// ...at no less than this rate \[rad/s²\]...
pub const LOCK_DOUBT_RATE_MIN_RAD_S2: f64 = 5.0;
/// ...and for no longer than this \[s\].
pub const LOCK_DOUBT_MAX_S: f64 = 0.05;
/// A clutch's torque turns direction once its slip estimate is past zero by this many of its
/// standard deviations...
pub const DIR_SIGMAS: f64 = 3.0;
/// ...and by this \[rad/s\].
pub const DIR_SLIP_RAD_S: f64 = 0.05;

/// Below this wheel speed the machine counts as (nearly) standing: its load follows the drive
/// ([`Tuning::load_at_rest`]) \[rad/s\], about 4 cm/s.
pub const REST_RAD_S: f64 = 0.05;

/// A brake torque above this holds a standing machine \[N·m\].
pub const BRAKE_HOLDS_NM: f64 = 1.0;

/// A stuck clutch whose capacity is less than this many times the torque it carries may break
/// away: the road load then walks as slowly as in a shift \[-\].
pub const STUCK_MARGIN: f64 = 1.5;
/// A slip further from zero than this (and than its doubt) arms the stick test \[rad/s\].
pub const ARM_SLIP_RAD_S: f64 = 0.1;

/// Which clutches the model has slipping.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Coupling {
    /// Both slip (or are open): 2 DOF.
    Slipping,
    /// The clutch of this gear is stuck: 1 DOF.
    Locked(Gear),
}

/// What drove the drivetrain over the sample just ended, as the actuator model has it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inputs {
    /// Mean modelled motor torque \[N·m\].
    pub motor_nm: f64,
    /// Mean modelled clutch capacities \[N·m\].
    pub capacity_nm: [f64; 2],
    /// Modelled service-brake torque \[N·m\] (its magnitude; it opposes the motion).
    pub brake_nm: f64,
}

/// The estimate at one sample.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Estimate {
    /// Motor speed \[rad/s\].
    pub omega_m_rad_s: f64,
    /// Wheel speed \[rad/s\].
    pub omega_v_rad_s: f64,
    /// Motor acceleration \[rad/s²\] with the present modelled torques.
    pub accel_m_rad_s2: f64,
    /// Wheel acceleration \[rad/s²\] with the present modelled torques.
    pub accel_v_rad_s2: f64,
    /// Slip of each clutch, `w_m - R_k w_v` \[rad/s\].
    pub slip_rad_s: [f64; 2],
    /// Its standard deviation \[rad/s\] (0 for a stuck clutch in a stuck mode).
    pub slip_sd_rad_s: [f64; 2],
    /// Its rate \[rad/s²\].
    pub slip_rate_rad_s2: [f64; 2],
    /// Road load at the wheels \[N·m\].
    pub load_nm: f64,
    /// Its standard deviation \[N·m\]: large until the filter has settled after power-up.
    pub load_sd_nm: f64,
    /// Each clutch's friction gain, transmitted over modelled capacity while slipping, as the
    /// controller should use it \[-\]: the filter's estimate once its uncertainty is below
    /// [`GAIN_TRUSTED_SD`], the last trusted value above [`GAIN_UNTRUSTED_SD`], blended between
    /// (while a gain converges from its prior, the filter's mean wanders with the sensors' noise
    /// by as much as its prior's spread, and a capacity command that followed it would pass
    /// that noise to the wheels).
    pub gain: [f64; 2],
    /// The filter's own estimate of each gain \[-\] and its standard deviation.
    pub gain_filter: [(f64, f64); 2],
    /// Motor acceleration disturbance \[rad/s²\].
    pub motor_disturbance_rad_s2: f64,
    /// Torque each clutch transmits \[N·m\] (a stuck one's from the 1-DOF balance).
    pub clutch_torque_nm: [f64; 2],
}

/// The controller's drivetrain constants the estimator needs.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Driveline {
    ratio: [f64; 2],
    eta: f64,
    j_m: f64,
    j_v: f64,
}

/// The estimator's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimatorConfig {
    /// The motor and the output speed sensors (the output one referred to the wheels).
    pub sensors: [SensorModel; 2],
    /// Process noise.
    pub tuning: Tuning,
}

impl EstimatorConfig {
    /// Ideal sensors, default tuning.
    pub const IDEAL: EstimatorConfig = EstimatorConfig {
        sensors: [SensorModel::IDEAL, SensorModel::IDEAL],
        tuning: Tuning::DEFAULT,
    };
}

/// The filter's state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimator {
    k: Driveline,
    cfg: EstimatorConfig,
    period_s: f64,
    x: Vector,
    p: Matrix,
    coupling: Coupling,
    t_s: f64,
    primed: bool,
    /// The model's accelerations at the last prediction, for the delay correction.
    accel: [f64; 2],
    /// Break-away test in a stuck mode: the measured slip's exponential mean.
    slip_mean_rad_s: f64,
    /// Each reading as it came (motor, output), and when it last changed \[rad/s, s\].
    changed: [(f64, f64); 2],
    /// What the output reading carries that the rigid model does not, as a variance added to
    /// the reading's ([`Estimator::set_output_model_error`]).
    output_model_variance: f64,
    /// The mean capacities of the last sample and their rates \[N·m, N·m/s\].
    last_capacity: [f64; 2],
    capacity_rate: [f64; 2],
    /// Each gain error as last trusted ([`Estimate::gain`]).
    trusted: [f64; 2],
    /// The direction each clutch's torque acts in (the sign of its slip), with hysteresis: it
    /// turns only once the slip estimate is past zero by [`DIR_SIGMAS`] of its spread. Near
    /// zero slip the estimate's noise would flip a plain sign, and with it the whole capacity.
    dir: [f64; 2],
    /// The slips and their standard deviations at the last sample, for the stick test.
    last_slip: [(f64, f64); 2],
    /// When the present stuck mode began, and how long its start is in doubt \[s\].
    stuck: Option<Stuck>,
    /// In the slipping mode, the side of zero each clutch's slip has been clearly on (+1, -1;
    /// 0 for none yet): only coming back from there can it stick (a clutch just released slips
    /// from zero, and its estimate's noise crosses zero at first).
    armed: [f64; 2],
}

/// A stuck mode the estimator entered, and since when.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stuck {
    /// The clutch stuck.
    pub gear: Gear,
    /// Since \[s\].
    pub since_s: f64,
    /// How long after `since_s` the lock-up is in doubt \[s\]: the slip estimate crossed zero
    /// within its own uncertainty, and the true slip may still close that far at the rate it
    /// had (0 when the controller set the mode, or with exact readings).
    pub doubt_s: f64,
}

/// The accelerations and the transition of one mode at a state.
struct Dynamics {
    accel: [f64; 2],
    clutch_nm: [f64; 2],
    f: Transition,
}

impl Estimator {
    /// An estimator for the controller's model `p` sampled every `period_s`, the machine in
    /// `coupling`; the clutches' gain errors start at `gain_error` (the adapted values).
    pub fn new(
        p: &MachineParams,
        period_s: f64,
        cfg: EstimatorConfig,
        coupling: Coupling,
        gain_error: [f64; 2],
    ) -> Self {
        let mut x = [0.0; N];
        x[G[0]] = gain_error[0];
        x[G[1]] = gain_error[1];
        Self {
            k: Driveline {
                ratio: [p.total_ratio(Gear::First), p.total_ratio(Gear::Second)],
                eta: p.eta,
                j_m: p.j_m_kg_m2,
                j_v: p.j_v_kg_m2(),
            },
            cfg,
            period_s,
            x,
            p: [[0.0; N]; N],
            coupling,
            t_s: 0.0,
            primed: false,
            accel: [0.0; 2],
            slip_mean_rad_s: 0.0,
            changed: [(f64::NAN, f64::NEG_INFINITY); 2],
            output_model_variance: 0.0,
            last_capacity: [0.0; 2],
            capacity_rate: [0.0; 2],
            trusted: gain_error,
            dir: [1.0; 2],
            last_slip: [(0.0, 0.0); 2],
            armed: [0.0; 2],
            stuck: match coupling {
                Coupling::Locked(gear) => Some(Stuck {
                    gear,
                    since_s: f64::NEG_INFINITY,
                    doubt_s: 0.0,
                }),
                Coupling::Slipping => None,
            },
        }
    }

    /// The mode the model is in.
    pub fn coupling(&self) -> Coupling {
        self.coupling
    }

    /// The stuck mode the model is in, if any, and since when.
    pub fn stuck(&self) -> Option<Stuck> {
        self.stuck
    }

    /// Switches the model's mode from the next sample on (the controller's knowledge: it
    /// clamped a clutch, or released one). Into a stuck mode the states are projected onto
    /// `w_m = R_k w_v` (the speeds' weighted mean, by their variances); into the slipping mode
    /// the motor disturbance starts afresh.
    pub fn set_coupling(&mut self, c: Coupling) {
        if c == self.coupling {
            return;
        }
        self.enter(c, self.t_s, 0.0);
    }

    fn enter(&mut self, c: Coupling, t_s: f64, doubt_s: f64) {
        self.coupling = c;
        self.armed = [0.0; 2];
        self.stuck = match c {
            Coupling::Locked(gear) => Some(Stuck {
                gear,
                since_s: t_s,
                doubt_s,
            }),
            Coupling::Slipping => None,
        };
        match c {
            Coupling::Locked(g) => {
                self.slip_mean_rad_s = 0.0;
                self.project(self.k.ratio[g.index()]);
            }
            Coupling::Slipping => {
                // The motor leaves the wheels: its speed is its own again, and so is what
                // explains its acceleration.
                self.x[D_M] = 0.0;
                self.reset_state(D_M, PRIOR_DISTURBANCE_SD * PRIOR_DISTURBANCE_SD);
                let var = self.p[W_M][W_M];
                self.reset_state(W_M, var);
            }
        }
    }

    /// The adapted gain errors, written into the states (a new shift's prior).
    pub fn set_gain_error(&mut self, gain_error: [f64; 2]) {
        for k in 0..2 {
            self.x[G[k]] = gain_error[k];
        }
        self.trusted = gain_error;
    }

    /// How far the output reading may be from the rigid model's wheel speed for a reason the
    /// model lacks, `rad_s` \[rad/s\] (the gear side's oscillation on a compliant shaft, as
    /// the paper controller's shaft observer has it): its square is added to the reading's
    /// variance, so that the filter
    /// does not learn the oscillation as friction gains, road load or a break-away. 0 by
    /// default, and 0 for a rigid model.
    pub fn set_output_model_error(&mut self, rad_s: f64) {
        let v = rad_s * rad_s;
        self.output_model_variance = if v.is_finite() { v } else { 0.0 };
    }

    /// One sample: the model driven by `u` from the last sample to `t_s`, then the readings
    /// (`None` for one the monitor does not trust).
    pub fn step(&mut self, t_s: f64, u: &Inputs, omega_m: Option<f64>, omega_v: Option<f64>) {
        if !t_s.is_finite() {
            return;
        }
        if !self.primed {
            self.prime(t_s, omega_m, omega_v);
            return;
        }
        let dt = t_s - self.t_s;
        if dt > 0.0 {
            for c in 0..2 {
                self.capacity_rate[c] = (u.capacity_nm[c] - self.last_capacity[c]) / dt;
                self.last_capacity[c] = u.capacity_nm[c];
            }
            self.predict(dt, u);
            self.t_s = t_s;
        }
        for (i, y) in [omega_m, omega_v].into_iter().enumerate() {
            if let Some(y) = y
                && y != self.changed[i].0
            {
                self.changed[i] = (y, t_s);
            }
        }
        let period = self.period_s;
        // Each reading corrected for its delay, with its variance.
        let mut readings = [None; 2];
        for (i, y) in [(W_M, omega_m), (W_V, omega_v)] {
            let Some(y) = y.filter(|y| y.is_finite()) else {
                continue;
            };
            let s = &self.cfg.sensors[i];
            let w = self.x[i];
            let corr = s.delay_s(w, period) * self.accel[i];
            let mut r = (s.variance(w, period) + 0.25 * corr * corr).max(VARIANCE_FLOOR);
            if i == W_V {
                r += self.output_model_variance;
            }
            readings[i] = Some((y + corr, r));
        }
        if let (Coupling::Locked(g), Some((ym, rm)), Some((yv, rv))) =
            (self.coupling, readings[W_M], readings[W_V])
        {
            self.breakaway_test(g, u, (ym, rm), (yv, rv), dt.max(0.0));
        }
        let ratio = match self.coupling {
            Coupling::Locked(g) => Some(self.k.ratio[g.index()]),
            Coupling::Slipping => None,
        };
        for (i, reading) in readings.iter().enumerate() {
            let Some((y, r)) = *reading else {
                continue;
            };
            let mut h = [0.0; N];
            h[i] = 1.0;
            if update_scalar(&mut self.x, &mut self.p, &h, y, r).is_some()
                && let Some(r) = ratio
            {
                // The update keeps `w_m = R_k w_v` in expectation; rounding does not.
                self.x[W_M] = r * self.x[W_V];
            }
        }
        self.bound_gains();
        for c in 0..2 {
            if self.gain_weight(c) >= 1.0 {
                self.trusted[c] = self.x[G[c]];
            }
        }
        if self.coupling == Coupling::Slipping {
            self.stick_test(t_s, u);
        }
        let r = self.k.ratio;
        for c in 0..2 {
            let (slip, sd) = (self.x[W_M] - r[c] * self.x[W_V], self.slip_sd(r[c]));
            self.last_slip[c] = (slip, sd);
            let h = (DIR_SIGMAS * sd).max(DIR_SLIP_RAD_S);
            if slip > h {
                self.dir[c] = 1.0;
            } else if slip < -h {
                self.dir[c] = -1.0;
            }
        }
    }

    /// In the slipping mode, a clutch whose slip estimate has reached or crossed zero sticks if
    /// the torque it must then carry fits its capacity (the plant's own lock-up test): the model
    /// enters its stuck mode. The lock-up is in doubt for as long as the true slip, which the
    /// estimate may have run ahead of by [`LOCK_DOUBT_SIGMAS`] of its spread, would take to close
    /// at the rate the estimate had.
    fn stick_test(&mut self, t_s: f64, u: &Inputs) {
        let r = self.k.ratio;
        for c in 0..2 {
            let slip = self.x[W_M] - r[c] * self.x[W_V];
            let (last, last_sd) = self.last_slip[c];
            let sd = self.slip_sd(r[c]).max(last_sd);
            // Reached zero from the side it was armed on, at the last sample's arming.
            let reached = self.armed[c] * last > 0.0 && self.armed[c] * slip <= 0.0;
            // A clutch that broke away near zero slip and never left the doubt band may drift
            // to the side its friction opposes: there the model has it cross zero too (the
            // plant would stick or turn its friction round), not slip on against its torque;
            // beyond the band that turns the direction round, and beyond the swing of a
            // compliant shaft's gear side that the readings carry.
            let swing = r[c] * libm::sqrt(self.output_model_variance);
            let h = (DIR_SIGMAS * sd)
                .max(DIR_SLIP_RAD_S)
                .max(DIR_SIGMAS * swing);
            let wrong_side = self.armed[c] == 0.0 && self.dir[c] * slip < -h;
            if libm::fabs(slip) > (LOCK_DOUBT_SIGMAS * sd).max(ARM_SLIP_RAD_S) {
                self.armed[c] = if slip > 0.0 { 1.0 } else { -1.0 };
            }
            if !(reached || wrong_side) || u.capacity_nm[c] <= 0.0 {
                continue;
            }
            let g = if c == 0 { Gear::First } else { Gear::Second };
            let coupling = self.coupling;
            self.coupling = Coupling::Locked(g);
            let stuck = self.dynamics(u, 0.0);
            self.coupling = coupling;
            let fits = libm::fabs(stuck.clutch_nm[c]) <= (1.0 + self.x[G[c]]) * u.capacity_nm[c];
            if fits {
                let rate = libm::fabs(self.accel[0] - r[c] * self.accel[1]);
                let doubt = LOCK_DOUBT_SIGMAS * last_sd / rate.max(LOCK_DOUBT_RATE_MIN_RAD_S2);
                self.enter(Coupling::Locked(g), t_s, doubt.min(LOCK_DOUBT_MAX_S));
                return;
            }
        }
    }

    /// In a stuck mode, the measured slip `y_m - R_k y_v` averaged over [`BREAKAWAY_TAU_S`]:
    /// beyond [`BREAKAWAY_SIGMAS`] of its own spread and [`BREAKAWAY_SLIP_RAD_S`], the clutch
    /// has broken away, and the model slips from here on, the motor's reading taken as it is.
    /// A clutch clamped far beyond what it carries (below the lowest friction gain's share of
    /// its modelled capacity, `1 +` [`GAIN_ERROR_RANGE`]`.0`: in drive) whose slip is measured
    /// against a reading that has not changed at all, to the bit, for [`FROZEN_READING_S`] has
    /// not broken away: a live reading always moves a little, and a stuck one is the monitor's
    /// frozen-reading check's to find. (Taken as a break-away, an output reading stuck in drive
    /// set the model slipping on it, its road load jumped by 2 kN·m, and the drive law's motor
    /// torque from 290 to 845 N·m, 1.37 times the demand at the wheels, until the
    /// frozen-reading check found the sensor 45 ms later.) Either alone is no such evidence:
    /// a clutch whose capacity is lost breaks away from its clamp on live readings, and one
    /// released in a shift breaks away whatever the readings, its slip then the monitor's to
    /// check.
    fn breakaway_test(
        &mut self,
        g: Gear,
        u: &Inputs,
        (ym, rm): (f64, f64),
        (yv, rv): (f64, f64),
        dt: f64,
    ) {
        let r = self.k.ratio[g.index()];
        let z = ym - r * yv;
        let alpha = (dt / BREAKAWAY_TAU_S).min(1.0);
        self.slip_mean_rad_s += alpha * (z - self.slip_mean_rad_s);
        let var = (rm + r * r * rv) * alpha / (2.0 - alpha).max(1e-9);
        let bound = (BREAKAWAY_SIGMAS * libm::sqrt(var)).max(BREAKAWAY_SLIP_RAD_S);
        if libm::fabs(self.slip_mean_rad_s) > bound && self.can_break_away(g, u) {
            self.dir[g.index()] = if self.slip_mean_rad_s < 0.0 {
                -1.0
            } else {
                1.0
            };
            self.enter(Coupling::Slipping, self.t_s, 0.0);
            self.x[W_M] = ym;
            self.reset_state(W_M, rm);
            self.x[D_M] = 0.0;
            self.reset_state(D_M, PRIOR_DISTURBANCE_SD * PRIOR_DISTURBANCE_SD);
        }
    }

    /// Whether clutch `g`, its measured slip out of its band, may be taken to have broken away
    /// ([`Self::breakaway_test`]): not while clamped far beyond what it carries against a
    /// frozen reading.
    fn can_break_away(&self, g: Gear, u: &Inputs) -> bool {
        let live = self
            .changed
            .iter()
            .all(|&(_, since)| self.t_s - since < FROZEN_READING_S);
        let carried = libm::fabs(self.dynamics(u, 0.0).clutch_nm[g.index()]);
        live || carried >= (1.0 + GAIN_ERROR_RANGE.0) * u.capacity_nm[g.index()]
    }

    /// The estimate with the present modelled torques `now` (the actuators' values at this
    /// sample, the brake's included).
    pub fn estimate(&self, now: &Inputs) -> Estimate {
        let d = self.dynamics(now, 0.0);
        let (wm, wv) = (self.x[W_M], self.x[W_V]);
        let r = self.k.ratio;
        Estimate {
            omega_m_rad_s: wm,
            omega_v_rad_s: wv,
            accel_m_rad_s2: d.accel[0],
            accel_v_rad_s2: d.accel[1],
            slip_rad_s: [wm - r[0] * wv, wm - r[1] * wv],
            slip_sd_rad_s: [self.slip_sd(r[0]), self.slip_sd(r[1])],
            slip_rate_rad_s2: [
                d.accel[0] - r[0] * d.accel[1],
                d.accel[0] - r[1] * d.accel[1],
            ],
            load_nm: self.x[LOAD],
            load_sd_nm: libm::sqrt(self.p[LOAD][LOAD].max(0.0)),
            gain: [1.0 + self.gain_used(0), 1.0 + self.gain_used(1)],
            gain_filter: [
                (1.0 + self.x[G[0]], libm::sqrt(self.p[G[0]][G[0]].max(0.0))),
                (1.0 + self.x[G[1]], libm::sqrt(self.p[G[1]][G[1]].max(0.0))),
            ],
            motor_disturbance_rad_s2: self.x[D_M],
            clutch_torque_nm: d.clutch_nm,
        }
    }

    /// Whether the wheels (nearly) stand with no brake on: the rolling resistance then holds
    /// what the drive leaves, and the load follows the drive ([`Tuning::load_at_rest`]). With
    /// the brake holding them, the road is not observable and its load is kept.
    fn at_rest(&self, u: &Inputs) -> bool {
        libm::fabs(self.x[W_V]) < REST_RAD_S && u.brake_nm < BRAKE_HOLDS_NM
    }

    /// How far the controller follows the filter's gain of clutch `c`: 1 at or below
    /// [`GAIN_TRUSTED_SD`], 0 at or above [`GAIN_UNTRUSTED_SD`], linear between.
    fn gain_weight(&self, c: usize) -> f64 {
        let sd = libm::sqrt(self.p[G[c]][G[c]].max(0.0));
        ((GAIN_UNTRUSTED_SD - sd) / (GAIN_UNTRUSTED_SD - GAIN_TRUSTED_SD)).clamp(0.0, 1.0)
    }

    /// The gain error the controller uses ([`Estimate::gain`]).
    fn gain_used(&self, c: usize) -> f64 {
        let w = self.gain_weight(c);
        self.trusted[c] + w * (self.x[G[c]] - self.trusted[c])
    }

    /// The standard deviation of `w_m - r w_v`.
    fn slip_sd(&self, r: f64) -> f64 {
        let p = &self.p;
        let var = p[W_M][W_M] - 2.0 * r * p[W_M][W_V] + r * r * p[W_V][W_V];
        libm::sqrt(var.max(0.0))
    }

    /// The gain errors and their standard deviations now.
    pub fn gain_error(&self) -> ([f64; 2], [f64; 2]) {
        (
            [self.x[G[0]], self.x[G[1]]],
            [
                libm::sqrt(self.p[G[0]][G[0]].max(0.0)),
                libm::sqrt(self.p[G[1]][G[1]].max(0.0)),
            ],
        )
    }

    fn prime(&mut self, t_s: f64, omega_m: Option<f64>, omega_v: Option<f64>) {
        let wv = omega_v.filter(|w| w.is_finite());
        let wm = omega_m.filter(|w| w.is_finite());
        let r = match self.coupling {
            Coupling::Locked(g) => self.k.ratio[g.index()],
            Coupling::Slipping => self.k.ratio[0],
        };
        self.x[W_V] = wv.or(wm.map(|w| w / r)).unwrap_or(0.0);
        self.x[W_M] = wm.unwrap_or(r * self.x[W_V]);
        let sd = self.cfg.tuning.gain_sd_prior;
        let mut p = [[0.0; N]; N];
        p[W_M][W_M] = PRIOR_SPEED_SD * PRIOR_SPEED_SD;
        p[W_V][W_V] = PRIOR_SPEED_SD * PRIOR_SPEED_SD / (r * r);
        p[D_M][D_M] = PRIOR_DISTURBANCE_SD * PRIOR_DISTURBANCE_SD;
        p[LOAD][LOAD] = PRIOR_LOAD_SD * PRIOR_LOAD_SD;
        p[G[0]][G[0]] = sd * sd;
        p[G[1]][G[1]] = sd * sd;
        self.p = p;
        if let Coupling::Locked(g) = self.coupling {
            self.project(self.k.ratio[g.index()]);
        }
        self.t_s = t_s;
        self.primed = true;
    }

    /// Projects the speeds onto `w_m = R w_v`: the motor's reading and the wheels' are one speed
    /// now, fused by their variances.
    fn project(&mut self, r: f64) {
        // w_v' = (var_m/r² · w_v + var_v · w_m/r) / (var_m/r² + var_v), as a linear map T on
        // the state: x' = T x, P' = T P T^T.
        let vm = self.p[W_M][W_M] / (r * r);
        let vv = self.p[W_V][W_V];
        let (a, b) = if vm + vv > 0.0 {
            (vm / (vm + vv), vv / (vm + vv) / r)
        } else {
            (1.0, 0.0)
        };
        // Row W_V of T: a e_WV + b e_WM; row W_M: r times it.
        let row_v = |x: &Vector| a * x[W_V] + b * x[W_M];
        let wv = row_v(&self.x);
        self.x[W_V] = wv;
        self.x[W_M] = r * wv;
        let p = self.p;
        let mut tp = p;
        for c in 0..N {
            let v = a * p[W_V][c] + b * p[W_M][c];
            tp[W_V][c] = v;
            tp[W_M][c] = r * v;
        }
        let mut out = tp;
        for row in 0..N {
            let v = a * tp[row][W_V] + b * tp[row][W_M];
            out[row][W_V] = v;
            out[row][W_M] = r * v;
        }
        self.p = out;
    }

    /// Sets state `i` to be uncorrelated with the others, with variance `var`.
    fn reset_state(&mut self, i: usize, var: f64) {
        for j in 0..N {
            self.p[i][j] = 0.0;
            self.p[j][i] = 0.0;
        }
        self.p[i][i] = var;
    }

    fn bound_gains(&mut self) {
        let sd = self.cfg.tuning.gain_sd_max;
        for &i in &G {
            self.x[i] = self.x[i].clamp(GAIN_ERROR_RANGE.0, GAIN_ERROR_RANGE.1);
            if self.p[i][i] > sd * sd {
                // Rescale the row and column so that the covariance stays positive.
                let s = sd / libm::sqrt(self.p[i][i]);
                for j in 0..N {
                    self.p[i][j] *= s;
                    self.p[j][i] *= s;
                }
            }
        }
    }

    /// Whether the gain of clutch `c` is observable under torques `u`: it slips (in the model)
    /// by more than [`Tuning::gain_slip_min_rad_s`] at more than
    /// [`Tuning::gain_capacity_min_nm`] (the window where production controllers adapt too).
    fn gain_observable(&self, c: usize, u: &Inputs) -> bool {
        let t = &self.cfg.tuning;
        let slipping = match self.coupling {
            Coupling::Slipping => true,
            Coupling::Locked(g) => g.index() != c,
        };
        let slip = self.x[W_M] - self.k.ratio[c] * self.x[W_V];
        // Slipping at the last sample too: a prediction that opens a slip within the sample
        // (a release at a long period) is not yet evidence of a gain.
        // Both clear of zero by the slip's own doubt, which the sensors' noise sets.
        let (last, last_sd) = self.last_slip[c];
        let min = t.gain_slip_min_rad_s.max(LOCK_DOUBT_SIGMAS * last_sd);
        slipping
            && libm::fabs(slip) > min
            && libm::fabs(last) > min
            && u.capacity_nm[c] > t.gain_capacity_min_nm
            && libm::fabs(self.capacity_rate[c]) < t.gain_steady_per_s * u.capacity_nm[c]
    }

    /// The accelerations of the present mode at the present state under torques `u`, and the
    /// transition over `dt` (in which only observable gains are coupled).
    fn dynamics(&self, u: &Inputs, dt: f64) -> Dynamics {
        let k = &self.k;
        let x = &self.x;
        let wv = x[W_V];
        let observable = [self.gain_observable(0, u), self.gain_observable(1, u)];
        // The brake is a Coulomb friction: moving, it opposes the motion with its capacity;
        // once that would stop the wheels within a sample (or they stand), it holds whatever
        // else acts on them, up to its capacity. `j` is the inertia the net torque acts on.
        let period = self.period_s;
        let brake = |net: f64, j: f64| {
            let kinetic = libm::copysign(u.brake_nm, wv);
            let moving = wv != 0.0 && (wv + (net - kinetic) / j * period) * wv > 0.0;
            if moving {
                kinetic
            } else {
                net.clamp(-u.brake_nm, u.brake_nm)
            }
        };
        let sign = |c: usize| self.dir[c];
        let mut f = Transition::IDENTITY;
        match self.coupling {
            Coupling::Slipping => {
                let mut t_c = [0.0; 2];
                let mut gain = [0.0; 2];
                let mut drive = 0.0;
                for c in 0..2 {
                    let sc = sign(c) * u.capacity_nm[c];
                    t_c[c] = (1.0 + x[G[c]]) * sc;
                    gain[c] = wheel_gain(k.eta, k.ratio[c], t_c[c], wv);
                    drive += gain[c] * t_c[c];
                    // The gains are learnt from the wheels' balance only (module doc).
                    if observable[c] {
                        f.set(c, W_V, G[c], gain[c] * sc * dt / k.j_v);
                    }
                }
                let a_m = (u.motor_nm - t_c[0] - t_c[1]) / k.j_m + x[D_M];
                let net = drive - x[LOAD];
                let a_v = (net - brake(net, k.j_v)) / k.j_v;
                f.set(2, W_M, D_M, dt);
                f.set(3, W_V, LOAD, -dt / k.j_v);
                Dynamics {
                    accel: [a_m, a_v],
                    clutch_nm: t_c,
                    f,
                }
            }
            Coupling::Locked(g) => {
                let (l, o) = (g.index(), g.other().index());
                let r = k.ratio[l];
                let so = sign(o) * u.capacity_nm[o];
                let t_co = (1.0 + x[G[o]]) * so;
                let k_l = wheel_gain(k.eta, r, u.motor_nm, wv);
                let k_o = wheel_gain(k.eta, k.ratio[o], t_co, wv);
                let j_eq = k.j_v + k_l * k.j_m * r;
                let net = k_l * u.motor_nm + (k_o - k_l) * t_co - x[LOAD];
                let a_v = (net - brake(net, j_eq)) / j_eq;
                let mut t_c = [0.0; 2];
                t_c[o] = t_co;
                t_c[l] = u.motor_nm - t_co - k.j_m * r * a_v;
                let dv_load = -dt / j_eq;
                let dv_gain = if observable[o] {
                    (k_o - k_l) * so * dt / j_eq
                } else {
                    0.0
                };
                f.set(0, W_V, LOAD, dv_load);
                f.set(1, W_V, G[o], dv_gain);
                f.set(2, W_M, LOAD, r * dv_load);
                f.set(3, W_M, G[o], r * dv_gain);
                Dynamics {
                    accel: [r * a_v, a_v],
                    clutch_nm: t_c,
                    f,
                }
            }
        }
    }

    fn predict(&mut self, dt: f64, u: &Inputs) {
        let d = self.dynamics(u, dt);
        let observable = [self.gain_observable(0, u), self.gain_observable(1, u)];
        for c in 0..2 {
            if !observable[c] {
                // Held: no measurement may move it while it cannot be seen.
                let var = self.p[G[c]][G[c]];
                self.reset_state(G[c], var);
            }
        }
        self.accel = d.accel;
        match self.coupling {
            Coupling::Slipping => {
                self.x[W_M] += d.accel[0] * dt;
                self.x[W_V] += d.accel[1] * dt;
            }
            Coupling::Locked(g) => {
                self.x[W_V] += d.accel[1] * dt;
                self.x[W_M] = self.k.ratio[g.index()] * self.x[W_V];
            }
        }
        d.f.propagate(&mut self.p);
        let t = &self.cfg.tuning;
        let q_speed = t.speed * dt;
        match self.coupling {
            Coupling::Slipping => {
                self.p[W_M][W_M] += q_speed;
                self.p[W_V][W_V] += q_speed / (self.k.ratio[0] * self.k.ratio[0]);
                self.p[D_M][D_M] += t.motor_disturbance * dt;
                let q_load = if self.at_rest(u) {
                    t.load_at_rest
                } else {
                    t.load_in_shift
                };
                self.p[LOAD][LOAD] += q_load * dt;
                for c in 0..2 {
                    if self.p[G[c]][G[c]] < t.gain_sd_max * t.gain_sd_max {
                        self.p[G[c]][G[c]] += t.gain * dt;
                    }
                }
            }
            Coupling::Locked(g) => {
                // Speed noise along the constraint `w_m = R w_v`.
                let r = self.k.ratio[g.index()];
                let qv = q_speed / (r * r);
                self.p[W_V][W_V] += qv;
                self.p[W_V][W_M] += r * qv;
                self.p[W_M][W_V] += r * qv;
                self.p[W_M][W_M] += r * r * qv;
                // A stuck clutch let go toward the torque it must carry may break away at any
                // moment (a release): then the road is taken as a shift takes it, so that the
                // break-away's transient is not learnt as a road. One whose capacity rises (a
                // clamp) does not.
                let l = g.index();
                let near = (1.0 + self.x[G[l]]) * u.capacity_nm[l]
                    < STUCK_MARGIN * libm::fabs(d.clutch_nm[l])
                    && self.capacity_rate[l] <= 0.0;
                let q_load = if self.at_rest(u) {
                    t.load_at_rest
                } else if near {
                    t.load_in_shift
                } else {
                    t.load_in_gear
                };
                self.p[LOAD][LOAD] += q_load * dt;
                for c in 0..2 {
                    if self.p[G[c]][G[c]] < t.gain_sd_max * t.gain_sd_max {
                        self.p[G[c]][G[c]] += t.gain * dt;
                    }
                }
            }
        }
    }
}
impl Estimator {
    /// TEMP debug.
    pub fn dbg(&self) -> (Vector, Matrix) {
        (self.x, self.p)
    }
}
