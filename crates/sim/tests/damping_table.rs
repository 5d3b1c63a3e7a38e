//! The side-by-side table of the controller's three treatments of the drive shaft in
//! docs/controller.md ("Drive-shaft compliance") and docs/model.md is this test's output: both compliant shipped
//! shifts, the paper's controller as it is (`off`), with the paper's rate constraint
//! (`rate-limit`) and with active damping (`active`), on the preset's stiffness and on it
//! drawn -30 % and +30 % with the controller's model at the nominal one. The last column
//! checks each row against the targets of issue 21 (their values are the issue's, not the
//! code's). `POWERSHIFT_BLESS=1` rewrites the table.
//!
//! Physical failure this guards against: documented figures that are not what the
//! controller does (a changed law with stale docs).

mod common;

use common::scenario;
use powershift_control::damping::ShaftDamping;
use powershift_sim::recorder::NullRecorder;
use powershift_sim::run::build_controller;
use powershift_sim::simulate_with;
use std::path::Path;

const MARK: (&str, &str) = ("<!-- damping-table -->\n", "<!-- /damping-table -->");

/// Issue 21's targets: post-lock-up p-p (of the demand), settling \[s\], peak jerk \[m/s³\],
/// tracking RMS and max (of the demand).
const TARGETS: [f64; 5] = [0.02, 0.3, 10.0, 0.015, 0.05];

fn row(name: &str, text: &str, stiffness: f64, d: ShaftDamping) -> String {
    let mut nominal = scenario(text);
    nominal.controller.shaft_damping = d;
    let mut plant = nominal.clone();
    plant.machine.shaft_stiffness_nm_per_rad *= stiffness;
    let k = format!("{:+.0} %", (stiffness - 1.0) * 100.0);
    let head = format!("| {name} | {k} | {} |", d.name());
    let mut ctrl = build_controller(&nominal).unwrap_or_else(|e| panic!("{e}"));
    let r = match simulate_with(&plant, &mut ctrl, &mut NullRecorder) {
        Ok(r) => r,
        Err(e) => return format!("{head} run fails: {e} | | | | | | | no |\n"),
    };
    let m = r.shift.expect("a shift");
    let dl = m.driveline.expect("compliant");
    let lock = match m.lockup_s {
        Some(t) => format!("{t:.3} s"),
        None => "none".into(),
    };
    let pp = dl.oscillation_pp_rel.unwrap_or(f64::NAN);
    let settle = dl.settling_s.unwrap_or(f64::INFINITY);
    let met = m.completed
        && pp <= TARGETS[0]
        && settle <= TARGETS[1]
        && m.peak_jerk_m_s3 <= TARGETS[2]
        && m.tracking_rms_rel <= TARGETS[3]
        && m.tracking_max_rel <= TARGETS[4];
    format!(
        "{head} {lock} | {:.1} %, {:.1} % | {} | {} | {:.1} m/s³ | {:.2} m/s² | {:.3} | {} |\n",
        100.0 * m.tracking_rms_rel,
        100.0 * m.tracking_max_rel,
        dl.oscillation_pp_rel
            .map_or("-".into(), |v| format!("{:.1} %", 100.0 * v)),
        dl.settling_s
            .map_or("not settled".into(), |v| format!("{v:.3} s")),
        m.peak_jerk_m_s3,
        dl.peak_accel_m_s2,
        dl.vdv_m_s175,
        if met { "yes" } else { "no" },
    )
}

fn table() -> String {
    let mut out = String::from(
        "| shift | plant `k_s` | controller | lock-up | tracking RMS, max | p-p after lock-up + 0.2 s | settling | peak jerk | peak abs(a) | VDV (Wd) | targets |\n\
         | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    let shifts = [
        (
            "upshift 1 → 2",
            include_str!("../../../scenarios/upshift-compliant.toml"),
        ),
        (
            "downshift 2 → 1",
            include_str!("../../../scenarios/downshift-compliant.toml"),
        ),
    ];
    for (name, text) in shifts {
        for stiffness in [1.0, 0.7, 1.3] {
            for d in ShaftDamping::ALL {
                out.push_str(&row(name, text, stiffness, d));
            }
        }
    }
    out
}

