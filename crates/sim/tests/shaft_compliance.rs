//! The compliant driveline against physics: the free two-mass oscillation against its analytic
//! solution, energy conserved without damping, the stuck-clutch torque law with the shaft, the
//! hybrid logic (stick/slip, standstill, power flow, events) with the extra states, and the
//! convergence of the compliant model to the rigid one as the stiffness grows.
//!
//! Physical failures these guard against: a shaft whose frequency or damping is not the one its
//! parameters give, a spring that creates or loses energy, a stuck clutch that carries the
//! rigid model's torque while the shaft twists, mode logic that reads the wheels where the
//! clutches see the gear side, and a compliant model that does not become the rigid one.
mod common;
use common::*;
use powershift_control::Command;
use powershift_plant::model::{
    HybridSystem, IDX_E_DAMPER, IDX_OMEGA_G, IDX_OMEGA_M, IDX_OMEGA_V, IDX_TWIST,
};
use powershift_plant::{
    ActuatorCommand, Gear, MachineParams, Plant, Road, ShaftGeometry, TorsionalMode,
};
use powershift_sim::integrator::{Stats, advance};

/// The 10 t loader with its compliant driveline, no road load and `eta = 1` (the efficiency
/// would switch between `eta` and `1/eta` with the sign of the oscillating power and make
/// the oscillator piecewise linear), damping `d`.
fn free_machine(d: f64) -> MachineParams {
    let mut p = ShaftGeometry::wheel_loader_10t().apply(&MachineParams::wheel_loader_10t());
    p.eta = 1.0;
    p.drag_coefficient = 0.0;
    p.shaft_damping_nm_s_per_rad = d;
    p
}

const FLAT_FREE: Road = Road {
    grade_percent: 0.0,
    rolling_resistance: 0.0,
};

/// Clutch 1 stuck, no motor torque, the shaft twisted by `phi0` at rest relative to the
/// vehicle; integrated for `t_end` at step `h`. Returns the twist sampled every `dt`.
fn free_oscillation(p: MachineParams, phi0: f64, t_end: f64, h: f64, dt: f64) -> Vec<[f64; 12]> {
    let mut plant = Plant::new(p, &FLAT_FREE).unwrap();
    let mut x = plant.initial_state(2.0, Gear::First);
    let cmd = ActuatorCommand {
        motor_torque_nm: 0.0,
        capacity_nm: [1500.0, 0.0],
        brake_nm: 0.0,
    };
    plant.start(0.0, &mut x, &cmd).unwrap();
    assert!(plant.modes().clutch[0].is_stuck());
    x[IDX_TWIST] = phi0;
    let mut out = vec![x];
    let mut stats = Stats::default();
    let n = (t_end / dt).round() as usize;
    for i in 0..n {
        let (t0, t1) = (i as f64 * dt, (i + 1) as f64 * dt);
        advance(&mut plant, &mut x, t0, t1, h, &mut stats, &mut |_, _, _| {}).unwrap();
        out.push(x);
    }
    assert!(plant.modes().clutch[0].is_stuck(), "clutch 1 stayed stuck");
    out
}

/// `φ(t)` of the damped oscillator released from `φ0` at rest.
fn analytic_twist(m: &TorsionalMode, phi0: f64, t: f64) -> f64 {
    let (wn, z) = (m.omega_n_rad_s, m.damping_ratio);
    let wd = m.omega_d_rad_s();
    (-z * wn * t).exp() * phi0 * ((wd * t).cos() + z * wn / wd * (wd * t).sin())
}

