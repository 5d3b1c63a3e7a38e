//! The paper controller's `Γ2,2` as a calibration map (`[controller.gamma_22_map]`), against
//! the physics it is derived from: eq. TorqueDrop, `ΔT_d = R eta J_m J_v Γ2,2 / (J_v + J_m R² eta)`,
//! the lock-up step at the slip rate of lock-up.
//!
//! Physical failures these guard against: a map read at the wrong demand (a step that is not
//! the map's fraction of the demand), a map that is not the scalar when flat (the shipped
//! figures would move), and a derived map whose light-demand steps leave the 3 % target.
use powershift_sim::Scenario;
use powershift_sim::recorder::MemoryRecorder;
use powershift_sim::shift::ShiftMetrics;
use std::path::Path;

fn shipped(name: &str, sets: &[&str]) -> Result<Scenario, String> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(name);
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Scenario::load(&p, &sets).map_err(|e| e.to_string())
}

fn run(sc: &Scenario) -> (ShiftMetrics, Vec<String>) {
    let mut rec = MemoryRecorder::default();
    let r = powershift_sim::simulate(sc, &mut rec).unwrap();
    let rows = rec.rows.iter().map(|r| format!("{r:?}")).collect();
    (r.shift.expect("the scenario requests a shift"), rows)
}

/// Eq. TorqueDrop's factor for the oncoming gear \[N·m per rad/s²\].
fn torque_drop_per_rate(sc: &Scenario) -> f64 {
    let m = &sc.machine;
    let r = m.total_ratio(sc.shift.unwrap().to_gear);
    let j_v = m.j_v_kg_m2();
    r * m.eta * m.j_m_kg_m2 * j_v / (j_v + m.j_m_kg_m2 * r * r * m.eta)
}

/// The light downshift: 5 % grade, 4.4 kN·m, 1.5 m/s (a 7.8 % step at Γ2,2 = -10).
const LIGHT: [&str; 3] = [
    "road.grade_percent=5",
    "demand.drive_torque_nm=4400",
    "start.speed_m_s=1.5",
];

#[test]
fn a_flat_map_runs_the_same_trace_as_its_scalar() {
    for (name, g) in [("upshift.toml", -10.0), ("downshift.toml", -7.3)] {
        let scalar = shipped(name, &[&format!("controller.gamma_22={g}")]).unwrap();
        let map = format!(
            "controller.gamma_22_map={{demand_nm = [1000.0, 8000.0, 20000.0], speed_m_s = [0.5, 3.0], \
             values = [[{g}, {g}], [{g}, {g}], [{g}, {g}]]}}"
        );
        let flat = shipped(name, &["controller.gamma_22=", &map]).unwrap();
        assert!(flat.controller.gamma_22_map.unwrap().is_flat());
        let (a, rows_a) = run(&scalar);
        let (b, rows_b) = run(&flat);
        assert!(a.completed);
        assert_eq!(rows_a, rows_b, "{name}: the flat map's trace differs");
        assert_eq!(format!("{a:?}"), format!("{b:?}"));
    }
}

#[test]
fn the_map_is_read_at_the_request_s_demand_and_sets_the_step_by_eq_torque_drop() {
    // Γ2,2 = -T/1725 between 1725 and 17250 N m, -1 and -10 outside: at 4.4 kN·m, -2.55.
    for (sensors, period) in [
        ("ideal", "0.001"),
        ("ideal", "0.01"),
        ("realistic", "0.001"),
    ] {
        let s = format!("sensors.preset=\"{sensors}\"");
        let p = format!("controller.period_s={period}");
        let sets: Vec<&str> = LIGHT
            .iter()
            .copied()
            .chain([s.as_str(), p.as_str()])
            .collect();
        let sc = shipped("downshift-gamma-map.toml", &sets).unwrap();
        let (m, _) = run(&sc);
        assert!(m.completed, "{sets:?}: {m:?}");
        let k = torque_drop_per_rate(&sc);
        let step = m.lockup_torque_step_nm.unwrap();
        let rate = m.lockup_slip_rate_rad_s2.unwrap();
        // The step is eq. TorqueDrop at the slip rate of lock-up...
        assert!(
            (step - k * rate).abs() <= 0.05 * (k * rate).abs() + 1.0,
            "{sets:?}: step {step} vs eq. TorqueDrop at {rate}: {}",
            k * rate
        );
        // ...that rate is the map's at the request's demand, to the forced loop's settling (and
        // the realistic sensors' doubt about the lock-up instant)...
        let gamma = -4400.0 / 1725.0;
        let tol = if sensors == "ideal" { 0.1 } else { 0.5 };
        assert!(
            (rate - gamma).abs() <= tol * gamma.abs(),
            "{sets:?}: rate {rate} vs map {gamma}"
        );
        // ...and the step is within the 3 % target, where Γ2,2 = -10 gives 7.8 %.
        assert!(step.abs() <= 0.03 * 4400.0, "{sets:?}: step {step} N m");
    }
    let sc = shipped("downshift.toml", &LIGHT).unwrap();
    let (m, _) = run(&sc);
    let step = m.lockup_torque_step_nm.unwrap();
    assert!(
        step.abs() > 0.03 * 4400.0,
        "the scalar default misses the target: {step}"
    );
}

