//! Regression: a clutch stuck closed during a shift.
//!
//! Physical failure: the off-going clutch, stuck at the capacity it had (a valve stuck open),
//! cannot let go, and the shift went on as if it had. In the paper's downshift it slipped at
//! its 720 N·m after the lock-up of gear 1, against the clamped clutch 1: the 10 t machine was
//! braked from 1.5 m/s to a stop in 0.45 s and nothing was detected. In the paper's upshift it
//! braked against the oncoming clutch for 1.4 s, until the response check saw the motor; in the
//! interrupted upshift the synchronisation braked the motor, and through the stuck clutch the
//! machine, to a stop. Three checks now find it: the release check in the shift (the motor stays
//! at the stuck gear's speed although the model has that clutch open), the response check
//! (the motor does not move as the modelled torques make it move: a clutch that holds more
//! than modelled and a motor that gives less move it alike, and in the paper's upshift the
//! stuck clutch, slipping at some 4 rad/s at what it holds, stays outside the release check's
//! band, so it is named a motor fault) and the drag check just after a lock-up (the wheels decelerate
//! as if the drive were reversed). The reaction is the
//! limp in the stuck clutch's gear: the machine is in that gear whatever is commanded.

mod common;

use common::run;
use powershift_plant::{Gear, MachineParams};
use powershift_sim::Scenario;
use powershift_sim::recorder::TraceRow;

fn with_stuck(name: &str, duration_s: f64, t0: f64, clutch: u8) -> Scenario {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let text = std::fs::read_to_string(dir.join(name)).unwrap();
    let text =
        format!("{text}\n[[faults]]\nkind = \"clutch-stuck\"\nclutch = {clutch}\nstart_s = {t0}\n");
    Scenario::from_toml_str(&text, name, &[format!("sim.duration_s={duration_s}")]).unwrap()
}

fn nominal(name: &str) -> Scenario {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    Scenario::load(&dir.join(name), &["sim.duration_s=5".to_string()]).unwrap()
}

fn first(rows: &[TraceRow], phase: &str) -> f64 {
    rows.iter().find(|r| r.phase.name() == phase).unwrap().t_s
}

