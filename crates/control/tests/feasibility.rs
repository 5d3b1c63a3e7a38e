//! The feasibility function against limits derived by hand from the preset's parameters
//! (`MachineParams::wheel_loader_10t`): `η R_k T_max`, the motor's power at the gear's speed,
//! its speed limit, the clutch capacity, and the torque phase's power balance.

use powershift_control::feasibility::{Bound, Feasibility, Manoeuvre, State, feasibility, of};
use powershift_plant::{Gear, MachineParams};

fn preset() -> MachineParams {
    MachineParams::wheel_loader_10t()
}

/// The limit `limit` is trackable and 1 N·m above it is not, with `bound` named.
fn pin(p: &MachineParams, w: f64, m: Manoeuvre, limit: f64, bound: Bound) {
    let at = of(p, w, m, limit);
    assert!(at.trackable, "{m:?} at {w} rad/s, {limit} N m: {at:?}");
    assert_eq!(at.bound, Bound::None);
    assert_eq!(at.limit, bound, "{m:?} at {w} rad/s");
    assert!(
        (at.max_demand_nm - limit).abs() <= 1e-9 * limit,
        "{m:?} at {w} rad/s: {} against {limit} by hand",
        at.max_demand_nm
    );
    let above = of(p, w, m, limit + 1.0);
    assert!(
        !above.trackable,
        "{m:?}: {} N m above the limit",
        limit + 1.0
    );
    assert_eq!(above.bound, bound);
    assert_eq!(above.limit, bound);
}

#[test]
fn in_gear_at_low_speed_the_gear_s_static_capacity_bounds() {
    let p = preset();
    // Below gear 1's corner speed P_max / (R_1 T_max) = 120 kW / (57.70 · 1000 N m) = 2.08 rad/s
    // the torque limit binds: η R_1 T_max = 0.9 · 3.74 · 15.429 · 1000 = 51 935 N m.
    let r1 = p.i_1 * p.i_final;
    let r2 = p.i_2 * p.i_final;
    let w = 1.0;
    assert!(w < p.motor_power_max_w / (r1 * p.motor_torque_max_nm));
    let g1 = p.eta * r1 * p.motor_torque_max_nm;
    assert!((g1 - 51_935.0).abs() < 1.0);
    pin(&p, w, Manoeuvre::Stay(Gear::First), g1, Bound::MotorTorque);
    // Gear 2: η R_2 T_max = 20 829 N m (its corner is at 5.18 rad/s).
    let g2 = p.eta * r2 * p.motor_torque_max_nm;
    assert!((g2 - 20_829.0).abs() < 1.0);
    pin(&p, w, Manoeuvre::Stay(Gear::Second), g2, Bound::MotorTorque);
}

#[test]
fn in_gear_above_the_corner_the_motor_s_power_bounds() {
    let p = preset();
    // T_d* ω_v ≤ η P_max: at 5 rad/s (3.1 m/s), 0.9 · 120 kW / 5 rad/s = 21 600 N m in either
    // gear; gear 2's torque limit (20 829 N m) is lower there, gear 1's (51 935 N m) is not.
    let w = 5.0;
    let power = p.eta * p.motor_power_max_w / w;
    assert!((power - 21_600.0).abs() < 1e-6);
    pin(
        &p,
        w,
        Manoeuvre::Stay(Gear::First),
        power,
        Bound::MotorPower,
    );
    let g2 = p.eta * p.i_2 * p.i_final * p.motor_torque_max_nm;
    pin(&p, w, Manoeuvre::Stay(Gear::Second), g2, Bound::MotorTorque);
    // At 6 rad/s gear 2 is past its corner too: 18 000 N m.
    let w = 6.0;
    pin(
        &p,
        w,
        Manoeuvre::Stay(Gear::Second),
        p.eta * p.motor_power_max_w / w,
        Bound::MotorPower,
    );
}

