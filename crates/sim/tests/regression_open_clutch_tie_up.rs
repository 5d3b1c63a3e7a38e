//! Regression: an open clutch was reported stuck at standstill, a fake tie-up.
//!
//! Physical failure: at standstill on a flat road with zero demand every speed is zero, and
//! the tie-up torque split gives the open clutch exactly zero torque, which "fits" its zero
//! capacity. The mode selection, preferring sticking, declared both clutches stuck, counted
//! tie-up samples and then a spurious break-away of a clutch that never carried torque. A
//! clutch without capacity cannot stick.
mod common;
use common::*;

#[test]
fn an_open_clutch_at_standstill_is_not_stuck() {
    let sc = scenario_with(
        UPHILL,
        &[
            "road.grade_percent=0",
            "start.speed_m_s=0",
            "demand.drive_torque_nm=[[0,0],[1,0],[1.5,5000]]",
            "controller.kind=hold",
        ],
    );
    let (r, rows) = run(&sc);
    assert_eq!(r.tie_up_samples, 0);
    assert_eq!(r.lock_transitions.clutch2, 0, "{:?}", r.events);
    assert!(rows.iter().all(|row| !row.locked[1]));
    assert!(
        rows.last().unwrap().vehicle_speed_m_s > 0.0,
        "it pulls away once the demand rises"
    );
}