#[test]
fn docs_have_the_measured_damping_table() {
    let table = table();
    println!("{table}");
    for doc in ["controller.md", "model.md"] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../docs")
            .join(doc);
        let docs = std::fs::read_to_string(&path).unwrap();
        let start = docs.find(MARK.0).expect("the marker") + MARK.0.len();
        let end = docs[start..].find(MARK.1).expect("the end marker") + start;
        if docs[start..end] == table {
            continue;
        }
        if std::env::var("POWERSHIFT_BLESS").as_deref() == Ok("1") {
            std::fs::write(&path, format!("{}{table}{}", &docs[..start], &docs[end..])).unwrap();
            continue;
        }
        panic!(
            "docs/{doc}'s damping table is stale; rewrite it with POWERSHIFT_BLESS=1 \
             cargo test --release -p powershift-sim --test damping_table:\n{table}"
        );
    }
}

#[test]
fn a_bad_shaft_damping_names_the_key_the_value_and_the_variants() {
    let text = include_str!("../../../scenarios/upshift-compliant.toml");
    let err = |sets: &[&str]| {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        powershift_sim::Scenario::from_toml_str(text, "t", &sets)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default()
    };
    let e = err(&["controller.shaft_damping=\"on\""]);
    assert!(
        e.contains("controller.shaft_damping") && e.contains("\"on\"") && e.contains("rate-limit"),
        "{e}"
    );
    let open = [
        "controller.kind=\"hold\"",
        "controller.shaft_damping=\"active\"",
    ];
    // The scenario's own gamma settings are rejected first for `hold`; without them:
    let stripped: String = text
        .lines()
        .filter(|l| !l.starts_with("gamma_2") && !l.starts_with("shaft_damping"))
        .collect::<Vec<_>>()
        .join("\n");
    let sets: Vec<String> = open.iter().map(|s| s.to_string()).collect();
    let e = powershift_sim::Scenario::from_toml_str(&stripped, "t", &sets)
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert!(
        e.contains("controller.shaft_damping") && e.contains("paper"),
        "{e}"
    );
    // Every variant loads, and the default is the paper's controller as it is.
    for d in ShaftDamping::ALL {
        assert!(err(&[&format!("controller.shaft_damping=\"{}\"", d.name())]).is_empty());
    }
    let plain = scenario(&stripped);
    assert_eq!(plain.controller.shaft_damping, ShaftDamping::Off);
}

#[test]
fn with_active_damping_the_work_cycles_keep_the_shaft_within_what_the_motor_can_drive() {
    // The work cycles (shift management, the driver) on the compliant driveline at 1 ms. The
    // paper's controller as it is rings the shaft beyond anything the motor can drive through
    // gear 1 statically, `eta R_1 T_m,max` (docs/model.md: +-90 kN m, and the monitor latches
    // a fault); with active damping the shaft stays inside it, no fault reaction runs, and the
    // books close (the ringing was what RK4's truncation grew on).
    for name in ["load-and-carry", "transport"] {
        let text = std::fs::read_to_string(format!("../../scenarios/{name}.toml")).unwrap();
        let run = |d: ShaftDamping| {
            let sets = [
                "machine.driveline=\"compliant\"".to_string(),
                format!("controller.shaft_damping=\"{}\"", d.name()),
            ];
            let sc = powershift_sim::Scenario::from_toml_str(&text, name, &sets).unwrap();
            let p = sc.machine;
            let bound =
                p.eta * p.total_ratio(powershift_plant::Gear::First) * p.motor_torque_max_nm;
            let mut rec = powershift_sim::recorder::MemoryRecorder::default();
            let r = powershift_sim::simulate(&sc, &mut rec).unwrap_or_else(|e| panic!("{e}"));
            let peak = rec
                .rows
                .iter()
                .map(|w| w.shaft.unwrap().torque_nm.abs())
                .fold(0.0, f64::max);
            let faulted = rec.rows.iter().any(|w| w.phase.name().starts_with("fault"));
            println!(
                "{name} {}: peak |T_s| {peak:.0} N m of {bound:.0}, fault reaction {faulted}, books {:.1e}",
                d.name(),
                r.energy_balance_rel_error
            );
            (peak / bound, faulted, r.energy_balance_rel_error)
        };
        let (peak_off, faulted_off, _) = run(ShaftDamping::Off);
        assert!(
            peak_off > 1.0 && faulted_off,
            "{name}: the rigid law's ringing is gone?"
        );
        let (peak, faulted, books) = run(ShaftDamping::Active);
        assert!(peak < 1.0, "{name}: {peak}");
        assert!(!faulted, "{name}");
        assert!(books < 1e-9, "{name}: {books:e}");
    }
}
