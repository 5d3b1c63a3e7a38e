//! Regression (issue 16): the motor speed sensor wrong in the middle of the upshift's torque
//! handover.
//!
//! Physical failure: in the paper's upshift (`upshift.toml`, 10 kN·m up 10 %), the motor speed
//! sensor stuck at its reading, reading 0, or scaled by 0.92 (a wrong pulse count) from 0.85 s,
//! in the handover. Each is found (as the motor sensor) and the reaction is the limp in gear 1,
//! which clamps clutch 1 while it slips: the drive torque reached 4.5 times the 10 kN·m asked.
//! A reaction must engage at a controlled slip rate, as a shift does: no drive torque more than
//! 10 % above the demand for more than 20 ms, no acceleration beyond the nominal shift's plus
//! 1 m/s².

mod common;

use common::fault_classes::FaultRun;

const FAULTS: [&str; 3] = [
    r#"kind = "sensor-stuck", sensor = "motor""#,
    r#"kind = "sensor-dropout", sensor = "motor""#,
    r#"kind = "sensor-scale", sensor = "motor", factor = 0.92"#,
];

fn case(fault: &str) -> FaultRun {
    FaultRun::new("upshift.toml", &[(fault, 0.85)])
}

#[test]
fn the_wrong_motor_speed_is_found_and_the_strict_invariants_hold() {
    for f in FAULTS {
        let r = case(f);
        r.assert_strict();
        r.assert_named_within(0.3);
        assert_eq!(
            r.fault().detected_as,
            Some("fault-motor-speed-sensor"),
            "{f}"
        );
    }
}

#[test]
fn the_limp_gives_the_wheels_no_more_than_the_demand() {
    for f in FAULTS {
        case(f).assert_no_surge();
    }
}

#[test]
fn the_limp_does_not_jolt_the_machine() {
    for f in FAULTS {
        case(f).assert_accel_bounded();
    }
}
