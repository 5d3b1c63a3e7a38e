//! Regression: an off-going clutch stuck at its clamp through the upshift's torque slip went
//! unnamed.
//!
//! Physical failure: clutch 1 stuck at its clamp (1500 N·m) from the paper's upshift's request
//! (0.5 s). The torque slip lowers the off-going clutch's capacity until it slips and raises
//! the motor torque for the slip to come; stuck, the clutch never slipped, the motor's torque
//! all reached the wheels (1.55 times the 10 kN·m demand for 1.9 s), and the torque slip waited
//! until the watchdog at 3.5 s, then retried, every 3.5 s, for the rest of the run: no fault
//! was named. The release check waited for the torque slip to end. Now it runs there too once
//! the model has the clutch let go: its capacity below 2 % of the motor's torque limit, or,
//! even at the highest friction gain the estimator allows, below the torque it would carry
//! stuck.

mod common;

use common::fault_classes::FaultRun;

const STUCK_CLUTCH1: &str = r#"kind = "clutch-stuck", clutch = 1"#;

#[test]
fn a_clutch_stuck_through_the_torque_slip_is_named_and_the_limp_takes_over() {
    for t0 in [0.3, 0.5, 0.6] {
        let run = FaultRun::new("upshift.toml", &[(STUCK_CLUTCH1, t0)]);
        run.assert_strict();
        let f = run.fault();
        assert_eq!(
            f.detected_as,
            Some("fault-clutch-not-released"),
            "from {t0} s"
        );
        // Named in the torque slip, long before the watchdog's 3 s after the request.
        assert!(
            f.detected_s.is_some_and(|t| t < 1.0),
            "from {t0} s: named at {:?} s",
            f.detected_s
        );
        assert!(run.rows.iter().any(|x| x.phase.name() == "fault-limp"));
    }
}