#[test]
fn free_two_mass_oscillation_has_the_analytic_frequency_decay_and_waveform() {
    let p = free_machine(
        ShaftGeometry::wheel_loader_10t()
            .apply(&MachineParams::wheel_loader_10t())
            .shaft_damping_nm_s_per_rad,
    );
    let m = TorsionalMode::of(&p, Gear::First).unwrap();
    // J_1 = J_g + J_m R_1^2 (eta = 1), J_2 = m r^2, written out from the parameters.
    let r1 = p.i_1 * p.i_final;
    let j1 = p.j_gear_kg_m2 + p.j_m_kg_m2 * r1 * r1;
    let j2 = p.mass_kg * p.wheel_radius_m * p.wheel_radius_m;
    let wn = (p.shaft_stiffness_nm_per_rad * (j1 + j2) / (j1 * j2)).sqrt();
    assert!((m.omega_n_rad_s - wn).abs() < 1e-12 * wn);
    let phi0 = 2e-3;
    let dt = 1e-3;
    let xs = free_oscillation(p, phi0, 3.0, 1e-3, dt);
    // Waveform against the analytic solution.
    let mut err: f64 = 0.0;
    for (i, x) in xs.iter().enumerate() {
        err = err.max((x[IDX_TWIST] - analytic_twist(&m, phi0, i as f64 * dt)).abs());
    }
    println!(
        "free oscillation, 1 ms step: max twist error {:.3e} of phi0",
        err / phi0
    );
    assert!(err < 1e-6 * phi0, "twist error {err:e}");
    // Frequency from the upward zero crossings (interpolated), decay from successive maxima.
    let tw: Vec<f64> = xs.iter().map(|x| x[IDX_TWIST]).collect();
    let mut ups = Vec::new();
    for i in 1..tw.len() {
        if tw[i - 1] < 0.0 && tw[i] >= 0.0 {
            ups.push((i as f64 - 1.0 + tw[i - 1] / (tw[i - 1] - tw[i])) * dt);
        }
    }
    let period = (ups[ups.len() - 1] - ups[0]) / (ups.len() - 1) as f64;
    let wd = 2.0 * std::f64::consts::PI / period;
    let rel_f = (wd - m.omega_d_rad_s()).abs() / m.omega_d_rad_s();
    println!(
        "damped frequency {wd:.6} rad/s measured, {:.6} analytic (rel {rel_f:.2e})",
        m.omega_d_rad_s()
    );
    assert!(rel_f < 1e-4);
    let peaks: Vec<(f64, f64)> = (1..tw.len() - 1)
        .filter(|&i| tw[i] > tw[i - 1] && tw[i] >= tw[i + 1] && tw[i] > 0.0)
        .map(|i| (i as f64 * dt, tw[i]))
        .collect();
    let (a, b) = (peaks[0], peaks[peaks.len() - 1]);
    let decay = (a.1 / b.1).ln() / (b.0 - a.0);
    let rel_d = (decay - m.decay_rate_per_s()).abs() / m.decay_rate_per_s();
    println!(
        "decay rate {decay:.5} 1/s measured, {:.5} analytic (rel {rel_d:.2e})",
        m.decay_rate_per_s()
    );
    assert!(rel_d < 1e-3);
    // No external torque: the momentum J_1 w_g + J_2 w_v is conserved.
    let mom = |x: &[f64; 12]| j1 * x[IDX_OMEGA_G] + j2 * x[IDX_OMEGA_V];
    let m0 = mom(&xs[0]);
    for x in &xs {
        assert!((mom(x) - m0).abs() < 1e-9 * m0, "momentum");
        assert!(
            (x[IDX_OMEGA_M] - r1 * x[IDX_OMEGA_G]).abs() < 1e-9,
            "w_m = R_1 w_g"
        );
    }
}

#[test]
fn free_oscillation_converges_at_fourth_order_in_the_step() {
    let p = free_machine(300.0);
    let m = TorsionalMode::of(&p, Gear::First).unwrap();
    let phi0 = 2e-3;
    let err = |h: f64| {
        let xs = free_oscillation(p, phi0, 1.0, h, 0.01);
        xs.iter()
            .enumerate()
            .map(|(i, x)| (x[IDX_TWIST] - analytic_twist(&m, phi0, i as f64 * 0.01)).abs())
            .fold(0.0, f64::max)
    };
    let e: Vec<f64> = [0.01, 0.005, 0.0025].iter().map(|h| err(*h)).collect();
    let orders: Vec<f64> = e.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
    println!("free oscillation errors {e:?}, observed orders {orders:?}");
    for q in orders {
        assert!((q - 4.0).abs() < 0.3, "order {q}");
    }
}

