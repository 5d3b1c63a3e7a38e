//! The drive checks every run is measured against (`summary.json`, `"drive_checks"`): how the
//! machine was driven against what was asked, whatever the scenario and its faults
//! ([`DriveChecks`], counted sample by sample by [`DriveTracker`]):
//!
//! * **surges**: stretches of samples with the drive torque above the demand by more than
//!   [`SURGE_FRACTION`] of it, and never less than [`SURGE_FLOOR_NM`], lasting longer than
//!   [`SURGE_MIN_S`]; the demand they are measured against is the largest forward demand
//!   (negative demands count as zero) of the last [`response_time_s`]: a demand that falls is
//!   followed through the motor's lag and the controller's acceleration estimate, and a drive
//!   torque that has not yet come down to it is no surge; nor is less braking than a negative
//!   demand asks (an interrupted shift gives traction up, braking included), only a forward
//!   push beyond the floor; nor a forward drive torque while the wheels turn backward, which
//!   brakes the roll-back (the motor's inertia, coupled through the gear, does so by itself as
//!   a machine starts rolling back from rest); nor, as for the reversal invariant, within
//!   [`response_time_s`] of the run's start (the initial state, the pre-roll's, need not be
//!   steady) or of the wheels leaving standstill or changing direction (the road's rolling
//!   resistance steps there at once, and the drive torque's inertial share with the
//!   acceleration). A lock-up's own step is not left out, unlike for the reversal invariant: a
//!   controlled lock-up steps the drive torque by eq. TorqueDrop at its slip rate (the paper's
//!   upshift: −256 N·m, 3 % of the demand, and downward), within the margin; a step beyond it,
//!   a clutch clamped while it slips, is what the check is for;
//! * the vehicle's **peak |acceleration|** and **peak jerk** (the acceleration through a
//!   first-order low-pass of [`JERK_FILTER_HZ`], differentiated between samples, as the shift's
//!   figure);
//! * **unexplained loss of tracking**: stretches longer than [`TRACKING_LOSS_MIN_S`] with the
//!   drive torque off the demand by more than [`TRACKING_LOSS_FRACTION`] of it (for a demand of
//!   at least [`REVERSAL_DEMAND_MIN_NM`]) while the controller's telemetry `reason` names
//!   nothing. Off is measured from the band of the demands of the last [`response_time_s`], as
//!   for surges. Not counted: an interrupted shift's phases (it takes the traction away by
//!   design: the cycle's figures measure that), and a drive short of the demand while the motor
//!   delivers its torque or power limit (within [`MOTOR_AT_LIMIT`]): the machine cannot give
//!   more, whatever the controller says.
//!
//! Durations count samples: `n` samples in a row last `n` sample periods (times are
//! `k · period`; [`TIME_TOL_S`] absorbs the rounding of their differences).

use super::{LOCKUP_TRANSIENT_S, REVERSAL_DEMAND_MIN_NM};
use crate::recorder::TraceRow;
use powershift_control::paper::constants::ACCEL_FILTER_TAU_S;
use powershift_control::{Phase, Reason};
use powershift_plant::Plant;
use serde::Serialize;
use std::collections::VecDeque;

/// A surge is a drive torque above the demand by more than this fraction of it \[-\].
pub const SURGE_FRACTION: f64 = 0.1;
/// ... and by more than this, whatever the demand \[N·m\]: 10 % of the smallest demand the
/// reversal invariant watches ([`REVERSAL_DEMAND_MIN_NM`]).
pub const SURGE_FLOOR_NM: f64 = 100.0;
/// A surge counts when it lasts longer than this \[s\].
pub const SURGE_MIN_S: f64 = 0.02;
/// Tracking is lost when the drive torque is off the demand by more than this fraction of it
/// \[-\].
pub const TRACKING_LOSS_FRACTION: f64 = 0.2;
/// A loss of tracking counts when it lasts longer than this \[s\].
pub const TRACKING_LOSS_MIN_S: f64 = 0.5;
/// The motor is at its limit when it delivers this fraction of its torque limit, or of its
/// power limit at its speed \[-\].
pub const MOTOR_AT_LIMIT: f64 = 0.99;
/// Corner frequency of the jerk filter \[Hz\].
pub const JERK_FILTER_HZ: f64 = 10.0;
/// Rounding allowed in differences of sample times \[s\].
pub const TIME_TOL_S: f64 = 1e-9;

