//! Shift management (issue 5): the manager's choices on the road, the interrupted shift's
//! physics, the driver model in the loop, and the shipped work cycles.
//!
//! Each test states the physics it checks: the kind the paper's rule gives for the road, the
//! friction an interrupted shift cannot exceed, no roll-back and no tie-up, the resistance
//! estimate against the road's own formula, the lock-up step of the interrupted engagement
//! against eq. TorqueDrop at its designed slip rate.

mod common;

use common::{run, scenario, scenario_with};
use powershift_sim::cycle::CycleMetrics;
use powershift_sim::recorder::TraceRow;

const FLAT: &str = r#"
[machine]
preset = "wheel-loader-10t"
[road]
grade_percent = 0.0
rolling_resistance = 0.02
[start]
speed_m_s = 1.7
gear = 1
[demand]
drive_torque_nm = 6000.0
[controller]
kind = "auto"
[sim]
duration_s = 4.0
"#;

fn cycle(r: &powershift_sim::metrics::RunSummary) -> &CycleMetrics {
    r.cycle
        .as_ref()
        .expect("a run with shift management has cycle figures")
}

/// `100 (sin a + f_r cos a)`: the resistance of grade and rolling as an equivalent grade.
fn equivalent_grade_percent(grade_percent: f64, rolling: f64) -> f64 {
    let a = (grade_percent / 100.0).atan();
    100.0 * (a.sin() + rolling * a.cos())
}

#[test]
fn on_the_flat_the_manager_interrupts_and_saves_almost_all_the_friction() {
    let (auto, rows) = run(&scenario(FLAT));
    let (power, _) = run(&scenario_with(FLAT, &["manager.kind=power"]));
    let (a, p) = (cycle(&auto), cycle(&power));
    assert_eq!(a.shift_log.len(), 1, "{:?}", a.shift_log);
    assert_eq!(p.shift_log.len(), 1, "{:?}", p.shift_log);
    let (sa, sp) = (&a.shift_log[0], &p.shift_log[0]);
    // Same decision, at the same speed: only the kind differs.
    assert_eq!(
        (sa.decision, sp.decision),
        ("upshift-speed", "upshift-speed")
    );
    assert!((sa.speed_m_s - sp.speed_m_s).abs() < 1e-9);
    assert_eq!(sa.kind, "interrupted");
    assert_eq!(sa.kind_reason, "grade-below-threshold");
    assert_eq!(sp.kind, "power");
    // The interrupted shift slips its clutches only at the engagement: at most the engaging
    // capacity times the engagement slip, for the time the slip takes through zero at Γ_e,
    // plus the opening clutch's residual capacity over the synchronisation.
    use powershift_control::interrupted as i;
    let p10 = powershift_plant::MachineParams::wheel_loader_10t();
    let engage = i::ENGAGE_FRACTION
        * p10.clutch_capacity_max_nm
        * i::ENGAGE_SLIP_RAD_S
        * (i::ENGAGE_SLIP_RAD_S / i::ENGAGE_RATE_RAD_S2);
    let in_shift = rows.iter().filter(|r| !r.shift_kind.name().is_empty());
    let max_slip = in_shift
        .map(|r| r.slip_rad_s[0].abs().max(r.slip_rad_s[1].abs()))
        .fold(0.0, f64::max);
    let opening = i::OPEN_NM * max_slip * sa.duration_s;
    assert!(
        sa.friction_energy_j < engage + opening,
        "interrupted shift heat {} J above the bound {} J",
        sa.friction_energy_j,
        engage + opening
    );
    // ...and a power shift of the same speeds pays the slip of the whole inertia phase.
    let ratio = sa.friction_energy_j / sp.friction_energy_j;
    assert!(ratio < 0.01, "friction ratio interrupted/power = {ratio}");
    // The price: traction. The power shift keeps it; the interrupted one gives it up for
    // most of the shift, and the impulse lost is at least the demand over the time without it.
    assert!(
        sp.traction_interruption_s < 0.05,
        "{}",
        sp.traction_interruption_s
    );
    assert!(
        sa.traction_interruption_s > 0.5,
        "{}",
        sa.traction_interruption_s
    );
    assert!(sa.lost_impulse_nms > 0.5 * 6000.0 * sa.traction_interruption_s);
    assert_eq!(auto.tie_up_samples, 0);
}

