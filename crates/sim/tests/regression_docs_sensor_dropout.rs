//! Regression (issue 16): the docs' own sensor-dropout example (docs/faults.md, "Injecting
//! faults": the output speed reading NaN from 0.6 s to 2.0 s) in the paper's upshift.
//!
//! Physical failure: a new user's trial of that example found the drive torque 65 % above the
//! 10 kN·m asked just after the fault, in the upshift's torque phase, as the limp in gear 1
//! takes over (for a few milliseconds: not a surge by the drive checks' 20 ms; the limp's
//! engagement still accelerates the machine harder than the shift does). A reaction must give the wheels no more than the demand: no drive torque more
//! than 10 % above it for more than 20 ms, no acceleration beyond the nominal shift's plus
//! 1 m/s²; and the lost sensor is named within 0.3 s.

mod common;

use common::fault_classes::FaultRun;

fn case() -> FaultRun {
    FaultRun::new(
        "upshift.toml",
        &[(
            r#"kind = "sensor-dropout", sensor = "output", reading = "nan", end_s = 2.0"#,
            0.6,
        )],
    )
}

#[test]
fn the_lost_output_speed_is_named_at_once_and_the_strict_invariants_hold() {
    let r = case();
    r.assert_strict();
    r.assert_named_within(0.3);
    assert_eq!(r.fault().detected_as, Some("fault-output-speed-sensor"));
}

#[test]
fn the_limp_gives_the_wheels_no_more_than_the_demand() {
    case().assert_no_surge();
}

#[test]
fn the_limp_does_not_jolt_the_machine() {
    case().assert_accel_bounded();
}
