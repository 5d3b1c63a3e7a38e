//! Regression: a machine cruising exactly against its road's resistance, read by ideal
//! sensors, was taken for one whose two speed sensors are stuck.
//!
//! The upshift at 5 % grade and 0.8 m/s with the demand equal to the road's resistance
//! (3986 N·m) does not accelerate: its exact readings are the same, to the bit, from the first
//! sample on. The both-frozen check compared them with the motion the model predicts against
//! the road load estimated when the readings last changed, which was the estimator's power-up
//! guess (the road unknown to 20 kN·m): it latched `fault-motor-speed-sensor` at 0 s, and the
//! shift never happened. The check now counts only the net torque beyond three standard
//! deviations of that load.

mod common;

use std::path::Path;

#[test]
fn a_steady_cruise_read_exactly_is_no_sensor_fault() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/upshift.toml");
    let sets: Vec<String> = [
        "road.grade_percent=5.0",
        "demand.drive_torque_nm=3986.112254324525",
        "start.speed_m_s=0.8",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let sc = powershift_sim::Scenario::load(&path, &sets).unwrap();
    let (r, rows) = common::run(&sc);
    // The premise: the machine does not accelerate before the shift, so exact readings stand.
    let first = rows.iter().position(|r| r.phase.name() != "drive").unwrap();
    let dv = (rows[first].vehicle_speed_m_s - rows[0].vehicle_speed_m_s).abs();
    assert!(dv < 1e-3, "the machine accelerated by {dv} m/s");
    assert!(
        r.reasons.iter().all(|e| !e.reason.starts_with("fault")),
        "{:?}",
        r.reasons
    );
    let shift = r.shift.unwrap();
    assert!(shift.completed, "{:?}", shift.incomplete_reason);
}
