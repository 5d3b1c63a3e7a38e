//! A solution as a run: its trace rows (the run's own before the request, the solver's from
//! it on), its mode events, its shift metrics computed by the simulator's own
//! [`ShiftTracker`], and the scripted controller that replays its commands through the
//! simulator.
//!
//! The solver's rows report its states at every controller sample; torques, accelerations and
//! resistance are the plant's own `dynamics::solve` at those states in the solver's mode.
//! Clutch heat and distance are integrated by the trapezoidal rule on the samples (the plant
//! integrates them with its RK4; the difference is second order in the period).

use crate::model::{NU, NX, Role, TM, WM, WV, cap};
use crate::problem::Problem;
use crate::transcription::{Plan, Solution};
use powershift_control::{
    Command, Controller, Demand, Measurement, Phase, Reason, ShiftInfo, ShiftKind, Telemetry,
};
use powershift_plant::Plant;
use powershift_sim::events::{Lockup, ModeEvent, torque_drop_nm};
use powershift_sim::recorder::{MemoryRecorder, TraceRow};
use powershift_sim::shift::{ShiftMetrics, ShiftTracker};
use serde::Serialize;

/// A solution written out as a run.
#[derive(Debug, Clone)]
pub struct Trajectory {
    /// One row per controller sample from `t = 0` to the end of the window after lock-up.
    pub rows: Vec<TraceRow>,
    /// The mode events of the solution (break-away of the off-going clutch, lock-up of the
    /// oncoming one with its drive-torque step).
    pub events: Vec<ModeEvent>,
    /// Its shift metrics, by the simulator's `ShiftTracker`.
    pub shift: ShiftMetrics,
    /// The commands from the request sample on, one per controller sample.
    pub commands: Vec<Command>,
    /// The telemetry the replay reports with them.
    pub telemetry: Vec<Telemetry>,
}

/// The trace's phase for each of the four phases (the controllers' vocabulary:
/// `powershift_control::Phase` has no phase of its own for an offline solution).
pub fn phase_name(upshift: bool, p: usize) -> Phase {
    match (upshift, p) {
        (true, 0) => Phase::TorqueHandover,
        (true, 1) => Phase::TorqueSlip,
        (true, 2) => Phase::InertiaFast,
        (false, 0 | 1) => Phase::P0FirstFast,
        (false, 2) => Phase::P2SecondFast,
        _ => Phase::Clamp,
    }
}

fn phase_of(plan: &Plan, k: usize) -> usize {
    plan.b.iter().rposition(|&b| b <= k).unwrap_or(0)
}

impl Problem {
    /// The state and command at every controller sample from the request on, and each
    /// sample's node interval and offset (the solution's grid may be coarser).
    fn samples(&self, s: &Solution) -> Vec<([f64; NX], [f64; NU], usize)> {
        let kk = s.u.len();
        let mut out = Vec::with_capacity(kk * self.stride + 1);
        for k in 0..kk {
            let mode = self.mode(&s.plan, k);
            let xk = self.node_state(s, k);
            for j in 0..self.stride {
                let x = if j == 0 {
                    xk
                } else {
                    self.model
                        .advance(&mode, &xk, &s.u[k], j as f64 * self.period)
                };
                out.push((x, s.u[k], k));
            }
        }
        out.push((s.x[kk], s.u[kk - 1], kk));
        out
    }

