//! Regression: a break-away could stop a run with "more than 64 events within one step".
//!
//! Physical failure: when a stuck clutch's demanded torque crossed its capacity, the event
//! locator returned a point where the break-away indicator was exactly zero. The mode
//! selection, allowed to stick at equality, kept the clutch stuck; the next step started
//! from an indicator of zero, found the "crossing" again at an offset below the rounding of
//! `t`, and time stopped advancing. The locator now returns a point where the indicator is
//! strictly negative, so the update always sees the violation it must resolve.
mod common;
use common::*;

const STORM: &str = r#"
[machine]
clutch_capacity_max_nm = 90
[road]
grade_percent = 0.0
rolling_resistance = 0.02
[start]
speed_m_s = 2.0
gear = 1
[demand]
drive_torque_nm = [[0,5000],[0.5,5000],[1.0,33000],[1.2,33000],[1.3,3000],[3,3000]]
[controller]
kind = "hold"
[sim]
duration_s = 3.0
"#;

/// The hold controller without the simulator's pre-roll, as the run was when reported: its
/// acceleration estimate starts at zero, which is what brought the break-away to t = 0.413 s.
struct NoPreRoll(powershift_control::hold::HoldGear);

impl powershift_control::Controller for NoPreRoll {
    fn step(
        &mut self,
        m: &powershift_control::Measurement,
        d: &powershift_control::Demand,
    ) -> (powershift_control::Command, powershift_control::Telemetry) {
        if m.t_s < 0.0 {
            // What the run held at t = 0 when reported: the hold law with a zero acceleration
            // estimate, clutch 1 clamped.
            let cmd = powershift_control::Command {
                motor_torque_nm: d.drive_torque_nm / (0.9 * 3.74 * 15.429),
                capacity_nm: [90.0, 0.0],
                brake_nm: 0.0,
            };
            return (
                cmd,
                powershift_control::Telemetry::drive(powershift_control::Gear::First),
            );
        }
        self.0.step(m, d)
    }
}

fn run_as_reported(
    sc: &powershift_sim::Scenario,
) -> Result<powershift_sim::RunSummary, powershift_sim::SimError> {
    let hold = powershift_control::hold::HoldConfig {
        model: sc.machine,
        gear: sc.start_gear,
        inertia_compensation: true,
    }
    .build()
    .unwrap();
    let mut rec = powershift_sim::recorder::NullRecorder;
    powershift_sim::simulate_with(sc, &mut NoPreRoll(hold), &mut rec)
}

#[test]
fn the_reported_case_runs_with_one_break_away() {
    let r = run_as_reported(&scenario(STORM)).unwrap();
    let c1: Vec<_> = r
        .events
        .iter()
        .filter(|e| e.contact == "clutch1")
        .map(|e| e.change)
        .collect();
    assert_eq!(c1, ["break-away"], "{:?}", r.events);
    assert!((r.events[0].t_s - 0.413).abs() < 1e-3, "{:?}", r.events);
}

#[test]
fn with_the_pre_roll_the_clutch_slips_from_the_start_and_slips_on() {
    let (r, rows) = run(&scenario(STORM));
    // In equilibrium at 5 kN m the motor already needs more than the 90 N m clamp.
    assert!(r.events.is_empty(), "{:?}", r.events);
    assert!(!rows[0].locked[0]);
    // The 90 N m clamp cannot hold the motor torque of the 33 kN m demand: it slips on.
    assert!(rows.last().unwrap().slip_rad_s[0] > 0.0);
    assert!(r.energy_balance_rel_error < 1e-4);
}

#[test]
fn break_away_never_stalls_time_across_capacities_ratios_and_steps() {
    for cap in [60.0, 90.0, 120.0, 200.0] {
        for ratio in [1.0, 1.5, 2.0] {
            for (period, step) in [(1e-3, 1e-3), (1e-2, 1e-3), (1e-2, 1e-2), (1e-3, 2.5e-4)] {
                let sets = [
                    format!("machine.clutch_capacity_max_nm={cap}"),
                    format!("machine.static_kinetic_ratio={ratio}"),
                    format!("controller.period_s={period}"),
                    format!("sim.max_step_s={step}"),
                ];
                let sets: Vec<&str> = sets.iter().map(String::as_str).collect();
                let sc = scenario_with(STORM, &sets);
                let r = run_as_reported(&sc).unwrap_or_else(|e| panic!("{sets:?}: {e}"));
                assert!(
                    r.energy_balance_rel_error < 1e-4,
                    "{sets:?}: {}",
                    r.energy_balance_rel_error
                );
            }
        }
    }
}
