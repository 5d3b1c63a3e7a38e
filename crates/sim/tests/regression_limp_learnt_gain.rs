//! Regression: a limp commanded its clutch at a friction gain learnt from a slow actuator.
//!
//! Physical failure: on `load-and-carry.toml` with clutch 2's actuator three times slower than
//! modelled from the start, the estimator read its lag as low friction (its gain learnt down to
//! 0.77: while the command rises the clutch transmits less than the model's capacity). In the
//! uphill downshift at 12 s the response check found the motor not following its model at
//! 12.835 s and the limp in gear 2 took over, commanding clutch 2, still slipping, for the
//! demand at gain 0.84: the clutch, at its true friction, gave the wheels 1.2 times the demand
//! for 0.55 s. Once a fault is latched no learnt gain below the nominal 1 is used, so that a
//! clutch commanded for a torque transmits at most that.

mod common;

use common::run;
use powershift_sim::Scenario;

#[test]
fn after_the_fault_is_named_the_limp_gives_the_wheels_no_more_than_the_demand() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let text = std::fs::read_to_string(dir.join("load-and-carry.toml")).unwrap();
    let text = format!(
        "{text}\n[[faults]]\nkind = \"slow-actuator\"\nactuator = \"clutch2\"\nfactor = 3.0\nstart_s = 0.0\n"
    );
    let sc = Scenario::from_toml_str(&text, "load-and-carry", &["sim.duration_s=15".to_string()])
        .unwrap();
    let (r, rows) = run(&sc);
    assert!(r.invariants.strict_hold(), "{:?}", r.invariants);
    let named = rows
        .iter()
        .position(|x| x.reason.name().starts_with("fault-"))
        .expect("the slow clutch is found");
    // The surge check's rule (docs/faults.md): above the largest demand of the last 0.22 s by
    // more than 10 % and 100 N·m, for longer than 20 ms.
    let period = 0.001;
    let band = (0.22 / period) as usize;
    let (mut run_s, mut longest_s, mut worst) = (0.0f64, 0.0f64, 0.0f64);
    for i in named..rows.len() {
        let top = rows[i.saturating_sub(band)..=i]
            .iter()
            .map(|x| x.drive_torque_demand_nm.max(0.0))
            .fold(0.0, f64::max);
        let t_d = rows[i].drive_torque_nm;
        if t_d > 1.1 * top && t_d - top > 100.0 {
            run_s += period;
            worst = worst.max(t_d / top.max(1.0));
        } else {
            run_s = 0.0;
        }
        longest_s = longest_s.max(run_s);
    }
    assert!(
        longest_s <= 0.02 + 1e-9,
        "the drive torque above the demand for {longest_s} s after {} s (up to {worst} times)",
        rows[named].t_s
    );
}
