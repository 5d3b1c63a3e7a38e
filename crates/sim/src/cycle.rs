//! The figures of a whole work cycle (`summary.json`, `"cycle"`): every shift with its
//! traction interruption, lost impulse and heat, and the run's totals.
//!
//! A shift is the span of samples whose telemetry names a shift kind. For each:
//!
//! * `traction_interruption_s`: the time within it during which the delivered drive torque is
//!   below half the reference `T_ref` (`T_d < T_ref/2` for `T_ref > 0`; `T_d > T_ref/2` for
//!   `T_ref < 0`), with `T_ref` the demand bounded in magnitude by the drive torque delivered
//!   when the shift began: a demand the motor could not meet before the shift is no loss of
//!   the shift's;
//! * `lost_impulse_nms`: `∫ (T_d* - T_d) dt` over it (trapezoidal), the definition;
//! * `friction_energy_j`: the clutch heat over it; `min_speed_m_s`: the lowest speed in it,
//!   negative if the machine rolled back; `max_speed_m_s`: the highest.
//!
//! Over the run: shifts counted by kind and direction, friction per clutch, motor work
//! (`∫ T_m w_m dt`), `tracking_rms_rel` (RMS of `T_d - T_d*` over the mean `|T_d*|`, every
//! sample) and `tracking_rms_tracked_rel` (the same against the torque the controller tracked,
//! which leaves out what the motor cannot deliver and the interrupted shift's ramps), the refusals with their reasons, and `tie_up_moving_samples`: samples with both
//! clutches stuck while the machine moves faster than [`TIE_UP_SPEED_M_S`].

pub use crate::invariants::TIE_UP_SPEED_M_S;

use crate::energy::EnergyBooks;
use crate::recorder::TraceRow;
use crate::shift::ShiftDirection;
use powershift_control::{Decision, ShiftKind};
use serde::Serialize;

/// Shifts counted by kind and direction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct ShiftCounts {
    /// All shifts that changed gear.
    pub total: u32,
    /// Power upshifts.
    pub power_upshifts: u32,
    /// Power downshifts.
    pub power_downshifts: u32,
    /// Interrupted upshifts.
    pub interrupted_upshifts: u32,
    /// Interrupted downshifts.
    pub interrupted_downshifts: u32,
    /// Shifts that ended in the gear they started in (aborted).
    pub aborted: u32,
    /// Shifts still under way when the run ended.
    pub unfinished: u32,
}

/// One shift of a cycle.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ShiftRecord {
    /// First sample of the shift \[s\].
    pub start_s: f64,
    /// First sample back in drive \[s\].
    pub end_s: f64,
    /// `end_s - start_s` \[s\].
    pub duration_s: f64,
    /// Gear before.
    pub from_gear: u8,
    /// Gear after.
    pub to_gear: u8,
    /// Upshift, downshift, aborted, or unfinished (still under way at the end).
    pub direction: ShiftDirection,
    /// `power` or `interrupted`.
    pub kind: &'static str,
    /// Why the manager shifted.
    pub decision: &'static str,
    /// Why this kind.
    pub kind_reason: &'static str,
    /// Speed at the start \[m/s\].
    pub speed_m_s: f64,
    /// Distance driven at the start \[m\].
    pub distance_m: f64,
    /// Road grade at the start \[%\].
    pub grade_percent: f64,
    /// The controller's resistance estimate at the start \[%\].
    pub resistance_grade_est_percent: f64,
    /// Demand at the start \[N·m\].
    pub demand_nm: f64,
    /// Clutch heat over the shift \[J\].
    pub friction_energy_j: f64,
    /// Time with less than half the reference drive torque \[s\] (see the module docs).
    pub traction_interruption_s: f64,
    /// Highest speed during the shift \[m/s\].
    pub max_speed_m_s: f64,
    /// `∫ (T_d* - T_d) dt` \[N·m·s\].
    pub lost_impulse_nms: f64,
    /// Lowest speed during the shift \[m/s\].
    pub min_speed_m_s: f64,
}

/// One refusal reason and how often the manager met it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Refusal {
    /// The controller's reason.
    pub reason: &'static str,
    /// Refusals.
    pub count: u32,
    /// First one \[s\].
    pub first_t_s: f64,
}

