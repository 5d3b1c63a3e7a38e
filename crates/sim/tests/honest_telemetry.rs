//! `demand_tracked_nm` in gear is what the controller really tracks: at the motor's power limit
//! the drive law saturates, and the telemetry reports the bounded torque and why.
//!
//! The physics (docs/model.md): in gear `k`, clutch stuck, `T_d = η R_k (T_m - J_m R_k ω̇_v)`
//! while driving. Above the corner speed the motor gives at most `P_max / ω_m` with
//! `ω_m = R_k ω_v`, so in steady state `T_d = η P_max / ω_v`, the same in both gears. The speed
//! settles where that balances the road, `η P_max / ω_v = T_v(v)` with
//! `T_v = r (f_r m g cos a + m g sin a + ½ ρ c_w A v²)`, `a = atan(grade / 100)`, `v = r ω_v`.
//!
//! Physical failures this guards against: a telemetry that says the demand is tracked while
//! the motor's power delivers a third less (issue 19: 6.8 of 10 kN·m on the upshift's road,
//! with no reason), one that reports a bound the wheels do not get, and a reason that names
//! the torque limit where the power limit bounds.
mod common;
use common::*;

/// Gear 2 from 9 m/s up 10 % against a 10 kN·m demand, no shift: above the corner speed, the
/// motor's power cannot carry the demand, and the machine settles at the power balance.
const STEADY_GEAR_2: &str = r#"
name = "steady-power-bound"
[machine]
preset = "wheel-loader-10t"
[road]
grade_percent = 10.0
rolling_resistance = 0.02
[start]
speed_m_s = 9.0
gear = 2
[demand]
drive_torque_nm = 10000.0
[controller]
kind = "paper"
period_s = 0.001
[sim]
duration_s = 120.0
"#;

