//! Fault injection between the plant and the controller: what a fault is ([`FaultSpec`]) and
//! how it acts on the readings ([`SensorFaults`]) and on the commands ([`ActuatorFaults`]). The
//! scenario's `[[faults]]` entries are checked into [`FaultSpec`]s when the scenario loads.
//!
//! Sensor faults change what the controller reads (the plant is untouched); actuator faults
//! change what reaches the plant (the trace's `*_cmd_*` columns keep what the controller sent,
//! the capacity and torque columns show what the plant got). Each entry acts from `start_s`
//! to `end_s` (default: the end of the run).
//!
//! | kind | keys | effect |
//! | --- | --- | --- |
//! | `sensor-stuck` | `sensor`, `value` (default: the reading at `start_s`) | the reading stays at the value |
//! | `sensor-dropout` | `sensor`, `reading` = `"zero"` (default) or `"nan"` | the reading is 0, or NaN |
//! | `sensor-noise` | `sensor`, `std_rad_s`, `seed` (default 1) | white Gaussian noise added to the reading |
//! | `sensor-offset` | `sensor`, `offset_rad_s` | a constant added |
//! | `sensor-scale` | `sensor`, `factor` | the reading multiplied (a wrong pulse count) |
//! | `clutch-capacity` | `clutch`, `fraction` | the clutch's capacity command multiplied (pressure loss; 0: lost) |
//! | `clutch-stuck` | `clutch` | the clutch's capacity stays at what it was at `start_s` |
//! | `motor-derate` | `fraction` | the motor torque limited to the fraction of its torque limit (a derated pump) |
//! | `slow-actuator` | `actuator` = `"motor"`, `"clutch1"` or `"clutch2"`, `factor` | its time constant multiplied |
//!
//! `sensor` is `"motor"` (the motor speed `w_m`) or `"output"` (`w_v`).

use crate::rng::SplitMix64;
use powershift_control::{Command, Measurement};
use powershift_plant::{Plant, State};

/// Which speed sensor.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sensor {
    /// The motor speed sensor.
    Motor,
    /// The output speed sensor.
    Output,
}

/// Which actuator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Actuator {
    /// The motor torque.
    Motor,
    /// A clutch's capacity (0 or 1).
    Clutch(usize),
}

/// What a fault does.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FaultKind {
    /// The reading stays at `value` (or the reading at the start).
    SensorStuck(Sensor, Option<f64>),
    /// The reading is 0, or NaN if `nan`.
    SensorDropout(Sensor, bool),
    /// Gaussian noise of this standard deviation \[rad/s\], from this seed.
    SensorNoise(Sensor, f64, u64),
    /// A constant added \[rad/s\].
    SensorOffset(Sensor, f64),
    /// The reading multiplied.
    SensorScale(Sensor, f64),
    /// The clutch's (0 or 1) capacity command multiplied by the fraction.
    ClutchCapacity(usize, f64),
    /// The clutch's capacity stays where it was at the start.
    ClutchStuck(usize),
    /// The motor torque limited to the fraction of its limit.
    MotorDerate(f64),
    /// The actuator's time constant multiplied.
    SlowActuator(Actuator, f64),
}

impl FaultKind {
    /// The name used in scenario files.
    pub const fn name(&self) -> &'static str {
        match self {
            FaultKind::SensorStuck(..) => "sensor-stuck",
            FaultKind::SensorDropout(..) => "sensor-dropout",
            FaultKind::SensorNoise(..) => "sensor-noise",
            FaultKind::SensorOffset(..) => "sensor-offset",
            FaultKind::SensorScale(..) => "sensor-scale",
            FaultKind::ClutchCapacity(..) => "clutch-capacity",
            FaultKind::ClutchStuck(..) => "clutch-stuck",
            FaultKind::MotorDerate(..) => "motor-derate",
            FaultKind::SlowActuator(..) => "slow-actuator",
        }
    }
}

