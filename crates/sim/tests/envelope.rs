//! The envelope study's grid, rows and feasibility against hand-derived physics.
//!
//! The demand axis's ends: the road's resistance `T_v = r (f_r m g cos a + m g sin a +
//! ½ ρ c_w A v²)`, `a = atan(grade/100)` (docs/model.md), and the shift's static limit, the
//! motor's torque through gear 2, `η R_2 T_max` (gear 2 has the lower ratio; the clutches'
//! `c C_max` through it are larger on the preset). A point is infeasible when its demand is
//! above `η R_2 T_max`, or above what the motor's power gives in the torque phase at the
//! request's speed, `η R_2 P_max / (R_1 ω_v)`.
//!
//! Physical failures this guards against: a demand axis that starts below the road (points
//! that decelerate into the shift) or stops short of or beyond the gear's limit, a grid in
//! another order or count than asked, rows that depend on the number of threads or shards,
//! and a point the physics cannot track shown as feasible.
use powershift_sim::Scenario;
use powershift_sim::envelope::{self, EnvelopeError, EnvelopeGrid, Flags, Record, Targets};
use powershift_sim::shard::Shard;
use std::path::Path;

fn shipped(name: &str) -> (Scenario, String) {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(name);
    (
        Scenario::load(&p, &[]).unwrap(),
        std::fs::read_to_string(p).unwrap(),
    )
}

fn flags(grade: &str, demand: Option<&str>, demand_nm: Option<&str>, speed: &str) -> Flags {
    Flags {
        grade: grade.into(),
        demand: demand.map(Into::into),
        demand_nm: demand_nm.map(Into::into),
        speed: speed.into(),
    }
}

/// `T_v` by hand \[N·m\].
fn resistance(sc: &Scenario, grade: f64, v: f64) -> f64 {
    let p = &sc.machine;
    let a = (grade / 100.0).atan();
    let mg = p.mass_kg * p.gravity_m_s2;
    p.wheel_radius_m
        * (sc.road.rolling_resistance * mg * a.cos()
            + mg * a.sin()
            + 0.5 * p.air_density_kg_m3 * p.drag_coefficient * p.frontal_area_m2 * v * v)
}

/// `η R_2 T_max` by hand \[N·m\].
fn gear_2_limit(sc: &Scenario) -> f64 {
    let p = &sc.machine;
    p.eta * p.i_2 * p.i_final * p.motor_torque_max_nm
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * b.abs().max(1.0)
}

#[test]
fn the_default_grid_is_the_issue_s_envelope_from_the_road_to_the_gear_limit() {
    let (sc, _) = shipped("upshift.toml");
    let g = EnvelopeGrid::new(&sc, &flags(Flags::GRADE, None, None, Flags::SPEED)).unwrap();
    // 6 grades × 6 demands × 3 speeds, grade slowest, start speed fastest.
    assert_eq!(g.len(), 6 * 6 * 3);
    let first = g.point(0);
    assert_eq!((first.grade_percent, first.speed_m_s), (5.0, 0.8));
    assert_eq!(first.demand_fraction, Some(0.0));
    assert!(close(first.demand_nm, resistance(&sc, 5.0, 0.8)));
    assert_eq!(g.point(1).speed_m_s, 1.65);
    assert_eq!(g.point(1).demand_fraction, Some(0.0));
    assert_eq!(g.point(3).demand_fraction, Some(0.2));
    assert_eq!(g.point(18).grade_percent, 10.0);
    let last = g.point(g.len() - 1);
    assert_eq!((last.grade_percent, last.speed_m_s), (30.0, 2.5));
    assert!(close(last.demand_nm, gear_2_limit(&sc)), "{last:?}");
    // Every column runs from its own road's resistance to the same limit.
    for i in 0..g.len() {
        let p = g.point(i);
        let t_v = resistance(&sc, p.grade_percent, p.speed_m_s);
        assert!(close(p.resistance_nm, t_v));
        let f = p.demand_fraction.unwrap();
        assert!(close(p.demand_nm, t_v + f * (gear_2_limit(&sc) - t_v)));
    }
}

#[test]
fn an_absolute_demand_axis_is_the_same_at_every_grade() {
    let (sc, _) = shipped("downshift.toml");
    let g = EnvelopeGrid::new(&sc, &flags("5:25:2", None, Some("8000:16000:3"), "1:1:1")).unwrap();
    assert_eq!(g.len(), 6);
    let d: Vec<f64> = (0..6).map(|i| g.point(i).demand_nm).collect();
    assert_eq!(d, [8000.0, 12000.0, 16000.0, 8000.0, 12000.0, 16000.0]);
    assert_eq!(g.point(4).grade_percent, 25.0);
    assert_eq!(g.point(4).demand_fraction, None);
}