#[test]
fn undamped_shaft_conserves_energy_and_the_damper_heat_closes_the_books() {
    for d in [0.0, 3000.0] {
        let p = free_machine(d);
        let plant = Plant::new(p, &FLAT_FREE).unwrap();
        // At 0.5 ms RK4's energy error on the 16 rad/s oscillator is ~1e-11 of it over 5 s.
        let xs = free_oscillation(p, 2e-3, 5.0, 5e-4, 0.01);
        // The plant's books: kinetic (motor, gear side, vehicle) and spring energy plus the
        // damper's heat stay constant, to the rounding of the 17 kJ of the machine's motion.
        let e = |x: &[f64; 12]| plant.kinetic_energy_j(x) + plant.spring_energy_j(x);
        let e0 = e(&xs[0]);
        let spring0 = plant.spring_energy_j(&xs[0]);
        // The oscillation's own energy, written from the parameters: with the momentum
        // conserved it is the total less the motion of the centre of mass,
        // ½ J_eq (w_g - w_v)² + ½ k_s φ², held to RK4's truncation.
        let m = TorsionalMode::of(&p, Gear::First).unwrap();
        let e_rel = |x: &[f64; 12]| {
            let rate = x[IDX_OMEGA_G] - x[IDX_OMEGA_V];
            0.5 * m.j_eq_kg_m2 * rate * rate
                + 0.5 * p.shaft_stiffness_nm_per_rad * x[IDX_TWIST] * x[IDX_TWIST]
        };
        let (mut worst, mut worst_rel): (f64, f64) = (0.0, 0.0);
        for x in &xs {
            worst = worst.max((e(x) + x[IDX_E_DAMPER] - e0).abs());
            worst_rel = worst_rel.max((e_rel(x) + x[IDX_E_DAMPER] - spring0).abs());
        }
        println!(
            "d_s = {d}: books drift {:.3e} of the motion's {e0:.1} J; oscillation energy drift \
             {:.3e} of its initial {spring0:.4} J",
            worst / e0,
            worst_rel / spring0
        );
        assert!(worst < 1e-12 * e0, "d_s = {d}: drift {worst:e} J");
        assert!(
            worst_rel < 1e-9 * spring0,
            "d_s = {d}: drift {worst_rel:e} J"
        );
        let last = xs.last().unwrap();
        if d == 0.0 {
            assert_eq!(last[IDX_E_DAMPER], 0.0);
        } else {
            // The damper took most of the spring's energy over 5 s.
            assert!(last[IDX_E_DAMPER] > 0.9 * spring0);
        }
    }
}

/// The upshift scenario's text with a compliant driveline (the paper's controller).
fn compliant(text: &str, sets: &[&str]) -> powershift_sim::Scenario {
    let mut all = vec!["machine.driveline=\"compliant\""];
    all.extend_from_slice(sets);
    scenario_with(text, &all)
}

const UPSHIFT: &str = include_str!("../../../scenarios/upshift-compliant.toml");
const DOWNSHIFT: &str = include_str!("../../../scenarios/downshift-compliant.toml");

