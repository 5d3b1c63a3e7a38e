//! The stuck clutch: the torque it carries (paper eq. cp4_tc1_engage), and no chatter or drift
//! when it is commanded to exactly that torque (notes section 1, Filippov pitfall).
//!
//! Physical failure this guards against: a lock test that only checks `|T_stuck| <= c`
//! without tolerance breaks away on rounding when a tracking controller commands exactly the
//! needed torque, and then chatters between stick and slip; a too loose tolerance would keep
//! a clutch stuck that must slip.
mod common;
use common::*;
use powershift_control::Command;

#[test]
fn stuck_torque_along_a_hold_run_is_eq_cp4_tc1_engage() {
    let sc = scenario(UPHILL);
    let (_, rows) = run(&sc);
    let m = &sc.machine;
    let r1 = m.i_1 * m.i_final;
    let j_v = m.mass_kg * m.wheel_radius_m.powi(2);
    for row in &rows {
        assert!(row.locked[0]);
        let (t_m, t_v) = (row.motor_torque_nm, row.resistance_torque_nm);
        let paper = (t_m * j_v + m.j_m_kg_m2 * t_v * r1) / (j_v + r1 * r1 * m.eta * m.j_m_kg_m2);
        assert!(
            (row.clutch_torque_nm[0] - paper).abs() < 1e-9 * paper.abs(),
            "t = {}",
            row.t_s
        );
        // And the drive torque is that clutch torque through gear 1 and the final drive.
        assert!((row.drive_torque_nm - m.eta * r1 * paper).abs() < 1e-8 * paper.abs());
    }
}

/// Motor torque that holds the machine at 2 m/s up 10 %: `eta R_1 T_m = T_v(2 m/s)`.
fn equilibrium_torque(sc: &powershift_sim::Scenario) -> f64 {
    let m = &sc.machine;
    let alpha = (10.0f64 / 100.0).atan();
    let v: f64 = 2.0;
    let t_v = m.wheel_radius_m
        * (m.mass_kg * m.gravity_m_s2 * (alpha.sin() + 0.02 * alpha.cos())
            + 0.5 * m.air_density_kg_m3 * m.drag_coefficient * m.frontal_area_m2 * v * v);
    t_v / (m.eta * m.i_1 * m.i_final)
}

#[test]
fn capacity_exactly_equal_to_the_needed_torque_neither_chatters_nor_drifts() {
    let sc = scenario(UPHILL);
    let t_m = equilibrium_torque(&sc);
    // In equilibrium dw_v = 0, so by eq. cp4_tc1_engage the clutch carries exactly T_m.
    let (r, rows) = run_scripted(&sc, |_| Command {
        motor_torque_nm: t_m,
        capacity_nm: [t_m, 0.0],
        brake_nm: 0.0,
    });
    assert!(r.lock_transitions.clutch1 <= 2, "{:?}", r.events);
    assert_eq!(r.lock_transitions.clutch1, 0, "{:?}", r.events);
    let last = rows.last().unwrap();
    assert!(
        (last.vehicle_speed_m_s - 2.0).abs() < 1e-9,
        "drift: {}",
        last.vehicle_speed_m_s
    );
    assert!(
        rows.iter()
            .all(|row| row.locked[0] && row.slip_rad_s[0] == 0.0)
    );
    assert!(r.friction_energy_j == 0.0);
}

#[test]
fn capacity_lowered_onto_the_needed_torque_through_the_actuator_lag_holds() {
    let sc = scenario(UPHILL);
    let t_m = equilibrium_torque(&sc);
    // Clamped at first, then commanded to exactly the needed torque: the capacity creeps down
    // onto it exponentially through theta_c and ends equal to it.
    let (r, rows) = run_scripted(&sc, |t| Command {
        motor_torque_nm: t_m,
        capacity_nm: [if t < 0.1 { 1500.0 } else { t_m }, 0.0],
        brake_nm: 0.0,
    });
    assert!(r.lock_transitions.clutch1 <= 2, "{:?}", r.events);
    let last = rows.last().unwrap();
    assert!(
        (last.capacity_nm[0] - t_m).abs() < 1e-9 * t_m,
        "capacity settled on the torque"
    );
    assert!((last.vehicle_speed_m_s - 2.0).abs() < 1e-6);
}

#[test]
fn capacity_a_little_below_the_needed_torque_breaks_away() {
    // The tolerance must not hide real slip: 1e-4 below the needed torque is a slipping clutch.
    let sc = scenario(UPHILL);
    let t_m = equilibrium_torque(&sc);
    let (r, rows) = run_scripted(&sc, |t| Command {
        motor_torque_nm: t_m,
        capacity_nm: [if t < 0.1 { t_m } else { t_m * (1.0 - 1e-4) }, 0.0],
        brake_nm: 0.0,
    });
    assert_eq!(r.lock_transitions.clutch1, 1, "{:?}", r.events);
    let last = rows.last().unwrap();
    assert!(
        !last.locked[0] && last.slip_rad_s[0] > 0.0,
        "the motor runs ahead of gear 1"
    );
}

#[test]
fn a_clutch_that_locks_up_and_then_must_carry_exactly_its_capacity_holds() {
    // Clutch 1 breaks away, locks up again by its slip crossing zero (a real lock-up event),
    // then the motor torque creeps up to the value at which the stuck clutch must carry
    // exactly its capacity (eq. cp4_tc1_engage = c): the Filippov boundary, approached
    // from inside. Drag is off so that the needed torque is constant.
    let sc = scenario_with(
        UPHILL,
        &["machine.drag_coefficient=0.0", "sim.duration_s=4.0"],
    );
    let m = sc.machine;
    let c = 150.0;
    let r1 = m.i_1 * m.i_final;
    let j_v = m.mass_kg * m.wheel_radius_m.powi(2);
    let alpha = (10.0f64 / 100.0).atan();
    let t_v = m.wheel_radius_m * m.mass_kg * m.gravity_m_s2 * (alpha.sin() + 0.02 * alpha.cos());
    // Invert eq. cp4_tc1_engage for T_m at T_c1 = c.
    let t_eq = (c * (j_v + r1 * r1 * m.eta * m.j_m_kg_m2) - m.j_m_kg_m2 * t_v * r1) / j_v;
    let (r, rows) = run_scripted(&sc, |t| {
        let (t_m, c1) = if t < 0.1 {
            (250.0, 1500.0)
        } else if t < 0.4 {
            (250.0, c)
        } else if t < 1.0 {
            (t_eq - 60.0, c)
        } else {
            (t_eq, c)
        };
        Command {
            motor_torque_nm: t_m,
            capacity_nm: [c1, 0.0],
            brake_nm: 0.0,
        }
    });
    let c1: Vec<_> = r
        .events
        .iter()
        .filter(|e| e.contact == "clutch1")
        .map(|e| e.change)
        .collect();
    assert_eq!(c1, ["break-away", "lock-up"], "{:?}", r.events);
    assert!(r.lock_transitions.clutch1 <= 2);
    let last = rows.last().unwrap();
    assert!(last.locked[0] && last.slip_rad_s[0] == 0.0);
    assert!(
        (last.clutch_torque_nm[0] / c - 1.0).abs() < 1e-9,
        "carries {}",
        last.clutch_torque_nm[0]
    );
}