#[test]
fn bad_ranges_name_the_flag_the_value_and_the_range() {
    let (sc, _) = shipped("upshift.toml");
    let err = |f: Flags| EnvelopeGrid::new(&sc, &f).unwrap_err().to_string();
    let e = err(flags("5:30", None, None, Flags::SPEED));
    assert!(
        e.contains("--grade") && e.contains("5:30") && e.contains("START:STOP:N"),
        "{e}"
    );
    let e = err(flags("5:300:3", None, None, Flags::SPEED));
    assert!(
        e.contains("--grade") && e.contains("300") && e.contains("[-100, 100]"),
        "{e}"
    );
    let e = err(flags(Flags::GRADE, None, None, "0:2:3"));
    assert!(
        e.contains("--speed") && e.contains("0:2:3") && e.contains("(0, 60]"),
        "{e}"
    );
    let e = err(flags(Flags::GRADE, Some("0:3:4"), None, Flags::SPEED));
    assert!(
        e.contains("--demand") && e.contains("3 is outside [0, 2]"),
        "{e}"
    );
    let e = err(flags(Flags::GRADE, None, Some("-5:10:2"), Flags::SPEED));
    assert!(
        e.contains("--demand-nm") && e.contains("-5 is outside"),
        "{e}"
    );
    let e = err(flags("5:30:0", None, None, Flags::SPEED));
    assert!(e.contains("--grade") && e.contains("N must be"), "{e}");
    // The same end twice with N > 1 would run one point N times.
    let e = err(flags("5:5:3", None, None, Flags::SPEED));
    assert!(e.contains("--grade") && e.contains("both 5"), "{e}");
    assert!(EnvelopeGrid::new(&sc, &flags("5:5:1", None, None, Flags::SPEED)).is_ok());
    let e = err(flags(Flags::GRADE, None, None, "1:nan:2"));
    assert!(e.contains("--speed") && e.contains("finite"), "{e}");
    assert!(matches!(
        EnvelopeGrid::new(
            &sc,
            &flags(Flags::GRADE, Some("0:1:2"), Some("1:2:2"), "1:1:1")
        ),
        Err(EnvelopeError::TwoDemandAxes { .. })
    ));
    let (hold, _) = shipped("hold-uphill.toml");
    let e = EnvelopeGrid::new(&hold, &flags(Flags::GRADE, None, None, Flags::SPEED))
        .unwrap_err()
        .to_string();
    assert!(e.contains("power shift"), "{e}");
}

/// The rows of `grid`'s points that `shard` owns, on `threads` threads, as lines of
/// `envelope.csv`.
fn rows(text: &str, g: &EnvelopeGrid, shard: Shard, threads: usize) -> String {
    let mut out = String::new();
    powershift_sim::sweep::stream_indexed(
        g.len(),
        &|i| shard.owns(i),
        threads,
        &|i| envelope::run_point(text, "t", &[], &g.point(i)),
        &mut |i, r| -> Result<(), ()> {
            out.push_str(&r.csv_line(i, &Targets::ISSUE_19));
            Ok(())
        },
    )
    .unwrap();
    out
}

#[test]
fn rows_are_identical_at_one_and_two_threads_and_shards_merge_to_the_whole() {
    let (sc, text) = shipped("upshift.toml");
    let g = EnvelopeGrid::new(&sc, &flags("10:20:2", Some("0.2:0.8:2"), None, "1:2:2")).unwrap();
    let whole = format!(
        "{}{}",
        envelope::row::header(),
        rows(&text, &g, Shard::ALL, 1)
    );
    assert_eq!(whole.lines().count(), 1 + 8);
    assert_eq!(
        whole,
        format!(
            "{}{}",
            envelope::row::header(),
            rows(&text, &g, Shard::ALL, 2)
        )
    );
    let shards: Vec<(String, String, String)> = (1..=3)
        .map(|k| {
            let s = Shard { k, n: 3 };
            let manifest = format!(
                "kind = \"envelope\"\nshard = \"{k}/3\"\npoints = {}\nfingerprint = \"x\"\n",
                g.len()
            );
            let csv = format!("{}{}", envelope::row::header(), rows(&text, &g, s, 2));
            (format!("shard{k}"), manifest, csv)
        })
        .collect();
    assert_eq!(envelope::merge(&shards).unwrap(), whole);
    // A missing shard is named.
    let e = envelope::merge(&shards[..2]).unwrap_err();
    assert!(e.contains("missing shard(s): 3/3"), "{e}");
    // Every row reads back with its own numbers.
    for (line, i) in whole.lines().skip(1).zip(0..) {
        let r = Record::parse(line).unwrap();
        assert_eq!(r.index, i);
        assert_eq!(r.demand_nm, g.point(i).demand_nm);
    }
}

