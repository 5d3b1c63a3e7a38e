//! Regression: the final drive's flow direction at and near standstill.
//!
//! Physical failure: the final drive's efficiency is `eta` with power flowing to the wheels and
//! `1/eta` back. (1) A machine held at standstill on a downhill by a braking motor torque found
//! neither direction consistent: forward flow let it roll forward, where the power flows back;
//! backward flow braked it backward, where the power flows forward. The mode selection switched
//! at every step and the run died with "more than 64 events within one step" at t = 0. At
//! standstill nothing moves, so the torque ratio is that of a static gear mesh, anywhere
//! between the two: the machine is held if any ratio in the range holds it. (2) Near
//! standstill, with the demand crossing zero, the two directions could each imply the other
//! for a gearbox torque near zero; a band of 0.5 N m around zero now counts as consistent
//! either way.

mod common;

use common::{run, scenario};

const STOP: &str = r#"
[road]
grade_percent = 0.0
rolling_resistance = 0.02
[start]
speed_m_s = 0.0
gear = 1
[driver]
target_speed_m_s = [[0.0, 0.0], [4.0, 4.0], [20.0, 4.0], [24.0, 0.0]]
bandwidth_rad_s = 1.0
[controller]
kind = "auto"
[sim]
duration_s = 30.0
"#;

#[test]
fn a_drive_and_stop_on_the_flat_settles_at_standstill() {
    let (r, rows) = run(&scenario(STOP));
    assert!(r.invariants.hold(), "{:?}", r.invariants);
    assert!(r.energy_balance_rel_error < 1e-9);
    let last = rows.last().unwrap();
    assert!(
        last.vehicle_speed_m_s.abs() < 0.01,
        "{}",
        last.vehicle_speed_m_s
    );
}

#[test]
fn a_start_at_standstill_on_a_downhill_is_held_and_then_drives_forward() {
    for grade in [-10.0, -20.0] {
        let text = STOP.replace("grade_percent = 0.0", &format!("grade_percent = {grade}"));
        let (r, rows) = run(&scenario(&text));
        assert!(r.invariants.strict_hold(), "{grade} %: {:?}", r.invariants);
        assert!(r.energy_balance_rel_error < 1e-9, "{grade} %");
        // Forward only: the driver never drives it backwards, and it never runs away.
        let v_min = rows
            .iter()
            .map(|x| x.vehicle_speed_m_s)
            .fold(f64::INFINITY, f64::min);
        let v_max = rows.iter().map(|x| x.vehicle_speed_m_s).fold(0.0, f64::max);
        assert!(v_min > -0.01, "{grade} %: rolled back to {v_min} m/s");
        assert!(v_max < 4.5, "{grade} %: ran away to {v_max} m/s");
        // Braking downhill, no shift takes the motor's braking away.
        for s in &r.cycle.as_ref().unwrap().shift_log {
            assert!(
                !(s.kind == "interrupted" && s.demand_nm <= 0.0 && grade <= -10.0),
                "{grade} %: {s:?}"
            );
        }
    }
}