/// The case, its checks: found as a clutch that holds, limp in its gear, the machine keeps
/// moving, and once the other clutch has let go it drives in the stuck gear with what the
/// stuck capacity allows, `T_d = min(T_d*, eta R_g c)`.
fn check(sc: &Scenario, rows: &[TraceRow], t0: f64, clutch: u8, steady_demand: bool) {
    let p: &MachineParams = &sc.machine;
    let gear = if clutch == 1 {
        Gear::First
    } else {
        Gear::Second
    };
    let r_g = p.total_ratio(gear);
    let found = rows
        .iter()
        .find(|r| r.t_s >= t0 && r.reason.name().starts_with("fault-"))
        .unwrap_or_else(|| panic!("{}: not found", sc.name));
    assert!(found.t_s >= t0);
    // Named as a clutch that holds, or as a motor that does not move as the modelled torques
    // make it move: with the off-going clutch let go in the model and the oncoming one
    // slipping, `J_m w_m' = T_m - T_c1 - T_c2`; a motor that stays at the stuck gear's speed
    // says that the motor gives less, or the clutches take more, than modelled, and the speeds
    // alone cannot tell which until the model's motion has left the gear's band (the release
    // check). Either way the machine is in that gear, which the reaction must follow.
    assert!(
        ["fault-clutch-not-released", "fault-motor-response"].contains(&found.reason.name()),
        "{}: found as {}",
        sc.name,
        found.reason.name()
    );
    let after: Vec<&TraceRow> = rows.iter().filter(|r| r.t_s >= found.t_s).collect();
    assert!(
        after
            .iter()
            .all(|r| r.phase.name() == "fault-limp" && r.gear == clutch),
        "{}",
        sc.name
    );
    let v0 = rows.iter().find(|r| r.t_s >= t0).unwrap().vehicle_speed_m_s;
    let v_min = rows
        .iter()
        .filter(|r| r.t_s >= t0)
        .map(|r| r.vehicle_speed_m_s)
        .fold(f64::INFINITY, f64::min);
    assert!(
        v_min >= 0.5 * v0,
        "{}: {v0} m/s fell to {v_min} m/s",
        sc.name
    );
    let stuck_nm = rows.iter().find(|r| r.t_s >= t0).unwrap().capacity_nm[usize::from(clutch - 1)];
    // Once the other clutch has let go (a second after the finding), with a constant demand,
    // wherever it is steady (it changed by less than 2 kN·m/s over the last 0.1 s) and the
    // governor is out of play (the motor below 90 % of its speed limit: the governor's band
    // starts at 95 %, earlier by its lead): below what the stuck clutch carries, the gear is
    // locked and the demand delivered; above it, the stuck clutch slips at its capacity and
    // delivers that.
    let carried = p.eta * r_g * stuck_nm;
    let mut checked = 0;
    if !steady_demand {
        // A driver's demand: over the last second the drive follows it as the drive law does in
        // gear, within 10 % on average (a demand that changes is delivered some 30 to 90 ms
        // late, and the ramp's grade comes in unannounced).
        let last: Vec<&&TraceRow> = after.iter().filter(|r| r.t_s >= found.t_s + 1.0).collect();
        let err: f64 = last
            .iter()
            .map(|r| {
                (r.drive_torque_nm - r.drive_torque_demand_nm.min(p.eta * r_g * stuck_nm)).abs()
            })
            .sum();
        let mean: f64 = last.iter().map(|r| r.drive_torque_demand_nm.abs()).sum();
        assert!(
            err <= 0.1 * mean,
            "{}: tracking error {}",
            sc.name,
            err / mean
        );
        return;
    }
    let lag = (0.1 / sc.controller.period_s).round() as usize;
    for w in after
        .windows(lag + 1)
        .filter(|w| w[lag].t_s >= found.t_s + 1.0)
    {
        let (a, r) = (w[0], w[lag]);
        let rate = (r.drive_torque_demand_nm - a.drive_torque_demand_nm) / (r.t_s - a.t_s);
        if rate.abs() > 2000.0 || r.omega_m_rad_s > 0.9 * p.motor_speed_max_rad_s {
            continue;
        }
        checked += 1;
        let demand = r.drive_torque_demand_nm;
        let want = demand.min(carried);
        assert!(
            (r.drive_torque_nm - want).abs() <= 0.02 * want.abs() + 50.0,
            "{} at {}: {} N m, want {want}",
            sc.name,
            r.t_s,
            r.drive_torque_nm
        );
        if demand < 0.95 * carried {
            let wm = r.omega_m_rad_s;
            assert!(
                (wm - r_g * r.omega_v_rad_s).abs() <= 0.01 * wm.abs() + 0.1,
                "{}: {r:?}",
                sc.name
            );
        }
    }
    assert!(
        checked > 100,
        "{}: only {checked} samples to check",
        sc.name
    );
}

#[test]
fn a_clutch_stuck_in_the_paper_upshift_is_found_and_the_machine_limps_in_its_gear() {
    let (_, nominal) = run(&nominal("upshift.toml"));
    let t0 = first(&nominal, "torque-handover");
    let sc = with_stuck("upshift.toml", 5.0, t0, 1);
    let (r, rows) = run(&sc);
    assert!(r.invariants.strict_hold(), "{:?}", r.invariants);
    check(&sc, &rows, t0, 1, true);
}

#[test]
fn a_clutch_stuck_in_the_paper_downshift_is_found_after_the_lock_up_and_does_not_stop_the_machine()
{
    let (_, nominal) = run(&nominal("downshift.toml"));
    let t0 = first(&nominal, "p1-first-smooth");
    let sc = with_stuck("downshift.toml", 5.0, t0, 2);
    let (r, rows) = run(&sc);
    assert!(r.invariants.strict_hold(), "{:?}", r.invariants);
    check(&sc, &rows, t0, 2, true);
}

#[test]
fn a_clutch_stuck_before_an_interrupted_upshift_is_found_in_the_synchronisation() {
    let sc = with_stuck("load-and-carry.toml", 8.0, 2.0, 1);
    let (r, rows) = run(&sc);
    assert!(r.invariants.strict_hold(), "{:?}", r.invariants);
    // The synchronisation found it: the motor never left gear 1's speed.
    let found = rows
        .iter()
        .find(|r| r.reason.name() == "fault-clutch-not-released")
        .unwrap();
    let sync = rows
        .iter()
        .find(|r| r.phase.name() == "int-sync")
        .unwrap()
        .t_s;
    assert!(
        found.t_s >= sync && found.t_s <= sync + 0.2,
        "{} vs {sync}",
        found.t_s
    );
    check(&sc, &rows, 2.0, 1, false);
}
