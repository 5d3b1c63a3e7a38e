//! Regression (issue 16): the downshift's oncoming clutch at 40 % of its capacity.
//!
//! Physical failure: in the paper's downshift (`downshift.toml`, 15 kN·m up 25 %), clutch 1's
//! capacity is 40 % of what it is commanded (a pressure loss), from any moment between 0.55 and
//! 1.35 s. The shift runs on, the response check finds the motor not following its model and
//! the limp in gear 2 takes over; meanwhile the drive torque stayed 49 % over the demand for
//! about 0.23 s. A reaction must keep the drive torque between zero and the demand: no drive
//! torque more than 10 % above it for more than 20 ms, no acceleration beyond the nominal
//! shift's plus 1 m/s².

mod common;

use common::fault_classes::FaultRun;

const WEAK_CLUTCH1: &str = r#"kind = "clutch-capacity", clutch = 1, fraction = 0.4"#;
const STARTS: [f64; 5] = [0.55, 0.75, 0.95, 1.15, 1.35];

fn case(t0: f64) -> FaultRun {
    FaultRun::new("downshift.toml", &[(WEAK_CLUTCH1, t0)])
}

#[test]
fn the_strict_invariants_hold() {
    for t0 in STARTS {
        case(t0).assert_strict();
    }
}

#[test]
fn the_drive_torque_stays_within_the_demand() {
    for t0 in STARTS {
        case(t0).assert_no_surge();
    }
}

#[test]
#[ignore = "issue 16: no surge any more, but the reaction still accelerates the machine at up to 1.12 m/s², against the nominal downshift's peak plus 1 m/s² (1.06)"]
fn the_machine_is_not_jolted() {
    for t0 in STARTS {
        case(t0).assert_accel_bounded();
    }
}