#[test]
fn the_interrupted_engagement_locks_up_at_its_designed_slip_rate() {
    // Eq. TorqueDrop with the slip rate before lock-up is checked by the events module; here
    // the rate itself: the forced engagement holds `Γ_e` through zero slip, so the step is the
    // eq. at `Γ_e`, a fraction of the demand instead of the whole demand.
    let (r, _) = run(&scenario(FLAT));
    let lock = r
        .events
        .iter()
        .filter_map(|e| e.lockup.as_ref().map(|l| (e.contact, l)))
        .find(|(c, _)| *c == "clutch2")
        .expect("clutch 2 locks up");
    let rate = lock.1.slip_rate_before_rad_s2;
    let design = -powershift_control::interrupted::ENGAGE_RATE_RAD_S2;
    assert!(
        (rate - design).abs() < 0.15 * design.abs(),
        "slip rate at lock-up {rate} rad/s^2, designed {design}"
    );
    assert!(
        (lock.1.step_nm - lock.1.step_predicted_nm).abs() < 0.02 * lock.1.step_predicted_nm.abs()
    );
    assert!(lock.1.step_nm.abs() < 0.15 * 6000.0, "{}", lock.1.step_nm);
}

#[test]
fn during_the_synchronisation_no_clutch_carries_torque() {
    let (_, rows) = run(&scenario(FLAT));
    let sync: Vec<&TraceRow> = rows
        .iter()
        .filter(|r| r.phase.name() == "int-sync")
        .collect();
    assert!(sync.len() > 50, "{} sync samples", sync.len());
    for r in &sync {
        for k in 0..2 {
            assert!(
                r.clutch_torque_nm[k].abs() <= powershift_control::interrupted::OPEN_NM + 1e-9,
                "t = {}: clutch {} carries {} N m",
                r.t_s,
                k + 1,
                r.clutch_torque_nm[k]
            );
        }
    }
}

const HILL: &str = r#"
[machine]
preset = "wheel-loader-10t"
[road]
grade_percent = 20.0
rolling_resistance = 0.02
[start]
speed_m_s = 0.0
gear = 1
[driver]
target_speed_m_s = [[0.0, 0.0], [4.0, 3.0]]
[controller]
kind = "auto"
[sim]
duration_s = 8.0
"#;

#[test]
fn from_standstill_up_twenty_percent_through_a_power_shift_without_rolling_back() {
    let (r, rows) = run(&scenario(HILL));
    let c = cycle(&r);
    assert!(c.shifts.power_upshifts >= 1, "{:?}", c.shifts);
    let s = &c.shift_log[0];
    assert_eq!((s.kind, s.kind_reason), ("power", "uphill-low-speed"));
    // The machine never rolls back: not at the start (the driver's integrator starts at the
    // grade's holding torque), not during the shift.
    let v_min = rows
        .iter()
        .map(|r| r.vehicle_speed_m_s)
        .fold(f64::INFINITY, f64::min);
    assert!(v_min >= 0.0, "lowest speed {v_min} m/s");
    assert!(s.min_speed_m_s > 1.0, "{}", s.min_speed_m_s);
    // The resistance the controller inferred from its motor torque and the measured
    // acceleration is the road's: grade and rolling as an equivalent grade.
    let expected = equivalent_grade_percent(20.0, 0.02);
    assert!(
        (s.resistance_grade_est_percent - expected).abs() < 0.01 * expected,
        "estimated {} %, road {expected} %",
        s.resistance_grade_est_percent
    );
    assert_eq!(c.tie_up_moving_samples, 0);
    assert_eq!(r.tie_up_samples, 0);
    assert_eq!(r.overspeed_samples, 0);
    assert!(r.energy_balance_rel_error < 1e-9);
    // The driver follows the target: 3 m/s reached within its lag.
    let last = rows.last().unwrap();
    assert!(
        (last.vehicle_speed_m_s - 3.0).abs() < 0.1,
        "{}",
        last.vehicle_speed_m_s
    );
}