/// Figures of a whole cycle.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CycleMetrics {
    /// Shift counts.
    pub shifts: ShiftCounts,
    /// Every shift, in order.
    pub shift_log: Vec<ShiftRecord>,
    /// Clutch 1 heat \[J\].
    pub clutch1_friction_j: f64,
    /// Clutch 2 heat \[J\].
    pub clutch2_friction_j: f64,
    /// Motor work `∫ T_m w_m dt` \[J\].
    pub motor_energy_j: f64,
    /// Traction interruption over all shifts \[s\].
    pub traction_interruption_s: f64,
    /// Lost impulse over all shifts \[N·m·s\].
    pub lost_impulse_nms: f64,
    /// RMS of `T_d - T_d*` over the run \[N·m\].
    pub tracking_rms_nm: f64,
    /// `tracking_rms_nm` over the mean `|T_d*|` \[-\].
    pub tracking_rms_rel: f64,
    /// RMS of `T_d` against the torque the controller tracked after the motor's limits and
    /// the shift ramps, over the mean `|T_d*|` \[-\]: the transmission's own error, without
    /// what the machine cannot deliver.
    pub tracking_rms_tracked_rel: f64,
    /// Refused shift requests by reason.
    pub refusals: Vec<Refusal>,
    /// Samples with both clutches stuck while moving.
    pub tie_up_moving_samples: u32,
    /// Distance driven \[m\].
    pub distance_m: f64,
    /// Lowest and highest speed \[m/s\].
    pub speed_range_m_s: [f64; 2],
}

/// Gathers [`CycleMetrics`] sample by sample.
#[derive(Debug, Clone)]
pub struct CycleTracker {
    open: Option<ShiftRecord>,
    /// The kind of the open shift.
    open_kind: ShiftKind,
    friction_at_start_j: f64,
    drive_at_start_nm: f64,
    last: Option<TraceRow>,
    gear: u8,
    m: CycleMetrics,
    sum_sq: f64,
    sum_sq_tracked: f64,
    sum_abs: f64,
    samples: u64,
}

impl CycleTracker {
    /// A tracker for a run starting in `gear`.
    pub fn new(gear: u8) -> Self {
        Self {
            open: None,
            open_kind: ShiftKind::None,
            friction_at_start_j: 0.0,
            drive_at_start_nm: 0.0,
            last: None,
            gear,
            m: CycleMetrics {
                shifts: ShiftCounts::default(),
                shift_log: Vec::new(),
                clutch1_friction_j: 0.0,
                clutch2_friction_j: 0.0,
                motor_energy_j: 0.0,
                traction_interruption_s: 0.0,
                lost_impulse_nms: 0.0,
                tracking_rms_nm: 0.0,
                tracking_rms_rel: 0.0,
                tracking_rms_tracked_rel: 0.0,
                refusals: Vec::new(),
                tie_up_moving_samples: 0,
                distance_m: 0.0,
                speed_range_m_s: [f64::INFINITY, f64::NEG_INFINITY],
            },
            sum_sq: 0.0,
            sum_sq_tracked: 0.0,
            sum_abs: 0.0,
            samples: 0,
        }
    }

    /// Takes one sample.
    pub fn observe(&mut self, row: &TraceRow) {
        let e = row.drive_torque_nm - row.drive_torque_demand_nm;
        self.sum_sq += e * e;
        let et = row.drive_torque_nm - row.demand_tracked_nm;
        self.sum_sq_tracked += et * et;
        self.sum_abs += row.drive_torque_demand_nm.abs();
        self.samples += 1;
        let v = row.vehicle_speed_m_s;
        self.m.speed_range_m_s = [
            self.m.speed_range_m_s[0].min(v),
            self.m.speed_range_m_s[1].max(v),
        ];
        if row.locked[0] && row.locked[1] && v.abs() > TIE_UP_SPEED_M_S {
            self.m.tie_up_moving_samples += 1;
        }
        if row.decision == Decision::Refused {
            let reason = row.reason.name();
            match self.m.refusals.iter_mut().find(|r| r.reason == reason) {
                Some(r) => r.count += 1,
                None => self.m.refusals.push(Refusal {
                    reason,
                    count: 1,
                    first_t_s: row.t_s,
                }),
            }
        }
        let in_shift = row.shift_kind != ShiftKind::None;
        match (&mut self.open, in_shift) {
            (None, true) => {
                self.friction_at_start_j = self.last.map_or(0.0, |l| l.friction_energy_j);
                self.open_kind = row.shift_kind;
                self.open = Some(ShiftRecord {
                    start_s: row.t_s,
                    end_s: row.t_s,
                    duration_s: 0.0,
                    from_gear: self.gear,
                    to_gear: self.gear,
                    direction: ShiftDirection::Unfinished,
                    kind: row.shift_kind.name(),
                    decision: row.decision.name(),
                    kind_reason: row.kind_reason.name(),
                    speed_m_s: v,
                    distance_m: row.distance_m,
                    grade_percent: row.grade_percent,
                    resistance_grade_est_percent: row.resistance_grade_est_percent,
                    demand_nm: row.drive_torque_demand_nm,
                    friction_energy_j: 0.0,
                    traction_interruption_s: 0.0,
                    lost_impulse_nms: 0.0,
                    min_speed_m_s: v,
                    max_speed_m_s: v,
                });
                self.drive_at_start_nm =
                    self.last.map_or(row.drive_torque_nm, |l| l.drive_torque_nm);
            }
            (Some(rec), _) => {
                if let Some(last) = &self.last {
                    let dt = row.t_s - last.t_s;
                    let lost = |r: &TraceRow| r.drive_torque_demand_nm - r.drive_torque_nm;
                    rec.lost_impulse_nms += 0.5 * (lost(last) + lost(row)) * dt;
                    // The reference: the demand, but no more than the machine delivered when
                    // the shift began (a demand the motor could not meet is no shift's loss).
                    let d = row.drive_torque_demand_nm;
                    let d = d.signum() * d.abs().min(self.drive_at_start_nm.abs());
                    let t = row.drive_torque_nm;
                    if (d > 0.0 && t < 0.5 * d) || (d < 0.0 && t > 0.5 * d) {
                        rec.traction_interruption_s += dt;
                    }
                }
                rec.min_speed_m_s = rec.min_speed_m_s.min(v);
                rec.max_speed_m_s = rec.max_speed_m_s.max(v);
                if !in_shift {
                    rec.end_s = row.t_s;
                    rec.duration_s = row.t_s - rec.start_s;
                    rec.to_gear = row.gear;
                    rec.friction_energy_j = row.friction_energy_j - self.friction_at_start_j;
                    self.close(true);
                }
            }
            (None, false) => {}
        }
        if self.open.is_none() {
            self.gear = row.gear;
        }
        self.last = Some(*row);
    }