/// How long the drive torque takes to answer a step it was not told of \[s\]: the motor's lag
/// (twice its time constant, at least [`LOCKUP_TRANSIENT_S`]) after three time constants of
/// the controller's acceleration estimate. A demand that moves is followed that late.
pub fn response_time_s(theta_m_s: f64) -> f64 {
    LOCKUP_TRANSIENT_S.max(2.0 * theta_m_s) + 3.0 * ACCEL_FILTER_TAU_S
}

/// The phases of an interrupted shift, which takes the traction away by design.
pub fn interrupts_traction(phase: Phase) -> bool {
    matches!(
        phase,
        Phase::InterruptRampDown
            | Phase::InterruptOpen
            | Phase::InterruptSync
            | Phase::InterruptEngage
            | Phase::InterruptRampUp
    )
}

/// Stretches of a condition over a run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Episodes {
    /// Stretches longer than the check's duration.
    pub count: usize,
    /// The longest stretch, counted or not \[s\] (0 if none).
    pub longest_s: f64,
    /// When the longest stretch began \[s\].
    pub longest_from_s: Option<f64>,
}

/// Counts the stretches of consecutive samples where a condition holds: `n` samples in a row
/// last `n` sample periods, one still open at the end of the run is closed there.
#[derive(Debug, Clone)]
pub struct Stretches {
    min_s: f64,
    from: Option<f64>,
    last_t_s: Option<f64>,
    spacing_s: f64,
    episodes: Episodes,
}

impl Stretches {
    /// Counts the stretches longer than `min_s`.
    pub fn new(min_s: f64) -> Self {
        Self {
            min_s,
            from: None,
            last_t_s: None,
            spacing_s: 0.0,
            episodes: Episodes {
                count: 0,
                longest_s: 0.0,
                longest_from_s: None,
            },
        }
    }

    /// Takes the sample at `t_s`, where the condition is `on`; returns the stretch this sample
    /// ends (its start and duration), if any.
    pub fn observe(&mut self, t_s: f64, on: bool) -> Option<(f64, f64)> {
        if let Some(last) = self.last_t_s {
            self.spacing_s = t_s - last;
        }
        self.last_t_s = Some(t_s);
        match (self.from, on) {
            (None, true) => {
                self.from = Some(t_s);
                None
            }
            (Some(from), false) => {
                self.from = None;
                self.close(from, t_s - from);
                Some((from, t_s - from))
            }
            _ => None,
        }
    }

    fn close(&mut self, from: f64, duration_s: f64) {
        if duration_s > self.episodes.longest_s {
            self.episodes.longest_s = duration_s;
            self.episodes.longest_from_s = Some(from);
        }
        if self.counts(duration_s) {
            self.episodes.count += 1;
        }
    }

    /// Whether a stretch of `duration_s` is long enough to count.
    pub fn counts(&self, duration_s: f64) -> bool {
        duration_s > self.min_s + TIME_TOL_S
    }

    /// The start and the duration so far of the stretch under way (to the end of the last
    /// sample's period), if one is.
    pub fn open(&self) -> Option<(f64, f64)> {
        let (from, last) = (self.from?, self.last_t_s?);
        Some((from, last - from + self.spacing_s))
    }

    /// The figures so far, a stretch under way closed at the end of the last sample's period.
    pub fn episodes(&self) -> Episodes {
        let mut s = self.clone();
        if let Some((from, d)) = self.open() {
            s.close(from, d);
        }
        s.episodes
    }
}

/// The largest and the smallest value of a signal over a sliding time window.
#[derive(Debug, Clone)]
struct Window {
    len_s: f64,
    max: VecDeque<(f64, f64)>,
    min: VecDeque<(f64, f64)>,
}

impl Window {
    fn new(len_s: f64) -> Self {
        Self {
            len_s,
            max: VecDeque::new(),
            min: VecDeque::new(),
        }
    }

    /// Takes `v` at `t_s`; returns the smallest and the largest value from `t_s - len_s` to
    /// `t_s`, both ends included.
    fn push(&mut self, t_s: f64, v: f64) -> (f64, f64) {
        while self.max.back().is_some_and(|b| b.1 <= v) {
            self.max.pop_back();
        }
        self.max.push_back((t_s, v));
        while self.min.back().is_some_and(|b| b.1 >= v) {
            self.min.pop_back();
        }
        self.min.push_back((t_s, v));
        let from = t_s - self.len_s - TIME_TOL_S;
        for q in [&mut self.max, &mut self.min] {
            while q.len() > 1 && q.front().is_some_and(|f| f.0 < from) {
                q.pop_front();
            }
        }
        (self.min[0].1, self.max[0].1)
    }
}

