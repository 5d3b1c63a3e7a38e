//! Regression (issue 16): the output speed lost in the middle of the upshift's torque handover.
//!
//! Physical failure: in the paper's upshift (`upshift.toml`, 10 kN·m up 10 %), the output speed
//! sensor reads NaN from 0.85 s, in the handover. The fault is found at once and the reaction
//! is the limp in gear 1, which re-engaged clutch 1 at 27 rad/s of slip: its torque ramped to
//! 1036 N·m, the drive torque reached 53.8 kN·m against the 10 kN·m asked (5.4 times) and the
//! vehicle accelerated at 8.1 m/s², until clutch 1 locked up with a step of −46 kN·m. From
//! 0.68 s, earlier in the handover, the same gave 3.3 times the demand. A reaction must engage
//! at a controlled slip rate, as a shift does: no drive torque more than 10 % above the demand
//! for more than 20 ms, no acceleration beyond the nominal shift's plus 1 m/s².

mod common;

use common::fault_classes::FaultRun;

const OUTPUT_NAN: &str = r#"kind = "sensor-dropout", sensor = "output", reading = "nan""#;
const STARTS: [f64; 2] = [0.68, 0.85];

fn case(t0: f64) -> FaultRun {
    FaultRun::new("upshift.toml", &[(OUTPUT_NAN, t0)])
}

#[test]
fn the_lost_output_speed_is_found_at_once_and_the_strict_invariants_hold() {
    for t0 in STARTS {
        let r = case(t0);
        r.assert_strict();
        r.assert_named_within(0.3);
        assert_eq!(r.fault().detected_as, Some("fault-output-speed-sensor"));
    }
}

#[test]
fn the_limp_gives_the_wheels_no_more_than_the_demand() {
    for t0 in STARTS {
        case(t0).assert_no_surge();
    }
}

#[test]
fn the_limp_does_not_jolt_the_machine() {
    for t0 in STARTS {
        case(t0).assert_accel_bounded();
    }
}
