//! The optimal-control problem of one scenario: the machine and road, the shift, the state at
//! the request, the demand, the grid, and the bounds a solution must keep.
//!
//! The state at the request is the plant's at the first sample at or after `[shift] at_s`, in
//! the run of the scenario's own controller up to that sample: the optimum starts where the
//! scenario's controller has the machine when the shift is asked for (for the shipped shifts,
//! driving steadily with the off-going clutch at its clamp capacity), and the solver's
//! commands act from that sample on, as the controller's would.

use crate::model::{Mode, Model, NX, Role, TM, WM, WV, cap};
use powershift_plant::{Dir, Gear, Range, RangeError};
use powershift_sim::Scenario;
use powershift_sim::recorder::{MemoryRecorder, TraceRow};

/// Why a scenario or a bound cannot be solved for.
#[derive(Debug, thiserror::Error)]
pub enum ProblemError {
    /// A bound or setting out of its range (field, value, range).
    #[error("{0}")]
    Range(#[from] RangeError),
    /// The scenario has no `[shift]`.
    #[error("the scenario has no [shift]: the optimum is that of a shift")]
    NoShift,
    /// The scenario asks for the gear already engaged.
    #[error("[shift] to_gear = {0} is the start gear: there is no shift to optimise")]
    SameGear(u8),
    /// A scenario feature the transcription does not model.
    #[error("{0}")]
    Unsupported(String),
    /// The run up to the request failed.
    #[error("the run up to the shift request failed: {0}")]
    Sim(#[from] powershift_sim::SimError),
    /// The machine is not in the state the transcription starts from at the request.
    #[error("at the shift request ({t_s} s) {what}")]
    Start {
        /// The request sample.
        t_s: f64,
        /// What is wrong.
        what: String,
    },
}

/// Allowed lock-up step bound \[N·m\].
pub const STEP_RANGE: Range = Range::closed(0.0, 1e6);
/// Allowed relative RMS bound \[-\].
pub const RMS_RANGE: Range = Range::open_closed(0.0, 10.0);
/// Allowed relative tracking band \[-\].
pub const BAND_RANGE: Range = Range::open_closed(0.0, 10.0);
/// Allowed open capacity \[N·m\].
pub const OPEN_RANGE: Range = Range::closed(0.0, 1e6);
/// Allowed fixed shift duration \[s\].
pub const DURATION_RANGE: Range = Range::open_closed(0.0, 100.0);

/// The four phases of a shift, each a fixed mode: which clutch sticks and which way each
/// slips. `o` is the off-going clutch, `n` the oncoming one; a clutch slipping backwards is
/// open (capacity at most the open capacity).
///
/// | phase | upshift 1 → 2 | downshift 2 → 1 |
/// | --- | --- | --- |
/// | 1 | `o` stuck, `n` slips forward (it may take torque) | `o` stuck, `n` open |
/// | 2 | `o` slips forward, `n` slips forward | `o` slips forward, `n` open |
/// | 3 | `o` open, `n` slips forward | `o` slips forward, `n` slips forward |
/// | 4 (after lock-up) | `n` stuck, `o` open | `n` stuck, `o` slips forward |
///
/// In the upshift phase 2 may be empty (the off-going clutch carries its torque stuck and
/// breaks away backwards once empty); in the downshift the oncoming clutch's slip crosses
/// zero between phases 2 and 3.
pub fn phases(from: Gear, to: Gear) -> [Mode; 4] {
    let (o, n) = (from.index(), to.index());
    let m = |ro: Role, rn: Role| {
        let mut role = [Role::Stuck; 2];
        role[o] = ro;
        role[n] = rn;
        Mode { role }
    };
    let (fwd, back) = (Role::Slip(Dir::Pos), Role::Slip(Dir::Neg));
    if to.number() > from.number() {
        [
            m(Role::Stuck, fwd),
            m(fwd, fwd),
            m(back, fwd),
            m(back, Role::Stuck),
        ]
    } else {
        [
            m(Role::Stuck, back),
            m(fwd, back),
            m(fwd, fwd),
            m(fwd, Role::Stuck),
        ]
    }
}

/// Limits beyond the machine's own that the solution keeps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Lowest motor torque command \[N·m\] (default: minus the machine's torque limit; 0 keeps
    /// the power flowing forward through the motor, as the paper's fast phases do).
    pub motor_torque_min_nm: f64,
    /// Largest real capacity of an open clutch, one that slips backwards \[N·m\] (default
    /// [`powershift_sim::events::LOADED_CAPACITY_NM`], below which the shift metrics do not
    /// count a slip reversal).
    pub open_capacity_nm: f64,
}

/// One scenario's shift, ready for the transcription.
#[derive(Debug, Clone)]
pub struct Problem {
    /// The scenario (the controller's period is the grid step).
    pub scenario: Scenario,
    /// Machine and road.
    pub model: Model,
    /// Gear at the request.
    pub from: Gear,
    /// Gear asked for.
    pub to: Gear,
    /// The four phases' modes.
    pub phases: [Mode; 4],
    /// Grid step: `stride` controller periods \[s\].
    pub h: f64,
    /// The controller period \[s\].
    pub period: f64,
    /// Controller periods per grid step (1 for the solution; more for the coarse solve that
    /// starts the search).
    pub stride: usize,
    /// Index of the request sample in the run.
    pub k0: usize,
    /// Time of the request sample \[s\].
    pub t0: f64,
    /// State at the request.
    pub x0: [f64; NX],
    /// Nodes after the lock-up node in the shift metrics' window ([`window_after`]).
    pub post: usize,
    /// The limits beyond the machine's.
    pub limits: Limits,
    /// The run's rows before the request (the scenario's controller), for the trace.
    pub before: Vec<TraceRow>,
    /// The run's row at the request (its state is `x0`).
    pub at_request: TraceRow,
}

impl Problem {
    /// The problem of `sc`, with the default limits.
    pub fn new(sc: &Scenario) -> Result<Problem, ProblemError> {
        let limits = Limits {
            motor_torque_min_nm: -sc.machine.motor_torque_max_nm,
            open_capacity_nm: powershift_sim::events::LOADED_CAPACITY_NM,
        };
        Problem::with_limits(sc, limits)
    }

