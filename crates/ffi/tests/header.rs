//! `include/powershift.h` is what cbindgen makes of this crate today. To refresh it after a
//! change of the C ABI: `POWERSHIFT_BLESS=1 cargo test -p powershift-ffi --test header`. It also
//! checks that the C ABI's machine carries every machine parameter.
use std::path::Path;

#[test]
fn the_committed_header_is_current() {
    let crate_dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(crate_dir.join("cbindgen.toml")).unwrap();
    let mut fresh = Vec::new();
    cbindgen::Builder::new()
        .with_crate(crate_dir)
        .with_config(config)
        .generate()
        .expect("cbindgen parses the crate")
        .write(&mut fresh);
    let path = crate_dir.join("../../include/powershift.h");
    if std::env::var("POWERSHIFT_BLESS").as_deref() == Ok("1") {
        std::fs::write(&path, &fresh).unwrap();
    }
    let committed = std::fs::read(&path).unwrap_or_default();
    assert!(
        committed == fresh,
        "include/powershift.h is stale: regenerate it (see this file's header)"
    );
}

/// `PsMachine` copies `MachineParams` field by field (the `convert!` list in `src/lib.rs`,
/// which does not compile if either struct has a field the other lacks); its C layout is the
/// header's. This ties both to the plant's table of parameters: a parameter added to
/// `MachineParams` and `FIELDS` but not to `PsMachine` (or the other way round) fails here.
#[test]
fn ps_machine_has_every_machine_parameter_in_the_order_of_fields() {
    let header = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../include/powershift.h"),
    )
    .unwrap();
    let start = header
        .find("typedef struct PsMachine {")
        .expect("the header declares PsMachine");
    let body = &header[start..start + header[start..].find("} PsMachine;").unwrap()];
    let fields: Vec<&str> = body
        .lines()
        .skip(1)
        .filter_map(|l| l.trim().strip_prefix("double "))
        .map(|l| l.trim_end_matches(';'))
        .collect();
    let params: Vec<&str> = powershift_plant::FIELDS.iter().map(|f| f.name).collect();
    assert_eq!(fields, params);
    assert_eq!(
        std::mem::size_of::<powershift::PsMachine>(),
        params.len() * std::mem::size_of::<f64>(),
        "PsMachine holds one double per machine parameter and nothing else"
    );
    // Every field crosses the boundary both ways under its own name.
    let mut m = powershift_plant::MachineParams::wheel_loader_10t();
    for (k, f) in powershift_plant::FIELDS.iter().enumerate() {
        (f.set)(&mut m, 1.0 + k as f64);
    }
    let back = powershift_plant::MachineParams::from(&powershift::PsMachine::from(&m));
    assert_eq!(back, m);
}
