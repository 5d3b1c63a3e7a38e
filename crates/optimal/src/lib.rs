//! # powershift-optimal
//!
//! The optimal-control reference of a power shift: for a scenario with a `[shift]`, the shift
//! that minimises the paper's goal integral `∫ (T_d - T_d*)² dt`, or the shortest shift at a
//! bound on the lock-up step with the tracking kept within a band, on the same rigid model as
//! the plant. It is a bound for every controller that keeps the same constraints: none can do
//! better on the same grid of commands.
//!
//! * [`model`]: the plant's equations, linear within a mode, and the exact zero-order-hold
//!   step of the actuator lags;
//! * [`problem`]: the scenario's shift, the state at the request, the phases (a fixed mode
//!   sequence), the limits;
//! * [`transcription`]: the quadratic program of one plan (phase boundaries, lock-up node)
//!   around one linearisation, solved by clarabel;
//! * [`scp`]: sequential convexification of the motor's power limit (and the drag);
//! * [`search`]: the phase boundaries by pattern search, the lock-up node by bisection
//!   (minimum time) or by the least ISE (minimum ISE);
//! * [`trajectory`]: a solution as trace rows, events and shift metrics (the simulator's own
//!   `ShiftTracker`), and its replay through the simulator;
//! * [`front`]: the minimum time against the lock-up step bound and against the RMS bound;
//! * [`output`]: `trace.csv` and `summary.json` of a solution.
//!
//! The method, its constraints and the measured optimum are in `docs/optimal.md`.

pub mod front;
pub mod model;
pub mod output;
pub mod problem;
pub mod scp;
pub mod search;
pub mod trajectory;
pub mod transcription;

pub use problem::{Limits, Problem, ProblemError};
pub use transcription::{Bounds, Plan, Solution};

use powershift_plant::RangeError;
use powershift_sim::Scenario;
use problem::{BAND_RANGE, DURATION_RANGE, RMS_RANGE, STEP_RANGE, check};
use search::Effort;
use trajectory::{Deviation, Trajectory};

/// What to minimise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Objective {
    /// The paper's goal integral over the shift metrics' window, with the lock-up at
    /// `duration_s` after the request if given (else the shortest shift within 1 % of the least
    /// ISE).
    Ise {
        /// Fixed shift duration \[s\].
        duration_s: Option<f64>,
    },
    /// The shift duration, with the RMS tracking error at most `max_rms_rel` of the demand.
    Time {
        /// RMS bound \[-\].
        max_rms_rel: f64,
    },
}

impl Objective {
    /// `ise` or `time`.
    pub fn name(&self) -> &'static str {
        match self {
            Objective::Ise { .. } => "ise",
            Objective::Time { .. } => "time",
        }
    }
}

/// Default RMS bound of the minimum-time shift: the controller issue's target \[-\].
pub const DEFAULT_MAX_RMS_REL: f64 = 0.005;
/// Default lock-up step bound, as a fraction of the demand at the request \[-\].
pub const DEFAULT_MAX_STEP_REL: f64 = 0.01;

/// A request for an optimum.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Request {
    /// What to minimise.
    pub objective: Objective,
    /// Largest |lock-up step| \[N·m\] (default [`DEFAULT_MAX_STEP_REL`] of the demand at the
    /// request).
    pub max_step_nm: Option<f64>,
    /// Band on every sample's tracking error, relative to the demand, if any.
    pub max_error_rel: Option<f64>,
    /// Lowest motor torque command \[N·m\] (default the machine's `-motor_torque_max_nm`).
    pub motor_torque_min_nm: Option<f64>,
    /// Largest capacity of a clutch slipping backwards \[N·m\] (default 1).
    pub open_capacity_nm: Option<f64>,
}

impl Request {
    /// A request with every default.
    pub fn new(objective: Objective) -> Self {
        Request {
            objective,
            max_step_nm: None,
            max_error_rel: None,
            motor_torque_min_nm: None,
            open_capacity_nm: None,
        }
    }
}

