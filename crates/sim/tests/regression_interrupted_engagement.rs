//! Regression: an interrupted downshift's engagement braked against the driver's demand.
//!
//! Physical failure: the interrupted shift synchronises the motor to just below the low gear's
//! speed when it downshifts while braking to a stop, and engages from there, so that the
//! engaging clutch, slipping against the motor, brakes the wheels with its capacity:
//! `c R_1 / eta = 75 N·m · 57.7 / 0.9 = 4.8 kN·m`. On the load-and-carry cycle run on a 6 %
//! grade, the driver's demand turned positive during that engagement (to hold the machine on
//! the grade as it stops): the drive torque stood at -4.8 kN·m against +1 to +5.8 kN·m for
//! 0.2 s and the machine rolled back. While the engaging clutch's torque opposes the demand it
//! now gets no more capacity than brakes the wheels by a tenth of the demand; the motor moves
//! the slip through zero all the same.

mod common;

use common::run;
use powershift_sim::Scenario;

#[test]
fn the_load_and_carry_cycle_keeps_every_invariant_on_grades_either_way() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios/load-and-carry.toml");
    for grade in [6.0, -12.0] {
        let sc = Scenario::load(&path, &[format!("road.grade_percent={grade}")]).unwrap();
        let (r, rows) = run(&sc);
        assert!(
            rows.iter().any(|x| x.phase.name() == "int-engage"),
            "{grade}: no interrupted shift"
        );
        assert!(r.invariants.hold(), "{grade} %: {:?}", r.invariants);
    }
}
