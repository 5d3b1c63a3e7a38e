//! Regression: what an independent review of the service brake found (`powershift_control::brake`).
//!
//! Physical failures: (1) a roll-back stop's second strike held the full brake for as long as the
//! demand stayed forward, so a machine whose drive had come back climbed for 11 s against
//! 29 kN·m of brake (805 kJ of brake heat); the hold now lets go when the drive moves the
//! machine forward against it, and tries off again after `LATCH_HOLD_S`. (2) The governor's
//! lead `theta_b dw/dt` was unbounded: with a long brake lag (`theta_b_s = 10`) a healthy
//! pull-away up 20 % was braked at 8 % of the motor's speed limit; the lead is now bounded by half
//! the governor's band. (3) With the motor derated to nothing in an upshift's torque-slip down
//! 30 %, the free motor turned at 310 rad/s while the machine ran to 10.8 m/s, 580 rad/s through
//! gear 1: the brake, watching the motor alone, came in only when the watchdog locked the gear
//! (587 rad/s, 140 % of the limit). It now watches the gear's speed too, as the motor's governor
//! does.

mod common;

use common::run;
use powershift_sim::Scenario;

#[test]
fn a_latched_roll_back_hold_lets_go_once_the_drive_moves_the_machine_forward() {
    let text = r#"
[machine]
preset = "wheel-loader-10t"
[road]
grade_percent = 20.0
rolling_resistance = 0.02
[start]
speed_m_s = 0.0
gear = 1
[demand]
drive_torque_nm = [[0.0, 4000.0], [8.0, 4000.0], [8.5, 50000.0]]
[controller]
kind = "paper"
period_s = 0.001
[sim]
duration_s = 14.0
"#;
    let sc = Scenario::from_toml_str(text, "latch", &[]).unwrap();
    let (r, rows) = run(&sc);
    assert!(r.invariants.hold(), "{:?}", r.invariants);
    // Two roll-back stops under the 4 kN·m demand, the second one held...
    assert!(
        rows.iter()
            .any(|x| x.t_s > 3.5 && x.t_s < 8.0 && x.brake_cmd_nm > 0.0)
    );
    // ...until the raised demand drives the machine up the grade: then it is let go (the
    // release ramp's second included), and the machine climbs.
    let moving_from = rows
        .iter()
        .find(|x| x.t_s > 8.5 && x.vehicle_speed_m_s > 0.05)
        .unwrap()
        .t_s;
    let released = powershift_control::brake::RELEASE_S + 0.1;
    for x in rows.iter().filter(|x| x.t_s > moving_from + released) {
        assert_eq!(x.brake_cmd_nm, 0.0, "at {} s", x.t_s);
    }
    assert!(rows.last().unwrap().vehicle_speed_m_s > 1.0);
}

#[test]
fn a_long_brake_lag_does_not_brake_a_healthy_pull_away() {
    let text = r#"
[machine]
preset = "wheel-loader-10t"
theta_b_s = 10.0
[road]
grade_percent = 20.0
rolling_resistance = 0.02
[start]
speed_m_s = 0.0
gear = 1
[driver]
target_speed_m_s = [[0.0, 0.0], [4.0, 2.0]]
against = "time"
bandwidth_rad_s = 0.8
[controller]
kind = "auto"
period_s = 0.001
[sim]
duration_s = 8.0
"#;
    let sc = Scenario::from_toml_str(text, "pull-away", &[]).unwrap();
    let (r, rows) = run(&sc);
    assert!(r.invariants.hold(), "{:?}", r.invariants);
    assert!(rows.iter().all(|x| x.brake_cmd_nm == 0.0));
}

#[test]
fn a_free_motor_does_not_hide_a_machine_running_away_through_its_gear() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let text = std::fs::read_to_string(dir.join("upshift.toml")).unwrap();
    let text =
        format!("{text}\n[[faults]]\nstart_s = 0.3\nkind = \"motor-derate\"\nfraction = 0.0\n");
    let sets = [
        "road.grade_percent=-30".to_string(),
        "sim.duration_s=12".to_string(),
    ];
    let sc = Scenario::from_toml_str(&text, "upshift", &sets).unwrap();
    let (r, rows) = run(&sc);
    assert_eq!(
        r.overspeed_samples, 0,
        "max {} rad/s",
        r.max_motor_speed_rad_s
    );
    assert!(
        rows.iter()
            .any(|x| x.reason.name() == "brake-speed-governor")
    );
}
