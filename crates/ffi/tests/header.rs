//! `include/powershift.h` is what cbindgen makes of this crate today. To refresh it after a
//! change of the C ABI: `POWERSHIFT_BLESS=1 cargo test -p powershift-ffi --test header`.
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
