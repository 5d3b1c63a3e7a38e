//! How a run answers its injected faults (`summary.json`, `"fault_response"`, for a run with
//! `[[faults]]`; [`FaultResponse`]):
//!
//! * the fault that starts first, and when ([`FaultSpec::start_s`]);
//! * the first fault the controller's telemetry names (a `reason` of [`is_fault`]), when, and
//!   the **detection latency** from the fault's start to it (negative if the controller named a
//!   fault before any was injected: a false detection);
//! * the vehicle's peak |acceleration| from the fault's start on, as it is and with the service
//!   brake's share taken out, `a + T_b r / J_v` (`T_b` the brake's torque at the wheels, `J_v`
//!   the vehicle's inertia there): a reaction that brakes says so (`brake_cmd_nm`) and is
//!   bounded by the brake's capacity, apart from what the drive does;
//! * whether the fault **moved the delivered drive torque**: stretches with the drive torque
//!   off the same run's without the fault by more than [`MOVED_FRACTION`] of it (and never less
//!   than that fraction of [`REVERSAL_DEMAND_MIN_NM`]) for longer than [`MOVED_MIN_S`]
//!   ([`FaultFreeComparison`]; `run::simulate` runs the fault-free twin).

use super::REVERSAL_DEMAND_MIN_NM;
use super::drive::{Episodes, Stretches};
use crate::faults::FaultSpec;
use crate::recorder::{Recorder, TraceRow};
use powershift_control::Reason;
use powershift_plant::Plant;
use serde::Serialize;

/// The drive torque is moved when it is off the fault-free run's by more than this fraction of
/// it \[-\].
pub const MOVED_FRACTION: f64 = 0.2;
/// ... for longer than this \[s\].
pub const MOVED_MIN_S: f64 = 0.5;

/// Whether `reason` names a fault the controller found in its inputs or its actuators (the
/// sensor monitor's findings; a sample the input guard holds is not one).
pub fn is_fault(reason: Reason) -> bool {
    match reason {
        Reason::FaultMotorSensor
        | Reason::FaultOutputSensor
        | Reason::FaultSpeedMismatch
        | Reason::FaultMotorResponse
        | Reason::FaultClutchHolds => true,
        Reason::None
        | Reason::ShiftNotSupported
        | Reason::MeasurementNotFinite
        | Reason::MeasurementImplausible
        | Reason::DemandNotFinite
        | Reason::DownshiftWouldOverspeed
        | Reason::ShiftNeedsPositiveDemand
        | Reason::ShiftInProgress
        | Reason::DemandBoundedByMotor
        | Reason::MotorSpeedGoverned
        | Reason::DownshiftAbortedOverspeed
        | Reason::DownshiftNeedsMotorPower
        | Reason::ShiftDemandHeldAtZero
        | Reason::ShiftWatchdog
        | Reason::ShiftRetryWait
        | Reason::ShiftRefusedRollingBack
        | Reason::ShiftRefusedEstimatorSettling
        | Reason::DemandBoundedByMotorPower
        | Reason::DemandReturningAfterBound
        | Reason::ShiftAbortedRollingBack
        | Reason::BrakeSpeedGovernor
        | Reason::BrakeRollBackStop => false,
    }
}

/// How a run answered its injected faults ([module docs](self)).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FaultResponse {
    /// The kind of the fault that starts first.
    pub kind: &'static str,
    /// When it starts \[s\].
    pub start_s: f64,
    /// The first fault the telemetry names.
    pub detected_as: Option<&'static str>,
    /// When \[s\].
    pub detected_s: Option<f64>,
    /// From the fault's start to its detection \[s\].
    pub detection_latency_s: Option<f64>,
    /// The largest |vehicle acceleration| from the fault's start on \[m/s²\].
    pub peak_accel_m_s2: f64,
    /// The same with the service brake's share taken out \[m/s²\].
    pub peak_accel_brake_aside_m_s2: f64,
    /// Stretches of the drive torque moved against the same run without the fault, longer
    /// than [`MOVED_MIN_S`] (`None`: not compared).
    pub drive_torque_moved: Option<Episodes>,
}

impl FaultResponse {
    /// Whether the fault moved the drive torque by more than [`MOVED_FRACTION`] for longer
    /// than [`MOVED_MIN_S`] (`None`: not compared).
    pub fn moved(&self) -> Option<bool> {
        self.drive_torque_moved.map(|e| e.count > 0)
    }
}

/// Gathers the [`FaultResponse`] sample by sample (without the fault-free comparison, which
/// [`FaultFreeComparison`] makes).
#[derive(Debug, Clone)]
pub struct FaultTracker {
    response: FaultResponse,
    /// Brake torque at the wheels to vehicle acceleration, `r / J_v` \[m/s² per N·m\].
    brake_gain: f64,
}

