//! Regression: on the shipped TCU scenario (real pickups, a 10 ms task), the estimator's
//! model of the off-going clutch slipped on against its own friction, its slip rate jumped to
//! 600 rad/s², and the drive torque fell by a quarter in the torque phase.
//!
//! In the torque-slip phase of `scenarios/upshift-tcu.toml` clutch 1 breaks away at a slip
//! of a fraction of a rad/s, then sticks again. The estimator followed the break-away but its
//! model slip drifted to the other side of zero (−0.6 rad/s at 0.71 s) and never "reached"
//! zero from an armed side, so the model could not stick; when the slip direction then
//! turned round, the modelled friction flipped sign and the estimated slip rate jumped to
//! 600 rad/s². The slip law answered with −594 N·m of motor torque: the drive torque fell
//! by 26 % of the demand (beyond the robust study's 25 % limit). The model now takes a slip
//! on the side its friction opposes as a zero crossing, where the plant would stick.

use std::path::Path;

#[test]
fn the_tcu_upshift_keeps_its_torque_phase_and_its_slip_rate_estimate() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/upshift-tcu.toml");
    let sc = powershift_sim::Scenario::load(&path, &[]).unwrap();
    let r = powershift_sim::simulate(&sc, &mut powershift_sim::recorder::NullRecorder).unwrap();
    let shift = r.shift.unwrap();
    assert!(shift.completed);
    // The robust study's limit on the largest tracking error, which the drop broke.
    assert!(
        shift.tracking_max_rel <= 0.25,
        "largest tracking error {} of the demand",
        shift.tracking_max_rel
    );
    // A spike of the estimated slip rate shows in its error's tail: the estimator must read the
    // slip rate better than the filtered difference it replaced, in the RMS and in the p95.
    let e = r.estimator.unwrap();
    assert!(
        e.slip_rate_rad_s2.rms < e.difference_slip_rate_rad_s2.rms
            && e.slip_rate_rad_s2.p95 < e.difference_slip_rate_rad_s2.p95,
        "{e:?}"
    );
}
