//! Regression: a power upshift under a small demand ran into the watchdog's forced lock-up.
//!
//! Physical failure: in the paper's fast inertia phase the motor torque is zero and the
//! oncoming clutch alone, at the capacity that tracks the demand, `T_d*/(eta R_2)`, pulls the
//! motor down to gear 2's speed. Under 800 N·m at the wheels on the flat that is 38 N·m, a slip
//! rate of -26 rad/s² against a slip of 130 rad/s: the slip had not closed when the 3 s
//! watchdog clamped the clutch, and the lock-up step was -22.6 kN·m, 28 times the demand. The
//! fast phase now lets the motor help once the clutch alone could not bring the slip to `Ω0`
//! by `FAST_PHASE_DEADLINE_S` after the request; the wheel torque stays the tracked one.

mod common;

use common::run;
use powershift_control::paper::constants::{FAST_PHASE_DEADLINE_S, SHIFT_WATCHDOG_S};
use powershift_sim::Scenario;

fn small_demand_upshift(demand_nm: f64) -> Scenario {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/upshift.toml");
    let sets = [
        "road.grade_percent=0".to_string(),
        format!("demand.drive_torque_nm={demand_nm}"),
        "sim.duration_s=5".to_string(),
    ];
    Scenario::load(&path, &sets).unwrap()
}

#[test]
fn a_small_demand_upshift_locks_up_at_the_calibrated_rate_before_the_watchdog() {
    for demand in [800.0, 1500.0, 3000.0] {
        let sc = small_demand_upshift(demand);
        let (r, rows) = run(&sc);
        let m = r.shift.as_ref().unwrap();
        assert!(m.completed, "{demand}: {m:?}");
        assert!(
            rows.iter().all(|x| x.reason.name() != "shift-watchdog"),
            "{demand}: the watchdog ended the shift"
        );
        let duration = m.shift_duration_s.unwrap();
        assert!(duration < SHIFT_WATCHDOG_S, "{demand}: {duration} s");
        // The fast phase met its deadline: the smooth phase starts by then.
        let smooth = rows
            .iter()
            .find(|x| x.phase.name() == "inertia-smooth")
            .unwrap()
            .t_s;
        assert!(
            smooth <= sc.shift.unwrap().at_s + FAST_PHASE_DEADLINE_S,
            "{demand}: {smooth}"
        );
        // The lock-up comes through the forced phase at the calibrated slip rate Γ2,2, so that
        // its step is eq. TorqueDrop at that rate, not a clamp's.
        let rate = m.lockup_slip_rate_rad_s2.unwrap();
        let gamma_22 = sc.controller.gamma_22;
        assert!(
            (rate - gamma_22).abs() <= 0.3 * gamma_22.abs(),
            "{demand}: rate {rate}"
        );
        let step = m.lockup_torque_step_nm.unwrap();
        let predicted = m.lockup_torque_step_predicted_nm.unwrap();
        assert!(
            (step - predicted).abs() <= 0.1 * predicted.abs(),
            "{demand}: {step} vs {predicted}"
        );
        assert!(r.invariants.hold(), "{demand}: {:?}", r.invariants);
    }
}