#[test]
fn past_the_motor_s_speed_limit_nothing_is_trackable() {
    let p = preset();
    // Gear 1 turns the motor at R_1 ω_v: its speed limit 418.9 rad/s is reached at 7.26 rad/s
    // (4.46 m/s), where gear 2 is at 174 rad/s.
    let r1 = p.i_1 * p.i_final;
    let w_limit = p.motor_speed_max_rad_s / r1;
    assert!((w_limit * p.wheel_radius_m - 4.46).abs() < 0.01);
    let above = w_limit * (1.0 + 1e-9);
    for m in [
        Manoeuvre::Stay(Gear::First),
        Manoeuvre::Upshift,
        Manoeuvre::Downshift,
    ] {
        for d in [0.0, 100.0, -100.0] {
            let f = of(&p, above, m, d);
            assert!(!f.trackable, "{m:?}");
            assert_eq!((f.bound, f.limit), (Bound::MotorSpeed, Bound::MotorSpeed));
            assert_eq!(f.max_demand_nm, 0.0);
        }
        // Just below it the gear carries a small demand.
        assert!(of(&p, w_limit * (1.0 - 1e-9), m, 100.0).trackable, "{m:?}");
    }
    // Gear 2 alone is far from its speed limit there; backwards the same limits hold.
    assert!(of(&p, above, Manoeuvre::Stay(Gear::Second), 100.0).trackable);
    assert_eq!(
        of(&p, -above, Manoeuvre::Stay(Gear::First), 100.0).bound,
        Bound::MotorSpeed
    );
}

#[test]
fn a_clutch_weaker_than_the_motor_bounds_by_its_capacity() {
    // The preset's clamp capacity (1500 N m) is above the motor's torque limit, so it never
    // binds; a 600 N m clutch with a static peak of 1.5 does.
    let p = MachineParams {
        clutch_capacity_max_nm: 600.0,
        static_kinetic_ratio: 1.5,
        ..preset()
    };
    let r1 = p.i_1 * p.i_final;
    let r2 = p.i_2 * p.i_final;
    let w = 1.0;
    // Locked in gear 1: σ C_max = 900 N m < T_max, so η R_1 · 900.
    pin(
        &p,
        w,
        Manoeuvre::Stay(Gear::First),
        p.eta * r1 * 1.5 * 600.0,
        Bound::ClutchCapacity,
    );
    // Through a shift clutch 2 slips and holds only its kinetic capacity: η R_2 · 600.
    for m in [Manoeuvre::Upshift, Manoeuvre::Downshift] {
        pin(&p, w, m, p.eta * r2 * 600.0, Bound::ClutchCapacity);
    }
    // A clutch-2 friction gain of 2 lifts clutch 2 above the motor: the torque limit again.
    let strong = MachineParams {
        clutch2_gain: 2.0,
        ..p
    };
    pin(
        &strong,
        w,
        Manoeuvre::Upshift,
        p.eta * r2 * p.motor_torque_max_nm,
        Bound::MotorTorque,
    );
}

/// Wheel speed at the shift request of `scenarios/upshift.toml` with `road.grade_percent=20`,
/// `demand.drive_torque_nm=15989`, `start.speed_m_s=1.7`: the demand is tracked in gear 1 from
/// the start, so the vehicle accelerates at `(T_d* - T_res) / J_v` for the 0.5 s to the request.
/// `T_res = r m g (sin α + f_r cos α)` with `tan α = 0.2`, `f_r = 0.02`; the drag (about 1 N m at
/// 3.3 rad/s) is left out, 0.03 % of the net torque.
fn issue_example_request_speed(p: &MachineParams) -> f64 {
    let a = (0.2f64).atan();
    let t_res = p.wheel_radius_m * p.mass_kg * p.gravity_m_s2 * (a.sin() + 0.02 * a.cos());
    let accel = (15_989.0 - t_res) / p.j_v_kg_m2();
    1.7 / p.wheel_radius_m + accel * 0.5
}

#[test]
fn the_issue_s_uphill_upshift_is_bounded_by_the_torque_phase_s_power() {
    let p = preset();
    let r1 = p.i_1 * p.i_final;
    let r2 = p.i_2 * p.i_final;
    // The motor gives R_1 / (η R_2) times the wheel power in the torque phase: "≈ 2.8".
    let factor = r1 / (p.eta * r2);
    assert!((factor - 2.77).abs() < 0.01, "{factor}");
    let w = issue_example_request_speed(&p);
    assert!(
        (w * p.wheel_radius_m - 2.02).abs() < 0.01,
        "{} m/s",
        w * p.wheel_radius_m
    );
    let demand = 15_989.0;
    // The motor would need T_d* R_1 ω_v / (η R_2), about 145 kW at the request (151 kW at the end
    // of the handover, where the machine is faster), against its 120 kW.
    let needed_w = demand * r1 * w / (p.eta * r2);
    assert!(needed_w > p.motor_power_max_w);
    assert!((needed_w - 145_500.0).abs() < 1_000.0, "{needed_w} W");
    // The largest demand the power balance allows: η R_2 P_max / (R_1 ω_v), about 13.2 kN m.
    let max = p.eta * r2 * p.motor_power_max_w / (r1 * w);
    assert!((max - 13_190.0).abs() < 100.0, "{max}");
    let f = feasibility(
        &p,
        State {
            omega_v_rad_s: w,
            gear: Gear::First,
        },
        demand,
    );
    let up = f.shift();
    assert_eq!(up, f.upshift);
    assert!(!up.trackable);
    assert_eq!(up.bound, Bound::TorquePhasePower);
    assert!((up.max_demand_nm - max).abs() <= 1e-9 * max);
    pin(&p, w, Manoeuvre::Upshift, max, Bound::TorquePhasePower);
    // Either gear alone carries the demand: gear 1 at T_d* ω_v / η = 58 kW, gear 2 within its
    // η R_2 T_max = 20.8 kN m. Only the shift between them is bounded.
    assert!(f.present().trackable && f.stay[1].trackable);
    assert!(demand * w / p.eta < p.motor_power_max_w);
}

