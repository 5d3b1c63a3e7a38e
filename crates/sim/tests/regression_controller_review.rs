//! Regressions from the review of the paper's controller: each case once stalled, reversed a
//! loaded clutch, locked up unseen, overspeeded the motor or left the summary silent.
//!
//! Physical failures: a smooth phase without integral action settles above its target when
//! the oncoming clutch grips less than modelled, and the slip never reaches zero; a lock-up
//! outside the forced phase went unseen and the controller kept driving the slip law on a
//! locked clutch; a bound lifted in one sample stepped the clutch torque and sped the slip
//! through zero; the downshift ignored the machine's acceleration and the motor's speed limit.
mod common;
use common::*;
use powershift_sim::Scenario;
use std::path::Path;

fn shipped(name: &str, sets: &[&str]) -> Scenario {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(name);
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Scenario::load(&p, &sets).unwrap()
}

/// Runs and checks what every case must keep: the shift completes (or is refused with a
/// reason), no loaded clutch reverses, the motor stays below its speed limit.
fn check(name: &str, sets: &[&str]) -> powershift_sim::RunSummary {
    let sc = shipped(name, sets);
    let (r, rows) = run(&sc);
    let m = r.shift.clone().unwrap();
    let w_max = rows
        .iter()
        .map(|r| r.omega_m_rad_s.abs())
        .fold(0.0, f64::max);
    assert!(
        w_max <= sc.machine.motor_speed_max_rad_s,
        "{name} {sets:?}: motor at {w_max}"
    );
    assert_eq!(m.slip_reversals, 0, "{name} {sets:?}: {:?}", r.events);
    if !m.completed {
        assert!(
            !r.reasons.is_empty(),
            "{name} {sets:?}: incomplete without a reason"
        );
    }
    r
}

#[test]
fn a_clutch_gripping_less_than_modelled_still_locks_up() {
    for (name, key) in [
        ("upshift.toml", "machine.clutch2_gain=0.9"),
        ("downshift.toml", "machine.clutch1_gain=0.9"),
    ] {
        let r = check(name, &[key]);
        let m = r.shift.unwrap();
        assert!(
            m.completed && m.shift_duration_s.unwrap() < 2.5,
            "{name} {key}: {m:?}"
        );
    }
}

#[test]
fn extreme_calibrations_within_range_complete() {
    for set in [
        "controller.gamma_22=-150",
        "controller.gamma_21=150",
        "controller.gamma_21=200",
    ] {
        let r = check("downshift.toml", &[set]);
        assert!(r.shift.unwrap().completed, "{set}");
    }
}

#[test]
fn a_power_bounded_downshift_locks_up_at_the_calibrated_rate() {
    for set in [
        "start.speed_m_s=3.0",
        "demand.drive_torque_nm=20000",
        "road.grade_percent=5",
    ] {
        let sc = shipped("downshift.toml", &[set]);
        let r = check("downshift.toml", &[set]);
        let m = r.shift.unwrap();
        assert!(m.completed, "{set}: {m:?}");
        assert!(
            r.reasons
                .iter()
                .any(|x| x.reason == "demand-bounded-by-motor-limit"),
            "{set}"
        );
        // No uncontrolled lock-up: the step stays within twice the one Γ2,2 calibrates for.
        let m2 = &sc.machine;
        let r1 = m2.total_ratio(powershift_plant::Gear::First);
        let calibrated = r1 * m2.eta * m2.j_m_kg_m2 * m2.j_v_kg_m2() * sc.controller.gamma_22
            / (m2.j_v_kg_m2() + m2.j_m_kg_m2 * r1 * r1 * m2.eta);
        assert!(
            m.lockup_torque_step_nm.unwrap().abs() <= 2.0 * calibrated.abs(),
            "{set}: {m:?}"
        );
    }
}

#[test]
fn the_motor_speed_limit_holds_in_drive_and_a_late_downshift_is_aborted() {
    check(
        "upshift.toml",
        &[
            "road.grade_percent=0",
            "demand.drive_torque_nm=12000",
            "start.speed_m_s=3.5",
        ],
    );
    let r = check(
        "downshift.toml",
        &[
            "start.speed_m_s=3.9",
            "road.grade_percent=0",
            "demand.drive_torque_nm=4000",
        ],
    );
    assert!(
        r.reasons.iter().any(|x| x.reason.contains("overspeed")),
        "{:?}",
        r.reasons
    );
}

#[test]
fn demand_changes_during_the_shift_do_not_stall_it() {
    for d in [
        "[[0,10000],[0.69,10000],[0.7,0]]",
        "[[0,10000],[0.69,10000],[0.7,-3000]]",
        "[[0,10000],[1.49,10000],[1.5,20000]]",
    ] {
        let set = format!("demand.drive_torque_nm={d}");
        let r = check("upshift.toml", &[&set]);
        assert!(r.shift.unwrap().completed, "{d}");
    }
    let r = check(
        "downshift.toml",
        &["demand.drive_torque_nm=[[0,15000],[1.59,15000],[1.6,8000]]"],
    );
    assert!(r.shift.unwrap().completed);
}

#[test]
fn the_issue_s_literal_upshift_is_power_bounded_and_says_so() {
    let r = check("upshift.toml", &["start.speed_m_s=2.0"]);
    assert!(r.shift.unwrap().completed);
    assert!(
        r.reasons
            .iter()
            .any(|x| x.reason == "demand-bounded-by-motor-limit"),
        "{:?}",
        r.reasons
    );
}

#[test]
fn a_loaded_upshift_near_the_power_limit_does_not_reverse_the_off_going_clutch() {
    let r = check(
        "upshift.toml",
        &[
            "road.grade_percent=20",
            "demand.drive_torque_nm=15000",
            "start.speed_m_s=1.5",
        ],
    );
    assert!(r.shift.unwrap().completed);
}

#[test]
fn a_shift_requested_at_t_zero_starts_from_the_held_state() {
    let r = check("upshift.toml", &["shift.at_s=0"]);
    let m = r.shift.unwrap();
    assert!(m.completed && m.tracking_max_rel < 0.05, "{m:?}");
}