#[test]
fn uphill_the_rule_weighs_the_speed_an_interruption_would_cost() {
    // With the paper's low-speed band narrowed to 1 m/s, the upshift at 2 m/s on 20 % is
    // outside it; but without traction the machine would lose `g ĝ t_int` = 9.81 * 0.216 * 1 s
    // = 2.1 m/s, more than it has: a power shift, for that reason.
    let (r, _) = run(&scenario_with(HILL, &["manager.power_speed_max_m_s=1.0"]));
    let s = &cycle(&r).shift_log[0];
    assert_eq!(
        (s.kind, s.kind_reason),
        ("power", "would-stop-during-interruption")
    );
    // On 6 % at 3 m/s an interruption (about 2.4 s, estimated) leaves 1.1 m/s: the rule
    // interrupts, the speed being above the band. (On 20 % it would stop the machine.)
    let (r, rows) = run(&scenario_with(
        HILL,
        &[
            "road.grade_percent=6.0",
            "manager.power_speed_max_m_s=1.0",
            "manager.upshift_speed_m_s=3.0",
            "driver.target_speed_m_s=[[0.0, 0.0], [4.0, 3.6]]",
        ],
    ));
    let s = &cycle(&r).shift_log[0];
    assert_eq!(
        (s.kind, s.kind_reason),
        ("interrupted", "speed-above-threshold")
    );
    let v_loss = s.speed_m_s - s.min_speed_m_s;
    let g_hat = s.resistance_grade_est_percent / 100.0;
    // The speed lost is what the estimate predicts for the time without traction (the
    // resistance decelerates the vehicle alone: dv/dt = -g ĝ), within the ramps' share.
    let predicted = 9.81 * g_hat * s.traction_interruption_s;
    assert!(
        (v_loss - predicted).abs() < 0.25 * predicted,
        "lost {v_loss} m/s, predicted {predicted} m/s"
    );
    assert!(rows.iter().all(|r| r.vehicle_speed_m_s >= 0.0));
}

/// A target speed that swings across both shift speeds every `half` seconds.
fn swinging(half_s: f64, lo: f64, hi: f64, n: usize) -> String {
    let mut pts = vec!["[0.0, 1.5]".to_string()];
    for k in 1..=n {
        let v = if k % 2 == 1 { hi } else { lo };
        pts.push(format!("[{:.1}, {v}]", k as f64 * half_s));
    }
    format!(
        r#"
[machine]
preset = "wheel-loader-10t"
[road]
rolling_resistance = 0.02
[start]
speed_m_s = 1.5
gear = 1
[driver]
target_speed_m_s = [{}]
bandwidth_rad_s = 3.0
[controller]
kind = "auto"
[manager]
dwell_s = 4.0
[sim]
duration_s = {}
"#,
        pts.join(", "),
        half_s * n as f64
    )
}

#[test]
fn hysteresis_and_dwell_prevent_hunting() {
    // Inside the hysteresis band (between v_down = 1.1 and v_up = 2.0 m/s) nothing shifts.
    let inside = swinging(1.5, 1.3, 1.8, 10);
    let (r, _) = run(&scenario(&inside));
    assert_eq!(cycle(&r).shifts.total, 0, "{:?}", cycle(&r).shift_log);
    // Across both thresholds every 1.5 s, the dwell of 4 s spaces the shifts: no shift
    // starts within 4 s of the end of the one before.
    let across = swinging(1.5, 0.6, 2.6, 16);
    let (r, _) = run(&scenario(&across));
    let log = &cycle(&r).shift_log;
    assert!(log.len() >= 2, "{log:?}");
    for w in log.windows(2) {
        assert!(
            w[1].start_s - w[0].end_s >= 4.0 - 1e-9,
            "shift at {} only {} s after the one before",
            w[1].start_s,
            w[1].start_s - w[0].end_s
        );
    }
    // At most one shift per dwell time over the run.
    assert!(log.len() as f64 <= 24.0 / 4.0 + 1.0, "{} shifts", log.len());
}

