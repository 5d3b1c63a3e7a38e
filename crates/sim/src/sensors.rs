//! The speed pickups: toothed wheels read by a timer, with the errors real ones have.
//!
//! Each pickup ([`PickupSpec`]) sits on a shaft: the motor's, or (for the output speed) the
//! transmission's output shaft ahead of the final drive, or the wheel. It has `N` teeth; the
//! reading is made by **pulse-period** measurement (one pitch over the time between the last two
//! edges, each edge time taken to the timer's resolution; 0 once no edge has come for
//! [`Pickup::TIMEOUT_S`]) or by **counting** (the edges of the last sample window times the
//! pitch, over the window). Each tooth sits off its nominal place by a fixed error (drawn once
//! per pickup, so the error repeats every revolution), the reading is late by a latency (only
//! edges that far back count), and white Gaussian noise is added. The shaft's angle is integrated
//! from its true speed at each sample, linearly in between.
//!
//! A reading of the transmission's output shaft is referred to the wheels by the final drive's
//! ratio, as the controller's [`powershift_control::Measurement`] has it; with a compliant
//! driveline it reads the shaft's gear side, and a pickup on the wheel the wheels'. The
//! controller is told
//! the same pickups ([`SensorsSpec::estimator_config`]): its estimator's measurement equation
//! has their delay and their variance ([`powershift_control::estimator::SensorModel`]).

use crate::rng::SplitMix64;
use powershift_control::Measurement;
use powershift_control::estimator::{EstimatorConfig, Method, SensorModel};
use powershift_plant::model::{IDX_OMEGA_G, IDX_OMEGA_M, IDX_OMEGA_V};
use powershift_plant::{MachineParams, RangeError, State};
use std::collections::VecDeque;

/// Where the output speed pickup sits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Location {
    /// On the motor's shaft (the motor pickup's only place).
    Motor,
    /// On the transmission's output shaft, ahead of the final drive.
    TransmissionOutput,
    /// On the wheel (or the axle, after the final drive).
    Wheel,
}

impl Location {
    /// The name used in scenario files.
    pub const fn name(self) -> &'static str {
        match self {
            Location::Motor => "motor",
            Location::TransmissionOutput => "transmission-output",
            Location::Wheel => "wheel",
        }
    }
}

/// One pickup as a scenario describes it (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PickupSpec {
    /// The shaft it sits on.
    pub location: Location,
    /// Teeth on its wheel, pulses per revolution of that shaft; 0 for an ideal, unquantised
    /// reading.
    pub pulses_per_rev: u32,
    /// How the pulses become a speed.
    pub method: Method,
    /// Timer resolution of the edge times \[s\]; 0 for exact.
    pub timer_resolution_s: f64,
    /// White noise on the reading, one standard deviation, of the shaft it sits on \[rad/s\].
    pub noise_rad_s: f64,
    /// Tooth-spacing error: each tooth off its place by this standard deviation, relative to
    /// the pitch \[-\].
    pub tooth_error_rel: f64,
    /// Latency of the reading \[s\].
    pub latency_s: f64,
}

impl PickupSpec {
    /// A perfect reading on `location`.
    pub const fn ideal(location: Location) -> Self {
        Self {
            location,
            pulses_per_rev: 0,
            method: Method::PulsePeriod,
            timer_resolution_s: 0.0,
            noise_rad_s: 0.0,
            tooth_error_rel: 0.0,
            latency_s: 0.0,
        }
    }

    /// The gear between the measured speed (the motor's, or the wheels') and this pickup's
    /// shaft.
    fn ratio(&self, p: &MachineParams) -> f64 {
        match self.location {
            Location::TransmissionOutput => p.i_final,
            Location::Motor | Location::Wheel => 1.0,
        }
    }

    /// The pickup as the estimator sees it, referred to the speed it measures.
    pub fn model(&self, p: &MachineParams) -> SensorModel {
        let r = self.ratio(p);
        SensorModel {
            pulses_per_rev: (self.pulses_per_rev as f64 * r).round() as u32,
            method: self.method,
            timer_resolution_s: self.timer_resolution_s,
            noise_rad_s: self.noise_rad_s / r,
            tooth_error_rel: self.tooth_error_rel,
            latency_s: self.latency_s,
        }
    }
}