/// Why no optimum could be given.
#[derive(Debug, thiserror::Error)]
pub enum OptimalError {
    /// The scenario or a bound.
    #[error(transparent)]
    Problem(#[from] ProblemError),
    /// A bound out of range.
    #[error("{0}")]
    Range(#[from] RangeError),
    /// The step bound is below the step of the slowest lock-up the transcription allows.
    #[error(
        "max_step_nm = {value} is outside the allowed range [{min:.2}, {max}]: the slowest lock-up allowed, {rate} rad/s² of slip rate (a crossing, not a touch), gives a step of {min:.2} N m",
        rate = problem::LOCKUP_RATE_MIN_RAD_S2
    )]
    StepBelowSlowestLockup {
        /// The bound asked for \[N·m\].
        value: f64,
        /// The step of the slowest lock-up \[N·m\].
        min: f64,
        /// The largest bound \[N·m\].
        max: f64,
    },
    /// No shift within the run meets the bounds.
    #[error("{0}")]
    Infeasible(String),
    /// The replay through the simulator failed.
    #[error("the replay of the optimal commands failed: {0}")]
    Replay(#[from] powershift_sim::SimError),
}

/// An optimum with everything written about it.
#[derive(Debug, Clone)]
pub struct Optimum {
    /// The request, its defaults resolved.
    pub request: Request,
    /// The lock-up step bound used \[N·m\].
    pub max_step_nm: f64,
    /// The problem.
    pub problem: Problem,
    /// The solution.
    pub solution: Solution,
    /// The solution as a run.
    pub trajectory: Trajectory,
    /// The objective's value: the shift duration \[s\] or the ISE \[N²·m²·s\].
    pub value: f64,
    /// With the ISE objective and a free duration: the least ISE found.
    pub least_ise_n2m2s: Option<f64>,
    /// What the search did.
    pub effort: Effort,
    /// The simulator fed the solution's commands: its whole-run figures.
    pub replay: powershift_sim::RunSummary,
    /// How far that replay is from the solution.
    pub deviation: Deviation,
}

/// The problem of `sc` under the limits of `req`, and the resolved step bound.
pub fn problem_of(sc: &Scenario, req: &Request) -> Result<(Problem, Bounds), OptimalError> {
    let t_max = sc.machine.motor_torque_max_nm;
    let limits = Limits {
        motor_torque_min_nm: req.motor_torque_min_nm.unwrap_or(-t_max),
        open_capacity_nm: req
            .open_capacity_nm
            .unwrap_or(powershift_sim::events::LOADED_CAPACITY_NM),
    };
    if let Some(v) = req.max_step_nm {
        check("max_step_nm", v, STEP_RANGE)?;
    }
    if let Some(v) = req.max_error_rel {
        check("max_error_rel", v, BAND_RANGE)?;
    }
    match req.objective {
        Objective::Time { max_rms_rel } => {
            check("max_rms_rel", max_rms_rel, RMS_RANGE)?;
        }
        Objective::Ise {
            duration_s: Some(d),
        } => {
            check("duration_s", d, DURATION_RANGE)?;
        }
        Objective::Ise { duration_s: None } => {}
    }
    let p = Problem::with_limits(sc, limits)?;
    let step = req
        .max_step_nm
        .unwrap_or(DEFAULT_MAX_STEP_REL * p.demand(0).abs());
    // The slowest lock-up allowed has a step of its own.
    if step < p.min_step_nm() {
        return Err(OptimalError::StepBelowSlowestLockup {
            value: step,
            min: p.min_step_nm(),
            max: STEP_RANGE.hi,
        });
    }
    Ok((
        p,
        Bounds {
            max_step_nm: step,
            max_error_rel: req.max_error_rel,
        },
    ))
}

/// The optimum of `sc` for `req`, its trajectory and its replay through the simulator.
pub fn solve(sc: &Scenario, req: &Request) -> Result<Optimum, OptimalError> {
    let (p, bounds) = problem_of(sc, req)?;
    let (solution, effort, least) = match req.objective {
        Objective::Time { max_rms_rel } => {
            let o = search::min_time(&p, &bounds, max_rms_rel).ok_or_else(|| {
                OptimalError::Infeasible(format!(
                    "no shift within the run ({} s) keeps |lock-up step| <= {} N m with tracking RMS <= {} of the demand",
                    sc.duration_s, bounds.max_step_nm, max_rms_rel
                ))
            })?;
            (o.solution, o.effort, None)
        }
        Objective::Ise { duration_s } => {
            let o = search::min_ise(&p, &bounds, duration_s).ok_or_else(|| {
                OptimalError::Infeasible(match duration_s {
                    Some(d) => format!(
                        "no shift locks up {d} s after the request with |lock-up step| <= {} N m",
                        bounds.max_step_nm
                    ),
                    None => format!(
                        "no shift within the run ({} s) locks up with |lock-up step| <= {} N m",
                        sc.duration_s, bounds.max_step_nm
                    ),
                })
            })?;
            (
                o.solution,
                o.effort,
                duration_s.is_none().then_some(o.least_ise_n2m2s),
            )
        }
    };
    let trajectory = p.trajectory(&solution);
    let value = match req.objective {
        Objective::Time { .. } => trajectory.shift.shift_duration_s.unwrap_or(f64::NAN),
        Objective::Ise { .. } => trajectory.shift.tracking_ise_n2m2s,
    };
    let (replay, rows) = trajectory::replay(&p, &trajectory)?;
    let deviation = trajectory::deviation(&trajectory, &replay, &rows, p.period);
    Ok(Optimum {
        request: *req,
        max_step_nm: bounds.max_step_nm,
        problem: p,
        solution,
        trajectory,
        value,
        least_ise_n2m2s: least,
        effort,
        replay,
        deviation,
    })
}
