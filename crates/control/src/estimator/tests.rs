//! The estimator against analytic motions: constant accelerations, a load step, a lock-up, a
//! clutch that grips less than modelled, and noisy readings.

use super::*;

fn machine() -> MachineParams {
    MachineParams::wheel_loader_10t()
}

/// A small deterministic normal generator (xorshift64* and Box–Muller).
struct Noise(u64);

impl Noise {
    fn unit(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let v = self.0.wrapping_mul(0x2545_f491_4f6c_dd1d);
        ((v >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (u1, u2) = (self.unit(), self.unit());
        libm::sqrt(-2.0 * libm::log(u1)) * libm::cos(core::f64::consts::TAU * u2)
    }
}

fn noisy(sd_m: f64, sd_v: f64) -> EstimatorConfig {
    let mut c = EstimatorConfig::IDEAL;
    c.sensors[0].noise_rad_s = sd_m;
    c.sensors[1].noise_rad_s = sd_v;
    c
}

/// Both clutches slipping under constant torques: the true accelerations, `eta R c` at the
/// wheels (power flowing forward).
fn slipping_accel(p: &MachineParams, u: &Inputs, load: f64, gain: [f64; 2]) -> (f64, f64) {
    let r = [p.total_ratio(Gear::First), p.total_ratio(Gear::Second)];
    let t_c = [gain[0] * u.capacity_nm[0], gain[1] * u.capacity_nm[1]];
    let a_m = (u.motor_nm - t_c[0] - t_c[1]) / p.j_m_kg_m2;
    let a_v = (p.eta * (r[0] * t_c[0] + r[1] * t_c[1]) - load) / p.j_v_kg_m2();
    (a_m, a_v)
}

#[test]
fn constant_accelerations_are_estimated_exactly_from_exact_readings() {
    // Clutch 2 slipping forward at 400 N m (both slips positive), the motor at 500 N m, a load
    // of 6 kN m at the wheels: w_m and w_v are straight lines.
    let p = machine();
    let u = Inputs {
        motor_nm: 500.0,
        capacity_nm: [0.0, 400.0],
        brake_nm: 0.0,
    };
    let load = 6000.0;
    let (a_m, a_v) = slipping_accel(&p, &u, load, [1.0, 1.0]);
    let mut e = Estimator::new(
        &p,
        1e-3,
        EstimatorConfig::IDEAL,
        Coupling::Slipping,
        [0.0; 2],
    );
    let (wm0, wv0) = (200.0, 2.5);
    for k in 0..=2000 {
        let t = k as f64 * 1e-3;
        e.step(t, &u, Some(wm0 + a_m * t), Some(wv0 + a_v * t));
    }
    let x = e.estimate(&u);
    let r2 = p.total_ratio(Gear::Second);
    // (Where the load and the clutch's gain split the wheels' balance is not observable while
    // the clutch slips: only their effect, the acceleration, is.)
    assert!(
        (x.accel_v_rad_s2 - a_v).abs() < 1e-3,
        "{} vs {a_v}",
        x.accel_v_rad_s2
    );
    assert!(
        (x.accel_m_rad_s2 - a_m).abs() < 1e-2,
        "{} vs {a_m}",
        x.accel_m_rad_s2
    );
    assert!((x.slip_rate_rad_s2[1] - (a_m - r2 * a_v)).abs() < 0.05);
    assert!((x.omega_m_rad_s - (wm0 + 2.0 * a_m)).abs() < 1e-6);
}

#[test]
fn a_load_step_in_gear_is_learnt_within_a_fraction_of_a_second() {
    // Gear 1 stuck, the motor at 400 N m; the road load steps from 4 to 7 kN m at 1 s (a
    // grade). In the 1-DOF mode `(J_v + eta J_m R²) w_v' = eta R T_m - T_L`.
    let p = machine();
    let r1 = p.total_ratio(Gear::First);
    let j_eq = p.j_v_kg_m2() + p.eta * p.j_m_kg_m2 * r1 * r1;
    let u = Inputs {
        motor_nm: 400.0,
        capacity_nm: [1500.0, 0.0],
        brake_nm: 0.0,
    };
    let accel = |load: f64| (p.eta * r1 * u.motor_nm - load) / j_eq;
    let cfg = noisy(0.2, 0.005);
    let mut e = Estimator::new(&p, 1e-3, cfg, Coupling::Locked(Gear::First), [0.0; 2]);
    let mut n = Noise(7);
    let mut wv = 2.0;
    let mut settled_at = None;
    for k in 0..=3000 {
        let t = k as f64 * 1e-3;
        let load = if t < 1.0 { 4000.0 } else { 7000.0 };
        if k > 0 {
            wv += accel(load) * 1e-3;
        }
        e.step(
            t,
            &u,
            Some(r1 * wv + 0.2 * n.normal()),
            Some(wv + 0.005 * n.normal()),
        );
        let x = e.estimate(&u);
        if t > 1.0 && settled_at.is_none() && (x.load_nm - 7000.0).abs() < 300.0 {
            settled_at = Some(t - 1.0);
        }
        if t > 0.9 && t < 1.0 {
            assert!((x.load_nm - 4000.0).abs() < 300.0, "before: {}", x.load_nm);
        }
        if t > 1.6 {
            assert!(
                (x.load_nm - 7000.0).abs() < 300.0,
                "after: {} at {t}",
                x.load_nm
            );
            // The motor speed follows the gear: w_m = R_1 w_v exactly in this mode.
            assert_eq!(x.omega_m_rad_s, r1 * x.omega_v_rad_s);
        }
    }
    let settled = settled_at.expect("the load step is learnt");
    assert!(settled < 0.3, "{settled} s");
}

#[test]
fn a_lock_up_switches_the_model_without_a_jump_in_the_speeds() {
    // Clutch 2 slipping down to zero slip at -10 rad/s^2, then stuck: the estimate of w_v is
    // continuous through the switch and w_m = R_2 w_v after it.
    let p = machine();
    let r2 = p.total_ratio(Gear::Second);
    let cfg = noisy(0.2, 0.005);
    let mut e = Estimator::new(&p, 1e-3, cfg, Coupling::Slipping, [0.0; 2]);
    let c2 = 450.0;
    let load = 0.9 * r2 * c2 - 0.0;
    // Wheels steady (the clutch's drive equals the load); the motor falls at 10 rad/s^2
    // relative to the gear: T_m = c2 - 10 J_m.
    let u = Inputs {
        motor_nm: c2 - 10.0 * p.j_m_kg_m2,
        capacity_nm: [0.0, c2],
        brake_nm: 0.0,
    };
    let wv = 4.0;
    let mut n = Noise(11);
    let mut last_wv = None;
    for k in 0..=1000 {
        let t = k as f64 * 1e-3;
        let slip = (5.0 - 10.0 * t).max(0.0);
        if slip == 0.0 && e.coupling() == Coupling::Slipping {
            let before = e.estimate(&u).omega_v_rad_s;
            e.set_coupling(Coupling::Locked(Gear::Second));
            let after = e.estimate(&u).omega_v_rad_s;
            assert!((after - before).abs() < 0.01, "{before} -> {after}");
        }
        let locked_u = Inputs {
            motor_nm: load / (0.9 * r2),
            ..u
        };
        let uu = if slip > 0.0 { u } else { locked_u };
        e.step(
            t,
            &uu,
            Some(r2 * wv + slip + 0.2 * n.normal()),
            Some(wv + 0.005 * n.normal()),
        );
        let x = e.estimate(&uu);
        if let Some(l) = last_wv {
            let jump: f64 = x.omega_v_rad_s - l;
            assert!(jump.abs() < 0.01, "w_v jumps by {jump} at {t}");
        }
        last_wv = Some(x.omega_v_rad_s);
        if t > 0.6 {
            assert_eq!(x.slip_rad_s[1], x.omega_m_rad_s - r2 * x.omega_v_rad_s);
            assert!(x.slip_rad_s[1].abs() < 1e-9);
            assert!((x.omega_v_rad_s - wv).abs() < 0.01);
        }
    }
}

#[test]
fn a_clutch_that_grips_less_than_modelled_is_found_while_it_slips() {
    // Clutch 2 transmits 80 % of its modelled capacity; the road load is known from before
    // (learnt in gear), and the gain error converges to -0.2.
    let p = machine();
    let u = Inputs {
        motor_nm: 450.0,
        capacity_nm: [0.0, 500.0],
        brake_nm: 0.0,
    };
    let load = 5000.0;
    let (a_m, a_v) = slipping_accel(&p, &u, load, [1.0, 0.8]);
    let cfg = noisy(0.2, 0.005);
    let mut e = Estimator::new(&p, 1e-3, cfg, Coupling::Slipping, [0.0; 2]);
    // The load as learnt in gear: start the filter with it.
    e.x[LOAD] = load;
    e.primed = true;
    e.p = [[0.0; N]; N];
    e.p[W_M][W_M] = 0.01;
    e.p[W_V][W_V] = 1e-6;
    e.p[LOAD][LOAD] = 200.0 * 200.0;
    e.p[D_M][D_M] = 10.0;
    e.p[G[0]][G[0]] = 0.09;
    e.p[G[1]][G[1]] = 0.09;
    let (wm0, wv0) = (250.0, 3.0);
    e.x[W_M] = wm0;
    e.x[W_V] = wv0;
    let mut n = Noise(3);
    let mut found_at = None;
    for k in 1..=600 {
        let t = k as f64 * 1e-3;
        e.step(
            t,
            &u,
            Some(wm0 + a_m * t + 0.2 * n.normal()),
            Some(wv0 + a_v * t + 0.005 * n.normal()),
        );
        let g = e.estimate(&u).gain[1];
        let sd = e.gain_error().1[1];
        if found_at.is_none() && (g - 0.8).abs() < 3.0 * sd {
            found_at = Some(t);
        }
        if t > 0.3 {
            // Within three of its own standard deviations, which is what the road load's
            // uncertainty leaves: `sd_g = sd_L / (eta R_2 c_2)`.
            assert!((g - 0.8).abs() < 3.0 * sd, "gain {g} ± {sd} at {t}");
            assert!(sd < 0.05, "{sd}");
        }
    }
    assert!(found_at.expect("the gain is found") < 0.2);
}

#[test]
fn its_slip_rate_is_far_less_noisy_than_a_filtered_difference() {
    // The default pickups' noise (0.2 rad/s motor, 0.005 rad/s wheels) on a slipping clutch 2
    // at constant torques: the estimator's slip-rate error against the 20 ms filtered
    // difference the controller used before.
    let p = machine();
    let r2 = p.total_ratio(Gear::Second);
    let u = Inputs {
        motor_nm: 420.0,
        capacity_nm: [0.0, 450.0],
        brake_nm: 0.0,
    };
    let (a_m, a_v) = slipping_accel(&p, &u, 6000.0, [1.0, 1.0]);
    let truth = a_m - r2 * a_v;
    let mut e = Estimator::new(&p, 1e-3, noisy(0.2, 0.005), Coupling::Slipping, [0.0; 2]);
    let mut diff = crate::estimate::RateEstimator::new(0.01);
    let mut n = Noise(5);
    let (mut se, mut sd, mut count) = (0.0, 0.0, 0.0);
    for k in 0..=2000 {
        let t = k as f64 * 1e-3;
        let wm = 220.0 + a_m * t + 0.2 * n.normal();
        let wv = 3.0 + a_v * t + 0.005 * n.normal();
        e.step(t, &u, Some(wm), Some(wv));
        let rd = diff.update(t, wm - r2 * wv);
        if t > 0.5 {
            let x = e.estimate(&u);
            se += (x.slip_rate_rad_s2[1] - truth).powi(2);
            sd += (rd - truth).powi(2);
            count += 1.0;
        }
    }
    let (rms_e, rms_d) = (libm::sqrt(se / count), libm::sqrt(sd / count));
    // Well below the rates the controller tracks (|Γ2,2| = 10 rad/s^2), and several times
    // below the difference's.
    assert!(rms_e < 5.0, "estimator {rms_e} rad/s^2");
    assert!(
        rms_e < rms_d / 5.0,
        "estimator {rms_e} against difference {rms_d}"
    );
}
