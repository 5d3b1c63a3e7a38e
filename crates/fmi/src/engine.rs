//! Stepping at the controller period, whatever the communication step.
//!
//! The controller samples at times `t0 + k · period`. A communication step `[t, t + h]` runs
//! every sample inside it: each sample strictly inside reads the inputs held since `t`; the
//! sample at `t + h` itself, when there is one, is left pending, so that it reads the inputs the
//! master sets at that communication point before it reads the outputs (direct feedthrough, as
//! a trace row holds the command computed from that sample's demand). When the master sets
//! inputs again at the same point, the pending sample is computed anew from the state kept
//! before it. A communication point between two samples holds the outputs of the last sample
//! before it (zero-order hold), and inputs set there act from the next sample on.

use powershift_sim::SimError;
use powershift_sim::recorder::TraceRow;

/// Input values, compared bit for bit to tell whether a pending sample must be redone.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Inputs {
    /// Drive-torque demand \[N·m\].
    pub demand_nm: f64,
    /// Target gear: 0 none, 1 or 2.
    pub target_gear: i32,
    /// Grade \[%\] (closed loop).
    pub grade_percent: f64,
    /// Measured motor speed \[rad/s\] (controller only).
    pub omega_m_rad_s: f64,
    /// Measured output speed at the wheels \[rad/s\] (controller only).
    pub omega_v_rad_s: f64,
}

impl Inputs {
    fn same(&self, o: &Inputs) -> bool {
        self.demand_nm.to_bits() == o.demand_nm.to_bits()
            && self.target_gear == o.target_gear
            && self.grade_percent.to_bits() == o.grade_percent.to_bits()
            && self.omega_m_rad_s.to_bits() == o.omega_m_rad_s.to_bits()
            && self.omega_v_rad_s.to_bits() == o.omega_v_rad_s.to_bits()
    }
}

/// Why the run of an instance cannot go on.
#[derive(Debug)]
pub enum RunError {
    /// The simulation failed (the plant, the controller's settings, the integrator).
    Sim(SimError),
    /// A step out of order, which the engine never asks for (a bug): what was out of order.
    Internal(&'static str),
}

impl std::fmt::Display for RunError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RunError::Sim(e) => e.fmt(f),
            RunError::Internal(what) => write!(f, "internal: {what}"),
        }
    }
}

impl std::error::Error for RunError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            RunError::Sim(e) => Some(e),
            RunError::Internal(_) => None,
        }
    }
}

impl From<SimError> for RunError {
    fn from(e: SimError) -> Self {
        RunError::Sim(e)
    }
}

/// What is stepped: the closed loop or the controller alone.
pub trait Stepper: Clone {
    /// The sample at time `t_s` with `inputs`: the controller's step (and its command
    /// applied); returns the sample's row.
    fn control(&mut self, t_s: f64, inputs: &Inputs) -> Result<TraceRow, RunError>;
    /// From one sample to the next, under the held command.
    fn integrate(&mut self) -> Result<(), RunError>;
}

/// Fraction of a period within which a communication point counts as a sample time.
pub const SAMPLE_TOLERANCE: f64 = 1e-6;

/// The sampling engine of an instance.
#[derive(Debug, Clone)]
pub struct Engine<S> {
    t0_s: f64,
    period_s: f64,
    /// The present sample.
    k: i64,
    /// The state before the control of sample `k`.
    before: S,
    /// The state after it, its row and the inputs it read.
    done: Option<(S, TraceRow, Inputs)>,
    /// Whether the present communication point is at sample `k` (else it is after it).
    at_sample: bool,
    /// The present communication point.
    time_s: f64,
}

impl<S: Stepper> Engine<S> {
    /// An engine whose first sample is at `start_s`, which must be a sample time
    /// `t0 + k · period` ([`Engine::aligned`]).
    pub fn new(stepper: S, t0_s: f64, period_s: f64, start_s: f64) -> Engine<S> {
        Engine {
            t0_s,
            period_s,
            k: ((start_s - t0_s) / period_s).round() as i64,
            before: stepper,
            done: None,
            at_sample: true,
            time_s: start_s,
        }
    }

    /// Whether `start_s` is a sample time `t0 + k · period`, to [`SAMPLE_TOLERANCE`].
    pub fn aligned(t0_s: f64, period_s: f64, start_s: f64) -> bool {
        let k = ((start_s - t0_s) / period_s).round();
        (t0_s + k * period_s - start_s).abs() <= SAMPLE_TOLERANCE * period_s
    }

    fn sample_time(&self, k: i64) -> f64 {
        self.t0_s + k as f64 * self.period_s
    }

    /// The present communication point.
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// The row of the last sample at or before the present communication point, computed now
    /// if it is pending or its inputs changed.
    pub fn row(&mut self, inputs: &Inputs) -> Result<TraceRow, RunError> {
        match &self.done {
            Some((_, row, used)) if used.same(inputs) || !self.at_sample => return Ok(*row),
            _ => {}
        }
        let mut s = self.before.clone();
        let row = s.control(self.sample_time(self.k), inputs)?;
        self.done = Some((s, row, *inputs));
        Ok(row)
    }

    /// The communication step `[time, time + h]`.
    pub fn step(&mut self, h_s: f64, inputs: &Inputs) -> Result<(), RunError> {
        let end = self.time_s + h_s;
        let k_end = ((end - self.t0_s) / self.period_s + SAMPLE_TOLERANCE).floor() as i64;
        if k_end > self.k {
            // Complete the present sample (with the inputs held now), then run to k_end.
            self.row(inputs)?;
            let Some((mut s, _, _)) = self.done.take() else {
                return Err(RunError::Internal("no sample to step from"));
            };
            for j in self.k + 1..=k_end {
                s.integrate()?;
                if j < k_end {
                    s.control(self.sample_time(j), inputs)?;
                }
            }
            self.k = k_end;
            self.before = s;
            self.at_sample =
                (self.sample_time(k_end) - end).abs() <= SAMPLE_TOLERANCE * self.period_s;
            if !self.at_sample {
                // The sample k_end lies inside the step: it reads the inputs held now.
                self.row(inputs)?;
            }
        } else {
            self.at_sample = false;
        }
        self.time_s = end;
        Ok(())
    }
}
