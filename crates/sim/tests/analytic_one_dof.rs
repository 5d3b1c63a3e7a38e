//! Gear 1 engaged, constant motor torque: the 1-DOF equation of the paper against its
//! analytic solutions.
//!
//! Physical failure this guards against: a wrong reflected inertia (`eta J_m R_1²`), a wrong
//! torque gain through the final drive, or resistance with the wrong sign, any of which
//! changes the acceleration of the machine in gear.
mod common;
use common::*;
use powershift_control::Command;

const T_M: f64 = 200.0;

fn hold_command(_t: f64) -> Command {
    Command {
        motor_torque_nm: T_M,
        capacity_nm: [1500.0, 0.0],
        brake_nm: 0.0,
    }
}

#[test]
fn constant_torque_gives_the_paper_one_dof_acceleration_without_drag() {
    let sc = scenario_with(
        UPHILL,
        &["machine.drag_coefficient=0.0", "sim.duration_s=2.0"],
    );
    let (_, rows) = run_scripted(&sc, hold_command);
    let m = &sc.machine;
    // Paper, 1-DOF system in gear 1: (J_v + J_m i_1² i_f² eta) dw_v = T_m i_1 i_f eta - T_v.
    let r1 = m.i_1 * m.i_final;
    let alpha = (10.0f64 / 100.0).atan();
    let t_v = m.wheel_radius_m * m.mass_kg * m.gravity_m_s2 * (alpha.sin() + 0.02 * alpha.cos());
    let j_v = m.mass_kg * m.wheel_radius_m.powi(2);
    let accel = (T_M * r1 * m.eta - t_v) / (j_v + m.j_m_kg_m2 * r1 * r1 * m.eta);
    for row in &rows {
        let omega = 2.0 / m.wheel_radius_m + accel * row.t_s;
        assert!((row.omega_v_rad_s - omega).abs() < 1e-9, "t = {}", row.t_s);
        assert!(
            (row.omega_m_rad_s - r1 * omega).abs() < 1e-7,
            "w_m = R_1 w_v at t = {}",
            row.t_s
        );
        assert!(row.locked[0] && !row.locked[1]);
    }
}

/// Analytic solution of `J dw/dt = A - k w²` from `w0 < sqrt(A/k)`.
fn tanh_solution(a: f64, k: f64, j: f64, w0: f64, t: f64) -> f64 {
    let w_inf = (a / k).sqrt();
    w_inf * (t * (a * k).sqrt() / j + (w0 / w_inf).atanh()).tanh()
}

fn drag_error(max_step: f64) -> f64 {
    // Strong drag so that the quadratic term shapes the solution.
    let sc = scenario_with(
        UPHILL,
        &[
            "machine.drag_coefficient=5.0",
            "machine.frontal_area_m2=100.0",
            "machine.air_density_kg_m3=5.0",
            "controller.period_s=0.05",
            &format!("sim.max_step_s={max_step}"),
            "sim.duration_s=3.0",
        ],
    );
    let (_, rows) = run_scripted(&sc, hold_command);
    let m = &sc.machine;
    let r1 = m.i_1 * m.i_final;
    let alpha = (10.0f64 / 100.0).atan();
    let r = m.wheel_radius_m;
    let t_gr = r * m.mass_kg * m.gravity_m_s2 * (alpha.sin() + 0.02 * alpha.cos());
    let k = 0.5 * 5.0 * 5.0 * 100.0 * r.powi(3);
    let j = m.mass_kg * r * r + m.j_m_kg_m2 * r1 * r1 * m.eta;
    let a = T_M * r1 * m.eta - t_gr;
    rows.iter()
        .map(|row| (row.omega_v_rad_s - tanh_solution(a, k, j, 2.0 / r, row.t_s)).abs())
        .fold(0.0, f64::max)
}

#[test]
fn quadratic_drag_matches_the_tanh_solution_at_fourth_order() {
    let e1 = drag_error(0.05);
    let e2 = drag_error(0.025);
    assert!(e1 < 1e-5, "error at 50 ms steps: {e1}");
    let order = (e1 / e2).log2();
    assert!(order > 3.5, "observed order {order} ({e1} -> {e2})");
}
