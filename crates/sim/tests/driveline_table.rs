//! The table of the presets' compliant drivelines in docs/model.md is this test's output: the
//! stiffness parts, the series stiffness, the gear-side inertia and damping, and the first
//! torsional mode per gear, all computed from [`ShaftGeometry`] by the plant.
//!
//! Physical failure this guards against: documented values that are not the ones the model
//! derives (a changed geometry or formula with stale docs).
use powershift_plant::{Gear, PRESETS, TorsionalMode};

/// The markdown table, one row per preset.
fn table() -> String {
    let mut out = String::from(
        "| preset | propeller shafts | half shafts | tyres | `k_s` | `J_g` | `d_s` | gear 1: `f_n`, zeta | gear 2: `f_n`, zeta | slipping: `f` |\n\
         | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    for p in PRESETS {
        let g = (p.shaft)();
        let m = p.compliant();
        let parts = g.stiffness_parts_nm_per_rad(&p.params());
        let mode = |gear| TorsionalMode::of(&m, gear).expect("compliant");
        let (m1, m2) = (mode(Gear::First), mode(Gear::Second));
        let slip = powershift_plant::shaft::slipping_mode_rad_s(&m).expect("compliant")
            / (2.0 * std::f64::consts::PI);
        out.push_str(&format!(
            "| {} | {:.3e} | {:.3e} | {:.3e} | {:.3e} N m/rad | {:.1} kg m² | {:.0} N m s/rad | {:.2} Hz, {:.3} | {:.2} Hz, {:.3} | {:.1} Hz |\n",
            p.name,
            parts[0],
            parts[1],
            parts[2],
            m.shaft_stiffness_nm_per_rad,
            m.j_gear_kg_m2,
            m.shaft_damping_nm_s_per_rad,
            m1.frequency_hz(),
            m1.damping_ratio,
            m2.frequency_hz(),
            m2.damping_ratio,
            slip,
        ));
    }
    out
}

#[test]
fn docs_model_md_has_the_computed_driveline_table() {
    let t = table();
    println!("{t}");
    let doc = std::fs::read_to_string("../../docs/model.md").unwrap();
    assert!(
        doc.contains(&t),
        "docs/model.md is missing the current table (run `cargo test -p powershift-sim --test driveline_table -- --nocapture` and paste it):\n{t}"
    );
}
