//! Monte Carlo: zero mismatch and ideal sensors reproduce the nominal run exactly, one seed
//! reproduces byte for byte, the draws stay in their ranges, and the encoder reads a constant
//! speed exactly.
use powershift_sim::Scenario;
use powershift_sim::recorder::NullRecorder;
use powershift_sim::robust::{
    Encoder, Limits, SensorSpec, SplitMix64, Spread, draw, percentile, run_sample, run_study,
    sample_seed, samples_csv,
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
        let s = run_sample(&sc, &Spread::NONE, &SensorSpec::IDEAL, 0, 12345);
        assert_eq!(s.truth, sc);
        assert_eq!(s.outcome.unwrap(), nominal, "{name}");
    }
}

#[test]
fn one_seed_reproduces_byte_for_byte_on_any_thread_count() {
    let sc = load("upshift.toml");
    let idx: Vec<u64> = (0..6).collect();
    let (sp, se) = (Spread::default(), SensorSpec::default());
    let a = samples_csv(
        &run_study(&sc, &sp, &se, 7, &idx, 1, &|| {}),
        &Limits::default(),
    );
    let b = samples_csv(
        &run_study(&sc, &sp, &se, 7, &idx, 2, &|| {}),
        &Limits::default(),
    );
    assert_eq!(a, b);
    let c = samples_csv(
        &run_study(&sc, &sp, &se, 8, &idx, 2, &|| {}),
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
fn the_encoder_reads_a_constant_speed_exactly_and_lags_a_step_by_at_most_two_pulses() {
    let mut rng = SplitMix64::new(0);
    let (ppr, omega, period) = (60, 150.0, 1e-3);
    let mut e = Encoder::new(ppr, 0.0, 0.0, omega);
    for k in 0..200 {
        let r = e.read(k as f64 * period, omega, &mut rng);
        assert!((r - omega).abs() < 1e-9 * omega, "{k}: {r}");
    }
    // A speed step from 150 to 200 rad/s: the pulse interval at 150 rad/s is 0.70 ms, so after
    // two intervals of the new speed (0.63 ms) plus a sample the reading is the new speed.
    let t0 = 0.2;
    let mut last = 0.0;
    for k in 1..=5 {
        last = e.read(t0 + k as f64 * period, 200.0, &mut rng);
    }
    assert!((last - 200.0).abs() < 1e-6, "{last}");
    // Standstill reads zero after the timeout.
    for k in 6..200 {
        last = e.read(t0 + k as f64 * period, 0.0, &mut rng);
    }
    assert_eq!(last, 0.0);
    // Turning backwards, it reads the negative speed exactly.
    let mut b = Encoder::new(ppr, 0.0, 0.0, -omega);
    for k in 0..50 {
        let r = b.read(k as f64 * period, -omega, &mut rng);
        assert!((r + omega).abs() < 1e-9 * omega, "{k}: {r}");
    }
    // Noise only: its standard deviation is what was asked.
    let mut n = Encoder::new(0, 0.5, 0.0, 10.0);
    let v: Vec<f64> = (0..20000)
        .map(|k| n.read(k as f64 * period, 10.0, &mut rng) - 10.0)
        .collect();
    let sd = (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
    assert!((sd - 0.5).abs() < 0.02, "{sd}");
}

#[test]
fn percentiles_are_nearest_rank() {
    let v: Vec<f64> = (1..=100).map(f64::from).collect();
    assert_eq!(percentile(&v, 50.0), 50.0);
    assert_eq!(percentile(&v, 95.0), 95.0);
    assert_eq!(percentile(&v, 100.0), 100.0);
    assert!(percentile(&[], 50.0).is_nan());
}
