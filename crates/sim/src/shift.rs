//! Shift-quality figures of a run with a shift request, gathered sample by sample.
//!
//! Definitions (all in `summary.json` under `"shift"`):
//!
//! * `shift_start_s`: the first sample at or after `[shift] at_s`: the command.
//! * `lockup_s`: the first lock-up of the oncoming clutch after the command;
//!   `shift_duration_s = lockup_s - shift_start_s`.
//! * The window runs from the command to `lockup_s + 0.5 s` (or the end of the run, or of the
//!   run if the shift never completes).
//! * `tracking_rms_rel`, `tracking_max_rel`: RMS and maximum of `|T_d - T_d*|` over the window,
//!   divided by the mean of `|T_d*|` over it. The maximum leaves out the lock-up instant: the
//!   samples within [`LOCKUP_ASIDE_S`] after the lock-up, where the torque step (measured on
//!   its own) is being corrected; `tracking_max_rel_with_lockup` keeps them.
//! * `tracking_ise_n2m2s`: the paper's goal integral `∫ (T_d - T_d*)² dt` over the window
//!   (trapezoidal rule on the samples).
//! * `lockup_torque_step_nm`: `T_d` just after minus just before the lock-up, the same state
//!   seen in both modes; `lockup_torque_step_predicted_nm`: eq. TorqueDrop with the slip rate
//!   just before the lock-up ([`crate::events`]).
//! * `friction_energy_j`: clutch heat over the window.
//! * `peak_jerk_m_s3`: the largest `|da_f/dt|` over the window, `a_f` the vehicle acceleration
//!   through a first-order low-pass of [`JERK_FILTER_HZ`] (exact discretisation), differentiated
//!   between samples: the lock-up step would otherwise give an infinite jerk
//!   ([`JerkFilter`]); `peak_accel_m_s2`: the largest |vehicle acceleration| over the window.
//! * `lock_transitions`: stick/slip changes per clutch in the window; `slip_reversals`: slip
//!   reversals of a torque-carrying clutch (capacity above
//!   [`crate::events::LOADED_CAPACITY_NM`]) in the window.
//!
//! * `feasibility`: whether the demand at the request could be tracked through the shift, by the
//!   quasi-static power balance of [`powershift_control::feasibility`] for the controller's
//!   nominal machine at the state of the request's sample (wheel speed, gear, demand): `trackable`,
//!   `bound` (what bounds it, `none` if nothing), `limit` (what sets `max_demand_nm`),
//!   `max_demand_nm` (the largest trackable demand), `demand_nm`, `omega_v_rad_s`. Only with the
//!   model given ([`ShiftTracker::with_model`]), as the runs of scenarios do.
//!
//! * `driveline` (compliant driveline only): the shaft's oscillation after lock-up and the
//!   ride figures ([`crate::ride`]).
//!
//! A shift that does not complete says so in `completed` and `incomplete_reason`; the figures
//! that need a lock-up are then `null`.

use crate::events::LockTransitions;
use crate::events::ModeEvent;
pub use crate::invariants::drive::{JERK_FILTER_HZ, JerkFilter};
use crate::recorder::TraceRow;
use crate::scenario::ShiftRequest;
use powershift_control::feasibility::{self, Manoeuvre};
use powershift_plant::{Gear, MachineParams};
use serde::Serialize;

/// The part of the window after lock-up left out of `tracking_max_rel` \[s\].
pub const LOCKUP_ASIDE_S: f64 = 0.02;
/// Length of the window after lock-up \[s\].
pub const AFTER_LOCKUP_S: f64 = 0.5;

/// Which way a gear change went.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ShiftDirection {
    /// To the higher gear.
    Upshift,
    /// To the lower gear (a request for the gear already engaged counts as one).
    Downshift,
    /// Back in the gear it left (a work cycle's shift only).
    Aborted,
    /// Still under way when the run ended (a work cycle's shift only).
    Unfinished,
}