#[test]
fn the_shipped_upshift_can_be_tracked_and_is_limited_by_the_torque_phase() {
    // scenarios/upshift.toml: 10 kN m, request at 2.0 m/s; the torque phase needs
    // 10 000 · R_1 ω_v / (η R_2) = 90 kW of 120 kW.
    let p = preset();
    let r1 = p.i_1 * p.i_final;
    let r2 = p.i_2 * p.i_final;
    let w = 2.0 / p.wheel_radius_m;
    let needed_w = 10_000.0 * r1 * w / (p.eta * r2);
    assert!((needed_w - 90_100.0).abs() < 500.0, "{needed_w}");
    let f = of(&p, w, Manoeuvre::Upshift, 10_000.0);
    assert!(f.trackable);
    assert_eq!((f.bound, f.limit), (Bound::None, Bound::TorquePhasePower));
    let max = p.eta * r2 * p.motor_power_max_w / (r1 * w);
    assert!((f.max_demand_nm - max).abs() <= 1e-9 * max);
}

#[test]
fn a_braking_demand_goes_through_the_final_drive_the_other_way() {
    // While the wheels drive the gearbox the gain is R_k / η: the motor's torque limit allows
    // R_1 T_max / η = 64 118 N m of braking in gear 1 at 1 rad/s, its power P_max / (η ω_v).
    let p = preset();
    let r1 = p.i_1 * p.i_final;
    let torque = r1 * p.motor_torque_max_nm / p.eta;
    let f = of(&p, 1.0, Manoeuvre::Stay(Gear::First), -torque);
    assert!(f.trackable);
    assert_eq!(f.limit, Bound::MotorTorque);
    assert!((f.max_demand_nm - torque).abs() <= 1e-9 * torque);
    assert!(!of(&p, 1.0, Manoeuvre::Stay(Gear::First), -torque - 1.0).trackable);
    let w = 3.0;
    let power = p.motor_power_max_w / (p.eta * w);
    let f = of(&p, w, Manoeuvre::Stay(Gear::First), -power);
    assert!(f.trackable);
    assert_eq!(f.limit, Bound::MotorPower);
    assert!((f.max_demand_nm - power).abs() <= 1e-9 * power);
    assert!(!of(&p, w, Manoeuvre::Stay(Gear::First), -power - 1.0).trackable);
}

#[test]
fn feasibility_is_monotonic_in_the_demand() {
    let p = preset();
    let manoeuvres = [
        Manoeuvre::Stay(Gear::First),
        Manoeuvre::Stay(Gear::Second),
        Manoeuvre::Upshift,
        Manoeuvre::Downshift,
    ];
    for k in 0..=16 {
        let w = -1.0 + 0.5 * f64::from(k);
        for m in manoeuvres {
            for sign in [1.0, -1.0] {
                let mut was: Option<Feasibility> = None;
                for j in 0..=600 {
                    let d = sign * 100.0 * f64::from(j);
                    let f = of(&p, w, m, d);
                    assert!(f.is_known() && f.max_demand_nm >= 0.0);
                    assert_eq!(f.trackable, d.abs() <= f.max_demand_nm, "{m:?} {w} {d}");
                    if let Some(prev) = was {
                        // Once untrackable, a larger demand stays so; the limit does not move.
                        assert!(
                            prev.trackable || !f.trackable,
                            "{m:?} at {w} rad/s, {d} N m"
                        );
                        if j > 1 {
                            assert_eq!(prev.max_demand_nm, f.max_demand_nm);
                            assert_eq!(prev.limit, f.limit);
                        }
                    }
                    was = Some(f);
                }
            }
        }
    }
}