impl FaultTracker {
    /// A tracker for the faults `faults` of a run of `plant`; `None` without faults.
    pub fn new(plant: &Plant, faults: &[FaultSpec]) -> Option<Self> {
        let first = faults
            .iter()
            .min_by(|a, b| a.start_s.total_cmp(&b.start_s))?;
        Some(Self {
            response: FaultResponse {
                kind: first.kind.name(),
                start_s: first.start_s,
                detected_as: None,
                detected_s: None,
                detection_latency_s: None,
                peak_accel_m_s2: 0.0,
                peak_accel_brake_aside_m_s2: 0.0,
                drive_torque_moved: None,
            },
            brake_gain: plant.params().wheel_radius_m / plant.driveline().j_v,
        })
    }

    /// Takes one sample.
    pub fn observe(&mut self, row: &TraceRow) {
        let r = &mut self.response;
        if r.detected_s.is_none() && is_fault(row.reason) {
            r.detected_as = Some(row.reason.name());
            r.detected_s = Some(row.t_s);
            r.detection_latency_s = Some(row.t_s - r.start_s);
        }
        if row.t_s >= r.start_s {
            let a = row.vehicle_accel_m_s2;
            r.peak_accel_m_s2 = r.peak_accel_m_s2.max(a.abs());
            let aside = a + self.brake_gain * row.brake_torque_nm;
            r.peak_accel_brake_aside_m_s2 = r.peak_accel_brake_aside_m_s2.max(aside.abs());
        }
    }

    /// The figures so far.
    pub fn response(&self) -> FaultResponse {
        self.response
    }
}

/// Compares a run's drive torque, sample by sample, with the same run's without its faults:
/// stretches off it by more than [`MOVED_FRACTION`] (never less than that fraction of
/// [`REVERSAL_DEMAND_MIN_NM`]), counted when longer than [`MOVED_MIN_S`].
#[derive(Debug, Clone)]
pub struct MovedTracker {
    fault_free_nm: Vec<f64>,
    k: usize,
    stretches: Stretches,
}

impl MovedTracker {
    /// Against `fault_free_nm`, the fault-free run's drive torque at each sample.
    pub fn new(fault_free_nm: Vec<f64>) -> Self {
        Self {
            fault_free_nm,
            k: 0,
            stretches: Stretches::new(MOVED_MIN_S),
        }
    }

    /// Takes the next sample of the run with the faults.
    pub fn observe(&mut self, row: &TraceRow) {
        // A run longer than its twin (it cannot be: same scenario) compares nothing more.
        let moved = self.fault_free_nm.get(self.k).is_some_and(|free| {
            (row.drive_torque_nm - free).abs()
                > MOVED_FRACTION * free.abs().max(REVERSAL_DEMAND_MIN_NM)
        });
        self.k += 1;
        self.stretches.observe(row.t_s, moved);
    }

    /// The stretches so far.
    pub fn episodes(&self) -> Episodes {
        self.stretches.episodes()
    }
}

/// A recorder that compares each row with the fault-free run ([`MovedTracker`]) and passes it
/// on to `inner`.
pub struct FaultFreeComparison<'a> {
    tracker: MovedTracker,
    inner: &'a mut dyn Recorder,
}

impl<'a> FaultFreeComparison<'a> {
    /// Compares against `fault_free_nm` (the fault-free run's drive torque at each sample) and
    /// records into `inner`.
    pub fn new(fault_free_nm: Vec<f64>, inner: &'a mut dyn Recorder) -> Self {
        Self {
            tracker: MovedTracker::new(fault_free_nm),
            inner,
        }
    }

    /// The stretches of the drive torque moved.
    pub fn episodes(&self) -> Episodes {
        self.tracker.episodes()
    }
}

impl Recorder for FaultFreeComparison<'_> {
    fn record(&mut self, row: &TraceRow) -> std::io::Result<()> {
        self.tracker.observe(row);
        self.inner.record(row)
    }
}

/// Keeps the drive torque of each row (the fault-free twin's, for [`FaultFreeComparison`]).
#[derive(Debug, Default)]
pub struct DriveTorqueRecorder {
    /// The drive torque at each sample so far \[N·m\].
    pub drive_torque_nm: Vec<f64>,
}

