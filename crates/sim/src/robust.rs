//! Monte Carlo robustness: the plant's true parameters drawn around the controller's nominal
//! model, and sensors with noise and encoder quantization.
//!
//! The controller is always built from the scenario as written ([`crate::controller::controller_model`]);
//! each sample then runs it against a *true* machine drawn from [`Spread`]:
//!
//! * `J_m` (motor inertia) and `J_v` (vehicle inertia: mass and wheel inertias together) scaled
//!   by `1 + u·inertia_rel`;
//! * `theta_m`, `theta_c1`, `theta_c2` (actuator lags) by `1 + u·theta_rel`, each on its own;
//! * `eta` by `1 + u·eta_rel`;
//! * each clutch's friction gain (capacity per commanded capacity) by `1 + u·clutch_gain_rel`;
//! * the road's grade by `+ u·grade_percent` and rolling resistance by `+ u·rolling`
//!   (at least 0); the controller never knew either;
//!
//! with `u` uniform on `[-1, 1]`, drawn anew for every parameter. The speed sensors are
//! [`Encoder`]s: pulse-period measurement on a toothed wheel plus Gaussian noise.
//!
//! Every sample has its own 64-bit seed, derived from the study's seed and the sample's index,
//! so the worst one reruns on its own. The generator is [`SplitMix64`] ([`crate::rng`]), whose
//! draws a published seed gives forever.
pub use crate::rng::SplitMix64;

use crate::Scenario;
use crate::controller::build_controller;
use crate::recorder::NullRecorder;
use crate::run::simulate_sensed;
use crate::shift::ShiftMetrics;
use powershift_control::Measurement;
use powershift_plant::model::{IDX_OMEGA_M, IDX_OMEGA_V};
use powershift_plant::{Range, RangeError, State};

/// Half-widths of the draws; see the module doc. Defaults are the calibration issue's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spread {
    /// `J_m` and `J_v`, relative \[-\]. Default 0.20.
    pub inertia_rel: f64,
    /// Actuator time constants, relative \[-\]. Default 0.30.
    pub theta_rel: f64,
    /// Final-drive efficiency, relative \[-\]. Default 0.05.
    pub eta_rel: f64,
    /// Clutch friction gains, relative \[-\]. Default 0.15.
    pub clutch_gain_rel: f64,
    /// Road grade, absolute \[%\]. Default 3.
    pub grade_percent: f64,
    /// Rolling resistance coefficient, absolute \[-\]. Default 0.01.
    pub rolling: f64,
}

impl Default for Spread {
    fn default() -> Self {
        Spread {
            inertia_rel: 0.20,
            theta_rel: 0.30,
            eta_rel: 0.05,
            clutch_gain_rel: 0.15,
            grade_percent: 3.0,
            rolling: 0.01,
        }
    }
}

impl Spread {
    /// No mismatch at all.
    pub const NONE: Spread = Spread {
        inertia_rel: 0.0,
        theta_rel: 0.0,
        eta_rel: 0.0,
        clutch_gain_rel: 0.0,
        grade_percent: 0.0,
        rolling: 0.0,
    };
}

/// The speed sensors. Defaults: 60 pulses per motor revolution, 1000 per wheel revolution (an
/// output-shaft wheel of 50 teeth ahead of a final drive of about 20), noise 0.2 rad/s on the
/// motor and 0.005 rad/s on the wheels (one standard deviation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorSpec {
    /// Pulses per motor revolution; 0 for an ideal (unquantized) sensor.
    pub motor_pulses_per_rev: u32,
    /// Pulses per wheel revolution; 0 for an ideal sensor.
    pub wheel_pulses_per_rev: u32,
    /// Motor speed noise, one standard deviation \[rad/s\].
    pub motor_noise_rad_s: f64,
    /// Wheel speed noise, one standard deviation \[rad/s\].
    pub wheel_noise_rad_s: f64,
}

impl Default for SensorSpec {
    fn default() -> Self {
        SensorSpec {
            motor_pulses_per_rev: 60,
            wheel_pulses_per_rev: 1000,
            motor_noise_rad_s: 0.2,
            wheel_noise_rad_s: 0.005,
        }
    }
}

impl SensorSpec {
    /// Ideal sensors: the true speeds.
    pub const IDEAL: SensorSpec = SensorSpec {
        motor_pulses_per_rev: 0,
        wheel_pulses_per_rev: 0,
        motor_noise_rad_s: 0.0,
        wheel_noise_rad_s: 0.0,
    };
}

