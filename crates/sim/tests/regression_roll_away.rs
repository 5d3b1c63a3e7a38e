//! Regression: roll-away on grades the motor cannot hold (the fault matrix's three known gaps
//! until the plant had a service brake and the controller asked for it).
//!
//! Physical failures: (1) on the downshift's 25 % grade, clutch 2 at 30 % of its capacity in
//! gear is found as speeds that disagree, and the reaction takes the torque off: the machine
//! stopped, rolled back and drove its motor backward through the slipping clutch, 7.2 s beyond
//! its speed limit. (2) With the motor derated to 20 % the limp gear cannot hold the grade:
//! the machine rolled back, and its motor passed the limit for 3 s. (3) Downhill, a hydraulic
//! motor at its speed limit brakes with at most `P_max / w_max`: a steeper grade pushes it
//! past the limit. Now the fault reaction's safe stop brakes the machine to a stand and holds
//! it, a machine losing against the grade under a forward demand is stopped and held, and the
//! speed governor's second stage asks for the brake (`powershift_control::brake`).

mod common;

use common::run;
use powershift_sim::Scenario;

fn downshift_with_fault(fault: &str) -> Scenario {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let text = std::fs::read_to_string(dir.join("downshift.toml")).unwrap();
    let text = format!("{text}\n[[faults]]\nstart_s = 0.3\n{fault}\n");
    Scenario::from_toml_str(&text, "downshift", &["sim.duration_s=15".to_string()]).unwrap()
}

#[test]
fn a_clutch_at_30_percent_in_gear_ends_braked_to_a_stand_not_rolling_away() {
    let sc = downshift_with_fault("kind = \"clutch-capacity\"\nclutch = 2\nfraction = 0.3");
    let (r, rows) = run(&sc);
    assert!(r.invariants.hold(), "{:?}", r.invariants);
    assert!(rows.iter().any(|x| x.phase.name() == "fault-torque-off"));
    // It never rolls back faster than a walking pace, and ends standing, held by the brake.
    let v_min = rows
        .iter()
        .map(|x| x.vehicle_speed_m_s)
        .fold(f64::INFINITY, f64::min);
    assert!(v_min > -0.5, "rolled back at {v_min} m/s");
    let stand = rows
        .iter()
        .rposition(|x| x.vehicle_speed_m_s != 0.0)
        .unwrap();
    assert!(
        rows[stand].t_s < 3.0,
        "still moving at {} s",
        rows[stand].t_s
    );
    assert!(rows[stand + 1..].iter().all(|x| x.brake_cmd_nm > 0.0));
}

#[test]
fn a_motor_derated_to_20_percent_ends_stopped_after_a_bounded_roll_back() {
    let sc = downshift_with_fault("kind = \"motor-derate\"\nfraction = 0.2");
    let (r, rows) = run(&sc);
    assert!(r.invariants.hold(), "{:?}", r.invariants);
    assert!(r.max_motor_speed_rad_s < sc.machine.motor_speed_max_rad_s);
    // The roll-back stop starts at 0.5 m/s; the brake's lag lets it gain a little more.
    let v_min = rows
        .iter()
        .map(|x| x.vehicle_speed_m_s)
        .fold(f64::INFINITY, f64::min);
    assert!(v_min > -1.0, "rolled back at {v_min} m/s");
    assert_eq!(rows.last().unwrap().vehicle_speed_m_s, 0.0);
}

#[test]
fn downhill_beyond_the_motor_s_braking_the_brake_holds_the_speed_limit() {
    // 30 % downhill in gear 2 at 9 m/s with no demand: the grade pulls 16.5 kN·m at the wheels,
    // the motor brakes with at most P_max / w_max R_2 / eta = 6.9 kN·m at its limit.
    let text = r#"
[machine]
preset = "wheel-loader-10t"
[road]
grade_percent = -30.0
rolling_resistance = 0.02
[start]
speed_m_s = 9.0
gear = 2
[demand]
drive_torque_nm = 0.0
[controller]
kind = "paper"
period_s = 0.001
[sim]
duration_s = 10.0
"#;
    let sc = Scenario::from_toml_str(text, "downhill", &[]).unwrap();
    let m = sc.machine;
    let r2 = m.i_2 * m.i_final;
    let a = 0.3f64.atan();
    let w = m.mass_kg * m.gravity_m_s2 * m.wheel_radius_m;
    let pull = w * (a.sin() - 0.02 * a.cos());
    let motor_brake = m.motor_power_max_w / m.motor_speed_max_rad_s * r2 / m.eta;
    assert!(
        pull > motor_brake,
        "the case needs a grade the motor cannot hold"
    );
    let (r, rows) = run(&sc);
    assert_eq!(r.overspeed_samples, 0, "max {}", r.max_motor_speed_rad_s);
    assert!(
        rows.iter()
            .any(|x| x.reason.name() == "brake-speed-governor")
    );
    // It settles below the limit: the brake takes what the motor cannot.
    let last = rows.last().unwrap();
    assert!(last.omega_m_rad_s > 0.97 * m.motor_speed_max_rad_s);
    assert!(
        last.vehicle_accel_m_s2.abs() < 0.01,
        "{}",
        last.vehicle_accel_m_s2
    );
    let need = pull - motor_brake;
    assert!(
        last.brake_torque_nm > 0.5 * need && last.brake_torque_nm < 1.5 * need + 2000.0,
        "brake {} N·m for {need} N·m",
        last.brake_torque_nm
    );
}
