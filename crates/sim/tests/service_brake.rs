//! The service brake at the wheels against its analytic solutions.
//!
//! Physical failure this guards against: a brake that pushes instead of opposing the motion, one
//! that keeps braking through zero speed (the machine would reverse under it), one that cannot
//! hold the machine at standstill within its capacity, or one that holds beyond it, and brake
//! heat missing from (or counted twice in) the energy books.
mod common;
use common::*;
use powershift_control::Command;

const FLAT: &str = r#"
[machine]
preset = "wheel-loader-10t"
drag_coefficient = 0.0
[road]
grade_percent = 0.0
rolling_resistance = 0.02
[start]
speed_m_s = 5.0
gear = 2
[demand]
drive_torque_nm = 0.0
[controller]
kind = "hold"
period_s = 0.001
[sim]
duration_s = 2.5
"#;

const B_NM: f64 = 20_000.0;
const T_BRAKE_S: f64 = 0.1;

/// Clutches open, no motor torque, the brake commanded to `B_NM` from `T_BRAKE_S`.
fn brake_script(t: f64) -> Command {
    Command {
        motor_torque_nm: 0.0,
        capacity_nm: [0.0; 2],
        brake_nm: if t >= T_BRAKE_S - 1e-9 { B_NM } else { 0.0 },
    }
}

#[test]
fn a_coasting_machine_brakes_to_a_stop_as_the_lagged_coulomb_torque_gives_and_stays_stopped() {
    let sc = scenario(FLAT);
    let (r, rows) = run_scripted(&sc, brake_script);
    let m = &sc.machine;
    let j_v = m.mass_kg * m.wheel_radius_m.powi(2);
    let rolling = m.wheel_radius_m * 0.02 * m.mass_kg * m.gravity_m_s2;
    let theta = m.theta_b_s;
    let w0 = 5.0 / m.wheel_radius_m;
    // The brake's command is applied at the first sample at or after T_BRAKE_S.
    let t1 = rows.iter().find(|x| x.brake_cmd_nm > 0.0).unwrap().t_s;
    // J_v w' = -T_roll - b(t), b = B (1 - exp(-(t - t1)/theta)) from t1 on.
    let omega = |t: f64| {
        let tau = (t - t1).max(0.0);
        w0 - (rolling * t + B_NM * (tau - theta * (1.0 - (-tau / theta).exp()))) / j_v
    };
    let mut stopped_at = None;
    for row in &rows {
        let w = omega(row.t_s);
        if w > 1e-6 {
            assert!(
                (row.omega_v_rad_s - w).abs() < 1e-8,
                "t = {}: {} vs {w}",
                row.t_s,
                row.omega_v_rad_s
            );
            // Opposing the motion, at its lagged capacity.
            let b = B_NM * (1.0 - (-(row.t_s - t1).max(0.0) / theta).exp());
            assert!(
                (row.brake_torque_nm - b).abs() < 1e-6 * B_NM,
                "t = {}",
                row.t_s
            );
        } else if w < -1e-6 {
            // Past the analytic stop: held at exactly zero, never reversed by the brake.
            stopped_at.get_or_insert(row.t_s);
            assert_eq!(row.omega_v_rad_s, 0.0, "t = {}", row.t_s);
            assert_eq!(row.vehicle_accel_m_s2, 0.0);
        }
    }
    assert!(
        stopped_at.is_some_and(|t| t < 2.0),
        "stopped at {stopped_at:?}"
    );
    // The books: the kinetic energy the wheels lost went into the brake and the rolling
    // resistance (the open clutches and the motor, torque-free, take nothing).
    let e = &r.energy;
    let lost = 0.5 * j_v * w0 * w0;
    assert!(e.brake_heat_j > 0.0);
    assert!(
        (e.brake_heat_j + e.resistance_work_j - lost).abs() < 1e-6 * lost,
        "{e:?} against {lost} J"
    );
    assert!(r.energy_balance_rel_error < 1e-9, "{:?}", r.energy);
}

fn on_grade(grade: f64, brake_nm: f64) -> (f64, Vec<powershift_sim::recorder::TraceRow>) {
    let sc = scenario_with(
        FLAT,
        &[
            &format!("road.grade_percent={grade}"),
            "start.speed_m_s=0.0",
            "sim.duration_s=1.0",
        ],
    );
    let m = sc.machine;
    let (_, rows) = run_scripted(&sc, move |_| Command {
        motor_torque_nm: 0.0,
        capacity_nm: [0.0; 2],
        brake_nm,
    });
    let a = (grade / 100.0f64).atan();
    let w = m.mass_kg * m.gravity_m_s2 * m.wheel_radius_m;
    // Downhill pull minus what rolling resistance and brake can hold, at the wheels.
    let net = -w * a.sin() - w * 0.02 * a.cos() - brake_nm;
    (net / (m.mass_kg * m.wheel_radius_m.powi(2)), rows)
}

#[test]
fn the_brake_holds_a_machine_on_a_grade_within_its_capacity_and_lets_it_go_beyond() {
    // 20 % downhill: the grade pulls with 11.2 kN·m at the wheels.
    let (accel, rows) = on_grade(-20.0, 12_000.0);
    assert!(accel < 0.0);
    assert!(rows.iter().all(|x| x.omega_v_rad_s == 0.0));
    // The reaction it holds (opposing the forward pull: positive) is the grade's less the
    // rolling resistance's part.
    let last = rows.last().unwrap();
    assert!(last.brake_torque_nm > 0.0 && last.brake_torque_nm < 12_000.0);
    // With less than the grade's pull it rolls away at the analytic acceleration.
    let (accel, rows) = on_grade(-20.0, 6_000.0);
    assert!(accel > 0.0);
    for row in rows.iter().skip(1) {
        assert!(
            (row.omega_v_rad_s - accel * row.t_s).abs() < 1e-9,
            "t = {}",
            row.t_s
        );
        assert!((row.brake_torque_nm - 6_000.0).abs() < 1e-9);
    }
}

#[test]
fn a_brake_command_beyond_the_capacity_is_clipped_and_a_non_finite_one_refused() {
    let sc = scenario_with(FLAT, &["sim.duration_s=0.2"]);
    let (_, rows) = run_scripted(&sc, |_| Command {
        motor_torque_nm: 0.0,
        capacity_nm: [0.0; 2],
        brake_nm: 1e9,
    });
    let cap = sc.machine.brake_torque_max_nm;
    assert!(rows.iter().all(|x| x.brake_torque_nm <= cap));
    let mut rec = powershift_sim::recorder::MemoryRecorder::default();
    let mut c = Scripted {
        f: |t: f64| Command {
            motor_torque_nm: 0.0,
            capacity_nm: [0.0; 2],
            brake_nm: if t > 0.05 { f64::NAN } else { 0.0 },
        },
    };
    let e = powershift_sim::simulate_with(&sc, &mut c, &mut rec).unwrap_err();
    assert!(e.to_string().contains("brake"), "{e}");
}