#[test]
fn stuck_clutch_carries_the_law_with_the_shaft_torque_as_its_load() {
    // T_ck = (T_m J_g + J_m R_k T_s) / (J_g + eta J_m R_k^2), the paper's eq. cp4_tc1_engage
    // with the gear side's inertia for J_v and the shaft torque for T_v, from the trace: each
    // clutch while it is stuck, the old gear's before the shift and the new gear's after it.
    // The paper's controller as it is (the plant's law does not depend on it): its rigid
    // model rings the shaft after the lock-up until the monitor's cross-check latches a limp
    // (docs/model.md), so the new gear alone is stuck for less than 0.5 s.
    for text in [UPSHIFT, DOWNSHIFT] {
        let sc = scenario_with(text, &["controller.shaft_damping=\"off\""]);
        let p = sc.machine;
        let (r, rows) = run(&sc);
        assert!(r.shift.unwrap().completed);
        let (mut n, mut back) = (0, 0);
        // The wheels driven, clear of the flow band. The flow's direction is the plant's
        // hybrid state (with its band's memory), which the trace does not carry: the law holds
        // to 1e-9 at the efficiency `e` of one direction, `eta` forward or `1/eta` back (the
        // two differ by 20 %; a motor braking the gear side while the shaft still drives the
        // wheels turns the flow back, as in the downshift's limp at 2.108 s).
        for (k, row) in rows.iter().flat_map(|w| {
            (0..2)
                .filter(|&k| w.locked[k] && !w.locked[1 - k] && w.drive_torque_nm > 500.0)
                .map(move |k| (k, w))
        }) {
            let rk = p.total_ratio(if k == 0 { Gear::First } else { Gear::Second });
            let rj = p.total_ratio(if k == 0 { Gear::Second } else { Gear::First });
            let ts = row.shaft.unwrap().torque_nm;
            let (tm, tj) = (row.motor_torque_nm, row.clutch_torque_nm[1 - k]);
            let jg = p.j_gear_kg_m2;
            // With the partner slipping: (J_g + e J_m R_k^2) a_g = e R_k T_m + e (R_j - R_k)
            // T_cj - T_s, T_ck = T_m - T_cj - J_m R_k a_g.
            let law = |e: f64| {
                let a_g =
                    (e * rk * tm + e * (rj - rk) * tj - ts) / (jg + e * p.j_m_kg_m2 * rk * rk);
                tm - tj - p.j_m_kg_m2 * rk * a_g
            };
            let tc = row.clutch_torque_nm[k];
            let close = |law: f64| (tc - law).abs() < 1e-9 * law.abs().max(1.0);
            let e = if close(law(p.eta)) {
                p.eta
            } else {
                back += 1;
                1.0 / p.eta
            };
            assert!(
                close(law(e)),
                "t = {}: {tc} vs {} (eta) or {} (1/eta)",
                row.t_s,
                law(p.eta),
                law(1.0 / p.eta)
            );
            if tj == 0.0 {
                let paper = (tm * jg + p.j_m_kg_m2 * ts * rk) / (jg + rk * rk * e * p.j_m_kg_m2);
                assert!((tc - paper).abs() < 1e-9 * paper.abs());
            }
            n += 1;
        }
        println!("{n} stuck samples, {back} with the flow back");
        // Most of them forward, as the shift's own demand drives the wheels.
        assert!(back < n / 4, "{back} of {n}");
        assert!(n > 500, "{n} stuck samples");
    }
}

