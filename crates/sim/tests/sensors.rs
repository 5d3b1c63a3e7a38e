//! The speed pickups against their kinematics: a toothed wheel read by pulse period gives one
//! pitch over the time between two edges, so a steady shaft reads exactly, a speed step shows
//! after two new edges, a stopped shaft reads zero after the timeout, and the noise has the
//! standard deviation asked. The scenario's `[sensors]` section, its errors, and the
//! estimator's view of the pickups.
use powershift_control::estimator::Method;
use powershift_sim::Scenario;
use powershift_sim::recorder::NullRecorder;
use powershift_sim::rng::SplitMix64;
use powershift_sim::sensors::{Location, Pickup, PickupSpec};
use std::path::Path;

fn pulse_period(n: u32) -> PickupSpec {
    PickupSpec {
        pulses_per_rev: n,
        ..PickupSpec::ideal(Location::Motor)
    }
}

#[test]
fn a_pickup_reads_a_steady_speed_exactly_and_a_step_after_two_new_edges() {
    let mut rng = SplitMix64::new(0);
    let (omega, period) = (150.0_f64, 1e-3);
    let mut e = Pickup::new(&pulse_period(60), 1.0, 0.0, omega, &mut rng);
    for k in 0..200 {
        let r = e.read(k as f64 * period, omega, &mut rng);
        assert!((r - omega).abs() < 1e-9 * omega, "{k}: {r}");
    }
    // 150 → 200 rad/s: a pitch takes 0.70 ms at 150 rad/s and 0.52 ms at 200, so after two
    // pitches of the new speed plus a sample the reading is the new speed.
    let t0 = 0.2;
    let mut last = 0.0;
    for k in 1..=5 {
        last = e.read(t0 + k as f64 * period, 200.0, &mut rng);
    }
    assert!((last - 200.0).abs() < 1e-6, "{last}");
    for k in 6..200 {
        last = e.read(t0 + k as f64 * period, 0.0, &mut rng);
    }
    assert_eq!(last, 0.0, "a stopped shaft reads zero after the timeout");
    let mut b = Pickup::new(&pulse_period(60), 1.0, 0.0, -omega, &mut rng);
    for k in 0..50 {
        let r = b.read(k as f64 * period, -omega, &mut rng);
        assert!((r + omega).abs() < 1e-9 * omega, "backwards {k}: {r}");
    }
}