    /// The problem of `sc` with `limits`.
    pub fn with_limits(sc: &Scenario, limits: Limits) -> Result<Problem, ProblemError> {
        let t_max = sc.machine.motor_torque_max_nm;
        check(
            "motor_torque_min_nm",
            limits.motor_torque_min_nm,
            Range::closed(-t_max, 0.0),
        )?;
        check("open_capacity_nm", limits.open_capacity_nm, OPEN_RANGE)?;
        let req = sc.shift.ok_or(ProblemError::NoShift)?;
        if req.to_gear == sc.start_gear {
            return Err(ProblemError::SameGear(req.to_gear.number()));
        }
        let unsupported = |what: &str| Err(ProblemError::Unsupported(what.to_string()));
        if sc.driver.is_some() {
            return unsupported(
                "the scenario has a [driver]: the optimum needs a given demand ([demand])",
            );
        }
        if sc.grade_profile.is_some() {
            return unsupported("the scenario's grade varies: the optimum needs a constant grade");
        }
        if sc.machine.is_compliant() {
            return unsupported(
                "the scenario's driveline is compliant: the optimum is transcribed on the rigid model",
            );
        }
        if !sc.faults.is_empty() {
            return unsupported(
                "the scenario injects faults: the optimum is that of the nominal machine",
            );
        }
        let h = sc.controller.period_s;
        // The run of the scenario's own controller up to the request sample.
        let k0 = (sc.shift.map_or(0.0, |s| s.at_s) / h - 1e-9)
            .ceil()
            .max(0.0) as usize;
        let mut pre = sc.clone();
        pre.duration_s = (k0.max(1)) as f64 * h;
        let mut rec = MemoryRecorder::default();
        powershift_sim::simulate(&pre, &mut rec)?;
        let mut rows = rec.rows;
        rows.truncate(k0 + 1);
        let at = *rows.last().expect("a run has its row at t = 0");
        let t0 = at.t_s;
        let err = |what: String| ProblemError::Start { t_s: t0, what };
        let o = sc.start_gear.index();
        if !at.locked[o] || at.locked[1 - o] {
            return Err(err(format!(
                "clutch {} is not the one that sticks (locked: clutch 1 {}, clutch 2 {})",
                o + 1,
                at.locked[0],
                at.locked[1]
            )));
        }
        if at.omega_v_rad_s <= 0.0 {
            return Err(err(format!(
                "the machine does not roll forward (wheel speed {} rad/s): a power shift needs it to",
                at.omega_v_rad_s
            )));
        }
        if at.brake_torque_nm != 0.0 || at.brake_cmd_nm != 0.0 {
            return Err(err("the service brake is applied".to_string()));
        }
        let p = &sc.machine;
        if (at.motor_torque_nm * at.omega_m_rad_s).abs() >= p.motor_power_max_w {
            return Err(err(
                "the motor is at its power limit (its actuator state is then unknown from the trace)"
                    .to_string(),
            ));
        }
        let gains = [p.clutch1_gain, p.clutch2_gain];
        let mut x0 = [0.0; NX];
        x0[WM] = at.omega_m_rad_s;
        x0[WV] = at.omega_v_rad_s;
        x0[TM] = at.motor_torque_nm;
        for k in 0..2 {
            x0[cap(k)] = at.capacity_nm[k] / gains[k];
        }
        let model = Model::new(&sc.machine, &sc.road);
        // The stuck clutch's slip is zero to rounding; make it exactly so.
        x0[WM] = model.driveline.ratio[o] * x0[WV];
        rows.pop();
        Ok(Problem {
            scenario: sc.clone(),
            model,
            from: sc.start_gear,
            to: req.to_gear,
            phases: phases(sc.start_gear, req.to_gear),
            h,
            period: h,
            stride: 1,
            k0,
            t0,
            x0,
            post: window_after(h),
            limits,
            before: rows,
            at_request: at,
        })
    }

