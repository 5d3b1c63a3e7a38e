//! The trace's measured and estimated columns against the plant's own (issue 17, item 1 and 2).
//!
//! * Kinematics: the true slip-rate columns are the derivatives of the true slips, and the
//!   measured columns are the true ones when the sensors are ideal.
//! * Estimation: on the realistic pickups, the estimator's slip rate is nearer the plant's than
//!   the filtered difference of the measured slip that the controller used before it (a 20 ms
//!   first-order filter, `control::estimate::RateEstimator`): the reason the estimator exists.
//!   The test prints both errors (RMS and p95) at 1 ms and at 10 ms.

mod common;

use powershift_sim::Scenario;
use powershift_sim::recorder::TraceRow;
use std::path::Path;

fn shipped(file: &str, sets: &[&str]) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(file);
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Scenario::load(&path, &sets).unwrap_or_else(|e| panic!("{e}"))
}

/// Whether clutch `c` slips at row `k` and its neighbours, away from any stick or break-away:
/// there the slip is smooth and its rate defined.
fn slipping(rows: &[TraceRow], k: usize, c: usize) -> bool {
    k >= 2 && k + 2 < rows.len() && rows[k - 2..=k + 2].iter().all(|r| !r.locked[c])
}

#[test]
fn the_true_slip_rate_is_the_derivative_of_the_true_slip() {
    let sc = shipped("upshift.toml", &[]);
    let (_, rows) = common::run(&sc);
    let mut checked = 0;
    for k in 1..rows.len() - 1 {
        for c in 0..2 {
            if !slipping(&rows, k, c) || rows[k].phase != rows[k + 1].phase {
                continue;
            }
            let dt = rows[k + 1].t_s - rows[k - 1].t_s;
            let central = (rows[k + 1].slip_rad_s[c] - rows[k - 1].slip_rad_s[c]) / dt;
            // The central difference errs by the third derivative times dt²/6; with the
            // actuators' lags of 40–80 ms that is well under 1 rad/s² at 1 ms, and a law's
            // switch between samples leaves a kink of at most the rate's own change.
            let kink = (rows[k + 1].slip_rate_rad_s2[c] - rows[k - 1].slip_rate_rad_s2[c]).abs();
            let err = (rows[k].slip_rate_rad_s2[c] - central).abs();
            assert!(
                err <= 1.0 + kink,
                "t = {} s, clutch {}: slip rate {} against the slips' central difference {}",
                rows[k].t_s,
                c + 1,
                rows[k].slip_rate_rad_s2[c],
                central
            );
            checked += 1;
        }
    }
    assert!(checked > 3000, "only {checked} samples slipped");
}

#[test]
fn ideal_sensors_read_the_true_speeds() {
    let sc = shipped("upshift.toml", &[]);
    let (_, rows) = common::run(&sc);
    for r in &rows {
        assert_eq!(
            r.measured_rad_s,
            [r.omega_m_rad_s, r.omega_v_rad_s],
            "t = {}",
            r.t_s
        );
        for c in 0..2 {
            assert!(
                (r.measured_slip_rad_s[c] - r.slip_rad_s[c]).abs() <= 1e-9 * r.omega_m_rad_s.abs(),
                "t = {}",
                r.t_s
            );
        }
        assert!(
            r.estimate.is_some(),
            "the paper controller reports its estimate"
        );
    }
}

#[test]
fn on_real_pickups_the_estimator_reads_the_slip_rate_better_than_a_filtered_difference() {
    println!(
        "| shift | period | estimator RMS / p95 [rad/s²] | filtered difference RMS / p95 [rad/s²] |"
    );
    println!("| --- | --- | --- | --- |");
    for file in ["upshift.toml", "downshift.toml"] {
        for period in [0.001, 0.01] {
            let p = format!("controller.period_s={period}");
            let sc = shipped(file, &["sensors.preset=\"realistic\"", &p]);
            let (r, _) = common::run(&sc);
            let e = r
                .estimator
                .expect("the paper controller reports its estimate");
            let (est, diff) = (e.slip_rate_rad_s2, e.difference_slip_rate_rad_s2);
            println!(
                "| {file} | {} ms | {:.1} / {:.1} | {:.1} / {:.1} |",
                period * 1e3,
                est.rms,
                est.p95,
                diff.rms,
                diff.p95
            );
            assert!(e.samples > 100, "{file}: {} samples", e.samples);
            assert!(
                est.rms < diff.rms,
                "{file} at {period} s: the estimator's RMS error {} is not below the filtered difference's {}",
                est.rms,
                diff.rms
            );
        }
    }
}

/// The tracker's statistics on rows whose errors are known: an estimate off by a constant,
/// readings exact.
#[test]
fn the_tracker_reports_a_known_error() {
    use powershift_sim::estimation::EstimatorTracker;
    let sc = shipped("upshift.toml", &[]);
    let (_, rows) = common::run(&sc);
    let mut t = EstimatorTracker::new();
    for r in &rows {
        let mut r = *r;
        let mut e = r.estimate.unwrap();
        e.slip_rad_s = [r.slip_rad_s[0] + 0.5, r.slip_rad_s[1] - 0.5];
        e.slip_rate_rad_s2 = [r.slip_rate_rad_s2[0] + 2.0, r.slip_rate_rad_s2[1] - 2.0];
        r.estimate = Some(e);
        t.observe(&r);
    }
    let e = t.finish().unwrap();
    let res = powershift_sim::estimation::P95_RESOLUTION;
    assert!((e.slip_rad_s.rms - 0.5).abs() < 1e-9 && (e.slip_rad_s.p95 / 0.5 - 1.0).abs() <= res);
    assert!((e.slip_rate_rad_s2.rms - 2.0).abs() < 1e-9);
    // Ideal readings: the measured slip is the true one.
    assert!(
        e.measured_slip_rad_s.rms < 1e-9,
        "{:?}",
        e.measured_slip_rad_s
    );
}
