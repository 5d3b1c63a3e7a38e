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
//! * a compliant driveline's shaft stiffness by `1 + u·shaft_stiffness_rel` (the damping
//!   coefficient kept); drawn only for a compliant machine, so that the draws of a rigid one
//!   are those they always were;
//!
//! with `u` uniform on `[-1, 1]`, drawn anew for every parameter. The speed pickups are the
//! study's ([`crate::sensors`]; the scenario's, or [`SensorsSpec::REALISTIC`] if it has none),
//! each sample with its own tooth errors and noise and a latency the controller does not know
//! (up to `latency_s`); the task's jitter is drawn up to `jitter_rel` of its period.
//!
//! Every sample has its own 64-bit seed, derived from the study's seed and the sample's index,
//! so the worst one reruns on its own. The generator is [`SplitMix64`] ([`crate::rng`]), whose
//! draws a published seed gives forever.
pub use crate::rng::SplitMix64;

use crate::Scenario;
use crate::controller::build_controller;
use crate::recorder::NullRecorder;
use crate::run::simulate_with;
pub use crate::sensors::SensorsSpec;
use crate::shift::ShiftMetrics;
use powershift_plant::{Range, RangeError};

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
    /// Shaft stiffness of a compliant driveline, relative \[-\]. Default 0.30.
    pub shaft_stiffness_rel: f64,
    /// Latency each pickup adds to its reading, unknown to the controller: uniform on
    /// `[0, latency_s]` \[s\] (real pickups only). Default 0.001.
    pub latency_s: f64,
    /// The task's jitter, relative to its period: up to `jitter_rel · period`, uniform
    /// \[-\]. Default 0.2.
    pub jitter_rel: f64,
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
            shaft_stiffness_rel: 0.30,
            latency_s: 0.001,
            jitter_rel: 0.2,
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
        shaft_stiffness_rel: 0.0,
        latency_s: 0.0,
        jitter_rel: 0.0,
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
    if sc.machine.is_compliant() {
        sc.machine.shaft_stiffness_nm_per_rad *= 1.0 + spread.shaft_stiffness_rel * rng.sym();
    }
    // Each sample's own tooth errors, noise and jitter, and a latency the controller never knew.
    sc.sensors.seed = rng.next_u64();
    if !sc.sensors.is_ideal() {
        sc.sensors.motor.latency_s += spread.latency_s * rng.unit();
        sc.sensors.output.latency_s += spread.latency_s * rng.unit();
    }
    let period = sc.controller.period_s;
    sc.controller.jitter_s =
        (sc.controller.jitter_s + spread.jitter_rel * period * rng.unit()).min(period);
    sc
}

/// One sample's result.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Index in the study.
    pub index: u64,
    /// Its own seed.
    pub seed: u64,
    /// Which shift of its machine, from 1 ([`run_machine`]).
    pub shift: u32,
    /// The friction gains (transmitted over modelled capacity) the controller had adapted
    /// by the end of the run, if it adapts.
    pub adapted_gain: Option<[f64; 2]>,
    /// The true machine and road it ran.
    pub truth: Scenario,
    /// Its shift metrics, or why there are none.
    pub outcome: Result<Option<ShiftMetrics>, String>,
}

/// The controller's scenario in a study with pickups `sensors`: `nominal` read through them
/// (the controller's estimator is told them).
pub fn known(nominal: &Scenario, sensors: &SensorsSpec) -> Scenario {
    Scenario {
        sensors: *sensors,
        ..nominal.clone()
    }
}

/// Runs the sample seeded `seed`: the nominal controller against a drawn machine, read through
/// `sensors` (each sample's own tooth errors, noise, latency and task jitter).
pub fn run_sample(
    nominal: &Scenario,
    spread: &Spread,
    sensors: &SensorsSpec,
    index: u64,
    seed: u64,
) -> Sample {
    let mut v = run_machine(nominal, spread, sensors, index, seed, 1);
    v.remove(0)
}

