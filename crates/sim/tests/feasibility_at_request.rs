//! The run summary's feasibility of the shift at its request, against the power balance by hand
//! at the state of the request's sample: the torque phase needs the motor to carry clutch 2's
//! `T_d* / (η R_2)` at gear 1's speed `R_1 ω_v`, so the largest trackable demand is
//! `η R_2 P_max / (R_1 ω_v)` unless `η R_2 T_max` is lower.
//!
//! Physical failures this guards against: a summary that calls a shift trackable while the
//! motor's power cannot carry its torque phase, one read at another state than the request's,
//! or one computed for a machine other than the controller's model.
mod common;
use common::*;
use powershift_plant::Gear;
use powershift_sim::Scenario;
use powershift_sim::recorder::TraceRow;
use powershift_sim::shift::FeasibilityAtRequest;
use std::path::Path;

fn shipped(name: &str, sets: &[&str]) -> Scenario {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(name);
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Scenario::load(&p, &sets).unwrap()
}

/// The run's feasibility and the row of the request's sample.
fn at_request(sc: &Scenario) -> (FeasibilityAtRequest, TraceRow, Vec<String>) {
    let (r, rows) = run(sc);
    let reasons = r.reasons.iter().map(|e| e.reason.to_string()).collect();
    let shift = r.shift.expect("the scenario requests a shift");
    let row = *rows
        .iter()
        .find(|row| row.t_s == shift.shift_start_s)
        .expect("a row at the request");
    (shift.feasibility.expect("a run gives it"), row, reasons)
}

/// `min(η R_2 T_max, η R_2 P_max / (R_1 ω_v))` for the scenario's machine, with its name.
fn by_hand(sc: &Scenario, omega_v: f64) -> (f64, &'static str) {
    let p = &sc.machine;
    let r1 = p.i_1 * p.i_final;
    let r2 = p.i_2 * p.i_final;
    let torque = p.eta * r2 * p.motor_torque_max_nm;
    let power = p.eta * r2 * p.motor_power_max_w / (r1 * omega_v);
    if power < torque {
        (power, "torque-phase-power")
    } else {
        (torque, "motor-torque")
    }
}

#[test]
fn the_issue_s_uphill_upshift_is_power_bounded_at_its_request() {
    // Issue 19's example: 20 % grade, 15 989 N m, 1.7 m/s start on the shipped upshift.
    let sc = shipped(
        "upshift.toml",
        &[
            "road.grade_percent=20",
            "demand.drive_torque_nm=15989",
            "start.speed_m_s=1.7",
        ],
    );
    let (f, row, reasons) = at_request(&sc);
    assert_eq!(row.gear, 1);
    assert_eq!(f.omega_v_rad_s, row.omega_v_rad_s);
    assert_eq!(f.demand_nm, 15_989.0);
    let (max, bound) = by_hand(&sc, row.omega_v_rad_s);
    assert_eq!(bound, "torque-phase-power");
    assert!(!f.trackable, "{f:?}");
    assert_eq!((f.bound, f.limit), (bound, bound));
    let got = f.max_demand_nm.unwrap();
    assert!((got - max).abs() <= 1e-9 * max, "{got} against {max}");
    // The motor would need T_d* R_1 ω_v / (η R_2) > P_max in the torque phase.
    let p = &sc.machine;
    let needed = 15_989.0 * p.i_1 * row.omega_v_rad_s / (p.eta * p.i_2);
    assert!(needed > p.motor_power_max_w, "{needed} W");
    // The controller finds the same: it bounds the tracked demand.
    assert!(
        reasons.iter().any(|r| r == "demand-bounded-by-motor-limit"),
        "{reasons:?}"
    );
}

#[test]
fn the_shipped_shifts_are_trackable_at_their_requests() {
    for name in ["upshift.toml", "downshift.toml"] {
        let sc = shipped(name, &[]);
        let (f, row, _) = at_request(&sc);
        let demand = sc.demand.value(row.t_s);
        assert_eq!(f.demand_nm, demand);
        let (max, bound) = by_hand(&sc, row.omega_v_rad_s);
        assert!(demand < max, "{name}: {demand} of {max}");
        assert!(f.trackable, "{name}: {f:?}");
        assert_eq!((f.bound, f.limit), ("none", bound), "{name}");
        let got = f.max_demand_nm.unwrap();
        assert!(
            (got - max).abs() <= 1e-9 * max,
            "{name}: {got} against {max}"
        );
        let from = if sc.shift.unwrap().to_gear == Gear::Second {
            1
        } else {
            2
        };
        assert_eq!(row.gear, from, "{name}");
    }
}

#[test]
fn the_feasibility_is_the_controller_s_model_s_not_the_plant_s() {
    // A clutch 2 that grips 0.3 of its nominal capacity is the plant's, not the model's
    // (the controller's model has its gains at 1): the feasibility stays that of the model.
    let sc = shipped("upshift.toml", &["machine.clutch2_gain=0.3"]);
    let (f, row, _) = at_request(&sc);
    let (max, bound) = by_hand(&sc, row.omega_v_rad_s);
    assert_eq!(f.limit, bound);
    assert!((f.max_demand_nm.unwrap() - max).abs() <= 1e-9 * max);
}

#[test]
fn a_run_without_a_shift_has_no_feasibility() {
    let sc = shipped("hold-uphill.toml", &[]);
    let (r, _) = run(&sc);
    assert!(r.shift.is_none());
}
