//! Energy conservation across slipping phases, lock-ups and break-aways (notes section 2).
//!
//! Physical failure this guards against: a mode switch or a projection onto a stuck
//! constraint that creates or destroys energy, or friction heat counted with the wrong sign.
mod common;
use common::*;

#[test]
fn energy_books_close_through_slips_and_lock_ups() {
    let sc = scenario(UPHILL);
    let (r, rows) = run_scripted(&sc, slip_and_lock_script);
    // The script must really produce what this test is about.
    let lockups: Vec<_> = r.events.iter().filter(|e| e.change == "lock-up").collect();
    let breaks: Vec<_> = r
        .events
        .iter()
        .filter(|e| e.change == "break-away")
        .collect();
    assert!(
        lockups.iter().any(|e| e.contact == "clutch1"),
        "{:?}",
        r.events
    );
    assert!(
        lockups.iter().any(|e| e.contact == "clutch2"),
        "{:?}",
        r.events
    );
    assert!(!breaks.is_empty(), "{:?}", r.events);
    assert!(
        rows.iter().any(|row| !row.locked[0] && !row.locked[1]),
        "a 2-DOF phase"
    );
    assert!(
        r.friction_energy_j > 1000.0,
        "real slip work: {}",
        r.friction_energy_j
    );
    assert!(r.energy_balance_rel_error < 1e-4, "{:?}", r.energy);
    // Friction heat is never negative: the clutch torque always opposes its slip.
    assert!(r.energy.clutch1_friction_j >= 0.0 && r.energy.clutch2_friction_j >= 0.0);
}

#[test]
fn friction_heat_equals_the_integral_of_torque_times_slip() {
    // Independent check of the friction books from the trace (trapezoidal rule at 1 ms).
    let sc = scenario(UPHILL);
    let (r, rows) = run_scripted(&sc, slip_and_lock_script);
    let mut q = [0.0f64; 2];
    for w in rows.windows(2) {
        let dt = w[1].t_s - w[0].t_s;
        for k in 0..2 {
            let p0 = w[0].clutch_torque_nm[k] * w[0].slip_rad_s[k];
            let p1 = w[1].clutch_torque_nm[k] * w[1].slip_rad_s[k];
            q[k] += 0.5 * dt * (p0 + p1);
        }
    }
    // The trapezoidal estimate is only as good as 1 ms sampling across lock-up kinks.
    for k in 0..2 {
        let books = [r.energy.clutch1_friction_j, r.energy.clutch2_friction_j][k];
        assert!(
            (q[k] - books).abs() < 1e-3 * books.max(1.0),
            "clutch {}: {} vs {}",
            k + 1,
            q[k],
            books
        );
    }
}