#[test]
fn every_shipped_scenario_runs_on_the_compliant_driveline_with_closed_books() {
    // Standstill starts, holds, work cycles with automatic shifts and the driver, and the
    // power shifts: the hybrid logic (stick/slip of both clutches, standstill, the power-flow
    // band, event location) with the shaft's extra states.
    for name in [
        "upshift",
        "downshift",
        "standstill-start",
        "hold-uphill",
        "load-and-carry",
        "transport",
    ] {
        let text = std::fs::read_to_string(format!("../../scenarios/{name}.toml")).unwrap();
        // The work cycles and the downshift at a finer step: the paper's controller, whose
        // model is rigid, rings the shaft there (up to +-90 kN m in the cycles, docs/model.md;
        // 1.3 kJ of damper heat in the downshift), and at 1 ms RK4's truncation on the gear
        // side's 12 Hz mode is 1e-9 of the throughput
        // (`books_residual_is_the_integrators_fourth_order_truncation`).
        let fine = ["sim.max_step_s=2.5e-4"];
        let cycle = matches!(name, "load-and-carry" | "transport" | "downshift");
        let sc = compliant(&text, if cycle { &fine[..] } else { &[] });
        let (r, rows) = run(&sc);
        let shaft = r.energy.shaft.expect("compliant books");
        println!(
            "{name}: balance {:.2e}, spring {:.1} J, damper {:.1} J, {} events",
            r.energy_balance_rel_error,
            shaft.spring_energy_change_j,
            shaft.damper_heat_j,
            r.events.len()
        );
        assert!(r.energy_balance_rel_error < 1e-9, "{name}: {:?}", r.energy);
        assert!(shaft.damper_heat_j >= 0.0);
        assert!(rows.iter().all(|w| w.shaft.is_some()));
        if let Some(s) = r.shift {
            assert!(s.completed, "{name}: {:?}", s.incomplete_reason);
        }
        assert!(r.rk4_steps > 0 && r.samples == rows.len());
        if name == "standstill-start" {
            assert!(
                r.events.iter().any(|e| e.change == "start"),
                "{name}: {:?}",
                r.events
            );
        }
    }
}

#[test]
fn lock_up_times_converge_with_the_step_on_the_compliant_driveline() {
    let times = |h: f64| -> Vec<f64> {
        let sc = compliant(
            UPHILL,
            &["controller.period_s=0.01", &format!("sim.max_step_s={h}")],
        );
        let (r, _) = run_scripted(&sc, slip_and_lock_script);
        r.events.iter().map(|e| e.t_s).collect()
    };
    let reference = times(1e-5);
    assert!(reference.len() >= 4, "{reference:?}");
    let e: Vec<f64> = [0.005, 0.0025, 0.00125]
        .iter()
        .map(|h| {
            let t = times(*h);
            assert_eq!(t.len(), reference.len());
            t.iter()
                .zip(&reference)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
        })
        .collect();
    println!("compliant event-time errors {e:?}");
    assert!(e[1] < 1e-6 && e[2] < 1e-6, "{e:?}");
}

/// The scripted slip-and-lock run on a driveline of stiffness `k` times the preset's (the
/// damping scaled by `sqrt(k)`, so the damping ratio stays), or the rigid one with the gear
/// side's inertia added at the wheels. Returns the speeds at the end and the event times.
fn slip_and_lock(factor: Option<f64>, damping_exp: f64) -> (f64, f64, Vec<f64>) {
    let base = ShaftGeometry::wheel_loader_10t().apply(&MachineParams::wheel_loader_10t());
    let sets: Vec<String> = match factor {
        Some(f) => vec![
            "machine.driveline=\"compliant\"".into(),
            format!(
                "machine.shaft_stiffness_nm_per_rad={}",
                base.shaft_stiffness_nm_per_rad * f
            ),
            format!(
                "machine.shaft_damping_nm_s_per_rad={}",
                base.shaft_damping_nm_s_per_rad * f.powf(damping_exp)
            ),
            "sim.max_step_s=2e-5".into(),
        ],
        None => vec![
            format!("machine.j_wheels_kg_m2={}", base.j_gear_kg_m2),
            "sim.max_step_s=2e-5".into(),
        ],
    };
    let refs: Vec<&str> = sets.iter().map(String::as_str).collect();
    let sc = scenario_with(UPHILL, &refs);
    let (r, rows) = run_scripted(&sc, slip_and_lock_script);
    let last = rows.last().unwrap();
    (
        last.vehicle_speed_m_s,
        last.omega_m_rad_s,
        r.events.iter().map(|e| e.t_s).collect(),
    )
}

