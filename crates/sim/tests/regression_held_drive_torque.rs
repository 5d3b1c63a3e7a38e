//! Regression: the drive torque logged while the machine is held at standstill (found by an
//! independent check of the trace's physics).
//!
//! Physical failure: the 10 t loader held at standstill on a 20 % grade under an 8 kN·m demand.
//! The plant holds it: nothing moves, no power flows, and the final drive's static ratio may be
//! anything between `eta` and `1/eta` (its gear mesh's static friction), so some ratio leaves a
//! reaction the rolling contact can take. The trace still logged the drive torque at `eta`,
//! 8000 N·m against a grade torque of 11181 N·m: `resistance_torque_nm` then showed a road
//! reaction of 3181 N·m, 1504 N·m more than the 1677 N·m the rolling resistance can supply. The
//! trace now logs the torque through the ratio that holds: the road's reaction at its limit,
//! the mesh taking the rest (`recorder::TraceRow::new`); nothing else of the run changes.

use powershift_plant::road::Resistance;
use powershift_sim::Scenario;
use powershift_sim::recorder::MemoryRecorder;
use std::path::Path;

fn held_run(sets: &[&str]) -> (Scenario, Vec<powershift_sim::recorder::TraceRow>) {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/standstill-start.toml");
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let sc = Scenario::load(&file, &sets).unwrap();
    let mut rec = MemoryRecorder::default();
    powershift_sim::simulate(&sc, &mut rec).unwrap();
    (sc, rec.rows)
}

#[test]
fn held_at_standstill_the_road_s_reaction_stays_within_what_it_can_supply() {
    held_within_the_road_s_reaction("hold");
}

#[test]
#[ignore = "open in issue 17: the estimator-based paper controller delivers the 8 kN m demand through the reverse flow's gain r/eta as soon as the machine creeps back, and on this 20 % grade it rolls back (0.25 m/s at 1 s) instead of being held; the hold controller's case alone is run by the test below"]
fn held_at_standstill_under_the_paper_controller_the_road_s_reaction_stays_within_what_it_can_supply()
 {
    held_within_the_road_s_reaction("paper");
}

fn held_within_the_road_s_reaction(kind: &str) {
    {
        let (sc, rows) = held_run(&[
            "road.grade_percent=20",
            "demand.drive_torque_nm=8000",
            "sim.duration_s=1",
            &format!("controller.kind={kind}"),
        ]);
        let res = Resistance::new(&sc.machine, &sc.road);
        let m = &sc.machine;
        let ratio = m.i_1 * m.i_final;
        let held: Vec<_> = rows
            .iter()
            .filter(|r| r.vehicle_speed_m_s == 0.0 && r.vehicle_accel_m_s2 == 0.0)
            .collect();
        assert!(
            held.len() > 900,
            "{kind}: the machine is held ({} samples)",
            held.len()
        );
        for r in held {
            // The rolling contact's part of the reaction (the brake's is apart).
            let contact = r.resistance_torque_nm - res.grade_nm;
            assert!(
                contact.abs() <= res.rolling_nm * (1.0 + 1e-9) + 1e-6,
                "{kind} at {} s: the road reacts {contact} N m, it can supply {}",
                r.t_s,
                res.rolling_nm
            );
            // The drive torque is the gearbox's through a ratio between the two efficiencies.
            let gearbox = ratio * r.clutch_torque_nm[0];
            let (lo, hi) = (m.eta * gearbox, gearbox / m.eta);
            assert!(
                r.drive_torque_nm >= lo.min(hi) - 1e-6 && r.drive_torque_nm <= lo.max(hi) + 1e-6,
                "{kind} at {} s: drive torque {} outside [{lo}, {hi}]",
                r.t_s,
                r.drive_torque_nm
            );
        }
    }
}

#[test]
fn a_held_machine_whose_reaction_fits_at_eta_keeps_its_logged_torques() {
    // The shipped standstill start is held at eta within the rolling resistance: its trace is
    // byte-identical to before the fix (checked by the fingerprint of the shipped scenarios),
    // and here the drive torque is eta R T_c to the bit.
    let (sc, rows) = held_run(&["sim.duration_s=0.2"]);
    let m = &sc.machine;
    let held = rows
        .iter()
        .filter(|r| r.vehicle_speed_m_s == 0.0 && r.vehicle_accel_m_s2 == 0.0)
        .count();
    assert!(held > 50, "{held} held samples");
    for r in rows.iter().filter(|r| r.vehicle_speed_m_s == 0.0) {
        let at_eta = m.eta * (m.i_1 * m.i_final) * r.clutch_torque_nm[0]
            + m.eta * (m.i_2 * m.i_final) * r.clutch_torque_nm[1];
        assert!(
            (r.drive_torque_nm - at_eta).abs() <= 1e-9 * at_eta.abs(),
            "{} s: {} against {at_eta}",
            r.t_s,
            r.drive_torque_nm
        );
    }
}