/// The vehicle acceleration through a first-order low-pass of [`JERK_FILTER_HZ`] (exact
/// discretisation), differentiated between samples: the jerk a lock-up step gives is then
/// finite.
#[derive(Debug, Clone, Copy)]
pub struct JerkFilter {
    accel_f: f64,
}

impl JerkFilter {
    /// Starts at the acceleration `a0` \[m/s²\].
    pub fn new(a0: f64) -> Self {
        Self { accel_f: a0 }
    }

    /// Takes the acceleration `a` \[m/s²\] a time `dt` \[s\] after the last one; returns the
    /// filtered jerk's magnitude \[m/s³\].
    pub fn step(&mut self, dt: f64, a: f64) -> f64 {
        let tau = 1.0 / (std::f64::consts::TAU * JERK_FILTER_HZ);
        let a_prev = self.accel_f;
        self.accel_f += (1.0 - (-dt / tau).exp()) * (a - self.accel_f);
        ((self.accel_f - a_prev) / dt).abs()
    }
}

/// The drive torque above the demand ([module docs](self)).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Surge {
    /// Surges longer than [`SURGE_MIN_S`], their longest (counted or not) and when it began.
    #[serde(flatten)]
    pub episodes: Episodes,
    /// The largest `T_d / T_d*` in a counted surge, over its samples with a demand of at least
    /// [`REVERSAL_DEMAND_MIN_NM`].
    pub worst_ratio: Option<f64>,
    /// The largest excess over the demand it is measured against in a counted surge \[N·m\].
    pub worst_excess_nm: Option<f64>,
}

/// The drive checks of a run ([module docs](self)).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DriveChecks {
    /// The drive torque above the demand.
    pub surge: Surge,
    /// The largest |vehicle acceleration| \[m/s²\].
    pub peak_accel_m_s2: f64,
    /// The largest filtered |jerk| \[m/s³\].
    pub peak_jerk_m_s3: f64,
    /// Losses of tracking longer than [`TRACKING_LOSS_MIN_S`] that no reason explains.
    pub unexplained_tracking_loss: Episodes,
}

/// Counts the [`DriveChecks`] sample by sample.
#[derive(Debug, Clone)]
pub struct DriveTracker {
    window: Window,
    surge: Stretches,
    /// The worst ratio and excess of the surge under way.
    open_ratio: Option<f64>,
    open_excess_nm: f64,
    worst_ratio: Option<f64>,
    worst_excess_nm: Option<f64>,
    loss: Stretches,
    peak_accel_m_s2: f64,
    jerk: Option<(f64, JerkFilter)>,
    peak_jerk_m_s3: f64,
    torque_max_nm: f64,
    power_max_w: f64,
    /// The last sample at which the wheels left standstill or changed direction (the run's
    /// start counts) \[s\].
    last_turn_t_s: f64,
    last_speed_m_s: f64,
    response_s: f64,
}

impl DriveTracker {
    /// Starts counting for `plant`.
    pub fn new(plant: &Plant) -> Self {
        let p = plant.params();
        Self {
            window: Window::new(response_time_s(p.theta_m_s)),
            surge: Stretches::new(SURGE_MIN_S),
            open_ratio: None,
            open_excess_nm: f64::NEG_INFINITY,
            worst_ratio: None,
            worst_excess_nm: None,
            loss: Stretches::new(TRACKING_LOSS_MIN_S),
            peak_accel_m_s2: 0.0,
            jerk: None,
            peak_jerk_m_s3: 0.0,
            torque_max_nm: p.motor_torque_max_nm,
            power_max_w: p.motor_power_max_w,
            last_turn_t_s: 0.0,
            last_speed_m_s: 0.0,
            response_s: response_time_s(p.theta_m_s),
        }
    }