    /// The solution `s` as a run.
    pub fn trajectory(&self, s: &Solution) -> Trajectory {
        let plan = &s.plan;
        let m = &self.model;
        let up = self.is_upshift();
        let n_lock = plan.lockup();
        let r = m.params.wheel_radius_m;
        let samples = self.samples(s);
        let mut rows = self.before.clone();
        let mut commands = Vec::with_capacity(samples.len());
        let mut telemetry = Vec::with_capacity(samples.len());
        let mut heat = self.at_request.friction_energy_j;
        let mut distance = self.at_request.distance_m;
        let mut last: Option<(f64, f64, f64)> = None;
        for (i, (x, u, k)) in samples.iter().enumerate() {
            let t = (self.k0 + i) as f64 * self.period;
            let node = *k;
            // The mode the sample is seen in: that of the interval it lies in, the last's at
            // the end.
            let at_node = i % self.stride == 0;
            let mode = if at_node {
                self.row_mode(plan, node)
            } else {
                self.mode(plan, node)
            };
            let p = if at_node {
                phase_of(plan, node.min(self.intervals(plan) - 1))
            } else {
                phase_of(plan, node)
            };
            let sol = m.plant_solution(&mode, x);
            let slip = [m.slip(0).at(x), m.slip(1).at(x)];
            let power: f64 = (0..2)
                .filter(|&c| mode.role[c] != Role::Stuck)
                .map(|c| sol.clutch_torque_nm[c] * slip[c])
                .sum();
            if let Some((t_prev, p_prev, v_prev)) = last {
                heat += 0.5 * (t - t_prev) * (p_prev + power);
                distance += 0.5 * (t - t_prev) * (v_prev + x[WV]) * r;
            }
            last = Some((t, power, x[WV]));
            let locked = t >= self.t(n_lock) - 1e-12;
            let gear = if locked { self.to } else { self.from };
            let cmd = Command {
                motor_torque_nm: u[0],
                capacity_nm: [u[1], u[2]],
                brake_nm: 0.0,
            };
            let tel = Telemetry {
                phase: phase_name(up, p),
                gear,
                reason: Reason::None,
                accel_v_est_rad_s2: sol.accel_v,
                slip_rate_est_rad_s2: 0.0,
                demand_tracked_nm: self.scenario.demand.value(t),
                shift: ShiftInfo {
                    kind: ShiftKind::Power,
                    ..ShiftInfo::NONE
                },
                estimate: None,
            };
            let p_max = m.params.motor_power_max_w;
            let w = x[WM].abs();
            let t_m = if w * x[TM].abs() > p_max {
                (p_max / w).copysign(x[TM])
            } else {
                x[TM]
            };
            rows.push(TraceRow {
                t_s: t,
                gear: gear.number(),
                phase: tel.phase,
                reason: Reason::None,
                omega_m_rad_s: x[WM],
                omega_v_rad_s: x[WV],
                slip_rad_s: slip,
                slip_rate_rad_s2: [0, 1].map(|k| sol.accel_m - m.driveline.ratio[k] * sol.accel_v),
                motor_torque_cmd_nm: cmd.motor_torque_nm,
                motor_torque_nm: t_m,
                capacity_cmd_nm: cmd.capacity_nm,
                capacity_nm: [
                    m.gain_friction[0] * x[cap(0)],
                    m.gain_friction[1] * x[cap(1)],
                ],
                clutch_torque_nm: sol.clutch_torque_nm,
                locked: [mode.role[0] == Role::Stuck, mode.role[1] == Role::Stuck],
                drive_torque_nm: sol.drive_torque_nm,
                drive_torque_demand_nm: self.scenario.demand.value(t),
                resistance_torque_nm: sol.resistance_nm,
                vehicle_speed_m_s: x[WV] * r,
                vehicle_accel_m_s2: sol.accel_v * r,
                friction_energy_j: heat,
                demand_tracked_nm: tel.demand_tracked_nm,
                shift_kind: ShiftKind::Power,
                decision: powershift_control::Decision::None,
                kind_reason: powershift_control::KindReason::None,
                resistance_grade_est_percent: 0.0,
                grade_percent: self.scenario.road.grade_percent,
                distance_m: distance,
                target_speed_m_s: None,
                fault_injected: None,
                brake_cmd_nm: 0.0,
                brake_torque_nm: 0.0,
                shaft: None,
                // The optimum knows the state exactly: it reads what is.
                measured_rad_s: [x[WM], x[WV]],
                measured_slip_rad_s: slip,
                estimate: None,
            });
            commands.push(cmd);
            telemetry.push(tel);
        }
        let events = self.events(s);
        let mut tracker = ShiftTracker::new(
            self.scenario.shift.expect("a problem has a shift"),
            self.from.number(),
        );
        for row in &rows {
            let upto = events
                .iter()
                .take_while(|e| e.t_s <= row.t_s + 1e-12)
                .count();
            tracker.observe(row, &events[..upto]);
        }
        let shift = tracker
            .finish(&[])
            .expect("the trajectory reaches the shift request");
        Trajectory {
            rows,
            events,
            shift,
            commands,
            telemetry,
        }
    }

