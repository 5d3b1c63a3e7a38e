//! Regression: the final drive created energy when power flowed back from the wheels.
//!
//! Physical failure: the paper's constant efficiency factor `T_d = eta i_f (i_1 T_c1 + i_2
//! T_c2)` makes the final-drive "loss" negative whenever the wheels drive the gearbox
//! (rolling back under gravity, coasting against the motor): the books still closed, but on
//! energy the final drive had made. The efficiency now follows the direction of the power
//! flow, `eta` forward and `1/eta` backward, so the final drive always dissipates.
mod common;
use common::*;
use powershift_control::Command;

#[test]
fn rolling_back_down_a_steep_grade_dissipates_in_the_final_drive() {
    let sc = scenario_with(
        UPHILL,
        &[
            "start.speed_m_s=0",
            "road.grade_percent=100",
            "demand.drive_torque_nm=0",
            "controller.kind=hold",
        ],
    );
    let (r, rows) = run(&sc);
    assert!(
        rows.last().unwrap().vehicle_speed_m_s < -1.0,
        "it rolls back"
    );
    assert!(r.energy.final_drive_loss_j > 0.0, "{:?}", r.energy);
    assert!(r.energy_balance_rel_error < 1e-4, "{:?}", r.energy);
}

#[test]
fn engine_braking_in_gear_goes_through_the_backward_efficiency() {
    // Flat road, no drag, a braking motor torque of -200 N m, clutch 1 clamped: the wheels
    // drive the motor against it, the power flows back, and the 1-DOF equation is
    // (J_v + J_m R_1^2 / eta) dw_v = T_m R_1 / eta - T_v.
    // (With zero motor torque the flow would be forward: the decelerating motor's inertia
    // pushes the wheels.)
    let t_m = -200.0;
    let sc = scenario_with(
        UPHILL,
        &[
            "road.grade_percent=0",
            "machine.drag_coefficient=0",
            "sim.duration_s=1.0",
        ],
    );
    let (r, rows) = run_scripted(&sc, |_| Command {
        motor_torque_nm: t_m,
        capacity_nm: [1500.0, 0.0],
        brake_nm: 0.0,
    });
    let m = &sc.machine;
    let r1 = m.i_1 * m.i_final;
    let t_v = m.wheel_radius_m * m.mass_kg * m.gravity_m_s2 * 0.02;
    let j_v = m.mass_kg * m.wheel_radius_m.powi(2);
    let accel = (t_m * r1 / m.eta - t_v) / (j_v + m.j_m_kg_m2 * r1 * r1 / m.eta);
    for row in &rows {
        let omega = 2.0 / m.wheel_radius_m + accel * row.t_s;
        assert!(
            (row.omega_v_rad_s - omega).abs() < 1e-9,
            "t = {}: {} vs {omega}",
            row.t_s,
            row.omega_v_rad_s
        );
        // The stuck clutch brakes the wheels: negative clutch and drive torque, through 1/eta.
        assert!(row.clutch_torque_nm[0] < 0.0);
        assert!(
            (row.drive_torque_nm - row.clutch_torque_nm[0] * r1 / m.eta).abs() < 1e-6,
            "t = {}: {} vs {}",
            row.t_s,
            row.drive_torque_nm,
            row.clutch_torque_nm[0] * r1 / m.eta
        );
    }
    assert!(r.energy.final_drive_loss_j > 0.0 && r.energy_balance_rel_error < 1e-4);
}