impl PickupSpec {
    /// Checks every setting against the estimator's own ranges
    /// ([`SensorModel::PULSES_RANGE`] and its siblings), naming them `prefix` + field.
    pub fn validate(&self, names: &[&'static str; 5]) -> Result<(), RangeError> {
        for (field, value, range) in self.model_unreferred().settings(names) {
            RangeError::check(field, value, range)?;
        }
        Ok(())
    }

    /// The settings as they are, on this pickup's own shaft.
    fn model_unreferred(&self) -> SensorModel {
        SensorModel {
            pulses_per_rev: self.pulses_per_rev,
            method: self.method,
            timer_resolution_s: self.timer_resolution_s,
            noise_rad_s: self.noise_rad_s,
            tooth_error_rel: self.tooth_error_rel,
            latency_s: self.latency_s,
        }
    }
}

/// The motor pickup's settings as a scenario names them.
pub const MOTOR_FIELDS: [&str; 5] = [
    "motor.pulses_per_rev",
    "motor.timer_resolution_s",
    "motor.noise_rad_s",
    "motor.tooth_error_rel",
    "motor.latency_s",
];
/// The output pickup's settings as a scenario names them.
pub const OUTPUT_FIELDS: [&str; 5] = [
    "output.pulses_per_rev",
    "output.timer_resolution_s",
    "output.noise_rad_s",
    "output.tooth_error_rel",
    "output.latency_s",
];

/// Both pickups of a machine.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorsSpec {
    /// The motor speed pickup.
    pub motor: PickupSpec,
    /// The output speed pickup.
    pub output: PickupSpec,
    /// Seed of their noise and tooth errors.
    pub seed: u64,
}

impl SensorsSpec {
    /// Perfect readings of the true speeds.
    pub const IDEAL: SensorsSpec = SensorsSpec {
        motor: PickupSpec::ideal(Location::Motor),
        output: PickupSpec::ideal(Location::TransmissionOutput),
        seed: 1,
    };

    /// Realistic pickups: 60 pulses per motor revolution with 0.2 rad/s of noise, and a
    /// 50-tooth wheel on the transmission's output shaft (about 1000 pulses per wheel
    /// revolution through the paper's final drive) with 0.1 rad/s of its shaft's speed
    /// (0.005 rad/s at the wheels), both by pulse period on a 1 µs timer.
    pub const REALISTIC: SensorsSpec = SensorsSpec {
        motor: PickupSpec {
            location: Location::Motor,
            pulses_per_rev: 60,
            method: Method::PulsePeriod,
            timer_resolution_s: 1e-6,
            noise_rad_s: 0.2,
            tooth_error_rel: 0.0,
            latency_s: 0.0,
        },
        output: PickupSpec {
            location: Location::TransmissionOutput,
            pulses_per_rev: 50,
            method: Method::PulsePeriod,
            timer_resolution_s: 1e-6,
            noise_rad_s: 0.1,
            tooth_error_rel: 0.0,
            latency_s: 0.0,
        },
        seed: 1,
    };