    fn close(&mut self, finished: bool) {
        let Some(mut rec) = self.open.take() else {
            return;
        };
        let c = &mut self.m.shifts;
        let power = self.open_kind == ShiftKind::Power;
        rec.direction = match rec.to_gear.cmp(&rec.from_gear) {
            _ if !finished => ShiftDirection::Unfinished,
            std::cmp::Ordering::Greater => ShiftDirection::Upshift,
            std::cmp::Ordering::Less => ShiftDirection::Downshift,
            std::cmp::Ordering::Equal => ShiftDirection::Aborted,
        };
        match (rec.direction, power) {
            (ShiftDirection::Upshift, true) => c.power_upshifts += 1,
            (ShiftDirection::Upshift, false) => c.interrupted_upshifts += 1,
            (ShiftDirection::Downshift, true) => c.power_downshifts += 1,
            (ShiftDirection::Downshift, false) => c.interrupted_downshifts += 1,
            (ShiftDirection::Unfinished, _) => c.unfinished += 1,
            (ShiftDirection::Aborted, _) => c.aborted += 1,
        }
        if matches!(
            rec.direction,
            ShiftDirection::Upshift | ShiftDirection::Downshift
        ) {
            c.total += 1;
        }
        self.m.traction_interruption_s += rec.traction_interruption_s;
        self.m.lost_impulse_nms += rec.lost_impulse_nms;
        self.m.shift_log.push(rec);
    }

    /// Closes the figures with the run's energy books; a shift still open at the end is
    /// logged as it stands.
    pub fn finish(mut self, books: &EnergyBooks) -> CycleMetrics {
        if let (Some(rec), Some(last)) = (self.open.as_mut(), self.last) {
            rec.end_s = last.t_s;
            rec.duration_s = last.t_s - rec.start_s;
            rec.to_gear = last.gear;
            rec.friction_energy_j = last.friction_energy_j - self.friction_at_start_j;
            self.close(false);
        }
        let n = self.samples.max(1) as f64;
        self.m.tracking_rms_nm = (self.sum_sq / n).sqrt();
        let mean = self.sum_abs / n;
        let rel = |sum_sq: f64| {
            if mean > 0.0 {
                (sum_sq / n).sqrt() / mean
            } else {
                0.0
            }
        };
        self.m.tracking_rms_rel = rel(self.sum_sq);
        self.m.tracking_rms_tracked_rel = rel(self.sum_sq_tracked);
        self.m.clutch1_friction_j = books.clutch1_friction_j;
        self.m.clutch2_friction_j = books.clutch2_friction_j;
        self.m.motor_energy_j = books.motor_work_j;
        self.m.distance_m = self.last.map_or(0.0, |l| l.distance_m);
        if self.samples == 0 {
            self.m.speed_range_m_s = [0.0, 0.0];
        }
        self.m
    }
}