/// The wheel speed at which `η P_max / ω_v` equals the road's resistance \[rad/s\], by
/// bisection (the resistance grows and the power's torque falls with speed).
fn balance_speed(sc: &powershift_sim::Scenario, grade_percent: f64, f_r: f64) -> f64 {
    let p = &sc.machine;
    let a = (grade_percent / 100.0).atan();
    let m_g = p.mass_kg * p.gravity_m_s2;
    let r = p.wheel_radius_m;
    let excess = |w: f64| {
        let v = r * w;
        let road = r
            * (f_r * m_g * a.cos()
                + m_g * a.sin()
                + 0.5 * p.air_density_kg_m3 * p.drag_coefficient * p.frontal_area_m2 * v * v);
        p.eta * p.motor_power_max_w / w - road
    };
    let (mut lo, mut hi) = (1.0, 100.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if excess(mid) > 0.0 {
            lo = mid
        } else {
            hi = mid
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn at_the_power_limit_in_gear_the_tracked_demand_is_what_the_power_delivers() {
    let sc = scenario(STEADY_GEAR_2);
    let (summary, rows) = run(&sc);
    let p = &sc.machine;
    let last = rows.last().unwrap();
    // The machine is in gear 2 at the power balance's speed (0.1 % of it: 120 s is many of
    // the machine's time constants under a power limit, the residual acceleration tiny).
    assert_eq!(last.gear, 2);
    let w_ss = balance_speed(&sc, 10.0, 0.02);
    assert!(
        (last.omega_v_rad_s - w_ss).abs() <= 1e-3 * w_ss,
        "ω_v {} against the balance's {w_ss}",
        last.omega_v_rad_s
    );
    // Power and torque limits, the state well above the corner speed.
    let omega_m = p.total_ratio(powershift_plant::Gear::Second) * last.omega_v_rad_s;
    assert!(omega_m * p.motor_torque_max_nm > 1.2 * p.motor_power_max_w);
    for row in rows.iter().filter(|r| r.t_s >= 100.0) {
        // Delivered: the power balance, `η P_max / ω_v` (0.1 %: the residual acceleration's
        // inertia term `J_m R ω̇_v` and the motor's lag are below it).
        let by_power = p.eta * p.motor_power_max_w / row.omega_v_rad_s;
        assert!(
            (row.drive_torque_nm - by_power).abs() <= 1e-3 * by_power,
            "t {}: delivered {} against η P_max / ω_v = {by_power}",
            row.t_s,
            row.drive_torque_nm
        );
        assert!(row.drive_torque_nm < 0.8 * row.drive_torque_demand_nm);
        // Reported: what is delivered (0.1 %), with the power limit as the reason.
        assert!(
            (row.demand_tracked_nm - row.drive_torque_nm).abs() <= 1e-3 * row.drive_torque_nm,
            "t {}: tracked {} against delivered {}",
            row.t_s,
            row.demand_tracked_nm,
            row.drive_torque_nm
        );
        assert_eq!(
            row.reason.name(),
            "demand-bounded-by-motor-power",
            "t {}",
            row.t_s
        );
    }
    // The summary names the bound, from when the power limit was first reached on.
    let e = summary
        .reasons
        .iter()
        .find(|e| e.reason == "demand-bounded-by-motor-power")
        .expect("the summary names the power bound");
    let first = rows
        .iter()
        .find(|r| r.reason.name() == "demand-bounded-by-motor-power")
        .unwrap();
    assert_eq!(e.first_t_s, first.t_s);
}

#[test]
fn below_the_power_limit_the_demand_is_tracked_and_no_bound_is_named() {
    // The same road and gear with a demand the power carries at the speed it settles at:
    // `η P_max / ω_v` above the road's resistance, so the machine is bounded nowhere before
    // the end of the run, and the demand is reported as tracked.
    let sc = scenario_with(
        STEADY_GEAR_2,
        &["demand.drive_torque_nm=6000", "sim.duration_s=5"],
    );
    let (summary, rows) = run(&sc);
    for row in rows.iter().filter(|r| r.t_s >= 1.0) {
        let by_power = sc.machine.eta * sc.machine.motor_power_max_w / row.omega_v_rad_s;
        assert!(
            by_power > 1.05 * 6000.0,
            "the case is below the power limit"
        );
        assert_eq!(row.demand_tracked_nm, 6000.0, "t {}", row.t_s);
    }
    assert!(
        summary
            .reasons
            .iter()
            .all(|e| !e.reason.starts_with("demand-bounded")),
        "{:?}",
        summary.reasons
    );
}

/// Issue 19's power-bounded upshift (`upshift.toml` up 20 % at 1.7 m/s against 15 989 N·m): the
/// torque phase bounds the tracked demand, and on its way back to the demand (held while the
/// slip nears zero, then along a ramp after the lock-up) it stayed at 15.0 of 16.0 kN·m through
/// the inertia phase with no reason given. Wherever the tracked demand is below the demand, a
/// reason now says why.
#[test]
fn in_a_bounded_shift_a_tracked_demand_below_the_demand_always_has_a_reason() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let sets = [
        "road.grade_percent=20".to_string(),
        "demand.drive_torque_nm=15989".to_string(),
        "start.speed_m_s=1.7".to_string(),
    ];
    let sc = powershift_sim::Scenario::load(&dir.join("upshift.toml"), &sets).unwrap();
    let (r, rows) = run(&sc);
    assert!(r.shift.as_ref().is_some_and(|s| s.completed));
    let below: Vec<_> = rows
        .iter()
        .filter(|x| x.demand_tracked_nm < x.drive_torque_demand_nm - 1e-6)
        .collect();
    assert!(!below.is_empty(), "the torque phase bounds this demand");
    for x in &below {
        assert_ne!(
            x.reason.name(),
            "",
            "at {} s: {} of {} N·m tracked with no reason",
            x.t_s,
            x.demand_tracked_nm,
            x.drive_torque_demand_nm
        );
    }
    assert!(
        below
            .iter()
            .any(|x| x.reason.name() == "demand-returning-after-bound")
    );
}