    /// The presets a scenario can name, with their pickups.
    pub const PRESETS: [(&'static str, SensorsSpec); 2] = [
        ("ideal", SensorsSpec::IDEAL),
        ("realistic", SensorsSpec::REALISTIC),
    ];

    /// True if both readings are the true speeds.
    pub fn is_ideal(&self) -> bool {
        let ideal = |p: &PickupSpec| {
            PickupSpec {
                location: p.location,
                ..PickupSpec::ideal(p.location)
            } == *p
        };
        ideal(&self.motor) && ideal(&self.output)
    }

    /// Checks both pickups (fields named as [`MOTOR_FIELDS`] and [`OUTPUT_FIELDS`]).
    pub fn validate(&self) -> Result<(), RangeError> {
        self.motor.validate(&MOTOR_FIELDS)?;
        self.output.validate(&OUTPUT_FIELDS)
    }

    /// What the controller's estimator is told of these pickups, with default tuning.
    pub fn estimator_config(&self, p: &MachineParams) -> EstimatorConfig {
        EstimatorConfig {
            sensors: [self.motor.model(p), self.output.model(p)],
            ..EstimatorConfig::IDEAL
        }
    }

    /// The pickups of machine `p`, steady at the speeds `omega_m`, `omega_v` since long before
    /// `t0`.
    pub fn build(&self, p: &MachineParams, t0: f64, omega_m: f64, omega_v: f64) -> Sensors {
        let mut rng = SplitMix64::new(self.seed);
        let motor = Pickup::new(&self.motor, 1.0, t0, omega_m, &mut rng);
        let r = self.output.ratio(p);
        let output = Pickup::new(&self.output, r, t0, omega_v, &mut rng);
        Sensors { motor, output, rng }
    }
}

/// Both pickups at work, with their noise's generator.
#[derive(Debug, Clone)]
pub struct Sensors {
    motor: Pickup,
    output: Pickup,
    rng: SplitMix64,
}

impl Sensors {
    /// What the pickups read of the true speeds `truth`.
    pub fn read(&mut self, truth: &Measurement) -> Measurement {
        let t = truth.t_s;
        Measurement {
            t_s: t,
            omega_m_rad_s: self.motor.read(t, truth.omega_m_rad_s, &mut self.rng),
            omega_v_rad_s: self.output.read(t, truth.omega_v_rad_s, &mut self.rng),
        }
    }
}

/// A machine's readings over a run: the true speeds through its pickups, which start at the
/// first reading as if the machine had turned steadily at those speeds since long before (the
/// pre-roll's steady motion). Ideal pickups pass the true speeds bit for bit.
#[derive(Debug, Clone)]
pub struct Readings {
    spec: SensorsSpec,
    machine: MachineParams,
    live: Option<Sensors>,
}

impl Readings {
    /// The readings of `spec`'s pickups on machine `machine`.
    pub fn new(spec: &SensorsSpec, machine: &MachineParams) -> Self {
        Self {
            spec: *spec,
            machine: *machine,
            live: None,
        }
    }

    /// What the pickups read at `t` of the machine in state `x`.
    pub fn read(&mut self, t: f64, x: &State) -> Measurement {
        let truth = Measurement {
            t_s: t,
            omega_m_rad_s: x[IDX_OMEGA_M],
            omega_v_rad_s: match self.spec.output.location {
                // The gear side of a compliant shaft (the wheels' speed in the rigid model).
                Location::TransmissionOutput | Location::Motor => x[IDX_OMEGA_G],
                Location::Wheel => x[IDX_OMEGA_V],
            },
        };
        if self.spec.is_ideal() {
            return truth;
        }
        let (spec, machine) = (&self.spec, &self.machine);
        self.live
            .get_or_insert_with(|| {
                spec.build(machine, truth.t_s, truth.omega_m_rad_s, truth.omega_v_rad_s)
            })
            .read(&truth)
    }
}

/// One pickup at work.
#[derive(Debug, Clone)]
pub struct Pickup {
    spec: PickupSpec,
    /// The measured speed over this pickup's shaft's speed.
    ratio: f64,
    pitch_rad: f64,
    /// Each tooth's offset from its nominal place \[rad\].
    tooth_offset_rad: Vec<f64>,
    angle_rad: f64,
    last_t: f64,
    last_omega: f64,
    /// The last edges, (time, tooth index), oldest first.
    edges: VecDeque<(f64, i64)>,
    last_read_t: f64,
}

impl Pickup {
    /// Reads zero when the last pulse is older than this \[s\].
    pub const TIMEOUT_S: f64 = 0.1;
    /// Edges kept for the counting method and the latency (a 10 ms window at 4000 pulses/s).
    const EDGES_KEPT: usize = 256;

