//! The drive checks on real runs (issue 16; their counting on synthetic rows is unit-tested in
//! `src/invariants/drive.rs` and `src/invariants/fault.rs`): the shipped shifts count no surge
//! and no unexplained loss of tracking, the per-shift peak acceleration is the trace's, and a
//! fault run is compared with its fault-free twin.

mod common;

use common::run;
use powershift_plant::{Gear, MachineParams};
use powershift_sim::Scenario;

fn shipped(name: &str, extra: &str) -> Scenario {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let text = std::fs::read_to_string(dir.join(name)).unwrap() + extra;
    Scenario::from_toml_str(&text, name, &[]).unwrap()
}

#[test]
fn the_shipped_shifts_and_starts_count_no_surge_and_no_unexplained_loss_of_tracking() {
    // (The cycles, load-and-carry and transport: shift_management.rs.)
    for name in [
        "upshift.toml",
        "downshift.toml",
        "hold-uphill.toml",
        "standstill-start.toml",
    ] {
        let (r, _) = run(&shipped(name, ""));
        let d = r.drive_checks;
        assert_eq!(d.surge.episodes.count, 0, "{name}: {d:?}");
        assert_eq!(d.unexplained_tracking_loss.count, 0, "{name}: {d:?}");
        assert!(r.fault_response.is_none(), "{name}: no faults, no response");
    }
}

#[test]
fn the_shifts_peak_acceleration_is_the_largest_of_its_window_and_the_runs_of_the_run() {
    for name in ["upshift.toml", "downshift.toml"] {
        let (r, rows) = run(&shipped(name, ""));
        let s = r.shift.as_ref().unwrap();
        let peak = |from: f64, to: f64| {
            rows.iter()
                .filter(|x| x.t_s >= from && x.t_s <= to)
                .map(|x| x.vehicle_accel_m_s2.abs())
                .fold(0.0, f64::max)
        };
        assert_eq!(
            s.peak_accel_m_s2,
            peak(s.shift_start_s, s.window_end_s),
            "{name}"
        );
        assert_eq!(
            r.drive_checks.peak_accel_m_s2,
            peak(0.0, f64::INFINITY),
            "{name}"
        );
        // The run's jerk is filtered as the shift's, over more samples.
        assert!(r.drive_checks.peak_jerk_m_s3 >= s.peak_jerk_m_s3, "{name}");
    }
}

#[test]
fn a_fault_run_is_compared_with_the_same_run_without_the_fault() {
    // The motor derated to 10 % from 0.3 s, in gear 1 before the upshift: whatever the
    // controller does, the drive torque can be at most eta R_1 0.1 T_max, well below the
    // 10 kN m the fault-free run delivers, until the end of the run.
    let p = MachineParams::wheel_loader_10t();
    let most = p.eta * p.total_ratio(Gear::First) * 0.1 * p.motor_torque_max_nm;
    assert!(most < 0.8 * 10_000.0, "{most}");
    let sc = shipped(
        "upshift.toml",
        "\n[[faults]]\nkind = \"motor-derate\"\nfraction = 0.1\nstart_s = 0.3\n",
    );
    let (r, _) = run(&sc);
    let f = r.fault_response.unwrap();
    assert_eq!(f.kind, "motor-derate");
    assert_eq!(f.start_s, 0.3);
    let moved = f
        .drive_torque_moved
        .expect("simulate compares with the fault-free run");
    assert_eq!(f.moved(), Some(true));
    assert!(moved.count >= 1, "{moved:?}");
    // From the fault's start plus the motor's lag to the end of the 3 s run.
    assert!(moved.longest_s > 2.0, "{moved:?}");
    // The summary carries both.
    let json = powershift_sim::output::summary_json(&sc, &r);
    assert!(json["drive_checks"]["surge"]["count"].is_u64());
    assert_eq!(json["fault_response"]["kind"], "motor-derate");
}
