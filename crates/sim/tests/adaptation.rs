//! The adaptation learns a clutch's true friction gain over a machine's shifts.
//!
//! A clutch transmits `mu_true/mu_model` times the capacity the controller commands: 1.25 for a
//! strong clutch, 0.8 for a weak one. In the upshift the oncoming clutch 2 slips loaded with a
//! steady capacity through the inertia phase, where the estimator sees its torque in the
//! motor's deceleration, `J_m w_m' = T_m - g c_2`: the gain is observable there. Each shift is a
//! power-up with the gain error the last one kept (`controller.gain_error`, what a TCU keeps in
//! non-volatile memory); the learnt gain must approach the true one, and the shift must stay a
//! success.

use powershift_sim::controller::build_controller;
use powershift_sim::recorder::NullRecorder;
use powershift_sim::{Scenario, simulate_with};

fn upshift(clutch2_gain: f64) -> Scenario {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let mut sc = Scenario::load(&dir.join("upshift.toml"), &[]).unwrap();
    sc.machine.clutch2_gain = clutch2_gain;
    // Real pickups: the estimator is tuned for their noise (docs/robustness.md).
    sc.sensors = powershift_sim::sensors::SensorsSpec::REALISTIC;
    sc
}

/// The learnt clutch-2 gain after each of `shifts` shifts, and whether each completed.
fn learn(true_gain: f64, shifts: usize) -> Vec<(f64, bool)> {
    let mut sc = upshift(true_gain);
    let mut out = Vec::new();
    for _ in 0..shifts {
        let mut ctrl = build_controller(&sc).unwrap();
        let r = simulate_with(&sc, &mut ctrl, &mut NullRecorder).unwrap();
        let adapted = ctrl.adapted().expect("the paper's controller adapts");
        sc.controller.gain_error = adapted.gain_error;
        out.push((
            1.0 + adapted.gain_error[1],
            r.shift.is_some_and(|s| s.completed),
        ));
    }
    out
}

#[test]
fn the_learnt_gain_of_the_upshift_s_oncoming_clutch_converges_to_the_true_one() {
    for true_gain in [1.25, 0.8] {
        let g = learn(true_gain, 6);
        println!("true {true_gain}: {g:?}");
        assert!(g.iter().all(|(_, done)| *done), "{true_gain}: {g:?}");
        let err = |k: usize| (g[k].0 - true_gain).abs() / true_gain;
        // The first shift moves the stored gain toward the truth by the adaptation's bound on
        // one step (`AdaptationConfig::step_max`, 0.1) or the whole error if it is smaller...
        let step = powershift_control::adaptation::AdaptationConfig::DEFAULT.step_max;
        let e = true_gain - 1.0;
        let moved = (g[0].0 - 1.0) * e.signum();
        assert!(moved > step.min(e.abs()) - 0.02, "{true_gain}: {g:?}");
        // ...and after the sixth it is within 2 % of the truth.
        assert!(err(5) < 0.02, "{true_gain}: {g:?}");
    }
}

#[test]
fn a_machine_as_modelled_learns_nothing() {
    // No gain error to find: what is learnt stays within the estimator's own doubt.
    let g = learn(1.0, 3);
    assert!(
        g.iter().all(|(v, done)| *done && (v - 1.0).abs() < 0.02),
        "{g:?}"
    );
}