    /// A pickup per `spec` on a shaft turning `ratio` times the measured speed, steady at
    /// `omega0` (of the measured speed) since long before `t0`.
    pub fn new(spec: &PickupSpec, ratio: f64, t0: f64, omega0: f64, rng: &mut SplitMix64) -> Self {
        let n = spec.pulses_per_rev;
        let pitch_rad = if n == 0 {
            0.0
        } else {
            std::f64::consts::TAU / n as f64
        };
        let tooth_offset_rad = (0..n)
            .map(|_| {
                // Within a third of a pitch, so that the teeth stay in order.
                let e = spec.tooth_error_rel * rng.normal();
                e.clamp(-0.33, 0.33) * pitch_rad
            })
            .collect();
        let w = omega0 * ratio;
        let mut edges = VecDeque::with_capacity(Self::EDGES_KEPT);
        if n > 0 && w != 0.0 {
            // Steady motion before: the last edges as they would have come.
            let dt = pitch_rad / w.abs();
            for k in (0..4).rev() {
                edges.push_back((t0 - k as f64 * dt, -(k as i64)));
            }
        }
        Pickup {
            spec: *spec,
            ratio,
            pitch_rad,
            tooth_offset_rad,
            angle_rad: 0.0,
            last_t: t0,
            last_omega: w,
            edges,
            last_read_t: t0,
        }
    }

    /// The reading at `t` (of the measured speed) of a shaft whose measured speed is `omega`.
    pub fn read(&mut self, t: f64, omega: f64, rng: &mut SplitMix64) -> f64 {
        let noise = if self.spec.noise_rad_s > 0.0 {
            self.spec.noise_rad_s * rng.normal()
        } else {
            0.0
        };
        let w = omega * self.ratio;
        if self.pitch_rad == 0.0 {
            return (w + noise) / self.ratio;
        }
        self.advance(t, w);
        let seen = t - self.spec.latency_s;
        let reading = match self.spec.method {
            Method::PulsePeriod => self.period_reading(seen, w),
            Method::Counting => self.count_reading(seen, t - self.last_read_t),
        };
        self.last_read_t = t;
        (reading + noise) / self.ratio
    }

    /// Integrates the shaft's angle to `t` and records the edges it passed.
    fn advance(&mut self, t: f64, w: f64) {
        let dt = t - self.last_t;
        let a0 = self.angle_rad;
        let a1 = a0 + 0.5 * (self.last_omega + w) * dt;
        let n = self.tooth_offset_rad.len() as i64;
        let place =
            |k: i64| k as f64 * self.pitch_rad + self.tooth_offset_rad[k.rem_euclid(n) as usize];
        let (lo, hi) = (a0.min(a1), a0.max(a1));
        let first = (lo / self.pitch_rad).floor() as i64 - 1;
        let last = (hi / self.pitch_rad).floor() as i64 + 1;
        let mut passed: Vec<(f64, i64)> = (first..=last)
            .filter(|&k| {
                let p = place(k);
                p > lo && p <= hi
            })
            .map(|k| {
                let frac = if a1 == a0 {
                    1.0
                } else {
                    ((place(k) - a0) / (a1 - a0)).clamp(0.0, 1.0)
                };
                let mut te = self.last_t + frac * dt;
                if self.spec.timer_resolution_s > 0.0 {
                    let q = self.spec.timer_resolution_s;
                    te = (te / q).floor() * q;
                }
                (te, k)
            })
            .collect();
        // In the order the shaft meets them.
        passed.sort_by(|a, b| a.0.total_cmp(&b.0));
        for e in passed {
            if self.edges.len() == Self::EDGES_KEPT {
                self.edges.pop_front();
            }
            self.edges.push_back(e);
        }
        self.angle_rad = a1;
        self.last_t = t;
        self.last_omega = w;
    }

    /// One nominal pitch over the time between the last two edges seen by `seen`.
    fn period_reading(&self, seen: f64, w: f64) -> f64 {
        let mut it = self.edges.iter().rev().filter(|e| e.0 <= seen);
        let (Some(&(t1, _)), Some(&(t0, _))) = (it.next(), it.next()) else {
            return 0.0;
        };
        let since = seen - t1;
        let period = t1 - t0;
        if since > Self::TIMEOUT_S || !period.is_finite() || period <= 0.0 {
            0.0
        } else {
            w.signum() * self.pitch_rad / period.max(since)
        }
    }