impl Recorder for DriveTorqueRecorder {
    fn record(&mut self, row: &TraceRow) -> std::io::Result<()> {
        self.drive_torque_nm.push(row.drive_torque_nm);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::faults::{FaultKind, Sensor};
    use crate::invariants::drive::tests::{plant, row};

    fn spec(kind: FaultKind, start_s: f64) -> FaultSpec {
        FaultSpec {
            kind,
            start_s,
            end_s: None,
        }
    }

    #[test]
    fn no_faults_no_response() {
        assert!(FaultTracker::new(&plant(), &[]).is_none());
    }

    #[test]
    fn the_first_fault_named_after_the_earliest_fault_starts_gives_the_latency() {
        // Two faults; the earlier starts at 0.3 s. The telemetry names a bound at 0.31 s (no
        // fault) and the motor sensor at 0.35 s: 50 ms.
        let faults = [
            spec(FaultKind::SensorDropout(Sensor::Output, true), 0.4),
            spec(FaultKind::SensorStuck(Sensor::Motor, None), 0.3),
        ];
        let mut t = FaultTracker::new(&plant(), &faults).unwrap();
        for k in 0..1000 {
            let mut r = row(k, 10_000.0, 10_000.0);
            r.reason = match k {
                310..350 => Reason::DemandBoundedByMotor,
                350.. => Reason::FaultMotorSensor,
                _ => Reason::None,
            };
            t.observe(&r);
        }
        let f = t.response();
        assert_eq!(f.kind, "sensor-stuck");
        assert_eq!(f.start_s, 0.3);
        assert_eq!(f.detected_as, Some("fault-motor-speed-sensor"));
        assert!((f.detected_s.unwrap() - 0.35).abs() < 1e-12);
        assert!((f.detection_latency_s.unwrap() - 0.05).abs() < 1e-12);
        assert_eq!(f.drive_torque_moved, None);
        assert_eq!(f.moved(), None);
    }

    #[test]
    fn peak_acceleration_from_the_fault_on_with_and_without_the_brake() {
        // -4 m/s² before the fault (not counted); after it -6 m/s² with the brake at 20 kN m,
        // whose share is 20 kN m r / J_v, J_v = m r² (the 10 t machine has no wheel inertia).
        let p = powershift_plant::MachineParams::wheel_loader_10t();
        let share = 20_000.0 * p.wheel_radius_m / (p.mass_kg * p.wheel_radius_m.powi(2));
        let mut t =
            FaultTracker::new(&plant(), &[spec(FaultKind::ClutchCapacity(0, 0.0), 0.5)]).unwrap();
        for k in 0..1000 {
            let mut r = row(k, 10_000.0, 10_000.0);
            if k < 500 {
                r.vehicle_accel_m_s2 = -4.0;
            } else if k < 700 {
                r.vehicle_accel_m_s2 = -1.0;
            } else {
                r.vehicle_accel_m_s2 = -6.0;
                r.brake_torque_nm = 20_000.0;
            }
            t.observe(&r);
        }
        let f = t.response();
        assert_eq!(f.detected_s, None);
        assert_eq!(f.peak_accel_m_s2, 6.0);
        assert!((f.peak_accel_brake_aside_m_s2 - (6.0 - share)).abs() < 1e-12);
        assert!(share > 3.0 && share < 3.6, "half a g of brake, {share}");
    }

    #[test]
    fn the_drive_torque_moved_by_more_than_twenty_percent_for_longer_than_half_a_second() {
        // Fault-free: 10 kN m, then 0 from 3 s. With the fault: 7.9 kN m (21 % off) for
        // 0.501 s: moved; 8.1 kN m (19 %) for 1 s: not; 250 N m against 0 (beyond 20 % of
        // 1 kN m) for 0.6 s: moved; 150 N m for 1 s: not.
        let free: Vec<f64> = (0..6000)
            .map(|k| if k < 3000 { 10_000.0 } else { 0.0 })
            .collect();
        let with = |k: usize| match k {
            500..1001 => 7_900.0,
            1500..2500 => 8_100.0,
            3000..3600 => 250.0,
            4000..5000 => 150.0,
            _ => free[k],
        };
        let mut inner = DriveTorqueRecorder::default();
        let mut c = FaultFreeComparison::new(free.clone(), &mut inner);
        for k in 0..6000 {
            c.record(&row(k, 10_000.0, with(k))).unwrap();
        }
        let e = c.episodes();
        assert_eq!(e.count, 2);
        assert!((e.longest_s - 0.6).abs() < 1e-12);
        assert!((e.longest_from_s.unwrap() - 3.0).abs() < 1e-12);
        // The rows went on to the inner recorder.
        assert_eq!(inner.drive_torque_nm.len(), 6000);
        assert_eq!(inner.drive_torque_nm[500], 7_900.0);
    }
}