#[test]
fn the_noise_has_the_standard_deviation_asked() {
    let mut rng = SplitMix64::new(0);
    let spec = PickupSpec {
        noise_rad_s: 0.5,
        ..PickupSpec::ideal(Location::Motor)
    };
    let mut n = Pickup::new(&spec, 1.0, 0.0, 10.0, &mut rng);
    let v: Vec<f64> = (0..20000)
        .map(|k| n.read(k as f64 * 1e-3, 10.0, &mut rng) - 10.0)
        .collect();
    let sd = (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
    assert!((sd - 0.5).abs() < 0.02, "{sd}");
}

#[test]
fn a_timer_quantises_the_pulse_period_reading_within_its_bound() {
    // 60 teeth at 200 rad/s: a pitch of 0.524 ms read on a 10 µs timer is off by at most one
    // tick in the interval, a relative error up to 10 µs / 0.524 ms = 1.9 %.
    let mut rng = SplitMix64::new(0);
    let spec = PickupSpec {
        timer_resolution_s: 1e-5,
        ..pulse_period(60)
    };
    let mut p = Pickup::new(&spec, 1.0, 0.0, 200.0, &mut rng);
    let pitch_s = std::f64::consts::TAU / 60.0 / 200.0;
    let mut worst = 0.0_f64;
    for k in 1..=2000 {
        let r = p.read(k as f64 * 1e-3, 200.0, &mut rng);
        worst = worst.max((r / 200.0 - 1.0).abs());
    }
    let bound = 1e-5 / (pitch_s - 1e-5);
    assert!(
        worst > 0.0 && worst <= bound * (1.0 + 1e-9),
        "{worst} vs {bound}"
    );
}

#[test]
fn an_output_pickup_on_the_transmission_is_referred_to_the_wheels() {
    // 50 teeth ahead of the final drive turn i_final times the wheels: the estimator is told
    // 50 i_final pulses per wheel revolution, and the noise of that shaft over i_final.
    let sc = load("upshift.toml", &["sensors.preset=\"realistic\""]);
    let i = sc.machine.i_final;
    let cfg = sc.sensors.estimator_config(&sc.machine);
    assert_eq!(cfg.sensors[1].pulses_per_rev, (50.0 * i).round() as u32);
    assert!((cfg.sensors[1].noise_rad_s - 0.1 / i).abs() < 1e-15);
    assert_eq!(cfg.sensors[0].pulses_per_rev, 60);
    // A steady wheel speed reads exactly through that gear.
    let mut rng = SplitMix64::new(1);
    let spec = PickupSpec {
        location: Location::TransmissionOutput,
        ..pulse_period(50)
    };
    let mut p = Pickup::new(&spec, i, 0.0, 2.0, &mut rng);
    for k in 1..100 {
        let r = p.read(k as f64 * 1e-3, 2.0, &mut rng);
        assert!((r - 2.0).abs() < 1e-9, "{r}");
    }
}

fn load(name: &str, sets: &[&str]) -> Scenario {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(name);
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Scenario::load(&p, &sets).unwrap()
}

#[test]
fn ideal_pickups_give_the_run_of_a_scenario_without_them() {
    let plain = load("upshift.toml", &[]);
    assert!(plain.sensors.is_ideal());
    let ideal = load(
        "upshift.toml",
        &["sensors.preset=\"ideal\"", "sensors.seed=7"],
    );
    let a = powershift_sim::simulate(&plain, &mut NullRecorder).unwrap();
    let b = powershift_sim::simulate(&ideal, &mut NullRecorder).unwrap();
    assert_eq!(a, b);
}

#[test]
fn the_sensors_section_names_a_bad_value_with_its_path_and_range() {
    let err = |sets: &[&str]| {
        let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/upshift.toml");
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        Scenario::load(&p, &sets).unwrap_err().to_string()
    };
    let e = err(&["sensors.motor.noise_rad_s=-1"]);
    assert!(
        e.contains("sensors.motor.noise_rad_s") && e.contains("[0, 100]"),
        "{e}"
    );
    let e = err(&["sensors.output.latency_s=0.2"]);
    assert!(
        e.contains("sensors.output.latency_s") && e.contains("0.2"),
        "{e}"
    );
    let e = err(&["sensors.output.location=\"motor\""]);
    assert!(e.contains("transmission-output, wheel"), "{e}");
    let e = err(&["sensors.motor.method=\"hall\""]);
    assert!(e.contains("pulse-period, counting"), "{e}");
    let e = err(&["sensors.preset=\"perfect\""]);
    assert!(e.contains("ideal, realistic"), "{e}");
    let e = err(&["sensors.motor.pulses_per_rev=-3"]);
    assert!(e.contains("sensors.motor.pulses_per_rev"), "{e}");
    let e = err(&["sensors.motor.teeth=60"]);
    assert!(e.contains("teeth"), "{e}");
    let e = err(&["controller.jitter_s=0.002"]);
    assert!(
        e.contains("controller.jitter_s") && e.contains("[0, 0.001]"),
        "{e}"
    );
}

#[test]
fn counting_is_a_setting_of_the_section() {
    let sc = load(
        "upshift.toml",
        &[
            "sensors.preset=\"realistic\"",
            "sensors.motor.method=\"counting\"",
        ],
    );
    assert_eq!(sc.sensors.motor.method, Method::Counting);
    assert_eq!(sc.sensors.output.method, Method::PulsePeriod);
    assert!(powershift_sim::simulate(&sc, &mut NullRecorder).is_ok());
}

struct Seen<C> {
    inner: C,
    readings: Vec<powershift_control::Measurement>,
}

impl<C: powershift_control::Controller> powershift_control::Controller for Seen<C> {
    fn step(
        &mut self,
        m: &powershift_control::Measurement,
        d: &powershift_control::Demand,
    ) -> (powershift_control::Command, powershift_control::Telemetry) {
        self.readings.push(*m);
        self.inner.step(m, d)
    }
}

struct Rows(Vec<(f64, f64)>);

impl powershift_sim::recorder::Recorder for Rows {
    fn record(&mut self, r: &powershift_sim::recorder::TraceRow) -> std::io::Result<()> {
        self.0.push((r.t_s, r.omega_m_rad_s));
        Ok(())
    }
}

/// The motor reading's errors against the true speed in gear before the shift of the upshift,
/// with `sets`.
fn motor_reading_errors(sets: &[&str]) -> Vec<(f64, f64)> {
    let sc = load("upshift.toml", sets);
    let mut ctrl = Seen {
        inner: powershift_sim::run::build_controller(&sc).unwrap(),
        readings: vec![],
    };
    let mut rows = Rows(vec![]);
    let r = powershift_sim::simulate_with(&sc, &mut ctrl, &mut rows).unwrap();
    assert!(r.shift.is_some_and(|m| m.completed));
    // The controller's readings from t = 0 on (before it, the pre-roll's exact ones).
    let from = ctrl.readings.len() - rows.0.len();
    rows.0
        .iter()
        .zip(&ctrl.readings[from..])
        .filter(|&(&(t, _), _)| t < sc.shift.unwrap().at_s)
        .map(|(&(t, w), m)| {
            assert_eq!(t, m.t_s);
            (w, m.omega_m_rad_s - w)
        })
        .collect()
}

#[test]
fn realistic_pickups_read_the_true_speeds_within_their_quantisation_and_noise() {
    // Without noise, a 60-tooth wheel on a 1 µs timer reads the mean speed over the last pitch
    // (2π / 60 ω, 0.84 ms at 125 rad/s), which ended up to a sample before: it lags by at most
    // 1.5 pitches of the motor's acceleration (about 80 rad/s² in this gear), and each edge's
    // time is floored to the tick, so the interval is off by less than 1 µs in 0.84 ms.
    let quiet = motor_reading_errors(&[
        "sensors.preset=\"realistic\"",
        "sensors.motor.noise_rad_s=0",
    ]);
    for &(w, e) in &quiet {
        let pitch_s = std::f64::consts::TAU / (60.0 * w);
        let bound = 1.5 * pitch_s * 80.0 + w * 1e-6 / (pitch_s - 1e-6);
        assert!(e.abs() <= bound, "{e} at {w} rad/s beyond {bound}");
    }
    // With the noise, the variance grows by the noise's (0.2 rad/s)², the rest unchanged.
    let noisy = motor_reading_errors(&["sensors.preset=\"realistic\""]);
    let var = |v: &[(f64, f64)]| {
        let n = v.len() as f64;
        let m = v.iter().map(|p| p.1).sum::<f64>() / n;
        v.iter().map(|p| (p.1 - m) * (p.1 - m)).sum::<f64>() / n
    };
    let added = var(&noisy) - var(&quiet);
    // 500 samples estimate a variance within 2/√500 ≈ 9 % (two standard errors of χ²).
    assert!((added / 0.04 - 1.0).abs() < 0.13, "added variance {added}");
}
