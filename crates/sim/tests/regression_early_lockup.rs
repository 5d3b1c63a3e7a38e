//! Regression: a lock-up taken as seen before the clutch has stopped slipping.
//!
//! Physical failure: on realistic pickups (60 pulses per motor revolution, 0.2 rad/s of noise)
//! the estimator takes the oncoming clutch as stuck while it still slips by up to a few tenths
//! of a rad/s. The controller then raised its capacity at once toward the clamp, and the last
//! of the slip closed under that excess at `ΔC / J_m`: in the paper's downshift with pickup
//! seeds 1 and 11 the clutch locked at -45 and -47 rad/s² instead of the forced phase's -10,
//! and eq. TorqueDrop put a lock-up step of -1500 N·m on the wheels, four times the nominal one.
//! The clamp now rises softly for its first 80 ms (`CLAMP_SOFT_S`), so that a residual slip
//! closes at about the forced phase's rate.

use powershift_sim::Scenario;
use powershift_sim::recorder::NullRecorder;
use std::path::Path;

#[test]
fn a_lock_up_seen_early_on_real_pickups_still_locks_at_about_the_forced_rate() {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/downshift.toml");
    let nominal = Scenario::load(&p, &[]).unwrap();
    // The forced phase closes the slip at Γ2,2; twice that bounds a lock-up whose residual slip
    // closed under the soft clamp (at most √(2 s0 r / J_m) = 16 rad/s² for s0 = 0.2 rad/s).
    let bound = 2.0 * nominal.controller.gamma_22.abs();
    for seed in 1..=16 {
        let sets = [
            "sensors.preset=\"realistic\"".to_string(),
            format!("sensors.seed={seed}"),
        ];
        let sc = Scenario::load(&p, &sets).unwrap();
        let m = powershift_sim::simulate(&sc, &mut NullRecorder)
            .unwrap()
            .shift
            .unwrap();
        assert!(m.completed, "seed {seed}");
        let rate = m.lockup_slip_rate_rad_s2.unwrap();
        assert!(
            rate.abs() <= bound,
            "seed {seed}: locked at {rate} rad/s², beyond {bound}"
        );
    }
}
