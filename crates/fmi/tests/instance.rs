//! The FMU instance without the C shim: it gives the native run's samples whatever the
//! communication step, its state can be saved and restored, and it refuses what FMI forbids.
use powershift_fmi::vars::{Causality, Type};
use powershift_fmi::{Instance, Mode, Variant};
use powershift_sim::recorder::{MemoryRecorder, TraceRow};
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

/// The native run of the scenario.
fn native(text: &str) -> (powershift_sim::Scenario, Vec<TraceRow>) {
    let sc = powershift_sim::Scenario::from_toml_str(text, "x", &[]).unwrap();
    let mut rec = MemoryRecorder::default();
    powershift_sim::simulate(&sc, &mut rec).unwrap();
    (sc, rec.rows)
}

fn started(text: &str) -> Instance {
    let mut i = Instance::new(Variant::ClosedLoop, text).unwrap();
    i.setup_experiment(0.0).unwrap();
    i.enter_initialization().unwrap();
    i.exit_initialization().unwrap();
    i
}

/// Steps the closed loop with `n` steps of `h`, setting the target gear to `to` from `at_s`
/// on, and returns (time, [sample time, motor speed, drive torque, clutch 2 capacity
/// command]) at every communication point.
fn drive(inst: &mut Instance, h: f64, n: usize, at_s: f64, to: f64) -> Vec<(f64, [f64; 4])> {
    let names = [
        "t_s",
        "omega_m_rad_s",
        "drive_torque_nm",
        "clutch2_capacity_cmd_nm",
    ];
    let refs: Vec<u32> = names.iter().map(|n| vr(inst, n)).collect();
    let target = vr(inst, "target_gear");
    let mut out = Vec::new();
    for j in 0..=n {
        let t = j as f64 * h;
        if t >= at_s - 1e-12 {
            inst.set(target, Type::Integer, to).unwrap();
        }
        let v: Vec<f64> = refs
            .iter()
            .map(|r| inst.get(*r, Type::Real).unwrap())
            .collect();
        out.push((t, [v[0], v[1], v[2], v[3]]));
        if j < n {
            inst.do_step(t, h).unwrap();
        }
    }
    out
}

fn picked(row: &TraceRow) -> [f64; 4] {
    [
        row.t_s,
        row.omega_m_rad_s,
        row.drive_torque_nm,
        row.capacity_cmd_nm[1],
    ]
}

#[test]
fn the_closed_loop_gives_the_native_samples_at_steps_of_one_period_and_of_two_and_a_half() {
    let text = text("upshift.toml");
    let (sc, rows) = native(&text);
    let to = f64::from(sc.shift.unwrap().to_gear.number());
    let period = sc.controller.period_s;
    // One period a step: every sample, equal to the native one bit for bit.
    let one = drive(&mut started(&text), period, 3000, 0.5, to);
    assert_eq!(one.len(), rows.len());
    for ((t, v), row) in one.iter().zip(&rows) {
        assert_eq!(v, &picked(row), "t = {t}");
    }
    // 2.5 periods a step: the request reaches the sample at 0.5 s as before (0.5 s is a
    // communication point, 200 × 2.5 ms); every second point lies between two samples and
    // shows the last sample before it.
    let h = 2.5 * period;
    let half = drive(&mut started(&text), h, 1200, 0.5, to);
    for (t, v) in &half {
        let k = ((t / period) + 1e-6).floor() as usize;
        assert_eq!(v, &picked(&rows[k]), "t = {t}: should hold sample {k}");
    }
}

#[test]
fn a_saved_state_restored_gives_the_same_future() {
    let text = text("upshift.toml");
    let mut inst = started(&text);
    let target = vr(&inst, "target_gear");
    let heat = vr(&inst, "friction_energy_j");
    let period = 0.001;
    for j in 0..400 {
        inst.do_step(j as f64 * period, period).unwrap();
    }
    let saved = inst.clone();
    let run_on = |inst: &mut Instance| {
        inst.set(target, Type::Integer, 2.0).unwrap();
        for j in 400..1500 {
            inst.do_step(j as f64 * period, period).unwrap();
        }
        inst.get(heat, Type::Real).unwrap()
    };
    let a = run_on(&mut inst);
    let b = run_on(&mut saved.clone());
    assert!(a > 1000.0 && a == b, "{a} vs {b}");
}

#[test]
fn inputs_set_again_at_a_sample_recompute_it_from_the_state_before() {
    // Read the outputs with one demand, then set another at the same point: the sample must
    // be the one computed from the second demand alone.
    let text = text("upshift.toml");
    let mut a = started(&text);
    let mut b = started(&text);
    let demand = vr(&a, "drive_torque_demand_nm");
    let cmd = vr(&a, "motor_torque_cmd_nm");
    for j in 0..10 {
        a.do_step(j as f64 * 1e-3, 1e-3).unwrap();
        b.do_step(j as f64 * 1e-3, 1e-3).unwrap();
    }
    a.set(demand, Type::Real, 5000.0).unwrap();
    let first = a.get(cmd, Type::Real).unwrap();
    a.set(demand, Type::Real, 8000.0).unwrap();
    b.set(demand, Type::Real, 8000.0).unwrap();
    let (ra, rb) = (
        a.get(cmd, Type::Real).unwrap(),
        b.get(cmd, Type::Real).unwrap(),
    );
    assert_eq!(ra, rb);
    assert_ne!(first, ra);
    a.do_step(0.01, 1e-3).unwrap();
    b.do_step(0.01, 1e-3).unwrap();
    assert_eq!(
        a.get(cmd, Type::Real).unwrap(),
        b.get(cmd, Type::Real).unwrap()
    );
}