    /// The edges seen in the last `window` up to `seen`, times the pitch, over the window.
    fn count_reading(&self, seen: f64, window: f64) -> f64 {
        if window <= 0.0 {
            return 0.0;
        }
        let count = self
            .edges
            .iter()
            .filter(|e| e.0 <= seen && e.0 > seen - window)
            .count();
        self.last_omega.signum() * count as f64 * self.pitch_rad / window
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(n: u32, method: Method) -> PickupSpec {
        PickupSpec {
            pulses_per_rev: n,
            method,
            ..PickupSpec::ideal(Location::Motor)
        }
    }

    #[test]
    fn a_pulse_period_reading_of_a_steady_shaft_is_exact() {
        let mut rng = SplitMix64::new(1);
        let mut p = Pickup::new(&spec(60, Method::PulsePeriod), 1.0, 0.0, 150.0, &mut rng);
        for k in 1..=100 {
            let r = p.read(k as f64 * 1e-3, 150.0, &mut rng);
            assert!((r - 150.0).abs() < 1e-9, "{r}");
        }
    }

    #[test]
    fn counting_quantises_to_one_pitch_per_window() {
        // 60 teeth at 100 rad/s: 955 pulses a second, 9.55 in a 10 ms window, so a reading is
        // 9 or 10 pitches over 10 ms, and their mean over many windows is the speed.
        let mut rng = SplitMix64::new(1);
        let mut p = Pickup::new(&spec(60, Method::Counting), 1.0, 0.0, 100.0, &mut rng);
        let pitch = std::f64::consts::TAU / 60.0;
        let mut sum = 0.0;
        for k in 1..=1000 {
            let r = p.read(k as f64 * 0.01, 100.0, &mut rng);
            let counts = r * 0.01 / pitch;
            assert!(
                (counts - counts.round()).abs() < 1e-9 && (9.0..=10.0).contains(&counts.round())
            );
            sum += r;
        }
        assert!((sum / 1000.0 - 100.0).abs() < 0.2);
    }

    #[test]
    fn a_latency_delays_the_reading_of_a_speed_step() {
        // A step from 100 to 200 rad/s at 0.5 s, read with 5 ms of latency: the reading still
        // shows 100 rad/s for those 5 ms (and one pitch).
        let mut rng = SplitMix64::new(1);
        let s = PickupSpec {
            latency_s: 0.005,
            ..spec(60, Method::PulsePeriod)
        };
        let mut p = Pickup::new(&s, 1.0, 0.0, 100.0, &mut rng);
        for k in 1..=520 {
            let t = k as f64 * 1e-3;
            let w = if t <= 0.5 { 100.0 } else { 200.0 };
            let r = p.read(t, w, &mut rng);
            if t > 0.5 && t <= 0.505 {
                assert!((r - 100.0).abs() < 1.0, "{t}: {r}");
            }
            if t > 0.515 {
                assert!((r - 200.0).abs() < 1.0, "{t}: {r}");
            }
        }
    }

    #[test]
    fn tooth_errors_repeat_every_revolution() {
        let mut rng = SplitMix64::new(3);
        let s = PickupSpec {
            tooth_error_rel: 0.01,
            ..spec(20, Method::PulsePeriod)
        };
        // 2 revolutions a second, sampled at 1 kHz: the readings of the first revolution and
        // the second are the same, and they differ from the speed.
        let mut p = Pickup::new(&s, 1.0, 0.0, std::f64::consts::TAU * 2.0, &mut rng);
        let w = std::f64::consts::TAU * 2.0;
        let readings: Vec<f64> = (1..=1000)
            .map(|k| p.read(k as f64 * 1e-3, w, &mut rng))
            .collect();
        let spread = readings.iter().map(|r| (r - w).abs()).fold(0.0, f64::max);
        assert!(spread > 0.01 * w * 0.5, "{spread}");
        for k in 100..400 {
            assert!((readings[k] - readings[k + 500]).abs() < 1e-6 * w);
        }
    }
}
