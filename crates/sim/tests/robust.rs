//! Monte Carlo: zero mismatch and ideal sensors reproduce the nominal run exactly, one seed
//! reproduces byte for byte, and the draws stay in their ranges (the pickups' own tests are in
//! tests/sensors.rs).
use powershift_sim::Scenario;
use powershift_sim::recorder::NullRecorder;
use powershift_sim::robust::{
    Limits, SensorsSpec, SplitMix64, Spread, draw, percentile, run_sample, run_study, sample_seed,
    samples_csv,
};
use std::path::Path;

fn load(name: &str) -> Scenario {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(name);
    Scenario::load(&p, &[]).unwrap()
}

#[test]
fn zero_mismatch_and_ideal_sensors_reproduce_the_nominal_run() {
    for name in ["upshift.toml", "downshift.toml"] {
        let sc = load(name);
        let nominal = powershift_sim::simulate(&sc, &mut NullRecorder)
            .unwrap()
            .shift;
        let s = run_sample(&sc, &Spread::NONE, &SensorsSpec::IDEAL, 0, 12345);
        // The same machine, road and task; only the (unused) seed of the ideal pickups differs.
        assert_eq!(s.truth.machine, sc.machine);
        assert_eq!(s.truth.road, sc.road);
        assert_eq!(s.truth.controller, sc.controller);
        assert_eq!(s.outcome.unwrap(), nominal, "{name}");
    }
}

#[test]
fn one_seed_reproduces_byte_for_byte_on_any_thread_count() {
    let sc = load("upshift.toml");
    let idx: Vec<u64> = (0..6).collect();
    let (sp, se) = (Spread::default(), SensorsSpec::REALISTIC);
    let a = samples_csv(
        &run_study(&sc, &sp, &se, 7, &idx, 1, 1, &|| {}),
        &Limits::default(),
    );
    let b = samples_csv(
        &run_study(&sc, &sp, &se, 7, &idx, 1, 2, &|| {}),
        &Limits::default(),
    );
    assert_eq!(a, b);
    let c = samples_csv(
        &run_study(&sc, &sp, &se, 8, &idx, 1, 2, &|| {}),
        &Limits::default(),
    );
    assert_ne!(a, c, "another seed, another study");
    // A sample reruns on its own from its seed.
    let one = run_sample(&sc, &sp, &se, 3, sample_seed(7, 3));
    let line = samples_csv(&[one], &Limits::default());
    assert_eq!(line.lines().nth(1), a.lines().nth(4));
}

#[test]
fn draws_stay_within_their_documented_ranges() {
    let sc = load("upshift.toml");
    let sp = Spread::default();
    let mut rng = SplitMix64::new(1);
    let within = |v: f64, nom: f64, half: f64| {
        assert!(
            (v / nom - 1.0).abs() <= half + 1e-12,
            "{v} vs {nom} ± {half}"
        );
    };
    let mut spread_seen = 0.0_f64;
    for _ in 0..2000 {
        let t = draw(&sc, &sp, &mut rng);
        let (m, n) = (&t.machine, &sc.machine);
        within(m.j_m_kg_m2, n.j_m_kg_m2, sp.inertia_rel);
        within(m.mass_kg, n.mass_kg, sp.inertia_rel);
        if n.j_wheels_kg_m2 > 0.0 {
            // J_v scales as one: mass and wheel inertias by the same factor.
            assert!((m.mass_kg / n.mass_kg - m.j_wheels_kg_m2 / n.j_wheels_kg_m2).abs() < 1e-12);
        }
        for (a, b) in [
            (m.theta_m_s, n.theta_m_s),
            (m.theta_c1_s, n.theta_c1_s),
            (m.theta_c2_s, n.theta_c2_s),
        ] {
            within(a, b, sp.theta_rel);
        }
        within(m.eta, n.eta, sp.eta_rel);
        within(m.clutch1_gain, n.clutch1_gain, sp.clutch_gain_rel);
        within(m.clutch2_gain, n.clutch2_gain, sp.clutch_gain_rel);
        assert!((t.road.grade_percent - sc.road.grade_percent).abs() <= sp.grade_percent);
        assert!(t.road.rolling_resistance >= 0.0);
        spread_seen = spread_seen.max((m.j_m_kg_m2 / n.j_m_kg_m2 - 1.0).abs());
    }
    // Uniform on ±20 %: 2000 draws reach within 1 % of the edge.
    assert!(spread_seen > 0.19, "{spread_seen}");
}

#[test]
fn percentiles_are_nearest_rank() {
    let v: Vec<f64> = (1..=100).map(f64::from).collect();
    assert_eq!(percentile(&v, 50.0), 50.0);
    assert_eq!(percentile(&v, 95.0), 95.0);
    assert_eq!(percentile(&v, 100.0), 100.0);
    assert!(percentile(&[], 50.0).is_nan());
}

#[test]
fn latency_and_jitter_draws_stay_within_their_ranges() {
    // Each real pickup adds a latency on [0, latency_s] to its own; the task's jitter is on
    // [0, jitter_rel · period]. Ideal pickups keep no latency (they have no reading to delay).
    let sc = load("upshift.toml");
    let sp = Spread::default();
    let real = powershift_sim::robust::known(&sc, &SensorsSpec::REALISTIC);
    let mut rng = SplitMix64::new(3);
    let (mut lat, mut jit) = (0.0_f64, 0.0_f64);
    for _ in 0..2000 {
        let t = draw(&real, &sp, &mut rng);
        for l in [t.sensors.motor.latency_s, t.sensors.output.latency_s] {
            assert!((0.0..=sp.latency_s).contains(&l), "{l}");
            lat = lat.max(l);
        }
        let j = t.controller.jitter_s;
        assert!(
            (0.0..=sp.jitter_rel * sc.controller.period_s).contains(&j),
            "{j}"
        );
        jit = jit.max(j);
        let ideal = draw(&sc, &sp, &mut rng);
        assert_eq!(ideal.sensors.motor.latency_s, 0.0);
    }
    assert!(lat > 0.99 * sp.latency_s && jit > 0.99 * sp.jitter_rel * 1e-3);
}
