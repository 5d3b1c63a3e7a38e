//! Regression: the speed governor downhill under a high demand (found by the property test of
//! `bad_input.rs`).
//!
//! Physical failures: (1) after an upshift's handover the governor still watched the speed the
//! output implies through gear 1, the gear being left: at 4.5 m/s that was above the motor's
//! limit although the motor itself ran at 200 rad/s of 419, so the governor braked the motor
//! through the inertia phase and the drive torque reversed at the lock-up. After the handover
//! it now watches the oncoming gear, whose speed the motor is brought to. (2) In an
//! interrupted upshift forced at 90 % of the motor's speed limit down a 15 % grade, the
//! off-going clutch's opening took 0.23 s with nobody governing the motor, which the machine
//! pushed through the still-closed clutch to 437 rad/s, 4 % past its limit. The governor now
//! holds through the opening, braking through that clutch.

mod common;

use common::run;
use powershift_sim::Scenario;

const BASE: &str = r#"
[machine]
preset = "wheel-loader-10t"
[road]
grade_percent = -15.0
rolling_resistance = 0.0
[start]
speed_m_s = 2.32
gear = 1
[demand]
drive_torque_nm = 17700.0
[shift]
at_s = 0.0
to_gear = 2
[controller]
kind = "paper"
period_s = 0.0005
gamma_21 = 5.0
gamma_22 = -23.6
[sim]
duration_s = 1.2
"#;

#[test]
fn after_an_upshift_handover_the_governor_watches_the_oncoming_gear() {
    // 1.5 s: with the estimator's torque feedback the inertia phase, bounded by the motor's
    // power, ends at about 1.25 s (it did within the case's first 1.2 s before).
    let sc =
        Scenario::from_toml_str(BASE, "governor", &["sim.duration_s=1.5".to_string()]).unwrap();
    let (r, rows) = run(&sc);
    assert!(r.shift.as_ref().unwrap().completed);
    let w_max = sc.machine.motor_speed_max_rad_s;
    let r2 = sc.machine.total_ratio(powershift_plant::Gear::Second);
    // The governor's band starts at 95 % of the limit: after the handover, with both the motor
    // and gear 2's speed below it, the governor has nothing to do.
    for x in rows
        .iter()
        .filter(|x| x.phase.name().starts_with("inertia"))
    {
        let w = x.omega_m_rad_s.max(r2 * x.omega_v_rad_s);
        if w < 0.95 * w_max {
            assert_ne!(
                x.reason.name(),
                "motor-speed-governor",
                "at {}: {x:?}",
                x.t_s
            );
        }
    }
    assert!(r.invariants.hold(), "{:?}", r.invariants);
}

#[test]
fn an_interrupted_upshift_downhill_keeps_the_motor_below_its_limit_while_the_clutch_opens() {
    let sets = [
        "controller.kind=auto".to_string(),
        "start.speed_m_s=1.572".to_string(),
        "demand.drive_torque_nm=16087".to_string(),
        "shift.at_s=0.753".to_string(),
        "controller.gamma_22=-60".to_string(),
        "machine.j_m_kg_m2=1".to_string(),
        "machine.theta_m_s=0.05".to_string(),
        "machine.eta=0.85".to_string(),
    ];
    let sc = Scenario::from_toml_str(BASE, "governor", &sets).unwrap();
    let (r, rows) = run(&sc);
    assert!(
        rows.iter().any(|x| x.phase.name() == "int-open"),
        "no interrupted shift"
    );
    let w_max = sc.machine.motor_speed_max_rad_s;
    let top = rows.iter().map(|x| x.omega_m_rad_s).fold(0.0, f64::max);
    assert!(top <= w_max, "{top} rad/s over {w_max}");
    assert!(
        rows.iter()
            .any(|x| x.phase.name() == "int-open" && x.reason.name() == "motor-speed-governor"),
        "the governor did not act in the opening"
    );
    assert!(r.invariants.hold(), "{:?}", r.invariants);
}