    /// The solution's mode events: break-aways and lock-ups at the phase boundaries (a
    /// reversal of an open clutch is not an event of the run's log either).
    pub fn events(&self, s: &Solution) -> Vec<ModeEvent> {
        let plan = &s.plan;
        let mut out = Vec::new();
        let plant = Plant::new(self.model.params, &self.scenario.road)
            .expect("the scenario's machine is valid");
        for ph in 1..4 {
            let b = plan.b[ph];
            // An empty phase has no boundary of its own.
            if b == 0 || (ph < 3 && plan.b[ph + 1] == b) {
                continue;
            }
            let before = self.mode(plan, b - 1);
            let after = self.mode(plan, b);
            if before == after {
                continue;
            }
            for c in 0..2 {
                let change = match (before.role[c], after.role[c]) {
                    (Role::Stuck, Role::Slip(_)) => "break-away",
                    (Role::Slip(_), Role::Stuck) => "lock-up",
                    _ => continue,
                };
                // The lock-up's step: the state at its instant, LOCKUP_LEAD_S before the node
                // (first order back from it), seen in both modes.
                let lockup = (change == "lock-up").then(|| {
                    let xb = &s.x[b];
                    let f0 = self.model.node(&before, xb[WV]);
                    let lead = crate::problem::LOCKUP_LEAD_S;
                    let rates = self.state_rate(&before, xb, &s.u[b - 1]);
                    let x: [f64; NX] = std::array::from_fn(|i| xb[i] - lead * rates[i]);
                    let f1 = self.model.node(&after, x[WV]);
                    let rate = f0.slip_rate[c].at(&x);
                    let (d0, d1) = (f0.drive.at(&x), f1.drive.at(&x));
                    Lockup {
                        drive_torque_before_nm: d0,
                        drive_torque_after_nm: d1,
                        step_nm: d1 - d0,
                        slip_rate_before_rad_s2: rate,
                        step_predicted_nm: torque_drop_nm(&plant, c, rate),
                    }
                });
                // A lock-up happens LOCKUP_LEAD_S before its node (when the slip falls).
                let lead = lockup
                    .filter(|l| l.slip_rate_before_rad_s2 < 0.0)
                    .map_or(0.0, |_| crate::problem::LOCKUP_LEAD_S);
                out.push(ModeEvent {
                    t_s: self.t(b) - lead,
                    contact: ["clutch1", "clutch2"][c],
                    change,
                    lockup,
                });
            }
        }
        out
    }
}

impl Problem {
    /// `dx/dt` at state `x` in `mode` under command `u`.
    pub fn state_rate(&self, mode: &crate::model::Mode, x: &[f64; NX], u: &[f64; NU]) -> [f64; NX] {
        let m = &self.model;
        let f = m.node(mode, x[WV]);
        let mut r = [0.0; NX];
        r[WM] = f.accel_m.at(x);
        r[WV] = f.accel_v.at(x);
        for (n, idx) in [TM, cap(0), cap(1)].into_iter().enumerate() {
            r[idx] = (u[n] - x[idx]) / m.theta_s[n];
        }
        r
    }
}

/// A controller that drives the machine with the scenario's own controller up to the request
/// sample and plays a solution's commands from it on (the last one held after them).
pub struct Replay<C> {
    inner: C,
    k0: usize,
    period_s: f64,
    commands: Vec<Command>,
    telemetry: Vec<Telemetry>,
}

impl<C: Controller> Replay<C> {
    /// The replay of `t` (from problem `p`) after `inner` up to the request.
    pub fn new(inner: C, p: &Problem, t: &Trajectory) -> Self {
        Replay {
            inner,
            k0: p.k0,
            period_s: p.period,
            commands: t.commands.clone(),
            telemetry: t.telemetry.clone(),
        }
    }
}