/// Errors against the rigid model at stiffness factors `factors`, damping `d_s f^exp`, and
/// their observed orders in `1/k`.
fn convergence(damping_exp: f64, factors: &[f64]) -> Vec<(Vec<f64>, Vec<f64>)> {
    let rigid = slip_and_lock(None, 0.0);
    let mut errs = Vec::new();
    for &f in factors {
        let c = slip_and_lock(Some(f), damping_exp);
        assert_eq!(
            c.2.len(),
            rigid.2.len(),
            "same events at x{f}: {:?} {:?}",
            c.2,
            rigid.2
        );
        let ev =
            c.2.iter()
                .zip(&rigid.2)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
        errs.push([(c.0 - rigid.0).abs(), (c.1 - rigid.1).abs(), ev]);
    }
    let names = ["final speed", "final motor speed", "event times"];
    let mut out = Vec::new();
    for (q, name) in names.iter().enumerate() {
        let e: Vec<f64> = errs.iter().map(|e| e[q]).collect();
        let orders: Vec<f64> = e
            .windows(2)
            .zip(factors.windows(2))
            .map(|(w, f)| (w[0] / w[1]).ln() / (f[1] / f[0]).ln())
            .collect();
        println!(
            "d_s x k^{damping_exp}: {name}: errors {e:?} at k x {factors:?}; observed order in \
             1/k {orders:?}"
        );
        out.push((e, orders));
    }
    out
}

#[test]
fn compliant_model_converges_to_the_rigid_one_as_the_stiffness_grows() {
    // The shaft passes a torque on as a second-order lag whose delay is 2 zeta / w_n. At the
    // preset's damping ratio (d_s ~ sqrt(k)) that is O(1/sqrt(k)): order one half in 1/k.
    // Every difference from the rigid model (speeds at the end, event times) follows it. (At a
    // fixed d_s the damping ratio falls as 1/sqrt(k) and the ringing after a torque step keeps
    // its amplitude: not a family that converges to the rigid model.)
    let factors = [16.0, 64.0, 256.0, 1024.0];
    for (exp, order) in [(0.5, 0.5)] {
        for (e, orders) in convergence(exp, &factors) {
            let last = orders[orders.len() - 1];
            assert!(
                (last - order).abs() < 0.15,
                "d_s x k^{exp}: orders {orders:?}"
            );
            assert!(e[e.len() - 1] < e[0]);
        }
    }
}

#[test]
fn a_compliant_start_at_steady_motion_does_not_ring() {
    // The shaft starts twisted to the steady motion's torque: with the command held, the
    // machine accelerates as one body, w_g = w_v throughout.
    // No air drag: its load grows with the speed, and the twist would follow it.
    let mut p = ShaftGeometry::wheel_loader_10t().apply(&MachineParams::wheel_loader_10t());
    p.drag_coefficient = 0.0;
    let road = Road {
        grade_percent: 10.0,
        rolling_resistance: 0.02,
    };
    let mut plant = Plant::new(p, &road).unwrap();
    let mut x = plant.initial_state(2.0, Gear::First);
    let cmd = ActuatorCommand {
        motor_torque_nm: 250.0,
        capacity_nm: [1500.0, 0.0],
        brake_nm: 0.0,
    };
    plant.start(0.0, &mut x, &cmd).unwrap();
    let t_s0 = plant.solution(0.0, &x).shaft_torque_nm;
    assert!(t_s0 > 0.0);
    let mut stats = Stats::default();
    let mut worst: f64 = 0.0;
    for i in 0..200 {
        let (a, b) = (i as f64 * 0.01, (i + 1) as f64 * 0.01);
        plant.apply_command(a, &cmd).unwrap();
        advance(
            &mut plant,
            &mut x,
            a,
            b,
            1e-3,
            &mut stats,
            &mut |_, _, _| {},
        )
        .unwrap();
        worst = worst.max((x[IDX_OMEGA_G] - x[IDX_OMEGA_V]).abs());
    }
    let mut dx = [0.0; 12];
    plant.derivatives(2.0, &x, &mut dx);
    assert!(worst < 1e-9, "relative speed {worst:e} rad/s");
    let _ = Command::default();
}