/// The record of one point of the shipped upshift, run with the `--set`s `base`.
fn upshift_point(base: &[&str], grade: f64, demand_nm: f64, speed: f64) -> Record {
    let (sc, text) = shipped("upshift.toml");
    let g = EnvelopeGrid::new(
        &sc,
        &flags(
            &format!("{grade}:{grade}:1"),
            None,
            Some(&format!("{demand_nm}:{demand_nm}:1")),
            &format!("{speed}:{speed}:1"),
        ),
    )
    .unwrap();
    let base: Vec<String> = base.iter().map(|s| s.to_string()).collect();
    let line = envelope::run_point(&text, "t", &base, &g.point(0)).csv_line(0, &Targets::ISSUE_19);
    Record::parse(line.trim_end()).unwrap()
}

#[test]
fn points_beyond_the_gear_s_torque_or_the_torque_phase_s_power_are_infeasible() {
    let (sc, _) = shipped("upshift.toml");
    let p = &sc.machine;
    let (r1, r2) = (p.i_1 * p.i_final, p.i_2 * p.i_final);
    // 10 % above η R_2 T_max at 0.8 m/s, where the torque phase's power bound is far above
    // (the shift requested at 10 ms, before the machine gains more than 0.1 m/s: its
    // acceleration is below `T_d / (m r)`, 4 m/s²).
    let over_torque = 1.1 * gear_2_limit(&sc);
    assert!(over_torque / (p.mass_kg * p.wheel_radius_m) < 10.0);
    let w = 0.9 / p.wheel_radius_m;
    assert!(p.eta * r2 * p.motor_power_max_w / (r1 * w) > 1.2 * over_torque);
    let r = upshift_point(&["shift.at_s=0.01"], 10.0, over_torque, 0.8);
    assert_eq!(r.trackable, Some(false), "{r:?}");
    assert_eq!(r.feasibility_bound, "motor-torque");
    assert!(close(r.max_trackable_demand_nm.unwrap(), gear_2_limit(&sc)));
    assert_ne!(r.success, Some(true));
    // 15 kN·m at 2.5 m/s: below η R_2 T_max, but above η R_2 P_max / (R_1 ω_v) at the start
    // speed (10.6 kN·m), and the machine only gains speed under it before the request.
    let w = 2.5 / p.wheel_radius_m;
    let power_bound = p.eta * r2 * p.motor_power_max_w / (r1 * w);
    assert!(15_000.0 > 1.3 * power_bound && 15_000.0 < gear_2_limit(&sc));
    let r = upshift_point(&[], 10.0, 15_000.0, 2.5);
    assert_eq!(r.trackable, Some(false), "{r:?}");
    assert_eq!(r.feasibility_bound, "torque-phase-power");
    assert!(r.max_trackable_demand_nm.unwrap() <= power_bound);
    // The shipped upshift's own point is feasible, and meets the targets.
    let r = upshift_point(&[], 10.0, 10_000.0, 1.73);
    assert_eq!(r.trackable, Some(true), "{r:?}");
    assert_eq!(r.success, Some(true), "{r:?}");
}

#[test]
fn the_targets_are_the_issue_s_and_a_missed_one_is_named_with_its_value() {
    let (sc, text) = shipped("upshift.toml");
    let t = Targets::ISSUE_19;
    assert_eq!(
        (
            t.tracking_rms_rel,
            t.tracking_max_rel,
            t.lockup_step_rel,
            t.shift_duration_s
        ),
        (0.015, 0.05, 0.03, 1.5)
    );
    let r = envelope::run_point(
        &text,
        "t",
        &[],
        &EnvelopeGrid::new(
            &sc,
            &flags("10:10:1", None, Some("10000:10000:1"), "1.73:1.73:1"),
        )
        .unwrap()
        .point(0),
    );
    let (m, _) = r.outcome.clone().unwrap();
    // A target 1 % below the run's RMS is missed, and named with both numbers.
    let tight = Targets {
        tracking_rms_rel: 0.99 * m.tracking_rms_rel,
        ..t
    };
    let why = r.failure(&tight).unwrap();
    assert!(why.starts_with("tracking RMS"), "{why}");
    assert!(tight.excess(&m, 10_000.0) > 1.0 && t.excess(&m, 10_000.0) <= 1.0);
}
