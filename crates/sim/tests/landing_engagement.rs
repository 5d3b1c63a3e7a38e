//! The landing engagement (`controller.engagement = "landing"`, `powershift_control::landing`)
//! on the shipped shifts, against the physics it claims and against the paper's engagement.
//!
//! Physical failures these guard against: a landing that reaches zero slip at a slip rate other
//! than the one planned (a lock-up step away from eq. TorqueDrop at `Γ2,2`), a bang that runs
//! into the lock-up (a step of the whole motor range), a bang or a landing that reverses a
//! loaded clutch's slip, and an engagement that is no faster than the paper's.
use powershift_sim::Scenario;
use powershift_sim::recorder::NullRecorder;
use powershift_sim::shift::ShiftMetrics;
use std::path::Path;

fn shipped(name: &str, sets: &[&str]) -> Scenario {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(name);
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Scenario::load(&p, &sets).unwrap()
}

fn shift_of(sc: &Scenario) -> ShiftMetrics {
    let r = powershift_sim::simulate(sc, &mut NullRecorder).unwrap();
    r.shift.expect("the scenario requests a shift")
}

/// Eq. TorqueDrop for the oncoming gear at slip rate `rate`.
fn torque_drop(sc: &Scenario, rate: f64) -> f64 {
    let m = &sc.machine;
    let g = sc.shift.unwrap().to_gear;
    let r = m.total_ratio(g);
    let j_v = m.j_v_kg_m2();
    r * m.eta * m.j_m_kg_m2 * j_v * rate / (j_v + m.j_m_kg_m2 * r * r * m.eta)
}

const LANDING: &str = "controller.engagement=\"landing\"";

#[test]
fn the_lockup_step_is_eq_torque_drop_at_the_planned_slip_rate() {
    for name in ["upshift.toml", "downshift.toml"] {
        for gamma in [-3.0, -10.0, -30.0] {
            let g = format!("controller.gamma_22={gamma}");
            let sc = shipped(name, &[LANDING, &g]);
            let m = shift_of(&sc);
            assert!(m.completed, "{name} {g}: {m:?}");
            let step = m.lockup_torque_step_nm.unwrap();
            let rate = m.lockup_slip_rate_rad_s2.unwrap();
            // The step is the one the slip rate at lock-up gives (eq. TorqueDrop)...
            let at_rate = torque_drop(&sc, rate);
            assert!(
                (step - at_rate).abs() <= 0.05 * at_rate.abs() + 1.0,
                "{name} {g}: step {step} vs eq. TorqueDrop at its rate {rate}: {at_rate}"
            );
            // ...and that rate is the planned one, Γ2,2, to the forced loop's settling.
            let planned = torque_drop(&sc, gamma);
            assert!(
                (step - planned).abs() <= 0.25 * planned.abs(),
                "{name} {g}: step {step} vs eq. TorqueDrop at Γ2,2: {planned}"
            );
        }
    }
}

#[test]
fn the_landing_beats_the_paper_at_the_same_lockup_rate_on_both_shifts() {
    // At Γ2,2 = -3 the step is under 1 % of the demand (eq. TorqueDrop: 78 N m of 10 kN m in
    // gear 2, 104 N m of 15 kN m in gear 1); ideal sensors at 1 ms and 10 ms, realistic at 1 ms.
    for name in ["upshift.toml", "downshift.toml"] {
        for extra in [
            vec![],
            vec!["controller.period_s=0.01"],
            vec!["sensors.preset=\"realistic\""],
        ] {
            let mut sets = vec!["controller.gamma_22=-3"];
            sets.extend(extra.iter().copied());
            let paper = shift_of(&shipped(name, &sets));
            sets.push(LANDING);
            let sc = shipped(name, &sets);
            let m = shift_of(&sc);
            let label = format!("{name} {sets:?}");
            assert!(m.completed, "{label}: {m:?}");
            assert_eq!(m.slip_reversals, 0, "{label}: {m:?}");
            let (d, d_paper) = (m.shift_duration_s.unwrap(), paper.shift_duration_s.unwrap());
            assert!(d < d_paper, "{label}: {d} s, the paper's {d_paper} s");
            if extra.is_empty() || extra[0].starts_with("controller.period_s") {
                let demand = sc.demand.value(m.shift_start_s);
                let step = m.lockup_torque_step_nm.unwrap().abs();
                assert!(step <= 0.01 * demand, "{label}: |step| {step} of {demand}");
            }
        }
    }
}

#[test]
fn the_compliant_shifts_complete_with_the_landing() {
    for name in ["upshift-compliant.toml", "downshift-compliant.toml"] {
        let m = shift_of(&shipped(name, &[LANDING]));
        assert!(m.completed, "{name}: {m:?}");
        assert_eq!(m.slip_reversals, 0, "{name}: {m:?}");
    }
}