    /// Takes one sample.
    pub fn observe(&mut self, row: &TraceRow) {
        let t = row.t_s;
        let d = row.drive_torque_demand_nm;
        let td = row.drive_torque_nm;
        let (lo, hi) = self.window.push(t, d);
        let v = row.vehicle_speed_m_s;
        if v * self.last_speed_m_s <= 0.0 && v != self.last_speed_m_s {
            self.last_turn_t_s = t;
        }
        self.last_speed_m_s = v;
        // Surge: above the largest forward demand of the window.
        let reference = hi.max(0.0);
        let excess = td - reference;
        let surging = excess > (SURGE_FRACTION * reference).max(SURGE_FLOOR_NM)
            && v >= 0.0
            && t - self.last_turn_t_s > self.response_s + TIME_TOL_S;
        if surging {
            self.open_excess_nm = self.open_excess_nm.max(excess);
            if d >= REVERSAL_DEMAND_MIN_NM {
                let ratio = td / d;
                self.open_ratio = Some(self.open_ratio.map_or(ratio, |r| r.max(ratio)));
            }
        }
        if let Some((_, dur)) = self.surge.observe(t, surging) {
            self.close_surge(dur);
        }
        // Tracking: off the band of the window's demands.
        let off = if td > hi {
            td - hi
        } else if td < lo {
            lo - td
        } else {
            0.0
        };
        let short = (d > 0.0 && td < lo) || (d < 0.0 && td > hi);
        let w = row.omega_m_rad_s.abs();
        let limit = if w > 0.0 {
            self.torque_max_nm.min(self.power_max_w / w)
        } else {
            self.torque_max_nm
        };
        let at_limit = row.motor_torque_nm * d.signum() >= MOTOR_AT_LIMIT * limit;
        let lost = d.abs() >= REVERSAL_DEMAND_MIN_NM
            && off > TRACKING_LOSS_FRACTION * d.abs()
            && row.reason == Reason::None
            && !interrupts_traction(row.phase)
            && !(short && at_limit);
        self.loss.observe(t, lost);
        // Motion.
        let a = row.vehicle_accel_m_s2;
        self.peak_accel_m_s2 = self.peak_accel_m_s2.max(a.abs());
        match &mut self.jerk {
            None => self.jerk = Some((t, JerkFilter::new(a))),
            Some((last, f)) => {
                let j = f.step(t - *last, a);
                *last = t;
                self.peak_jerk_m_s3 = self.peak_jerk_m_s3.max(j);
            }
        }
    }

    /// A surge of `duration_s` has ended: its worst values count if it does.
    fn close_surge(&mut self, duration_s: f64) {
        if self.surge.counts(duration_s) {
            if let Some(r) = self.open_ratio {
                self.worst_ratio = Some(self.worst_ratio.map_or(r, |w| w.max(r)));
            }
            let e = self.open_excess_nm;
            self.worst_excess_nm = Some(self.worst_excess_nm.map_or(e, |w| w.max(e)));
        }
        self.open_ratio = None;
        self.open_excess_nm = f64::NEG_INFINITY;
    }