    /// Time of node `k` \[s\] (computed as the run computes its sample times).
    pub fn t(&self, k: usize) -> f64 {
        (self.k0 + k * self.stride) as f64 * self.period
    }

    /// The same problem on a grid of `stride` controller periods per step (the window after
    /// lock-up rounded to whole steps).
    pub fn coarse(&self, stride: usize) -> Problem {
        let stride = stride.max(1);
        let mut p = self.clone();
        p.stride = stride;
        p.h = self.period * stride as f64;
        p.post = window_after(p.h);
        p
    }

    /// The demand at node `k` \[N·m\].
    pub fn demand(&self, k: usize) -> f64 {
        self.scenario.demand.value(self.t(k))
    }

    /// The lock-up step of the slowest lock-up allowed ([`LOCKUP_RATE_MIN_RAD_S2`]), by
    /// eq. TorqueDrop \[N·m\] (positive).
    pub fn min_step_nm(&self) -> f64 {
        self.model.torque_drop_gain(self.on()) * LOCKUP_RATE_MIN_RAD_S2
    }

    /// Whether the shift is an upshift.
    pub fn is_upshift(&self) -> bool {
        self.to.number() > self.from.number()
    }

    /// Index of the off-going clutch.
    pub fn off(&self) -> usize {
        self.from.index()
    }

    /// Index of the oncoming clutch.
    pub fn on(&self) -> usize {
        self.to.index()
    }

    /// The latest lock-up node whose window (lock-up plus [`Problem::post`] samples) ends
    /// within the scenario's run.
    pub fn max_lockup_node(&self) -> usize {
        let end = (self.scenario.duration_s / self.period).round() as usize;
        (end.saturating_sub(self.k0) / self.stride)
            .saturating_sub(self.post)
            .max(2)
    }
}

/// How long before its node the lock-up happens \[s\]: the oncoming slip at the lock-up node
/// is `LOCKUP_LEAD_S` times its rate before it, so that the plant's lock-up falls inside the
/// last interval, by far more than the speeds' error over the slip rate (1e-6 rad/s over a few
/// rad/s²), and the sample at the node sees the new mode, as the solution does. The wheels
/// then run stuck for that long before the node, which the transcription accounts for
/// ([`Problem::lockup_lead`]).
pub const LOCKUP_LEAD_S: f64 = 2e-5;

/// The slowest slip rate at lock-up \[rad/s²\]: the approach must cross zero, not touch it (a
/// tangent approach locks up wherever rounding puts it). The paper's `Γ2,2` range ends here
/// too; in the paper's machine it is a step of 26 N m in gear 2 and 35 N m in gear 1.
pub const LOCKUP_RATE_MIN_RAD_S2: f64 = 1.0;

/// Nodes of step `h` after the lock-up node within the shift metrics' window: the samples up
/// to `AFTER_LOCKUP_S` after a lock-up [`LOCKUP_LEAD_S`] before the node.
pub fn window_after(h: f64) -> usize {
    (((powershift_sim::shift::AFTER_LOCKUP_S - LOCKUP_LEAD_S) / h) + 1e-9)
        .floor()
        .max(1.0) as usize
}

/// Checks `value` against `range`, naming `field`.
pub fn check(field: &'static str, value: f64, range: Range) -> Result<f64, RangeError> {
    if range.contains(value) {
        Ok(value)
    } else {
        Err(RangeError {
            field,
            value,
            range,
        })
    }
}