/// The seed of sample `index` of a study seeded `seed`.
pub fn sample_seed(seed: u64, index: u64) -> u64 {
    let mut g = SplitMix64::new(seed ^ index.wrapping_mul(0xd1b5_4a32_d192_ed03));
    g.next_u64()
}

/// The true scenario of one sample: `nominal` with its machine and road drawn from `spread`.
pub fn draw(nominal: &Scenario, spread: &Spread, rng: &mut SplitMix64) -> Scenario {
    let mut sc = nominal.clone();
    let m = &mut sc.machine;
    let mut f = |half: f64| 1.0 + half * rng.sym();
    m.j_m_kg_m2 *= f(spread.inertia_rel);
    let jv = f(spread.inertia_rel);
    m.mass_kg *= jv;
    m.j_wheels_kg_m2 *= jv;
    m.theta_m_s *= f(spread.theta_rel);
    m.theta_c1_s *= f(spread.theta_rel);
    m.theta_c2_s *= f(spread.theta_rel);
    m.eta *= f(spread.eta_rel);
    m.clutch1_gain *= f(spread.clutch_gain_rel);
    m.clutch2_gain *= f(spread.clutch_gain_rel);
    sc.road.grade_percent += spread.grade_percent * rng.sym();
    sc.road.rolling_resistance = (sc.road.rolling_resistance + spread.rolling * rng.sym()).max(0.0);
    sc
}

/// One speed sensor: pulse-period measurement on a wheel of `ppr` teeth, plus noise.
///
/// The shaft angle is integrated from the true speed at each sample (linear in between, which
/// is how the sensor sees it at a 1 ms period); the reading is one pulse pitch over the time
/// between the last two pulse edges, found by interpolation within the period. So it lags by
/// up to a pulse interval and reads 0 once no pulse has come for [`Encoder::TIMEOUT_S`].
#[derive(Debug, Clone)]
pub struct Encoder {
    pitch_rad: f64,
    noise: f64,
    angle_rad: f64,
    last_t: f64,
    last_omega: f64,
    edges: [f64; 2],
    reading: f64,
}

impl Encoder {
    /// Reads zero when the last pulse is older than this \[s\].
    pub const TIMEOUT_S: f64 = 0.1;

    /// A sensor at rest at angle 0, at steady speed `omega0` since long before `t0`.
    pub fn new(ppr: u32, noise_rad_s: f64, t0: f64, omega0: f64) -> Self {
        let pitch_rad = if ppr == 0 {
            0.0
        } else {
            std::f64::consts::TAU / ppr as f64
        };
        let dt = if omega0 == 0.0 || ppr == 0 {
            f64::INFINITY
        } else {
            pitch_rad / omega0.abs()
        };
        Encoder {
            pitch_rad,
            noise: noise_rad_s,
            angle_rad: 0.0,
            last_t: t0,
            last_omega: omega0,
            edges: [t0 - dt, t0],
            reading: omega0,
        }
    }

    /// The reading at `t` of a shaft turning at `omega` now.
    pub fn read(&mut self, t: f64, omega: f64, rng: &mut SplitMix64) -> f64 {
        let noise = if self.noise > 0.0 {
            self.noise * rng.normal()
        } else {
            0.0
        };
        if self.pitch_rad == 0.0 {
            return omega + noise;
        }
        let dt = t - self.last_t;
        let a0 = self.angle_rad;
        let a1 = a0 + 0.5 * (self.last_omega + omega) * dt;
        // Edges crossed in (a0, a1], at linearly interpolated times.
        let (lo, hi) = (a0.min(a1), a0.max(a1));
        // Edges are taken in the order the shaft meets them, so a shaft turning backwards
        // gives edge times that increase too.
        let first = (lo / self.pitch_rad).floor() as i64 + 1;
        let last = (hi / self.pitch_rad).floor() as i64;
        let edge_time = |k: i64| {
            let frac = if a1 == a0 {
                1.0
            } else {
                ((k as f64 * self.pitch_rad - a0) / (a1 - a0)).clamp(0.0, 1.0)
            };
            self.last_t + frac * dt
        };
        let times: Vec<f64> = if a1 >= a0 {
            (first..=last).map(edge_time).collect()
        } else {
            (first..=last).rev().map(edge_time).collect()
        };
        for te in times {
            self.edges = [self.edges[1], te];
        }
        self.angle_rad = a1;
        self.last_t = t;
        self.last_omega = omega;
        let since = t - self.edges[1];
        let period = self.edges[1] - self.edges[0];
        self.reading = if since > Self::TIMEOUT_S || !period.is_finite() || period <= 0.0 {
            0.0
        } else {
            omega.signum() * self.pitch_rad / period.max(since)
        };
        self.reading + noise
    }
}

