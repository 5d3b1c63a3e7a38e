//! Regression: a power shift requested while the machine rolls back (found by the property
//! test of `bad_input.rs`).
//!
//! Physical failure: a paper upshift requested at standstill on a 20 % grade under 3.7 kN·m,
//! far less than the 11 kN·m that hold the 10 t machine there. The machine rolled back while
//! the shift's phases, which assume it moves with the demand, let the slips take the wrong
//! signs: the clutches braked each other and the drive torque reversed. A power shift is now
//! refused while the wheels turn backwards (`refused-rolling-back`) and aborted to the
//! off-going gear if they begin to before the oncoming clutch takes any torque
//! (`aborted-rolling-back`), or while the service brake holds the machine against a roll-back.
//! In gear, rolling back (and held by the brake), the drive law delivers the demand.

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
    let sc =
        Scenario::from_toml_str(HILL, "rollback", &["sim.duration_s=3.2".to_string()]).unwrap();
    let (r, rows) = run(&sc);
    assert!(
        rows.iter()
            .any(|x| x.reason.name() == "aborted-rolling-back")
    );
    assert!(
        rows.iter()
            .any(|x| x.reason.name() == "refused-rolling-back")
    );
    assert!(
        rows.iter()
            .all(|x| x.gear == 1 && !x.phase.name().starts_with("inertia"))
    );
    // The machine rolls back, as the demand cannot hold it, until the roll-back stop brakes
    // it to a stand (`powershift_control::brake`) and holds it there...
    assert!(rows.iter().any(|x| x.vehicle_speed_m_s < -0.1));
    let last = rows.last().unwrap();
    assert_eq!(last.vehicle_speed_m_s, 0.0, "{last:?}");
    assert!(last.brake_cmd_nm > 0.0);
    let v_min = rows
        .iter()
        .map(|x| x.vehicle_speed_m_s)
        .fold(f64::INFINITY, f64::min);
    assert!(v_min > -1.0, "rolled back at {v_min} m/s");
    // ...with the demand delivered in gear 1 once the start's transient is over: released at
    // rest on the grade, the motor's inertia first resists the backward acceleration, and the
    // drive law's inertia feed-forward converges on an acceleration it itself shapes, within
    // half a second.
    let t_abort = rows
        .iter()
        .find(|x| x.reason.name() == "aborted-rolling-back")
        .unwrap()
        .t_s;
    // (While the brake decelerates the machine, the motor's inertia, coupled through gear 1,
    // takes part of the drive torque: standing, the demand is delivered again.)
    // Once it stands, or leaves standstill again (the brake tried off), the motor's inertia
    // feed-forward converges again, as it does after the start: within half a second.
    let settle = 0.5;
    let mut stood_at = f64::NEG_INFINITY;
    let mut last_v = 0.0;
    let mut settled = |x: &powershift_sim::recorder::TraceRow| {
        if (x.vehicle_speed_m_s == 0.0) != (last_v == 0.0) {
            stood_at = x.t_s;
        }
        last_v = x.vehicle_speed_m_s;
        let braking = x.brake_cmd_nm > 0.0 && x.vehicle_speed_m_s != 0.0;
        !braking && x.t_s - stood_at > settle
    };
    for x in rows.iter().filter(|x| settled(x) && x.t_s > t_abort + 0.5) {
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