impl ShiftDirection {
    /// The name used in `summary.json` and reports.
    pub const fn name(self) -> &'static str {
        match self {
            ShiftDirection::Upshift => "upshift",
            ShiftDirection::Downshift => "downshift",
            ShiftDirection::Aborted => "aborted",
            ShiftDirection::Unfinished => "unfinished",
        }
    }
}

impl std::fmt::Display for ShiftDirection {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl Serialize for ShiftDirection {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

/// Shift-quality figures.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ShiftMetrics {
    /// Gear at the command.
    pub from_gear: u8,
    /// Gear asked for.
    pub to_gear: u8,
    /// Upshift or downshift.
    pub direction: ShiftDirection,
    /// Whether the oncoming clutch locked up.
    pub completed: bool,
    /// Why not, if not.
    pub incomplete_reason: Option<String>,
    /// Command time \[s\].
    pub shift_start_s: f64,
    /// Lock-up of the oncoming clutch \[s\].
    pub lockup_s: Option<f64>,
    /// Command to lock-up \[s\].
    pub shift_duration_s: Option<f64>,
    /// End of the tracking window \[s\].
    pub window_end_s: f64,
    /// RMS tracking error over mean |T_d*| \[-\].
    pub tracking_rms_rel: f64,
    /// Maximum tracking error over mean |T_d*|, the lock-up instant aside \[-\].
    pub tracking_max_rel: f64,
    /// Maximum tracking error over mean |T_d*|, lock-up included \[-\].
    pub tracking_max_rel_with_lockup: f64,
    /// `∫ (T_d - T_d*)² dt` \[N²·m²·s\].
    pub tracking_ise_n2m2s: f64,
    /// Drive-torque step at lock-up \[N·m\].
    pub lockup_torque_step_nm: Option<f64>,
    /// The step eq. TorqueDrop predicts \[N·m\].
    pub lockup_torque_step_predicted_nm: Option<f64>,
    /// Slip rate just before lock-up \[rad/s²\].
    pub lockup_slip_rate_rad_s2: Option<f64>,
    /// Clutch heat over the window \[J\].
    pub friction_energy_j: f64,
    /// Peak filtered jerk over the window \[m/s³\].
    pub peak_jerk_m_s3: f64,
    /// Peak |vehicle acceleration| over the window \[m/s²\].
    pub peak_accel_m_s2: f64,
    /// Stick/slip changes per clutch in the window.
    pub lock_transitions: LockTransitions,
    /// Slip reversals of a torque-carrying clutch (capacity above
    /// [`crate::events::LOADED_CAPACITY_NM`]) in the window.
    pub slip_reversals: u32,
    /// Whether the demand at the request could be tracked through the shift (the module docs);
    /// absent when the tracker was not given the model.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub feasibility: Option<FeasibilityAtRequest>,
    /// The compliant driveline's ride figures ([`crate::ride`]); absent for the rigid one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub driveline: Option<crate::ride::DrivelineMetrics>,
}

/// The feasibility of the demand at the shift request ([`powershift_control::feasibility`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FeasibilityAtRequest {
    /// Whether the demand could be tracked through the shift.
    pub trackable: bool,
    /// What bounds it (`none` if it is trackable), a [`feasibility::Bound`] name.
    pub bound: &'static str,
    /// What sets `max_demand_nm`, a [`feasibility::Bound`] name.
    pub limit: &'static str,
    /// The largest trackable demand of the same sign \[N·m\]; `null` if unknown.
    pub max_demand_nm: Option<f64>,
    /// The demand at the request \[N·m\].
    pub demand_nm: f64,
    /// The wheel speed at the request \[rad/s\].
    pub omega_v_rad_s: f64,
}

