//! The FMU's calibration-map parameters: the shipped map scenario's map is their start value, a
//! map set through them is the scenario's map (and so runs the trace the scenario file runs),
//! and `n_demand = 0` means the scalar.
use powershift_fmi::vars::Type;
use powershift_fmi::{Instance, Variant};
use std::path::Path;

fn text(name: &str) -> String {
    std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../scenarios")
            .join(name),
    )
    .unwrap()
}

fn vr(inst: &Instance, name: &str) -> u32 {
    inst.vars().iter().position(|v| v.name == name).unwrap() as u32
}

#[test]
fn a_scenario_s_map_is_the_start_value_and_round_trips() {
    let text = text("downshift-gamma-map.toml");
    let file = powershift_sim::Scenario::from_toml_str(&text, "x", &[]).unwrap();
    let i = Instance::new(Variant::ClosedLoop, &text).unwrap();
    assert_eq!(i.scenario().unwrap().controller, file.controller);
    let sc = i.scenario().unwrap();
    assert_eq!(sc.controller.gamma_22_map, file.controller.gamma_22_map);
    assert!(sc.controller.gamma_21_map.is_none());
}

#[test]
fn a_map_set_through_the_parameters_is_the_scenario_s_and_n_demand_0_is_the_scalar() {
    let mut i = Instance::new(Variant::ClosedLoop, &text("downshift.toml")).unwrap();
    let p = |i: &Instance, n: &str| vr(i, &format!("controller.gamma_22_map.{n}"));
    i.set(p(&i, "n_demand"), Type::Integer, 2.0).unwrap();
    i.set(p(&i, "n_speed"), Type::Integer, 1.0).unwrap();
    i.set(p(&i, "demand_nm_0"), Type::Real, 1725.0).unwrap();
    i.set(p(&i, "demand_nm_1"), Type::Real, 17250.0).unwrap();
    i.set(p(&i, "value_0_0"), Type::Real, -1.0).unwrap();
    i.set(p(&i, "value_1_0"), Type::Real, -10.0).unwrap();
    let from_file =
        powershift_sim::Scenario::from_toml_str(&text("downshift-gamma-map.toml"), "x", &[])
            .unwrap();
    assert_eq!(i.scenario().unwrap().controller, from_file.controller);

    // A value outside Γ2,2's range is refused naming the map's entry.
    i.set(p(&i, "value_1_0"), Type::Real, 3.0).unwrap();
    let e = i.scenario().unwrap_err();
    assert!(
        e.0.contains("gamma_22_map.values") && e.0.contains("[-200, -1]"),
        "{}",
        e.0
    );

    i.set(p(&i, "n_demand"), Type::Integer, 0.0).unwrap();
    i.set(vr(&i, "controller.gamma_22"), Type::Real, -4.0)
        .unwrap();
    let sc = i.scenario().unwrap();
    assert_eq!(
        (sc.controller.gamma_22, sc.controller.gamma_22_map),
        (-4.0, None)
    );
}
