//! Regression (issue 16): the downshift's off-going clutch stuck in the cross-shift, undetected.
//!
//! Physical failure: in the paper's downshift (`downshift.toml`, 15 kN·m up 25 %), clutch 2
//! sticks at the capacity it has at 1.35 s (in P2, the cross-shift): 336 N·m. It drags after
//! clutch 1 locks up; the controller, in `drive` in gear 1, commands 37 N·m of motor torque and
//! the drive torque is 4.5 kN·m against the 15 kN·m asked. The machine slows to a stand on the
//! 25 % grade and both clutches lock at standstill. No reason is reported and nothing reacts:
//! the drag is below the drag check's threshold. A clutch that drags must be found from the
//! tracking itself: no loss of tracking by more than 20 % for more than 0.5 s that no reason
//! explains, and a fault that moves the drive torque by more than 20 % for more than 0.5 s named
//! within 0.3 s.

mod common;

use common::fault_classes::FaultRun;

fn case() -> FaultRun {
    FaultRun::new(
        "downshift.toml",
        &[(r#"kind = "clutch-stuck", clutch = 2"#, 1.35)],
    )
}

#[test]
fn the_strict_invariants_hold() {
    case().assert_strict();
}

#[test]
fn the_drag_does_not_leave_the_tracking_lost_unexplained() {
    case().assert_no_unexplained_tracking_loss();
}

#[test]
fn the_dragging_clutch_is_named() {
    let r = case();
    let f = r.fault();
    assert!(f.detected_as.is_some(), "never named");
    let moved = f.drive_torque_moved.unwrap();
    if moved.count > 0 {
        let from = moved.longest_from_s.unwrap();
        assert!(
            f.detected_s.is_some_and(|t| t <= from + 0.3 + 1e-9),
            "the drive torque moved from {from} s; named at {:?}",
            f.detected_s
        );
    }
}