#[test]
fn the_derived_maps_hold_the_step_at_the_design_fraction_of_the_demand() {
    // The line Γ2,2 = -0.02 T / K through both breakpoints: a 2 % step between them.
    for (name, lo, hi) in [
        ("upshift-gamma-map.toml", 1300.0, 13000.0),
        ("downshift-gamma-map.toml", 1725.0, 17250.0),
    ] {
        let sc = shipped(name, &[]).unwrap();
        let k = torque_drop_per_rate(&sc);
        let map = sc.controller.gamma_22_map.unwrap();
        for t in [lo, 0.5 * (lo + hi), hi] {
            let frac = k * map.at(t, 1.0) / t;
            assert!(
                (frac + 0.02).abs() < 5e-4,
                "{name} at {t} N m: step {frac} of the demand"
            );
        }
        assert_eq!(map.at(0.5 * lo, 1.0), -1.0);
        assert_eq!(map.at(2.0 * hi, 1.0), -10.0);
    }
}

#[test]
fn a_scalar_and_a_map_together_or_a_bad_map_are_refused_naming_the_key() {
    let e = shipped(
        "downshift.toml",
        &["controller.gamma_22_map={demand_nm=[1.0], speed_m_s=[0.0], values=[[-2.0]]}"],
    )
    .unwrap_err();
    assert!(
        e.contains("controller.gamma_22 ") && e.contains("controller.gamma_22_map"),
        "{e}"
    );
    let bad = [
        (
            "controller.gamma_22_map={demand_nm=[2000.0, 1000.0], speed_m_s=[0.0], values=[[-2.0], [-3.0]]}",
            "controller.gamma_22_map.demand_nm",
            "strictly increasing",
        ),
        (
            "controller.gamma_22_map={demand_nm=[1000.0, 2000.0], speed_m_s=[0.0], values=[[-2.0], [3.0]]}",
            "controller.gamma_22_map.values",
            "[-200, -1]",
        ),
        (
            "controller.gamma_22_map={demand_nm=[1000.0, 2000.0], speed_m_s=[0.0, 1.0], values=[[-2.0, -2.0], [-3.0]]}",
            "controller.gamma_22_map.values[1]",
            "speed_m_s",
        ),
        (
            "controller.gamma_22_map={demand_nm=[1000.0, 2000.0], speed_m_s=[0.0], values=[[-2.0]]}",
            "controller.gamma_22_map.values",
            "demand_nm",
        ),
        (
            "controller.gamma_21_map={demand_nm=[1000.0], speed_m_s=[nan], values=[[20.0]]}",
            "controller.gamma_21_map.speed_m_s",
            "finite",
        ),
    ];
    for (set, key, words) in bad {
        let e = shipped("downshift-gamma-map.toml", &["controller.gamma_21=", set]).unwrap_err();
        assert!(e.contains(key) && e.contains(words), "{set}: {e}");
    }
}

/// The largest lock-up step over the demand at the feasible points of the default envelope
/// grid (docs/envelope.md), and how many points miss the 3 % target.
fn envelope_steps(name: &str) -> (f64, usize, usize) {
    use powershift_sim::envelope::{EnvelopeGrid, Flags, run_point};
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(name);
    let text = std::fs::read_to_string(&p).unwrap();
    let sc = Scenario::load(&p, &[]).unwrap();
    let flags = Flags {
        grade: Flags::GRADE.into(),
        demand: None,
        demand_nm: None,
        speed: Flags::SPEED.into(),
    };
    let grid = EnvelopeGrid::new(&sc, &flags).unwrap();
    let (mut worst, mut misses, mut feasible) = (0.0_f64, 0, 0);
    for i in 0..grid.len() {
        let point = grid.point(i);
        let run = run_point(&text, name, &[], &point);
        let Ok((m, _)) = run.outcome else { continue };
        if !m.feasibility.is_some_and(|f| f.trackable) {
            continue;
        }
        feasible += 1;
        if let Some(step) = m.lockup_torque_step_nm {
            let rel = step.abs() / point.demand_nm;
            worst = worst.max(rel);
            misses += usize::from(rel > 0.03);
        }
    }
    (worst, misses, feasible)
}

#[test]
fn over_the_envelope_the_derived_maps_keep_every_feasible_lock_up_step_within_3_percent() {
    for (scalar, mapped) in [
        ("upshift.toml", "upshift-gamma-map.toml"),
        ("downshift.toml", "downshift-gamma-map.toml"),
    ] {
        let (_, before, n) = envelope_steps(scalar);
        let (worst, after, n_after) = envelope_steps(mapped);
        assert_eq!(n, n_after, "the map changes no point's feasibility");
        assert!(
            before > 0,
            "{scalar}: the scalar default already meets the step target"
        );
        assert_eq!(
            after, 0,
            "{mapped}: {after} feasible points miss 3 % (worst {worst})"
        );
    }
}