/// One sample's result.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Index in the study.
    pub index: u64,
    /// Its own seed.
    pub seed: u64,
    /// The true machine and road it ran.
    pub truth: Scenario,
    /// Its shift metrics, or why there are none.
    pub outcome: Result<Option<ShiftMetrics>, String>,
}

/// Runs the sample seeded `seed`: the nominal controller against a drawn machine, with
/// `sensors`.
pub fn run_sample(
    nominal: &Scenario,
    spread: &Spread,
    sensors: &SensorSpec,
    index: u64,
    seed: u64,
) -> Sample {
    let (truth, run) = sample_run(nominal, spread, sensors, seed, &mut NullRecorder);
    Sample {
        index,
        seed,
        truth,
        outcome: run.map(|r| r.shift),
    }
}

/// The machine and road drawn for the sample seeded `seed`, and its run with every sample's
/// row written to `recorder` (for a rerun that writes its trace).
pub fn sample_run(
    nominal: &Scenario,
    spread: &Spread,
    sensors: &SensorSpec,
    seed: u64,
    recorder: &mut dyn crate::recorder::Recorder,
) -> (Scenario, Result<crate::RunSummary, String>) {
    let mut rng = SplitMix64::new(seed);
    let truth = draw(nominal, spread, &mut rng);
    let outcome = truth
        .machine
        .validate()
        .map_err(|e| format!("the drawn machine is not valid: {e}"))
        .and_then(|()| build_controller(nominal).map_err(|e| e.to_string()))
        .and_then(|mut ctrl| {
            // The sensors start at the true speeds, steady since long before.
            let mut enc: Option<[Encoder; 2]> = None;
            let mut sense = |t: f64, x: &State| {
                let [motor, wheel] = enc.get_or_insert_with(|| {
                    [
                        Encoder::new(
                            sensors.motor_pulses_per_rev,
                            sensors.motor_noise_rad_s,
                            t,
                            x[IDX_OMEGA_M],
                        ),
                        Encoder::new(
                            sensors.wheel_pulses_per_rev,
                            sensors.wheel_noise_rad_s,
                            t,
                            x[IDX_OMEGA_V],
                        ),
                    ]
                });
                Measurement {
                    t_s: t,
                    omega_m_rad_s: motor.read(t, x[IDX_OMEGA_M], &mut rng),
                    omega_v_rad_s: wheel.read(t, x[IDX_OMEGA_V], &mut rng),
                }
            };
            simulate_sensed(&truth, &mut ctrl, &mut sense, recorder).map_err(|e| e.to_string())
        });
    (truth, outcome)
}

mod study;
pub use study::{
    Limits, MetricOf, MetricSummary, STUDY_METRICS, StudyRow, TRUTH_COLUMNS, percentile, run_study,
    samples_csv, summarize, summary_csv,
};

impl Spread {
    /// Every half-width finite and small enough that no drawn parameter reaches zero.
    pub fn check(&self) -> Result<(), RangeError> {
        RangeError::check("inertia_rel", self.inertia_rel, Range::closed(0.0, 0.9))?;
        RangeError::check("theta_rel", self.theta_rel, Range::closed(0.0, 0.9))?;
        RangeError::check("eta_rel", self.eta_rel, Range::closed(0.0, 0.5))?;
        RangeError::check(
            "clutch_gain_rel",
            self.clutch_gain_rel,
            Range::closed(0.0, 0.9),
        )?;
        RangeError::check(
            "grade_percent",
            self.grade_percent,
            Range::closed(0.0, 50.0),
        )?;
        RangeError::check("rolling", self.rolling, Range::closed(0.0, 0.5))
    }
}

impl SensorSpec {
    /// Noise finite and non-negative, at most 100 rad/s; pulses at most 100,000 a revolution.
    pub fn check(&self) -> Result<(), RangeError> {
        let pulses = Range::closed(0.0, 1e5);
        RangeError::check(
            "motor_noise",
            self.motor_noise_rad_s,
            Range::closed(0.0, 100.0),
        )?;
        RangeError::check(
            "wheel_noise",
            self.wheel_noise_rad_s,
            Range::closed(0.0, 100.0),
        )?;
        RangeError::check("motor_ppr", f64::from(self.motor_pulses_per_rev), pulses)?;
        RangeError::check("wheel_ppr", f64::from(self.wheel_pulses_per_rev), pulses)
    }
}
