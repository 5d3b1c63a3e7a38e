//! Event times do not depend on the integration step: they converge as it shrinks.
//!
//! Physical failure this guards against: lock-up or break-away snapped to step boundaries,
//! which shifts the lock-up instant, and with it the lock-up torque step, with the step size.
mod common;
use common::*;

fn event_times(max_step: f64) -> Vec<(f64, &'static str, &'static str)> {
    let sc = scenario_with(
        UPHILL,
        &[
            "controller.period_s=0.01",
            &format!("sim.max_step_s={max_step}"),
        ],
    );
    let (r, _) = run_scripted(&sc, slip_and_lock_script);
    r.events
        .iter()
        .map(|e| (e.t_s, e.contact, e.change))
        .collect()
}

#[test]
fn lock_up_and_break_away_times_converge_as_the_step_shrinks() {
    let reference = event_times(1e-5);
    assert_eq!(reference.len(), 4, "{reference:?}");
    let steps = [0.01, 0.005, 0.0025, 0.00125];
    let runs: Vec<_> = steps.iter().map(|h| event_times(*h)).collect();
    for (i, ev) in reference.iter().enumerate() {
        let errs: Vec<f64> = runs
            .iter()
            .map(|r| {
                assert_eq!((r[i].1, r[i].2), (ev.1, ev.2), "same sequence of events");
                (r[i].0 - ev.0).abs()
            })
            .collect();
        // Below 1e-6 s from a 2.5 ms step on, and shrinking with the step (until rounding).
        assert!(
            errs[2] < 1e-6 && errs[3] < 1e-6,
            "event {ev:?}: errors {errs:?}"
        );
        for w in errs.windows(2) {
            assert!(
                w[1] <= w[0] || w[1] < 1e-11,
                "event {ev:?}: errors {errs:?}"
            );
        }
    }
}

#[test]
fn break_loose_from_standstill_happens_exactly_at_the_coulomb_limit() {
    // Held by rolling resistance in gear 1, the machine starts when the drive torque
    // eta R_1 T_m reaches grade plus full rolling resistance.
    let sc = powershift_sim::Scenario::load(
        std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../scenarios/standstill-start.toml"
        )),
        &[],
    )
    .unwrap();
    let (r, rows) = run(&sc);
    let start = r
        .events
        .iter()
        .find(|e| e.change == "start")
        .expect("the machine starts");
    let m = &sc.machine;
    let period = sc.controller.period_s;
    let k = (start.t_s / period).floor() as usize;
    let row = &rows[k];
    // Motor torque at the event from the exact lag response to the held command.
    let t_m = row.motor_torque_cmd_nm
        + (row.motor_torque_nm - row.motor_torque_cmd_nm)
            * (-(start.t_s - row.t_s) / m.theta_m_s).exp();
    let alpha = (sc.road.grade_percent / 100.0).atan();
    let w = m.wheel_radius_m * m.mass_kg * m.gravity_m_s2;
    let limit = w * alpha.sin() + w * sc.road.rolling_resistance * alpha.cos();
    let drive = m.eta * m.i_1 * m.i_final * t_m;
    assert!(
        (drive - limit).abs() < 1e-6 * limit,
        "drive {drive} vs limit {limit}"
    );
    assert!(
        rows[..k].iter().all(|r| r.vehicle_speed_m_s == 0.0),
        "held before the start"
    );
    assert!(
        rows[k + 1..].iter().all(|r| r.vehicle_speed_m_s > 0.0),
        "moving after it"
    );
}
