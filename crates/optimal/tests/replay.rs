//! The optimal commands, replayed open loop through the simulator (a scripted controller that
//! feeds them at the controller period through `powershift_sim::run::simulate_with`), give the
//! solver's trajectory back.
//!
//! The stated tolerance, from the transcription's error:
//!
//! * the transcription is exact for commands held over a sample (the lags in closed form, the
//!   speeds' integrals of them exact) except the drag integral, which is trapezoidal: third
//!   order per step (`model.rs`, `interval_step_is_exact_but_for_a_third_order_drag_term`),
//!   second order over a shift, about 1e-9 rad/s on the paper's machine at 10 ms;
//! * the interior point solves the equalities to 1e-8 of each row's scale (speeds in units of
//!   100 rad/s, torques of 1000 N m): 1e-6 rad/s and 1e-5 N m;
//! * the lock-up is placed `LOCKUP_LEAD_S` = 20 µs before its node, its slip rate there taken
//!   to first order back from the node: its time is off by `s̈ δ²/(2 ṡ)` (below 1e-6 s) and its
//!   step by `c s⃛ δ²/2` (eq. TorqueDrop's gain `c`; 0.25 N m measured at 1 ms).
//!
//! Hence: speeds within 1e-5 rad/s (motor) and 1e-6 rad/s (wheels), the drive torque within
//! 1e-3 N m at every sample, the lock-up within 2 µs and its step within 0.5 N m, the ISE within
//! 1e-6 of itself, the same mode events. On a machine whose drag is 625 times the
//! paper's the drag term dominates, and its error must shrink with the step (second order:
//! at least halving from 10 ms to 5 ms).

use powershift_optimal::problem::Problem;
use powershift_optimal::search::min_time;
use powershift_optimal::trajectory::{Deviation, deviation, replay};
use powershift_optimal::{Bounds, Objective, Request};
use std::path::Path;

fn scenario(name: &str, sets: &[&str]) -> powershift_sim::Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(name);
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    powershift_sim::Scenario::load(&path, &sets).unwrap()
}

/// The minimum-time shift of a scenario and its replay's deviation.
fn replayed(name: &str, sets: &[&str]) -> (Deviation, powershift_optimal::trajectory::Trajectory) {
    let sc = scenario(name, sets);
    let p = Problem::new(&sc).unwrap();
    let bounds = Bounds {
        max_step_nm: 0.01 * p.demand(0),
        max_error_rel: None,
    };
    let o = min_time(&p, &bounds, 0.005).expect("a minimum-time shift");
    let t = p.trajectory(&o.solution);
    let (summary, rows) = replay(&p, &t).unwrap();
    let r = summary.shift.as_ref().unwrap();
    assert!(r.completed, "{name} {sets:?}: the replay completes");
    assert_eq!(
        r.lock_transitions, t.shift.lock_transitions,
        "{name} {sets:?}"
    );
    assert_eq!(r.slip_reversals, 0, "{name} {sets:?}: no slip reversal");
    let kinds = |e: &[powershift_sim::events::ModeEvent]| {
        e.iter().map(|e| (e.contact, e.change)).collect::<Vec<_>>()
    };
    assert_eq!(kinds(&summary.events), kinds(&t.events), "{name} {sets:?}");
    (deviation(&t, &summary, &rows, p.period), t)
}

fn within_tolerance(name: &str, sets: &[&str], d: &Deviation, ise: f64) {
    let ctx = format!("{name} {sets:?}: {d:?}");
    assert!(d.omega_m_rad_s <= 1e-5, "{ctx}");
    assert!(d.omega_v_rad_s <= 1e-6, "{ctx}");
    assert!(d.drive_torque_all_nm <= 1e-3, "{ctx}");
    assert!(d.lockup_s.abs() <= 2e-6, "{ctx}");
    assert!(d.lockup_step_nm.abs() <= 0.5, "{ctx}");
    assert!(d.tracking_ise_n2m2s.abs() <= 1e-6 * ise + 1e-3, "{ctx}");
}

#[test]
fn replayed_commands_reproduce_the_minimum_time_shifts() {
    for (name, period) in [
        ("upshift.toml", "controller.period_s=0.01"),
        ("downshift.toml", "controller.period_s=0.01"),
        ("downshift.toml", "controller.period_s=0.005"),
    ] {
        let (d, t) = replayed(name, &[period]);
        within_tolerance(name, &[period], &d, t.shift.tracking_ise_n2m2s);
    }
}

#[test]
fn the_drag_terms_error_shrinks_with_the_step() {
    // 625 times the paper's drag (c_w 5, A 100 m²): the trapezoidal drag integral, the
    // transcription's only discretisation error, then exceeds the solver's tolerance.
    let drag = ["machine.drag_coefficient=5", "machine.frontal_area_m2=100"];
    let (d10, _) = replayed(
        "upshift.toml",
        &[drag[0], drag[1], "controller.period_s=0.01"],
    );
    let (d5, _) = replayed(
        "upshift.toml",
        &[drag[0], drag[1], "controller.period_s=0.005"],
    );
    assert!(
        d5.omega_v_rad_s <= 0.5 * d10.omega_v_rad_s,
        "10 ms: {d10:?}\n5 ms: {d5:?}"
    );
    assert!(d10.omega_v_rad_s <= 1e-6, "{d10:?}");
}

#[test]
fn the_cli_request_replays_too() {
    // The library's whole path (solve, trajectory, replay) on the ISE objective at a fixed
    // duration.
    let sc = scenario("downshift.toml", &["controller.period_s=0.01"]);
    let req = Request::new(Objective::Ise {
        duration_s: Some(0.8),
    });
    let o = powershift_optimal::solve(&sc, &req).unwrap();
    within_tolerance("downshift.toml", &[], &o.deviation, o.value);
    // The lock-up falls LOCKUP_LEAD_S before its node.
    let lead = powershift_optimal::problem::LOCKUP_LEAD_S;
    assert!((o.trajectory.shift.shift_duration_s.unwrap() - (0.8 - lead)).abs() < 1e-6);
}