/// One fault of a scenario.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FaultSpec {
    /// What it does.
    pub kind: FaultKind,
    /// From \[s\].
    pub start_s: f64,
    /// Until \[s\] (`None`: the end of the run).
    pub end_s: Option<f64>,
}

impl FaultSpec {
    fn active(&self, t_s: f64) -> bool {
        t_s >= self.start_s && self.end_s.is_none_or(|e| t_s < e)
    }

    /// As JSON, every value resolved.
    pub fn to_json(&self) -> serde_json::Value {
        let sensor = |s: Sensor| match s {
            Sensor::Motor => "motor",
            Sensor::Output => "output",
        };
        let mut m = serde_json::Map::new();
        m.insert("kind".into(), self.kind.name().into());
        m.insert("start_s".into(), self.start_s.into());
        m.insert("end_s".into(), self.end_s.into());
        match self.kind {
            FaultKind::SensorStuck(s, v) => {
                m.insert("sensor".into(), sensor(s).into());
                m.insert("value".into(), v.into());
            }
            FaultKind::SensorDropout(s, nan) => {
                m.insert("sensor".into(), sensor(s).into());
                m.insert("reading".into(), if nan { "nan" } else { "zero" }.into());
            }
            FaultKind::SensorNoise(s, std, seed) => {
                m.insert("sensor".into(), sensor(s).into());
                m.insert("std_rad_s".into(), std.into());
                m.insert("seed".into(), seed.into());
            }
            FaultKind::SensorOffset(s, o) => {
                m.insert("sensor".into(), sensor(s).into());
                m.insert("offset_rad_s".into(), o.into());
            }
            FaultKind::SensorScale(s, k) => {
                m.insert("sensor".into(), sensor(s).into());
                m.insert("factor".into(), k.into());
            }
            FaultKind::ClutchCapacity(k, f) => {
                m.insert("clutch".into(), (k + 1).into());
                m.insert("fraction".into(), f.into());
            }
            FaultKind::ClutchStuck(k) => {
                m.insert("clutch".into(), (k + 1).into());
            }
            FaultKind::MotorDerate(f) => {
                m.insert("fraction".into(), f.into());
            }
            FaultKind::SlowActuator(a, f) => {
                let name = match a {
                    Actuator::Motor => "motor",
                    Actuator::Clutch(0) => "clutch1",
                    Actuator::Clutch(_) => "clutch2",
                };
                m.insert("actuator".into(), name.into());
                m.insert("factor".into(), f.into());
            }
        }
        serde_json::Value::Object(m)
    }
}

/// The kind of the first of `faults` active at `t_s`, if any.
pub fn active_kind(faults: &[FaultSpec], t_s: f64) -> Option<FaultKind> {
    faults.iter().find(|f| f.active(t_s)).map(|f| f.kind)
}

/// The names of the fault kinds.
pub const KINDS: [&str; 9] = [
    "sensor-stuck",
    "sensor-dropout",
    "sensor-noise",
    "sensor-offset",
    "sensor-scale",
    "clutch-capacity",
    "clutch-stuck",
    "motor-derate",
    "slow-actuator",
];

/// The sensor faults of a run, applied to each reading.
#[derive(Debug, Clone)]
pub struct SensorFaults {
    specs: Vec<(FaultSpec, SplitMix64, Option<f64>)>,
}

impl SensorFaults {
    /// The sensor faults among `faults`.
    pub fn new(faults: &[FaultSpec]) -> Self {
        let specs = faults
            .iter()
            .filter(|f| {
                matches!(
                    f.kind,
                    FaultKind::SensorStuck(..)
                        | FaultKind::SensorDropout(..)
                        | FaultKind::SensorNoise(..)
                        | FaultKind::SensorOffset(..)
                        | FaultKind::SensorScale(..)
                )
            })
            .map(|f| {
                let seed = match f.kind {
                    FaultKind::SensorNoise(_, _, s) => s,
                    _ => 0,
                };
                (*f, SplitMix64::new(seed), None)
            })
            .collect();
        Self { specs }
    }

