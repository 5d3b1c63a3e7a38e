//! Regression: a safe stop whose clutch stayed clamped let the motor's inertia drive the wheels.
//!
//! Physical failure: both speed readings lost (NaN) in gear 1 of the paper's upshift, the
//! reaction `fault-torque-off` ramped the motor torque to zero with clutch 1 clamped while the
//! service brake stopped the machine. Through the clamped gear the decelerating motor drove the
//! wheels with `eta R_1 J_m R_1 |a|`: the drive torque reached 2.0 times the 10 kN·m demand for
//! 0.98 s against the brake (in gear 1 `eta J_m R_1²` exceeds the vehicle's inertia, so the
//! brake also had twice the vehicle's inertia to stop). The dense fault matrix counted 324 cases
//! with a surge; 86 went with this. Now the reactions that take the
//! torque away declutch: the clutch's capacity ramps down from the torque it carries, not
//! from its clamp.

mod common;

use common::run;
use powershift_plant::Gear;
use powershift_sim::Scenario;

fn upshift_blind_at(start_s: f64) -> Scenario {
    upshift_blind_with(start_s, &[])
}

fn upshift_blind_with(start_s: f64, sets: &[&str]) -> Scenario {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let text = std::fs::read_to_string(dir.join("upshift.toml")).unwrap();
    let mut text = format!("{text}\n");
    for sensor in ["motor", "output"] {
        text.push_str(&format!(
            "[[faults]]\nkind = \"sensor-dropout\"\nsensor = \"{sensor}\"\nreading = \"nan\"\nstart_s = {start_s}\n"
        ));
    }
    let mut sets: Vec<String> = sets.iter().map(|x| x.to_string()).collect();
    sets.push("sim.duration_s=6".to_string());
    Scenario::from_toml_str(&text, "upshift", &sets).unwrap()
}

/// Declutched, the motor is unloaded: were its torque to ramp down more slowly than the
/// clutch's capacity, it would speed up. With both readings lost there is no speed to govern
/// at: on a 25 % downhill from 3 m/s, a motor left at its 342 N·m against the clutch's 15 ran
/// from 351 to 420 rad/s, past its 419 rad/s limit. Its ramp now starts no higher than the
/// clutch's, and the brake stops and holds the machine on the grade.
#[test]
fn declutched_on_a_downhill_the_unloaded_motor_does_not_run_away() {
    let sc = upshift_blind_with(0.3, &["road.grade_percent=-25", "start.speed_m_s=3.0"]);
    let (r, rows) = run(&sc);
    assert!(r.invariants.strict_hold(), "{:?}", r.invariants);
    assert!(r.max_motor_speed_rad_s < sc.machine.motor_speed_max_rad_s);
    let last = rows.last().unwrap();
    assert_eq!(last.vehicle_speed_m_s, 0.0, "held on the grade");
    assert!(last.brake_torque_nm > 0.0);
}

#[test]
fn a_safe_stop_in_gear_1_lets_go_of_the_wheels_and_stops_on_the_vehicles_inertia_alone() {
    let sc = upshift_blind_at(0.3);
    let (r, rows) = run(&sc);
    assert!(r.invariants.strict_hold(), "{:?}", r.invariants);
    assert!(rows.iter().any(|x| x.phase.name() == "fault-torque-off"));
    // No surge (the check of issue 16), and no sample above the demand by its 10 %: the motor's
    // torque comes down with the clutch's capacity while the clutch leaves its clamp.
    let s = r.drive_checks.surge;
    assert_eq!(s.episodes.count, 0, "{s:?}");
    let demand = 10_000.0; // upshift.toml's constant demand
    assert!(
        rows.iter()
            .filter(|x| x.t_s >= 0.3)
            .all(|x| x.drive_torque_nm <= 1.1 * demand),
        "drive torque above the demand in the safe stop"
    );
    // Let go: from the ramp's end (plus three clutch lags) on, the wheels get nothing while the
    // machine still moves; clamped, the decelerating motor would give them
    // `eta R_1 J_m R_1 |a|`, about twice the demand.
    let p = &sc.machine;
    let after = 0.3 + 0.5 + 3.0 * p.theta_c1_s;
    let moving: Vec<_> = rows
        .iter()
        .filter(|x| x.t_s >= after && x.vehicle_speed_m_s > 0.01)
        .collect();
    assert!(!moving.is_empty(), "stopped before the ramp's end");
    for x in &moving {
        assert!(
            x.drive_torque_nm.abs() < 0.01 * demand,
            "at {} s the drive torque is {} N·m",
            x.t_s,
            x.drive_torque_nm
        );
    }
    // The stop is shorter than any stop of the coupled driveline could be: even with the brake
    // at its capacity from the fault's first instant, the coupled inertia
    // `J_v + eta J_m R_1²` would take `w_v0 (J_v + eta J_m R_1²) / (T_res + b)`.
    let j_v = p.j_v_kg_m2();
    let r1 = p.total_ratio(Gear::First);
    let j_coupled = j_v + p.eta * p.j_m_kg_m2 * r1 * r1;
    let at_fault = rows.iter().find(|x| x.t_s >= 0.3).unwrap();
    let w_v0 = at_fault.vehicle_speed_m_s / p.wheel_radius_m;
    let coupled_s = w_v0 * j_coupled / (at_fault.resistance_torque_nm + p.brake_torque_max_nm);
    let stop = rows
        .iter()
        .find(|x| x.t_s > 0.3 && x.vehicle_speed_m_s <= 0.0)
        .expect("the machine stops");
    assert!(
        stop.t_s - 0.3 < coupled_s,
        "stopped {} s after the fault; the coupled driveline needs at least {coupled_s} s",
        stop.t_s - 0.3
    );
}