impl FeasibilityAtRequest {
    /// For `model` at the state of `row`, shifting to `to` (staying in it if it is engaged).
    pub fn of(model: &MachineParams, row: &TraceRow, to: Gear) -> Self {
        let m = match Gear::from_number(i64::from(row.gear)) {
            Some(Gear::First) if to == Gear::Second => Manoeuvre::Upshift,
            Some(Gear::Second) if to == Gear::First => Manoeuvre::Downshift,
            _ => Manoeuvre::Stay(to),
        };
        let f = feasibility::of(model, row.omega_v_rad_s, m, row.drive_torque_demand_nm);
        Self {
            trackable: f.trackable,
            bound: f.bound.name(),
            limit: f.limit.name(),
            max_demand_nm: f.is_known().then_some(f.max_demand_nm),
            demand_nm: row.drive_torque_demand_nm,
            omega_v_rad_s: row.omega_v_rad_s,
        }
    }
}

/// Gathers [`ShiftMetrics`] from the rows and events of a run.
#[derive(Debug, Clone)]
pub struct ShiftTracker {
    req: ShiftRequest,
    from_gear: u8,
    start: Option<f64>,
    lockup: Option<(f64, Option<crate::events::Lockup>)>,
    events_seen: usize,
    transitions: [u32; 2],
    reversals: u32,
    last: Option<TraceRow>,
    sum_sq: f64,
    sum_abs_demand: f64,
    n: usize,
    max_err: f64,
    max_err_all: f64,
    ise: f64,
    heat0: f64,
    heat: f64,
    jerk: JerkFilter,
    peak_jerk: f64,
    peak_accel: f64,
    window_end: f64,
    closed: bool,
    model: Option<MachineParams>,
    feasibility: Option<FeasibilityAtRequest>,
}

impl ShiftTracker {
    /// A tracker for `req`, starting in `from_gear`.
    pub fn new(req: ShiftRequest, from_gear: u8) -> Self {
        Self {
            req,
            from_gear,
            start: None,
            lockup: None,
            events_seen: 0,
            transitions: [0; 2],
            reversals: 0,
            last: None,
            sum_sq: 0.0,
            sum_abs_demand: 0.0,
            n: 0,
            max_err: 0.0,
            max_err_all: 0.0,
            ise: 0.0,
            heat0: 0.0,
            heat: 0.0,
            jerk: JerkFilter::new(0.0),
            peak_jerk: 0.0,
            peak_accel: 0.0,
            window_end: f64::NAN,
            closed: false,
            model: None,
            feasibility: None,
        }
    }

    /// The same, with the controller's nominal machine `model`, for the feasibility of the
    /// demand at the request (`feasibility` in the figures).
    pub fn with_model(self, model: MachineParams) -> Self {
        Self {
            model: Some(model),
            ..self
        }
    }