/// Runs `shifts` shifts of the machine of sample `seed` one after the other, each a power-up of
/// the controller with the friction gains the last one adapted ([`crate::scenario::ControllerSpec::gain_error`]),
/// as a TCU keeps them in non-volatile memory; each with its own sensor noise.
pub fn run_machine(
    nominal: &Scenario,
    spread: &Spread,
    sensors: &SensorsSpec,
    index: u64,
    seed: u64,
    shifts: u32,
) -> Vec<Sample> {
    let mut known = known(nominal, sensors);
    let truth = draw_sample(&known, spread, seed);
    let mut out = Vec::with_capacity(shifts as usize);
    for shift in 1..=shifts.max(1) {
        let mut this = truth.clone();
        this.sensors.seed =
            truth.sensors.seed ^ u64::from(shift - 1).wrapping_mul(0x9e37_79b9_7f4a_7c15);
        let (outcome, adapted) = match run_adapting(&known, &this, &mut NullRecorder) {
            Ok((r, adapted)) => (Ok(r.shift), adapted),
            Err(e) => (Err(e), None),
        };
        out.push(Sample {
            index,
            seed,
            shift,
            adapted_gain: adapted.map(|a| a.gain_error.map(|g| 1.0 + g)),
            truth: truth.clone(),
            outcome,
        });
        if let Some(a) = adapted {
            known.controller.gain_error = a.gain_error;
        }
    }
    out
}

/// The machine, road and pickups drawn for the sample seeded `seed`, and its first shift's run
/// with every sample's row written to `recorder` (for a rerun that writes its trace).
pub fn sample_run(
    nominal: &Scenario,
    spread: &Spread,
    sensors: &SensorsSpec,
    seed: u64,
    recorder: &mut dyn crate::recorder::Recorder,
) -> (Scenario, Result<crate::RunSummary, String>) {
    let known = known(nominal, sensors);
    let truth = draw_sample(&known, spread, seed);
    let run = run_truth(&known, &truth, recorder);
    (truth, run)
}

/// The true scenario of the sample seeded `seed` of a study whose controller knows `known`.
pub fn draw_sample(known: &Scenario, spread: &Spread, seed: u64) -> Scenario {
    let mut rng = SplitMix64::new(seed);
    draw(known, spread, &mut rng)
}

/// Runs the controller of `known` against the machine, road and pickups of `truth`, writing
/// its rows to `recorder`.
pub fn run_truth(
    known: &Scenario,
    truth: &Scenario,
    recorder: &mut dyn crate::recorder::Recorder,
) -> Result<crate::RunSummary, String> {
    run_adapting(known, truth, recorder).map(|(r, _)| r)
}

/// [`run_truth`], and the friction gains the controller adapted over the run.
fn run_adapting(
    known: &Scenario,
    truth: &Scenario,
    recorder: &mut dyn crate::recorder::Recorder,
) -> Result<
    (
        crate::RunSummary,
        Option<powershift_control::adaptation::Adapted>,
    ),
    String,
> {
    truth
        .machine
        .validate()
        .map_err(|e| format!("the drawn machine is not valid: {e}"))?;
    let mut ctrl = build_controller(known).map_err(|e| e.to_string())?;
    let r = simulate_with(truth, &mut ctrl, recorder).map_err(|e| e.to_string())?;
    Ok((r, ctrl.adapted()))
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
        RangeError::check("rolling", self.rolling, Range::closed(0.0, 0.5))?;
        RangeError::check(
            "shaft_stiffness_rel",
            self.shaft_stiffness_rel,
            Range::closed(0.0, 0.9),
        )?;
        RangeError::check(
            "latency_s",
            self.latency_s,
            powershift_control::estimator::SensorModel::LATENCY_RANGE,
        )?;
        RangeError::check("jitter_rel", self.jitter_rel, Range::closed(0.0, 1.0))
    }
}