fn shipped(name: &str) -> powershift_sim::Scenario {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(name);
    powershift_sim::Scenario::load(&path, &[]).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn shipped_cycles_shift_both_ways_and_never_tie_up() {
    for (name, power_min, interrupted_min) in
        [("load-and-carry.toml", 1, 3), ("transport.toml", 1, 1)]
    {
        let (r, rows) = run(&shipped(name));
        let c = cycle(&r);
        assert_eq!(c.tie_up_moving_samples, 0, "{name}");
        // Not even at standstill: the controller never closes both clutches.
        assert!(
            rows.iter().all(|x| !(x.capacity_cmd_nm[0] > 0.0
                && x.capacity_cmd_nm[1] > 0.0
                && x.locked[0]
                && x.locked[1])),
            "{name}: both clutches closed"
        );
        assert_eq!(r.overspeed_samples, 0, "{name}");
        assert!(r.energy_balance_rel_error < 1e-9, "{name}");
        // The drive checks: no surge above the driver's demand, no loss of tracking that no
        // reason explains (the interrupted shifts' traction interruption is theirs by design).
        let d = r.drive_checks;
        assert_eq!(d.surge.episodes.count, 0, "{name}: {d:?}");
        assert_eq!(d.unexplained_tracking_loss.count, 0, "{name}: {d:?}");
        let s = &c.shifts;
        assert_eq!(s.aborted, 0, "{name}: {:?}", c.shift_log);
        assert!(
            s.power_upshifts + s.power_downshifts >= power_min,
            "{name}: {s:?}"
        );
        assert!(
            s.interrupted_upshifts + s.interrupted_downshifts >= interrupted_min,
            "{name}: {s:?}"
        );
        for x in &c.shift_log {
            // The rule the docs state: a power shift only uphill at low speed.
            if x.kind == "power" {
                assert!(x.grade_percent > 5.0 && x.speed_m_s < 3.5, "{name}: {x:?}");
                assert!(x.min_speed_m_s > 0.0, "{name}: rolled back in {x:?}");
            }
        }
        assert!(c.refusals.is_empty(), "{name}: {:?}", c.refusals);
    }
}

#[test]
fn grade_against_distance_is_applied_where_the_machine_is() {
    let text = r#"
[machine]
preset = "wheel-loader-10t"
[road]
grade_percent = [[0.0, 0.0], [10.0, 0.0], [10.5, 8.0]]
grade_against = "distance"
[start]
speed_m_s = 2.0
gear = 1
[demand]
drive_torque_nm = 9000.0
[controller]
kind = "hold"
[sim]
duration_s = 8.0
"#;
    let (_, rows) = run(&scenario(text));
    for r in &rows {
        let want = if r.distance_m <= 10.0 {
            0.0
        } else if r.distance_m >= 10.5 {
            8.0
        } else {
            16.0 * (r.distance_m - 10.0)
        };
        assert!(
            (r.grade_percent - want).abs() < 1e-9,
            "{} m: {}",
            r.distance_m,
            r.grade_percent
        );
        // The plant's resistance is the road's at that grade (rolling 0.02 by default).
        let p = powershift_plant::MachineParams::wheel_loader_10t();
        let a = (r.grade_percent / 100.0).atan();
        let w = p.mass_kg * p.gravity_m_s2 * p.wheel_radius_m;
        let v = r.omega_v_rad_s;
        let aero = 0.5
            * p.air_density_kg_m3
            * p.drag_coefficient
            * p.frontal_area_m2
            * p.wheel_radius_m.powi(3)
            * v
            * v.abs();
        let t_v = w * (a.sin() + 0.02 * a.cos()) + aero;
        assert!(
            (r.resistance_torque_nm - t_v).abs() < 1e-6 * w,
            "{} m",
            r.distance_m
        );
    }
    // The distance is the integral of the speed.
    let x_end = rows.last().unwrap().distance_m;
    let integral: f64 = rows
        .windows(2)
        .map(|w| 0.5 * (w[0].vehicle_speed_m_s + w[1].vehicle_speed_m_s) * (w[1].t_s - w[0].t_s))
        .sum();
    assert!((x_end - integral).abs() < 1e-9 * integral);
}

#[test]
fn bad_cycle_sections_are_refused_naming_the_field() {
    let cases: [(&str, &[&str], &str); 6] = [
        (
            FLAT,
            &["controller.kind=paper", "manager.dwell_s=1.0"],
            "manager",
        ),
        (
            FLAT,
            &["manager.downshift_speed_m_s=3.0"],
            "manager.downshift_speed_m_s",
        ),
        (FLAT, &["manager.kind=sometimes"], "manager.kind"),
        (FLAT, &["manager.ramp_s=0.0"], "manager.ramp_s"),
        (HILL, &["road.grade_against=altitude"], "road.grade_against"),
        (HILL, &["demand.drive_torque_nm=1000.0"], "driver"),
    ];
    for (text, sets, field) in cases {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        let e = powershift_sim::Scenario::from_toml_str(text, "t", &sets)
            .expect_err(&format!("{sets:?} should be refused"))
            .to_string();
        assert!(e.contains(field), "{sets:?}: {e}");
    }
}

#[test]
fn a_grade_gear_two_cannot_hold_keeps_gear_one_at_its_governed_top_speed() {
    // 25 % with a target above gear 1's top speed: at gear 1's speed limit gear 2 could not
    // hold the speed (and the interruption would stop the machine), so the manager keeps
    // gear 1, or shifts once with power; no kick-down loop.
    let (r, rows) = run(&scenario_with(
        HILL,
        &[
            "road.grade_percent=25.0",
            "driver.target_speed_m_s=[[0.0, 0.0], [4.0, 6.0]]",
            "sim.duration_s=30.0",
        ],
    ));
    let c = cycle(&r);
    assert!(c.shifts.total <= 1, "{:?}", c.shift_log);
    assert!(
        c.shift_log.iter().all(|s| s.kind == "power"),
        "{:?}",
        c.shift_log
    );
    assert!(rows.iter().all(|x| x.vehicle_speed_m_s >= 0.0));
    assert!(r.invariants.hold());
}