    /// Takes one sample; `events` is the event log so far.
    pub fn observe(&mut self, row: &TraceRow, events: &[ModeEvent]) {
        if self.closed {
            return;
        }
        if self.start.is_none() {
            if row.t_s + 1e-12 < self.req.at_s {
                return;
            }
            self.start = Some(row.t_s);
            self.feasibility = self
                .model
                .map(|p| FeasibilityAtRequest::of(&p, row, self.req.to_gear));
            self.heat0 = row.friction_energy_j;
            self.jerk = JerkFilter::new(row.vehicle_accel_m_s2);
            self.events_seen = events.iter().take_while(|e| e.t_s < row.t_s).count();
        }
        // Events since the last sample.
        let on = format!("clutch{}", self.req.to_gear.number());
        for e in &events[self.events_seen..] {
            let k = if e.contact == "clutch1" { 0 } else { 1 };
            match e.change {
                "lock-up" | "break-away" => self.transitions[k] += 1,
                "slip-reversal" => self.reversals += 1,
                _ => {}
            }
            if e.change == "lock-up" && e.contact == on && self.lockup.is_none() {
                self.lockup = Some((e.t_s, e.lockup));
            }
        }
        self.events_seen = events.len();
        if let Some((t_lock, _)) = self.lockup
            && row.t_s > t_lock + AFTER_LOCKUP_S + 1e-12
        {
            self.closed = true;
            return;
        }
        let err = (row.drive_torque_nm - row.drive_torque_demand_nm).abs();
        self.sum_sq += err * err;
        self.sum_abs_demand += row.drive_torque_demand_nm.abs();
        self.n += 1;
        self.max_err_all = self.max_err_all.max(err);
        let aside = self
            .lockup
            .is_some_and(|(t, _)| row.t_s >= t && row.t_s < t + LOCKUP_ASIDE_S);
        if !aside {
            self.max_err = self.max_err.max(err);
        }
        if let Some(prev) = &self.last {
            let dt = row.t_s - prev.t_s;
            let e0 = prev.drive_torque_nm - prev.drive_torque_demand_nm;
            let e1 = row.drive_torque_nm - row.drive_torque_demand_nm;
            self.ise += 0.5 * dt * (e0 * e0 + e1 * e1);
            let jerk = self.jerk.step(dt, row.vehicle_accel_m_s2);
            self.peak_jerk = self.peak_jerk.max(jerk);
        }
        self.peak_accel = self.peak_accel.max(row.vehicle_accel_m_s2.abs());
        self.heat = row.friction_energy_j - self.heat0;
        self.window_end = row.t_s;
        self.last = Some(*row);
    }

    /// The figures, once the run is over; `None` if the run ended before the command.
    pub fn finish(&self, reasons: &[String]) -> Option<ShiftMetrics> {
        let start = self.start?;
        let mean = if self.n > 0 {
            self.sum_abs_demand / self.n as f64
        } else {
            0.0
        };
        let rel = |v: f64| if mean > 0.0 { v / mean } else { 0.0 };
        let to = self.req.to_gear.number();
        let (lockup_s, step, predicted, rate) = match self.lockup {
            Some((t, l)) => (
                Some(t),
                l.map(|l| l.step_nm),
                l.map(|l| l.step_predicted_nm),
                l.map(|l| l.slip_rate_before_rad_s2),
            ),
            None => (None, None, None, None),
        };
        let incomplete_reason = if self.from_gear == to {
            Some(format!("already in gear {to}: no shift needed"))
        } else if lockup_s.is_none() {
            let mut why = format!(
                "clutch {to} did not lock up before the end of the run at {} s",
                self.window_end
            );
            if !reasons.is_empty() {
                why.push_str(&format!(" (controller: {})", reasons.join(", ")));
            }
            Some(why)
        } else {
            None
        };
        Some(ShiftMetrics {
            from_gear: self.from_gear,
            to_gear: to,
            direction: if to > self.from_gear {
                ShiftDirection::Upshift
            } else {
                ShiftDirection::Downshift
            },
            completed: lockup_s.is_some(),
            incomplete_reason,
            shift_start_s: start,
            lockup_s,
            shift_duration_s: lockup_s.map(|t| t - start),
            window_end_s: self.window_end,
            tracking_rms_rel: rel(if self.n > 0 {
                (self.sum_sq / self.n as f64).sqrt()
            } else {
                0.0
            }),
            tracking_max_rel: rel(self.max_err),
            tracking_max_rel_with_lockup: rel(self.max_err_all),
            tracking_ise_n2m2s: self.ise,
            lockup_torque_step_nm: step,
            lockup_torque_step_predicted_nm: predicted,
            lockup_slip_rate_rad_s2: rate,
            friction_energy_j: self.heat,
            peak_jerk_m_s3: self.peak_jerk,
            peak_accel_m_s2: self.peak_accel,
            feasibility: self.feasibility,
            driveline: None,
            lock_transitions: LockTransitions {
                clutch1: self.transitions[0],
                clutch2: self.transitions[1],
            },
            slip_reversals: self.reversals,
        })
    }
}
