//! The phase and reason codes that the C ABI and the FMUs pass as integers are listed in
//! docs/fmu.md; this keeps that list complete and right (a code added to the enums without the
//! docs, or renumbered, fails here).

use powershift_control::{Phase, Reason};

fn docs() -> String {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/fmu.md");
    // The list is wrapped over lines: compare with the line breaks taken out.
    std::fs::read_to_string(path).unwrap().replace('\n', " ")
}

#[test]
fn every_phase_code_is_in_the_fmu_docs() {
    let d = docs();
    for p in Phase::ALL {
        let entry = format!("{}={}", p.code(), p.name());
        assert!(d.contains(&entry), "docs/fmu.md lacks `{entry}`");
    }
}

#[test]
fn every_reason_code_is_in_the_fmu_docs() {
    let d = docs();
    for r in Reason::ALL {
        let name = if r.name().is_empty() {
            "(none)"
        } else {
            r.name()
        };
        let entry = format!("{}={}", r.code(), name);
        assert!(d.contains(&entry), "docs/fmu.md lacks `{entry}`");
    }
}