    /// The figures so far (a stretch under way closed at the end of the last sample's period).
    pub fn checks(&self) -> DriveChecks {
        let mut s = self.clone();
        if let Some((_, d)) = self.surge.open() {
            s.close_surge(d);
        }
        DriveChecks {
            surge: Surge {
                episodes: self.surge.episodes(),
                worst_ratio: s.worst_ratio,
                worst_excess_nm: s.worst_excess_nm,
            },
            peak_accel_m_s2: self.peak_accel_m_s2,
            peak_jerk_m_s3: self.peak_jerk_m_s3,
            unexplained_tracking_loss: self.loss.episodes(),
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use powershift_control::{Decision, KindReason, ShiftKind};
    use powershift_plant::{MachineParams, Road};

    /// The paper's 10 t machine on the flat.
    pub(crate) fn plant() -> Plant {
        Plant::new(MachineParams::wheel_loader_10t(), &Road::default()).unwrap()
    }

    /// Sample `k` (1 ms period) driving with `drive_nm` against `demand_nm`, nothing else
    /// going on: the motor at half its torque limit and speed.
    pub(crate) fn row(k: usize, demand_nm: f64, drive_nm: f64) -> TraceRow {
        let p = MachineParams::wheel_loader_10t();
        TraceRow {
            t_s: k as f64 * 1e-3,
            gear: 1,
            phase: Phase::Drive,
            reason: Reason::None,
            omega_m_rad_s: 0.5 * p.motor_speed_max_rad_s,
            omega_v_rad_s: 0.0,
            slip_rad_s: [0.0; 2],
            slip_rate_rad_s2: [0.0; 2],
            motor_torque_cmd_nm: 0.0,
            motor_torque_nm: 0.5 * p.motor_torque_max_nm,
            capacity_cmd_nm: [0.0; 2],
            capacity_nm: [0.0; 2],
            clutch_torque_nm: [0.0; 2],
            locked: [true, false],
            drive_torque_nm: drive_nm,
            drive_torque_demand_nm: demand_nm,
            resistance_torque_nm: 0.0,
            vehicle_speed_m_s: 1.0,
            vehicle_accel_m_s2: 0.0,
            friction_energy_j: 0.0,
            demand_tracked_nm: demand_nm,
            shift_kind: ShiftKind::None,
            decision: Decision::None,
            kind_reason: KindReason::None,
            resistance_grade_est_percent: 0.0,
            grade_percent: 0.0,
            distance_m: 0.0,
            target_speed_m_s: None,
            fault_injected: None,
            brake_cmd_nm: 0.0,
            brake_torque_nm: 0.0,
            shaft: None,
            measured_rad_s: [0.5 * p.motor_speed_max_rad_s, 0.0],
            measured_slip_rad_s: [0.0; 2],
            estimate: None,
        }
    }

    fn checks(rows: impl IntoIterator<Item = TraceRow>) -> DriveChecks {
        let mut t = DriveTracker::new(&plant());
        for r in rows {
            t.observe(&r);
        }
        t.checks()
    }

    #[test]
    fn stretches_last_as_many_periods_as_they_have_samples() {
        let mut s = Stretches::new(0.02);
        // 20 samples on (20 ms: not longer than 20 ms), off, 21 on (counted), off, then 3 on
        // at the end of the run.
        let on = |k: usize| (10..30).contains(&k) || (40..61).contains(&k) || k >= 97;
        let mut closed = Vec::new();
        for k in 0..100 {
            if let Some(c) = s.observe(k as f64 * 1e-3, on(k)) {
                closed.push(c);
            }
        }
        assert_eq!(closed.len(), 2);
        assert!((closed[0].1 - 0.020).abs() < 1e-12 && (closed[1].1 - 0.021).abs() < 1e-12);
        let open = s.open().unwrap();
        assert!((open.0 - 0.097).abs() < 1e-12 && (open.1 - 0.003).abs() < 1e-12);
        let e = s.episodes();
        assert_eq!(e.count, 1);
        assert!((e.longest_s - 0.021).abs() < 1e-12);
        assert!((e.longest_from_s.unwrap() - 0.040).abs() < 1e-12);
    }

    #[test]
    fn surges_are_counted_beyond_ten_percent_for_longer_than_twenty_ms() {
        // 10 kN m asked: the margin is 1 kN m. 9 % above for 0.1 s is no surge; 12 % above for
        // 21 ms is one (worst ratio 1.12); 15 % above for 20 ms is none (not longer than
        // 20 ms); 2.5 times for 50 ms is one (ratio 2.5, 15 kN m over).
        let drive = |k: usize| match k {
            100..200 => 10_900.0,
            300..321 => 11_200.0,
            400..420 => 11_500.0,
            500..550 => 25_000.0,
            _ => 10_000.0,
        };
        let c = checks((0..1000).map(|k| row(k, 10_000.0, drive(k))));
        assert_eq!(c.surge.episodes.count, 2);
        assert!((c.surge.episodes.longest_s - 0.050).abs() < 1e-12);
        assert!((c.surge.episodes.longest_from_s.unwrap() - 0.5).abs() < 1e-12);
        assert_eq!(c.surge.worst_ratio, Some(2.5));
        assert_eq!(c.surge.worst_excess_nm, Some(15_000.0));
        assert_eq!(c.unexplained_tracking_loss.count, 0);
    }

    #[test]
    fn a_falling_demand_is_followed_within_the_response_time() {
        // The demand falls from 10 to 2 kN m at 0.5 s. The 10 kN m are in the window until
        // 0.5 s + response time (0.16 s motor lag + 0.06 s estimate = 0.22 s for the 10 t
        // machine's 0.08 s motor): a drive torque still at 10 kN m until then is no surge;
        // one that stays at 10 kN m until 0.8 s surges from 0.72 s, for 80 ms, at 5 times the
        // demand and 8 kN m over it.
        let r = response_time_s(0.08);
        assert!((r - 0.22).abs() < 1e-12);
        let demand = |k: usize| if k < 500 { 10_000.0 } else { 2_000.0 };
        let late = |end: usize| {
            checks((0..1000).map(|k| row(k, demand(k), if k < end { 10_000.0 } else { 2_000.0 })))
        };
        assert_eq!(late(720).surge.episodes.count, 0);
        assert_eq!(late(720).surge.episodes.longest_s, 0.0);
        let c = late(800);
        assert_eq!(c.surge.episodes.count, 1);
        assert!((c.surge.episodes.longest_from_s.unwrap() - 0.720).abs() < 1e-12);
        assert!((c.surge.episodes.longest_s - 0.080).abs() < 1e-12);
        assert_eq!(c.surge.worst_ratio, Some(5.0));
        assert_eq!(c.surge.worst_excess_nm, Some(8_000.0));
    }

    #[test]
    fn only_a_forward_push_surges_against_a_braking_demand() {
        // -5 kN m asked: coasting (0) is less braking, not a surge; +150 N m (beyond the
        // 100 N m floor) for 30 ms is one, with no ratio (the demand is not forward).
        let drive = |k: usize| match k {
            100..400 => 0.0,
            500..530 => 150.0,
            600..700 => 90.0,
            _ => -5_000.0,
        };
        let c = checks((0..1000).map(|k| row(k, -5_000.0, drive(k))));
        assert_eq!(c.surge.episodes.count, 1);
        assert!((c.surge.episodes.longest_s - 0.030).abs() < 1e-12);
        assert_eq!(c.surge.worst_ratio, None);
        assert_eq!(c.surge.worst_excess_nm, Some(150.0));
    }

    #[test]
    fn a_forward_drive_torque_braking_a_roll_back_is_no_surge() {
        // Nothing asked, 5 kN m forward for 0.1 s: while rolling back, none; at standstill or
        // rolling forward, one.
        for (v, count) in [(-0.2, 0), (0.0, 1), (0.2, 1)] {
            let c = checks((0..1000).map(|k| {
                let mut r = row(
                    k,
                    0.0,
                    if (500..600).contains(&k) {
                        5_000.0
                    } else {
                        0.0
                    },
                );
                r.vehicle_speed_m_s = v;
                r
            }));
            assert_eq!(c.surge.episodes.count, count, "{v} m/s");
        }
    }

    #[test]
    fn the_runs_start_and_leaving_standstill_are_left_to_the_response_time() {
        // 10 kN m asked; 12 kN m for the first 0.2 s: within the 0.22 s after the start, none.
        let c =
            checks((0..1000).map(|k| row(k, 10_000.0, if k < 200 { 12_000.0 } else { 10_000.0 })));
        assert_eq!(c.surge.episodes.count, 0);
        // At standstill until 0.5 s, then moving, with 12 kN m from 0.5 to 0.6 s: none; to
        // 0.8 s: one, from 0.721 s (the first sample more than 0.22 s after 0.5 s).
        let moving = |end: usize| {
            checks((0..1000).map(|k| {
                let mut r = row(
                    k,
                    10_000.0,
                    if (500..end).contains(&k) {
                        12_000.0
                    } else {
                        10_000.0
                    },
                );
                r.vehicle_speed_m_s = if k < 500 { 0.0 } else { 0.1 };
                r
            }))
        };
        assert_eq!(moving(600).surge.episodes.count, 0);
        let c = moving(800);
        assert_eq!(c.surge.episodes.count, 1);
        assert!((c.surge.episodes.longest_from_s.unwrap() - 0.721).abs() < 1e-12);
        assert!((c.surge.episodes.longest_s - 0.079).abs() < 1e-12);
    }

    #[test]
    fn a_surge_still_under_way_at_the_end_counts() {
        let c =
            checks((0..1000).map(|k| row(k, 10_000.0, if k >= 970 { 12_000.0 } else { 10_000.0 })));
        assert_eq!(c.surge.episodes.count, 1);
        assert!((c.surge.episodes.longest_s - 0.030).abs() < 1e-12);
        assert_eq!(c.surge.worst_ratio, Some(1.2));
    }

    #[test]
    fn unexplained_losses_of_tracking_are_counted_beyond_twenty_percent_for_half_a_second() {
        // 15 kN m asked. 11 kN m (26.7 % short) for 0.6 s with no reason: one loss. 12.5 kN m
        // (16.7 %) for 1 s: none. 11 kN m for exactly 0.5 s: none; for 0.501 s: one.
        let drive = |k: usize| match k {
            1000..1600 => 11_000.0,
            2000..3000 => 12_500.0,
            3500..4000 => 11_000.0,
            4500..5001 => 11_000.0,
            _ => 15_000.0,
        };
        let c = checks((0..6000).map(|k| row(k, 15_000.0, drive(k))));
        assert_eq!(c.unexplained_tracking_loss.count, 2);
        assert!((c.unexplained_tracking_loss.longest_s - 0.6).abs() < 1e-12);
        assert!((c.unexplained_tracking_loss.longest_from_s.unwrap() - 1.0).abs() < 1e-12);
        assert_eq!(c.surge.episodes.count, 0);
        // Too much is off too: 19 kN m against 15 for 0.6 s (and a surge as well).
        let c = checks((0..2000).map(|k| {
            row(
                k,
                15_000.0,
                if (1000..1600).contains(&k) {
                    19_000.0
                } else {
                    15_000.0
                },
            )
        }));
        assert_eq!(c.unexplained_tracking_loss.count, 1);
        assert_eq!(c.surge.episodes.count, 1);
    }

    #[test]
    fn a_loss_of_tracking_a_reason_or_the_motor_limit_explains_is_not_counted() {
        let lost = |k: usize| (1000..2000).contains(&k);
        let base = |k: usize| row(k, 15_000.0, if lost(k) { 10_000.0 } else { 15_000.0 });
        // Reported: the demand bounded by the motor, a fault.
        for reason in [Reason::DemandBoundedByMotor, Reason::FaultClutchHolds] {
            let c = checks((0..3000).map(|k| {
                let mut r = base(k);
                if lost(k) {
                    r.reason = reason;
                }
                r
            }));
            assert_eq!(c.unexplained_tracking_loss.count, 0, "{reason:?}");
        }
        // An interrupted shift's synchronisation.
        let c = checks((0..3000).map(|k| {
            let mut r = base(k);
            if lost(k) {
                r.phase = Phase::InterruptSync;
            }
            r
        }));
        assert_eq!(c.unexplained_tracking_loss.count, 0);
        // The motor at its power limit (99.5 % of it at its speed), then at 98 %: counted.
        let p = MachineParams::wheel_loader_10t();
        for (fraction, count) in [(0.995, 0), (0.98, 1)] {
            let c = checks((0..3000).map(|k| {
                let mut r = base(k);
                r.omega_m_rad_s = 0.9 * p.motor_speed_max_rad_s;
                r.motor_torque_nm = fraction * p.motor_power_max_w / r.omega_m_rad_s;
                r
            }));
            assert_eq!(c.unexplained_tracking_loss.count, count, "{fraction}");
        }
        // A demand below 1 kN m is not watched: 900 N m asked, nothing delivered, for 1 s.
        let c = checks((0..3000).map(|k| row(k, 900.0, if lost(k) { 0.0 } else { 900.0 })));
        assert_eq!(c.unexplained_tracking_loss.count, 0);
    }

    #[test]
    fn peak_acceleration_and_filtered_jerk() {
        // A step of the acceleration from 0 to 1 m/s² at sample 10, to -3 m/s² at sample 20:
        // the first filtered step is (1 - exp(-dt/tau)) a / dt, tau = 1/(2 pi 10 Hz); the
        // largest is the second, from the filter's value after ten samples toward -3.
        let a = |k: usize| match k {
            0..10 => 0.0,
            10..20 => 1.0,
            _ => -3.0,
        };
        let c = checks((0..40).map(|k| {
            let mut r = row(k, 10_000.0, 10_000.0);
            r.vehicle_accel_m_s2 = a(k);
            r
        }));
        assert_eq!(c.peak_accel_m_s2, 3.0);
        let g = 1.0 - (-1e-3 * std::f64::consts::TAU * 10.0).exp();
        let after_ten = 1.0 - (1.0 - g).powi(10);
        let expected = g * (3.0 + after_ten) / 1e-3;
        assert!(
            (c.peak_jerk_m_s3 - expected).abs() < 1e-9 * expected,
            "{} against {expected}",
            c.peak_jerk_m_s3
        );
    }
}
