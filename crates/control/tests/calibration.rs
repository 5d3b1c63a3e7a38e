//! Calibration maps: exact at breakpoints, bilinear between, clamped outside, a flat map is
//! its scalar bit for bit, and bad maps are refused naming the field, the entry and the range.

use powershift_control::calibration::{CalibrationMap, MAP_MAX, MapError, MapFields, MapProblem};
use powershift_control::paper::{GAMMA_22_MAP_FIELDS, GAMMA_22_RANGE};
use powershift_plant::Range;

const ANY: Range = Range::closed(-1e9, 1e9);
const F: MapFields = GAMMA_22_MAP_FIELDS;

/// `f(T, v) = a + b T + c v + d T v` is bilinear, so the map of its values at the breakpoints
/// must give it exactly (to rounding) everywhere inside.
fn bilinear(t: f64, v: f64) -> f64 {
    -2.0 - 1e-3 * t + 0.7 * v - 2e-4 * t * v
}

fn map() -> (Vec<f64>, Vec<f64>, CalibrationMap) {
    let d = vec![2000.0, 5000.0, 9000.0, 15000.0];
    let s = vec![0.5, 1.0, 2.5];
    let values: Vec<f64> = d
        .iter()
        .flat_map(|&t| s.iter().map(move |&v| bilinear(t, v)))
        .collect();
    let m = CalibrationMap::new(&d, &s, &values, ANY, F).unwrap();
    (d, s, m)
}

#[test]
fn a_map_is_exact_at_its_breakpoints() {
    let (d, s, m) = map();
    for &t in &d {
        for &v in &s {
            assert_eq!(m.at(t, v), bilinear(t, v), "at {t} N m, {v} m/s");
        }
    }
}

#[test]
fn between_breakpoints_a_map_is_bilinear() {
    let (_, _, m) = map();
    for k in 0..=40 {
        let t = 2000.0 + 13000.0 * k as f64 / 40.0;
        for l in 0..=20 {
            let v = 0.5 + 2.0 * l as f64 / 20.0;
            let want = bilinear(t, v);
            assert!(
                (m.at(t, v) - want).abs() <= 1e-12 * want.abs().max(1.0),
                "{t} {v}"
            );
        }
    }
    // Along one axis, the midpoint is the mean of its neighbours.
    let mid = m.at(3500.0, 1.0);
    assert!((mid - 0.5 * (m.at(2000.0, 1.0) + m.at(5000.0, 1.0))).abs() < 1e-12);
}

#[test]
fn outside_its_breakpoints_a_map_holds_the_edge() {
    let (_, _, m) = map();
    assert_eq!(m.at(0.0, 1.0), m.at(2000.0, 1.0));
    assert_eq!(m.at(1e6, 1.0), m.at(15000.0, 1.0));
    assert_eq!(m.at(7000.0, 0.0), m.at(7000.0, 0.5));
    assert_eq!(m.at(7000.0, 40.0), m.at(7000.0, 2.5));
    assert_eq!(m.at(-5.0, -5.0), bilinear(2000.0, 0.5));
    assert_eq!(m.at(f64::NAN, f64::NAN), bilinear(2000.0, 0.5));
}

#[test]
fn a_flat_map_is_its_scalar_bit_for_bit() {
    for g in [-10.0, -3.3, -1.0 / 3.0, 0.1 + 0.2] {
        let one = CalibrationMap::flat(g);
        let wide =
            CalibrationMap::new(&[1000.0, 3000.0, 7000.0], &[0.1, 2.0], &[g; 6], ANY, F).unwrap();
        assert!(one.is_flat() && wide.is_flat());
        for t in [-1.0, 0.0, 1234.5, 2999.999, 5e4] {
            for v in [0.0, 0.77, 1.9, 9.0] {
                assert_eq!(one.at(t, v).to_bits(), g.to_bits());
                assert_eq!(wide.at(t, v).to_bits(), g.to_bits());
            }
        }
    }
}

fn err(d: &[f64], s: &[f64], v: &[f64]) -> MapError {
    CalibrationMap::new(d, s, v, GAMMA_22_RANGE, F).unwrap_err()
}

#[test]
fn bad_maps_are_refused_naming_the_field_the_entry_and_the_range() {
    let e = err(&[1000.0, 1000.0], &[0.0], &[-1.0, -2.0]);
    assert_eq!(e.field, "gamma_22_map.demand_nm");
    assert_eq!((e.index, e.problem), (1, MapProblem::NotIncreasing(1000.0)));
    let text = e.to_string();
    assert!(text.contains("demand_nm[1] = 1000") && text.contains("strictly increasing"));

    let e = err(&[1000.0], &[0.0, f64::NAN], &[-1.0, -2.0]);
    assert_eq!(
        (e.field, e.index, e.problem),
        ("gamma_22_map.speed_m_s", 1, MapProblem::NotFinite)
    );
    assert!(e.to_string().contains("not a finite number"));

    let e = err(&[1000.0, 2000.0], &[0.0], &[-1.0, 5.0]);
    assert_eq!((e.field, e.index, e.value), ("gamma_22_map.values", 1, 5.0));
    assert_eq!(e.problem, MapProblem::OutOfRange(GAMMA_22_RANGE));
    assert!(e.to_string().contains("[-200, -1]"), "{e}");

    let e = err(&[1000.0, 2000.0], &[0.0], &[-1.0, f64::INFINITY]);
    assert_eq!(e.problem, MapProblem::NotFinite);

    let e = err(&[1000.0, 2000.0], &[0.0, 1.0], &[-1.0, -2.0, -3.0]);
    assert_eq!((e.problem, e.index), (MapProblem::Shape, 3));
    assert!(e.to_string().contains("needs 4"), "{e}");

    let nine = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0];
    assert_eq!(nine.len(), MAP_MAX + 1);
    assert_eq!(err(&nine, &[0.0], &[-1.0; 9]).problem, MapProblem::Count);
    assert_eq!(err(&[], &[0.0], &[]).problem, MapProblem::Count);
}

#[test]
fn a_paper_config_refuses_a_map_outside_its_range() {
    let model = powershift_plant::MachineParams::wheel_loader_10t();
    let mut cfg =
        powershift_control::paper::PaperConfig::new(model, powershift_plant::Gear::First, 1e-3);
    cfg.gamma_22_map =
        Some(CalibrationMap::new(&[1.0, 2.0], &[0.0], &[-3.0, 4.0], ANY, F).unwrap());
    let e = cfg.validate().unwrap_err();
    assert!(
        matches!(e, powershift_control::ConfigError::Map(m) if m.field == "gamma_22_map.values" && m.index == 1)
    );
}