#[test]
fn the_robust_draw_varies_a_compliant_stiffness_and_leaves_rigid_draws_alone() {
    use powershift_sim::robust::{SplitMix64, Spread, draw};
    let rigid = scenario(include_str!("../../../scenarios/upshift.toml"));
    let comp = scenario(UPSHIFT);
    let k0 = comp.machine.shaft_stiffness_nm_per_rad;
    let no_shaft = Spread {
        shaft_stiffness_rel: 0.0,
        ..Spread::default()
    };
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for seed in 0..400 {
        let a = draw(&rigid, &Spread::default(), &mut SplitMix64::new(seed));
        let b = draw(&rigid, &no_shaft, &mut SplitMix64::new(seed));
        // A rigid machine's draws do not depend on the stiffness's spread.
        assert_eq!(a.machine, b.machine);
        assert_eq!(a.road, b.road);
        let c = draw(&comp, &Spread::default(), &mut SplitMix64::new(seed));
        // The compliant machine's other draws are the rigid one's; its stiffness moves by
        // at most 30 %, its damping and gear-side inertia not at all.
        assert_eq!(c.machine.j_m_kg_m2, a.machine.j_m_kg_m2);
        assert_eq!(c.machine.clutch2_gain, a.machine.clutch2_gain);
        assert_eq!(c.road, a.road);
        assert_eq!(
            c.machine.shaft_damping_nm_s_per_rad,
            comp.machine.shaft_damping_nm_s_per_rad
        );
        let r = c.machine.shaft_stiffness_nm_per_rad / k0;
        assert!((0.7..=1.3).contains(&r), "{r}");
        (lo, hi) = (lo.min(r), hi.max(r));
    }
    assert!(
        lo < 0.72 && hi > 1.28,
        "the draws cover the band: {lo} .. {hi}"
    );
}

#[test]
fn bad_driveline_input_names_the_key_the_value_and_the_rule() {
    let err = |sets: &[&str]| {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        powershift_sim::Scenario::from_toml_str(UPHILL, "test", &sets)
            .unwrap_err()
            .to_string()
    };
    let e = err(&["machine.driveline=\"soft\""]);
    assert!(e.contains("machine.driveline") && e.contains("soft"), "{e}");
    let e = err(&["machine.shaft_stiffness_nm_per_rad=-1"]);
    assert!(
        e.contains("shaft_stiffness_nm_per_rad` = -1 is outside the allowed range [0, 1000000000]"),
        "{e}"
    );
    let e = err(&["machine.shaft_damping_nm_s_per_rad=100"]);
    assert!(
        e.contains("shaft_damping_nm_s_per_rad` = 100") && e.contains("stiffness"),
        "{e}"
    );
    let e = err(&["machine.shaft_stiffness_nm_per_rad=5e5"]);
    assert!(e.contains("j_gear_kg_m2` = 0") && e.contains("> 0"), "{e}");
}

#[test]
fn books_residual_is_the_integrators_fourth_order_truncation() {
    // The downshift run compliant with the paper's rigid-model controller rings the shaft:
    // the residual of the energy books is RK4's global truncation, which falls as h^4 (a
    // bookkeeping or event error would not converge, or at a lower order).
    let text = std::fs::read_to_string("../../scenarios/downshift.toml").unwrap();
    let residual = |h: &str| {
        let sc = compliant(&text, &[&format!("sim.max_step_s={h}")]);
        let (r, _) = run(&sc);
        r.energy.residual_j.abs()
    };
    let e = [residual("1e-3"), residual("5e-4"), residual("2.5e-4")];
    for i in 0..2 {
        let order = (e[i] / e[i + 1]).log2();
        println!("order {order:.2} ({:.2e} J to {:.2e} J)", e[i], e[i + 1]);
        assert!((order - 4.0).abs() < 0.3, "{order}: {e:?}");
    }
}
