//! Regression: a power shift requested while the machine rolls back (found by the property
//! test of `bad_input.rs`).
//!
//! Physical failure: a paper upshift requested at standstill on a 20 % grade under 3.7 kN·m,
//! far less than the 11 kN·m that hold the 10 t machine there. The machine rolled back while
//! the shift's phases, which assume it moves with the demand, let the slips take the wrong
//! signs: the clutches braked each other and the drive torque reversed. A power shift is now
//! refused while the wheels turn backwards (`refused-rolling-back`) and aborted to the
//! off-going gear if they begin to before the oncoming clutch takes any torque
//! (`aborted-rolling-back`). In gear, rolling back, the drive law delivers the demand.

mod common;

use common::run;
use powershift_sim::Scenario;

const HILL: &str = r#"
[machine]
preset = "wheel-loader-10t"
[road]
grade_percent = 20.0
rolling_resistance = 0.0
[start]
speed_m_s = 0.0
gear = 1
[demand]
drive_torque_nm = 3750.0
[shift]
at_s = 0.0
to_gear = 2
[controller]
kind = "paper"
period_s = 0.0005
[sim]
duration_s = 1.2
"#;

#[test]
fn an_upshift_on_a_grade_the_demand_cannot_hold_is_aborted_and_the_demand_delivered_in_gear() {
    let sc = Scenario::from_toml_str(HILL, "rollback", &[]).unwrap();
    let (r, rows) = run(&sc);
    assert!(rows.iter().any(|x| x.reason == "aborted-rolling-back"));
    assert!(rows.iter().any(|x| x.reason == "refused-rolling-back"));
    assert!(
        rows.iter()
            .all(|x| x.gear == 1 && !x.phase.starts_with("inertia"))
    );
    // The machine rolls back, as the demand cannot hold it...
    let last = rows.last().unwrap();
    assert!(last.vehicle_speed_m_s < -0.1, "{last:?}");
    // ...with the demand delivered in gear 1 once the start's transient is over: released at
    // rest on the grade, the motor's inertia first resists the backward acceleration, and the
    // drive law's inertia feed-forward converges on an acceleration it itself shapes, within
    // half a second.
    let t_abort = rows
        .iter()
        .find(|x| x.reason == "aborted-rolling-back")
        .unwrap()
        .t_s;
    for x in rows.iter().filter(|x| x.t_s > t_abort + 0.5) {
        assert!(
            (x.drive_torque_nm - x.drive_torque_demand_nm).abs() <= 0.02 * x.drive_torque_demand_nm,
            "at {}: {} N m of {}",
            x.t_s,
            x.drive_torque_nm,
            x.drive_torque_demand_nm
        );
    }
    assert!(r.invariants.hold(), "{:?}", r.invariants);
}
