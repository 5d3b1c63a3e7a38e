//! Sweeps: rows equal single runs, the thread count does not change a byte, and a bad point
//! is a row that says why.
use powershift_sim::Scenario;
use powershift_sim::sweep::{Axis, points, run_all, run_point, sweep_csv};
use std::path::Path;

fn text() -> String {
    std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/downshift.toml"),
    )
    .unwrap()
}

#[test]
fn a_sweep_row_is_the_single_run_of_its_settings() {
    let axes = [Axis::parse("controller.gamma_22=-5:-45:3").unwrap()];
    let pts = points(&axes);
    let rows = run_all(&text(), "downshift", &[], &pts, 2, &|| {});
    for (p, row) in pts.iter().zip(&rows) {
        let sets: Vec<String> = p.iter().map(|(k, v)| format!("{k}={v:?}")).collect();
        let sc = Scenario::from_toml_str(&text(), "downshift", &sets).unwrap();
        let single =
            powershift_sim::simulate(&sc, &mut powershift_sim::recorder::NullRecorder).unwrap();
        assert_eq!(
            row.outcome.as_ref().unwrap().as_ref(),
            single.shift.as_ref(),
            "{p:?}"
        );
    }
}

#[test]
fn one_thread_and_two_give_identical_output() {
    let axes = [
        Axis::parse("controller.gamma_22=-5:-60:4").unwrap(),
        Axis::parse("controller.gamma_21=5:60:2").unwrap(),
    ];
    let pts = points(&axes);
    let one = sweep_csv(&axes, &run_all(&text(), "d", &[], &pts, 1, &|| {}));
    let two = sweep_csv(&axes, &run_all(&text(), "d", &[], &pts, 2, &|| {}));
    assert_eq!(one, two);
    assert_eq!(one.lines().count(), 1 + 8);
}

#[test]
fn a_bad_point_is_a_row_that_says_why() {
    let r = run_point(&text(), "d", &[], &[("controller.gamma_22".into(), -300.0)]);
    let err = r.outcome.unwrap_err();
    assert!(
        err.contains("controller.gamma_22") && err.contains("-300"),
        "{err}"
    );
    let axes = [Axis {
        key: "controller.gamma_22".into(),
        values: vec![-10.0, -300.0],
    }];
    let csv = sweep_csv(
        &axes,
        &run_all(&text(), "d", &[], &points(&axes), 2, &|| {}),
    );
    let last = csv.lines().last().unwrap();
    assert!(
        last.starts_with("1,-300,") && last.contains("outside the allowed range"),
        "{last}"
    );
}

/// `merge` rebuilds the fronts from `sweep.csv`'s text, so the text must give back every
/// objective exactly (bit for bit), and a failed point none.
#[test]
fn sweep_rows_give_back_their_objectives_exactly() {
    use powershift_sim::sweep::{Objectives, sweep_row};
    let axes = [Axis::parse("controller.gamma_22=-60:10:4").unwrap()];
    let pts = points(&axes);
    let rows = run_all(&text(), "downshift", &[], &pts, 2, &|| {});
    assert!(rows.iter().any(|r| r.outcome.is_err()));
    assert!(rows.iter().any(|r| r.outcome.is_ok()));
    let keys = vec![axes[0].key.clone()];
    for (i, r) in rows.iter().enumerate() {
        let want = Objectives::of(r);
        let line = sweep_row(i, r);
        let got = Objectives::parse_row(&keys, line.trim_end()).unwrap();
        assert_eq!(got.settings, want.settings);
        for (a, b) in [
            (got.duration_s, want.duration_s),
            (got.step_abs_nm, want.step_abs_nm),
            (got.rms_rel, want.rms_rel),
        ] {
            assert_eq!(a.to_bits(), b.to_bits(), "row {line}");
        }
    }
}

#[test]
fn a_streamed_sweep_gives_the_rows_of_a_collected_one_across_chunk_boundaries() {
    use powershift_sim::sweep::{CHUNK_PER_THREAD, Grid, run_stream, sweep_row};
    let axes = vec![
        Axis::parse("controller.gamma_21=5:60:3").unwrap(),
        Axis::parse("controller.gamma_22=-5:-60:50").unwrap(),
    ];
    let base = ["sim.duration_s=0.9".to_string()];
    let pts = points(&axes);
    let want: Vec<String> = run_all(&text(), "d", &base, &pts, 2, &|| {})
        .iter()
        .enumerate()
        .map(|(i, r)| sweep_row(i, r))
        .collect();
    // Two of every three of the 150 points are this shard's: 100 points on one thread are a
    // full chunk and a part one.
    const { assert!(CHUNK_PER_THREAD < 100 && 100 < 2 * CHUNK_PER_THREAD) };
    let grid = Grid { axes };
    let mut got = Vec::new();
    run_stream::<()>(
        &text(),
        "d",
        &base,
        &grid,
        &|i| i % 3 != 0,
        1,
        &|| {},
        &mut |i, r| {
            got.push(sweep_row(i, &r));
            Ok(())
        },
    )
    .unwrap();
    let want_owned: Vec<String> = want
        .into_iter()
        .enumerate()
        .filter(|(i, _)| i % 3 != 0)
        .map(|(_, r)| r)
        .collect();
    assert_eq!(got, want_owned);
}

#[test]
fn a_sweep_row_carries_the_feasibility_of_its_demand_and_it_turns_where_its_bound_says() {
    // The upshift's torque phase needs the motor's power at gear 1's speed for what clutch 2
    // carries: above the largest trackable demand a row is not trackable, below it is, and the
    // bound that turns it is the torque phase's power.
    use powershift_sim::sweep::{METRIC_COLUMNS, sweep_row};
    let up = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/upshift.toml"),
    )
    .unwrap();
    let axes = [Axis::parse("demand.drive_torque_nm=6000:18000:7").unwrap()];
    let pts = points(&axes);
    let rows = run_all(&up, "upshift", &[], &pts, 2, &|| {});
    let col = |name: &str| 1 + axes.len() + METRIC_COLUMNS.iter().position(|c| *c == name).unwrap();
    let mut seen = (false, false);
    for (i, r) in rows.iter().enumerate() {
        let line = sweep_row(i, r);
        let f: Vec<&str> = line.trim_end().split(',').collect();
        let demand: f64 = f[1].parse().unwrap();
        let trackable = f[col("trackable")];
        let bound = f[col("feasibility_bound")];
        let max: f64 = f[col("max_trackable_demand_nm")].parse().unwrap();
        assert!(max > 0.0, "{line}");
        if demand <= max {
            assert_eq!((trackable, bound), ("1", "none"), "{line}");
            seen.0 = true;
        } else {
            assert_eq!((trackable, bound), ("0", "torque-phase-power"), "{line}");
            seen.1 = true;
        }
    }
    assert!(seen.0 && seen.1, "the grid spans both sides of the bound");
}