#[test]
fn what_fmi_forbids_is_refused_and_changes_nothing() {
    let text = text("upshift.toml");
    let mut i = Instance::new(Variant::ClosedLoop, &text).unwrap();
    let g22 = vr(&i, "controller.gamma_22");
    let speed = vr(&i, "omega_m_rad_s");
    let grade = vr(&i, "grade_percent");
    assert!(
        i.do_step(0.0, 1e-3).is_err(),
        "a step before initialisation"
    );
    assert!(
        i.get(speed, Type::Real).is_err(),
        "an output before initialisation"
    );
    assert!(i.set(speed, Type::Real, 1.0).is_err(), "an output set");
    assert!(i.set(g22, Type::Integer, 1.0).is_err(), "the wrong type");
    assert!(
        i.set(9999, Type::Real, 1.0).is_err(),
        "an unknown reference"
    );
    i.set(g22, Type::Real, 5.0).unwrap();
    let e = i.enter_initialization().unwrap_err();
    assert!(
        e.0.contains("controller.gamma_22") && e.0.contains('5') && e.0.contains("[-200, -1]"),
        "{}",
        e.0
    );
    assert_eq!(i.mode(), Mode::Instantiated);
    i.set(g22, Type::Real, -10.0).unwrap();
    i.enter_initialization().unwrap();
    i.exit_initialization().unwrap();
    assert!(i.exit_initialization().is_err(), "twice");
    assert!(
        i.set(g22, Type::Real, -20.0).is_err(),
        "a fixed parameter after initialisation"
    );
    let e = i.set(grade, Type::Real, f64::NAN).unwrap_err();
    assert!(
        e.0.contains("grade_percent") && e.0.contains("NaN"),
        "{}",
        e.0
    );
    assert!(
        i.set(grade, Type::Real, 150.0).is_err(),
        "a grade beyond 100 %"
    );
    assert_eq!(
        i.get(grade, Type::Real).unwrap(),
        10.0,
        "the input kept its value"
    );
    assert!(
        i.do_step(0.5, 1e-3).is_err(),
        "the wrong communication point"
    );
    assert!(i.do_step(0.0, 0.0).is_err() && i.do_step(0.0, f64::NAN).is_err());
    i.do_step(0.0, 1e-3).unwrap();
    assert!(i.get(speed, Type::Real).unwrap().is_finite());
}

#[test]
fn the_model_description_is_well_formed_and_matches_the_variable_table() {
    for variant in [Variant::ClosedLoop, Variant::ControllerOnly] {
        let inst = Instance::new(variant, &text("downshift.toml")).unwrap();
        let xml = powershift_fmi::xml::model_description(&inst, 3.0).unwrap();
        let doc = roxmltree::Document::parse(&xml).unwrap();
        let vars: Vec<_> = doc
            .descendants()
            .filter(|n| n.has_tag_name("ScalarVariable"))
            .collect();
        assert_eq!(vars.len(), inst.vars().len());
        let mut names = std::collections::HashSet::new();
        for (i, (n, v)) in vars.iter().zip(inst.vars()).enumerate() {
            assert_eq!(n.attribute("valueReference"), Some(i.to_string().as_str()));
            assert_eq!(n.attribute("name"), Some(v.name.as_str()));
            assert!(names.insert(v.name.clone()), "{} twice", v.name);
        }
        let outputs: Vec<usize> = doc
            .descendants()
            .filter(|n| n.has_tag_name("Outputs"))
            .flat_map(|o| o.children().filter(|c| c.has_tag_name("Unknown")))
            .map(|u| u.attribute("index").unwrap().parse().unwrap())
            .collect();
        let want: Vec<usize> = inst
            .vars()
            .iter()
            .enumerate()
            .filter(|(_, v)| v.causality == Causality::Output)
            .map(|(i, _)| i + 1)
            .collect();
        assert_eq!(outputs, want);
        // The downshift's calibration and start gear are the start values.
        let sc = inst.scenario().unwrap();
        let start_of = |name: &str| {
            vars.iter()
                .find(|n| n.attribute("name") == Some(name))
                .and_then(|n| n.first_element_child())
                .and_then(|e| e.attribute("start"))
                .unwrap()
                .to_string()
        };
        let g21: f64 = start_of("controller.gamma_21").parse().unwrap();
        assert_eq!(g21, sc.controller.gamma_21);
        assert_eq!(start_of("start.gear"), "2");
    }
}

#[test]
fn the_gain_errors_learnt_before_are_parameters_checked_as_the_scenario_key() {
    // What a TCU kept from earlier shifts starts the controller's estimator and adaptation
    // there: the FMU's scenario carries it as `controller.gain_error`.
    let mut i = Instance::new(Variant::ClosedLoop, &text("upshift.toml")).unwrap();
    let g2 = vr(&i, "controller.gain_error_2");
    assert_eq!(i.get(g2, Type::Real).unwrap(), 0.0);
    i.set(g2, Type::Real, 0.2).unwrap();
    assert_eq!(i.scenario().unwrap().controller.gain_error, [0.0, 0.2]);
    // Out of range: refused with the key, the value and the range.
    i.set(g2, Type::Real, 0.7).unwrap();
    let e = i.scenario().unwrap_err().to_string();
    assert!(
        e.contains("gain_error[1]") && e.contains("0.7") && e.contains("[-0.5, 0.5]"),
        "{e}"
    );
}
