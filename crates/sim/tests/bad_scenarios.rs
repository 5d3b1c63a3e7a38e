//! Every kind of bad scenario is rejected with an error that names the field, the value and
//! what is allowed. One test per kind.
mod common;
use common::UPHILL;
use powershift_sim::{Scenario, ScenarioError};

fn load(text: &str, sets: &[&str]) -> Result<Scenario, ScenarioError> {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Scenario::from_toml_str(text, "bad", &sets)
}

fn err(text: &str, sets: &[&str]) -> String {
    match load(text, sets) {
        Ok(_) => panic!("accepted a bad scenario: {text}\n--set {sets:?}"),
        Err(e) => e.to_string(),
    }
}

fn with(line_after: &str, extra: &str) -> String {
    UPHILL.replacen(line_after, &format!("{line_after}\n{extra}"), 1)
}

#[test]
fn the_base_scenario_is_valid() {
    load(UPHILL, &[]).unwrap();
}

#[test]
fn unknown_key_in_a_section_is_named_with_its_path() {
    let e = err(&with("[road]", "grade = 5.0"), &[]);
    assert!(e.starts_with("unknown key `road.grade`"), "{e}");
    assert!(e.contains("grade_percent"), "lists the keys allowed: {e}");
}

#[test]
fn unknown_top_level_section_is_named() {
    let e = err(&format!("{UPHILL}\n[engine]\npower_kw = 120\n"), &[]);
    assert!(e.starts_with("unknown key `engine`"), "{e}");
}

#[test]
fn unknown_machine_parameter_is_named_and_the_known_ones_listed() {
    let e = err(&with("[machine]", "j_motor = 1.2"), &[]);
    assert!(e.starts_with("unknown key `machine.j_motor`"), "{e}");
    assert!(e.contains("j_m_kg_m2"), "{e}");
}

#[test]
fn negative_inertia_names_field_value_and_range() {
    let e = err(&with("[machine]", "j_m_kg_m2 = -1.5"), &[]);
    assert_eq!(
        e,
        "`machine.j_m_kg_m2` = -1.5 is outside the allowed range (0, 1000]"
    );
}

#[test]
fn efficiency_outside_zero_one_is_rejected() {
    let e = err(&with("[machine]", "eta = 1.2"), &[]);
    assert_eq!(e, "`machine.eta` = 1.2 is outside the allowed range (0, 1]");
    let e = err(&with("[machine]", "eta = 0"), &[]);
    assert_eq!(e, "`machine.eta` = 0 is outside the allowed range (0, 1]");
}

#[test]
fn non_finite_value_is_rejected() {
    let e = err(
        &UPHILL.replace("grade_percent = 10.0", "grade_percent = nan"),
        &[],
    );
    assert_eq!(
        e,
        "`road.grade_percent` = NaN is outside the allowed range [-100, 100]"
    );
    let e = err(
        &UPHILL.replace("drive_torque_nm = 10000.0", "drive_torque_nm = inf"),
        &[],
    );
    assert!(e.starts_with("`demand.drive_torque_nm` = inf"), "{e}");
}

#[test]
fn gear_that_does_not_exist_is_rejected() {
    let e = err(&UPHILL.replace("gear = 1", "gear = 3"), &[]);
    assert_eq!(
        e,
        "`start.gear` = 3 is outside the allowed range {1, 2} (the transmission has gears 1 and 2)"
    );
    let e = err(
        &format!("{UPHILL}\n[shift]\nat_s = 0.5\nto_gear = 0\n"),
        &[],
    );
    assert!(e.starts_with("`shift.to_gear` = 0"), "{e}");
}

#[test]
fn toml_syntax_error_gives_line_and_column() {
    let e = err("[road]\ngrade_percent = = 3\n", &[]);
    assert!(e.contains("line 2, column"), "{e}");
}

#[test]
fn wrong_type_names_the_key() {
    let e = err(
        &UPHILL.replace("grade_percent = 10.0", "grade_percent = \"steep\""),
        &[],
    );
    assert!(e.starts_with("`road.grade_percent`:"), "{e}");
}

#[test]
fn missing_demand_is_named() {
    let text = UPHILL.replace("[demand]\ndrive_torque_nm = 10000.0\n", "");
    assert_eq!(err(&text, &[]), "missing key `demand.drive_torque_nm`");
}

#[test]
fn demand_table_with_times_out_of_order_is_rejected() {
    let text = UPHILL.replace(
        "drive_torque_nm = 10000.0",
        "drive_torque_nm = [[0.0, 1.0], [2.0, 3.0], [1.0, 4.0]]",
    );
    let e = err(&text, &[]);
    assert!(
        e.starts_with("`demand.drive_torque_nm[2].t_s`: times must increase strictly"),
        "{e}"
    );
}

#[test]
fn start_speed_that_overspeeds_the_motor_is_rejected() {
    let e = err(&UPHILL.replace("speed_m_s = 2.0", "speed_m_s = 6.0"), &[]);
    assert!(
        e.starts_with("`start.speed_m_s` = 6 is outside the allowed range"),
        "{e}"
    );
    assert!(e.contains("motor_speed_max_rad_s"), "{e}");
}

#[test]
fn controller_period_outside_its_range_is_rejected() {
    let e = err(UPHILL, &["controller.period_s=0.5"]);
    assert_eq!(
        e,
        "`controller.period_s` = 0.5 is outside the allowed range [0.0001, 0.1]"
    );
}

#[test]
fn unknown_controller_kind_lists_the_kinds() {
    let e = err(UPHILL, &["controller.kind=magic"]);
    assert!(
        e.starts_with("`controller.kind`: unknown controller \"magic\""),
        "{e}"
    );
}

#[test]
fn unknown_engagement_lists_the_variants() {
    let e = err(
        UPHILL,
        &["controller.kind=paper", "controller.engagement=\"fast\""],
    );
    assert!(
        e.starts_with("`controller.engagement`: unknown engagement \"fast\"")
            && e.contains("paper, landing"),
        "{e}"
    );
}

#[test]
fn set_overrides_get_the_same_checks() {
    let e = err(UPHILL, &["machine.eta=2"]);
    assert_eq!(e, "`machine.eta` = 2 is outside the allowed range (0, 1]");
    let e = err(UPHILL, &["road.slope=3"]);
    assert!(e.starts_with("unknown key `road.slope`"), "{e}");
    let e = err(UPHILL, &["road.grade_percent"]);
    assert_eq!(e, "--set road.grade_percent: expected key=value");
    let e = err(UPHILL, &["road.grade_percent=[1,"]);
    assert!(
        e.starts_with("--set road.grade_percent=[1,: the value is not a TOML value"),
        "{e}"
    );
}

#[test]
fn set_overrides_take_effect() {
    let sc = load(
        UPHILL,
        &[
            "road.grade_percent=15",
            "machine.j_m_kg_m2=2.5",
            "controller.kind=hold",
        ],
    )
    .unwrap();
    assert_eq!(sc.road.grade_percent, 15.0);
    assert_eq!(sc.machine.j_m_kg_m2, 2.5);
}