    /// The reading with the active faults applied.
    pub fn apply(&mut self, t_s: f64, m: Measurement) -> Measurement {
        let mut out = m;
        for (spec, rng, held) in &mut self.specs {
            if !spec.active(t_s) {
                continue;
            }
            let sensor = match spec.kind {
                FaultKind::SensorStuck(s, _)
                | FaultKind::SensorDropout(s, _)
                | FaultKind::SensorNoise(s, _, _)
                | FaultKind::SensorOffset(s, _)
                | FaultKind::SensorScale(s, _) => s,
                _ => continue,
            };
            let x = match sensor {
                Sensor::Motor => &mut out.omega_m_rad_s,
                Sensor::Output => &mut out.omega_v_rad_s,
            };
            *x = match spec.kind {
                FaultKind::SensorStuck(_, v) => *held.get_or_insert(v.unwrap_or(*x)),
                FaultKind::SensorDropout(_, true) => f64::NAN,
                FaultKind::SensorDropout(_, false) => 0.0,
                FaultKind::SensorNoise(_, std, _) => *x + std * rng.normal(),
                FaultKind::SensorOffset(_, o) => *x + o,
                FaultKind::SensorScale(_, k) => *x * k,
                _ => *x,
            };
        }
        out
    }
}

/// The actuator faults of a run, applied to each command.
#[derive(Debug, Clone)]
pub struct ActuatorFaults {
    specs: Vec<(FaultSpec, Option<f64>)>,
    lags_applied: Option<[f64; 3]>,
    nominal_lags: [f64; 3],
    torque_max_nm: f64,
}

impl ActuatorFaults {
    /// The actuator faults among `faults`, for `plant`.
    pub fn new(faults: &[FaultSpec], plant: &Plant) -> Self {
        let p = plant.params();
        Self {
            specs: faults
                .iter()
                .filter(|f| {
                    matches!(
                        f.kind,
                        FaultKind::ClutchCapacity(..)
                            | FaultKind::ClutchStuck(..)
                            | FaultKind::MotorDerate(..)
                            | FaultKind::SlowActuator(..)
                    )
                })
                .map(|f| (*f, None))
                .collect(),
            lags_applied: None,
            nominal_lags: [p.theta_m_s, p.theta_c1_s, p.theta_c2_s],
            torque_max_nm: p.motor_torque_max_nm,
        }
    }

    /// Whether there is none.
    pub fn is_empty(&self) -> bool {
        self.specs.is_empty()
    }

    /// The command that reaches the plant at `t_s`, and the actuator time constants then.
    pub fn apply(
        &mut self,
        t_s: f64,
        cmd: &Command,
        plant: &Plant,
        x: &State,
    ) -> (Command, [f64; 3]) {
        let mut out = *cmd;
        let mut lags = self.nominal_lags;
        for (spec, held) in &mut self.specs {
            if !spec.active(t_s) {
                continue;
            }
            match spec.kind {
                FaultKind::ClutchCapacity(k, f) => out.capacity_nm[k] *= f,
                FaultKind::ClutchStuck(k) => {
                    out.capacity_nm[k] = *held.get_or_insert(plant.inputs(t_s, x).capacity_nm[k]);
                }
                FaultKind::MotorDerate(f) => {
                    let m = f * self.torque_max_nm;
                    out.motor_torque_nm = out.motor_torque_nm.clamp(-m, m);
                }
                FaultKind::SlowActuator(a, f) => match a {
                    Actuator::Motor => lags[0] *= f,
                    Actuator::Clutch(k) => lags[1 + k] *= f,
                },
                _ => {}
            }
        }
        (out, lags)
    }

    /// Records the time constants applied; true if they changed.
    pub(crate) fn lags_changed(&mut self, lags: [f64; 3]) -> bool {
        let changed = self
            .lags_applied
            .map_or(lags != self.nominal_lags, |l| l != lags);
        self.lags_applied = Some(lags);
        changed
    }
}