impl<C: Controller> Controller for Replay<C> {
    fn step(&mut self, m: &Measurement, d: &Demand) -> (Command, Telemetry) {
        let k = (m.t_s / self.period_s).round();
        if k < self.k0 as f64 {
            return self.inner.step(m, d);
        }
        let i = ((k as usize) - self.k0).min(self.commands.len() - 1);
        (self.commands[i], self.telemetry[i])
    }
}

/// How far the simulator, fed the solution's commands, ends from the solution.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Deviation {
    /// Largest |w_m| difference over the samples from the request on \[rad/s\].
    pub omega_m_rad_s: f64,
    /// Largest |w_v| difference \[rad/s\].
    pub omega_v_rad_s: f64,
    /// Largest |drive torque| difference, the samples within one period of either lock-up
    /// aside \[N·m\].
    pub drive_torque_nm: f64,
    /// Largest |drive torque| difference over all samples \[N·m\].
    pub drive_torque_all_nm: f64,
    /// Lock-up time of the replay minus the solution's \[s\].
    pub lockup_s: f64,
    /// Lock-up step of the replay minus the solution's \[N·m\].
    pub lockup_step_nm: f64,
    /// Tracking RMS of the replay minus the solution's \[-\].
    pub tracking_rms_rel: f64,
    /// ISE of the replay minus the solution's \[N²·m²·s\].
    pub tracking_ise_n2m2s: f64,
}

/// The simulator's run of the scenario with `t`'s commands from the request on, and its rows.
pub fn replay(
    p: &Problem,
    t: &Trajectory,
) -> Result<(powershift_sim::RunSummary, Vec<TraceRow>), powershift_sim::SimError> {
    let mut sc = p.scenario.clone();
    sc.duration_s = t.rows.last().map_or(sc.duration_s, |r| r.t_s);
    let inner = powershift_sim::run::build_controller(&sc)?;
    let mut ctrl = Replay::new(inner, p, t);
    let mut rec = MemoryRecorder::default();
    let summary = powershift_sim::simulate_with(&sc, &mut ctrl, &mut rec)?;
    Ok((summary, rec.rows))
}

/// The deviation of a replay (`summary`, `rows`) from the trajectory `t`.
pub fn deviation(
    t: &Trajectory,
    summary: &powershift_sim::RunSummary,
    rows: &[TraceRow],
    period_s: f64,
) -> Deviation {
    let start = t.shift.shift_start_s;
    let (mut wm, mut wv, mut td, mut td_all) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let lock_sol = t.shift.lockup_s.unwrap_or(f64::NAN);
    let lock_rep = summary
        .shift
        .as_ref()
        .and_then(|s| s.lockup_s)
        .unwrap_or(f64::NAN);
    for (a, b) in t.rows.iter().zip(rows) {
        if a.t_s < start - 1e-12 {
            continue;
        }
        wm = wm.max((a.omega_m_rad_s - b.omega_m_rad_s).abs());
        wv = wv.max((a.omega_v_rad_s - b.omega_v_rad_s).abs());
        let d = (a.drive_torque_nm - b.drive_torque_nm).abs();
        td_all = td_all.max(d);
        let near = |tl: f64| (a.t_s - tl).abs() <= period_s + 1e-12;
        if !(near(lock_sol) || near(lock_rep)) {
            td = td.max(d);
        }
    }
    let rs = summary.shift.as_ref();
    let f = |g: &dyn Fn(&ShiftMetrics) -> Option<f64>| {
        rs.and_then(|r| Some(g(r)? - g(&t.shift)?))
            .unwrap_or(f64::NAN)
    };
    Deviation {
        omega_m_rad_s: wm,
        omega_v_rad_s: wv,
        drive_torque_nm: td,
        drive_torque_all_nm: td_all,
        lockup_s: lock_rep - lock_sol,
        lockup_step_nm: f(&|s| s.lockup_torque_step_nm),
        tracking_rms_rel: f(&|s| Some(s.tracking_rms_rel)),
        tracking_ise_n2m2s: f(&|s| Some(s.tracking_ise_n2m2s)),
    }
}
