//! Regression: a limp on a clutch taken for stuck kept a holding margin while it slipped.
//!
//! Physical failure: the motor derated to 50 % from the paper's upshift's request (0.5 s):
//! in the torque handover the motor could not pull away from gear 1's speed, the release check
//! took clutch 1 for stuck (`fault-clutch-not-released`, the two speeds cannot tell the two
//! apart) and the limp in gear 1 commanded it 1.2 times the torque it must carry plus a margin,
//! so that a stuck clutch holds. Clutch 1 was not stuck: it slipped ahead (the motor some
//! 10 rad/s above gear 1's speed) and transmitted that whole capacity, 1.3 times the 10 kN·m
//! demand at the wheels for 0.24 s, until the motor came down to its speed. While the clutch
//! slips ahead its capacity is now what the demand needs at its gain; the margin comes back
//! once the estimator has it stuck.

mod common;

use common::fault_classes::FaultRun;

const DERATE_50: &str = r#"kind = "motor-derate", fraction = 0.5"#;

#[test]
fn the_limp_on_a_slipping_clutch_gives_the_wheels_the_demand_and_no_more() {
    for t0 in [0.5, 0.6, 0.7] {
        let run = FaultRun::new("upshift.toml", &[(DERATE_50, t0)]);
        run.assert_strict();
        assert_eq!(
            run.fault().detected_as,
            Some("fault-clutch-not-released"),
            "from {t0} s"
        );
        run.assert_no_surge();
        run.assert_accel_bounded();
    }
}
