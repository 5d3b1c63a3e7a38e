//! Regression: an output reading stuck through a downshift was taken for a clutch breaking
//! away in drive.
//!
//! Physical failure: the output speed sensor stuck at 1.167 s in the paper's downshift (its
//! first smooth phase). The shift completed on the motor's reading; in drive in gear 1 the
//! machine kept accelerating, and the measured slip of the clamped clutch 1, `w_m - R_1 w_v`
//! with `w_v` frozen, grew until the estimator's break-away test took it for a slip at
//! 2.78 s. The model then slipped on the frozen reading: its road load jumped by 2 kN·m, the
//! drive law's motor torque went from 290 to 845 N·m, and the drive torque reached 1.37 times
//! the 15 kN·m demand for 77 ms, until the monitor's frozen-reading check found the sensor.
//! A reading unchanged to the bit is now no evidence of a break-away
//! (`estimator::FROZEN_READING_S`).

mod common;

use common::run;
use powershift_sim::Scenario;

#[test]
fn a_stuck_output_reading_in_drive_leaves_the_drive_torque_at_the_demand() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let text = std::fs::read_to_string(dir.join("downshift.toml")).unwrap();
    let text = format!(
        "{text}\n[[faults]]\nkind = \"sensor-stuck\"\nsensor = \"output\"\nstart_s = 1.167\n"
    );
    let sc =
        Scenario::from_toml_str(&text, "downshift", &["sim.duration_s=6".to_string()]).unwrap();
    let (r, rows) = run(&sc);
    assert!(r.invariants.strict_hold(), "{:?}", r.invariants);
    // The shift completes on the motor's reading, at eq. TorqueDrop's step.
    let shift = r.shift.as_ref().expect("a shift");
    assert!(shift.completed, "{shift:?}");
    // No surge: the drive torque stays within 10 % of the 15 kN·m demand whenever the clutch is
    // clamped in drive.
    let s = r.drive_checks.surge;
    assert_eq!(s.episodes.count, 0, "{s:?}");
    let worst = rows
        .iter()
        .filter(|x| x.phase.name() == "drive" && x.t_s > 2.0)
        .map(|x| x.drive_torque_nm / 15_000.0)
        .fold(0.0, f64::max);
    assert!(
        worst < 1.1,
        "drive torque {worst} times the demand in drive"
    );
}

/// The other side of the rule: a clutch released in a shift breaks away whatever the readings.
/// With the output reading stuck from the paper's upshift's request (0.5 s), a rule that took
/// no break-away on a frozen reading kept the model's clutch 1 stuck through the torque phase:
/// the motor, let go, ran up to its speed limit (406 of 419 rad/s) while the controller waited
/// for a slip it could not see, the watchdog clamped clutch 1 on 400 rad/s of slip at 3.5 s
/// (7.8 times the demand, 12 m/s²), and the sensor was named only at 3.78 s.
#[test]
fn a_stuck_output_reading_does_not_hide_a_released_clutch_in_a_shift() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let text = std::fs::read_to_string(dir.join("upshift.toml")).unwrap();
    let text = format!(
        "{text}\n[[faults]]\nkind = \"sensor-stuck\"\nsensor = \"output\"\nstart_s = 0.5\n"
    );
    let sc = Scenario::from_toml_str(&text, "upshift", &["sim.duration_s=6".to_string()]).unwrap();
    let (r, _) = run(&sc);
    assert!(r.invariants.strict_hold(), "{:?}", r.invariants);
    let f = r.fault_response.expect("a fault response");
    assert!(
        f.detected_s.is_some_and(|t| t < 1.5),
        "named {:?} at {:?} s",
        f.detected_as,
        f.detected_s
    );
    assert!(
        r.max_motor_speed_rad_s < 0.9 * sc.machine.motor_speed_max_rad_s,
        "the motor ran up to {} rad/s",
        r.max_motor_speed_rad_s
    );
}
