//! Regression: clutch 1 lost in gear on a steep downhill was never named.
//!
//! Physical failure: on the paper's upshift scenario 25 % downhill, clutch 1's capacity lost
//! at 0.3 s (a pressure loss, in gear). The machine ran on at the speed governor, the upshift was
//! requested, ran into its watchdog at 3.5 s and was retried, every 3.5 s: within each retry
//! hold the cross-check waited while the clamped gear closed the slip the shift had opened,
//! which a lost clutch never closes, and the next shift took the clutch away again before the
//! check could see it. The service brake held the machine at 4.4 m/s and the motor command
//! swung between its limits. The wait now ends the cross-check's own hold before the retry.

mod common;

use common::run;
use powershift_sim::Scenario;

#[test]
fn a_clutch_lost_in_gear_downhill_is_named_before_the_shift_is_retried() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let text = std::fs::read_to_string(dir.join("upshift.toml")).unwrap();
    let text = format!(
        "{text}\n[[faults]]\nkind = \"clutch-capacity\"\nclutch = 1\nfraction = 0.0\nstart_s = 0.3\n"
    );
    let sets = [
        "road.grade_percent=-25".to_string(),
        "sim.duration_s=8".to_string(),
    ];
    let sc = Scenario::from_toml_str(&text, "upshift", &sets).unwrap();
    let (r, rows) = run(&sc);
    assert!(r.invariants.strict_hold(), "{:?}", r.invariants);
    let f = r.fault_response.expect("a fault response");
    assert_eq!(f.detected_as, Some("fault-speeds-disagree-in-gear"));
    // Named at the end of the first retry hold (the watchdog at 3.5 s, the hold 0.5 s), not
    // after a second shift has taken the clutch away again.
    let named = f.detected_s.expect("named");
    assert!(named <= 3.5 + 0.5 + 1e-9, "named at {named} s");
    assert!(
        rows.iter().any(|x| x.reason.name() == "shift-watchdog"),
        "the shift ran into its watchdog first"
    );
    // The reaction brakes the machine to a stand on the grade and holds it there.
    let last = rows.last().unwrap();
    assert_eq!(last.vehicle_speed_m_s, 0.0);
    assert!(last.brake_torque_nm > 0.0);
}
