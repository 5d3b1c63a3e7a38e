//! The C example closes the loop through the C ABI and must agree with `powershift run` to
//! 1e-9 relative on every shift metric; it is built with the strict flags of a C99 code base,
//! once plainly and once with AddressSanitizer and UndefinedBehaviorSanitizer.
use std::path::{Path, PathBuf};
use std::process::Command;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The static library cargo built beside this test binary (`target/<profile>/libpowershift.a`),
/// which must be newer than every source it is built from.
fn staticlib() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let dir = exe.parent().and_then(|d| d.parent()).unwrap();
    let lib = dir.join("libpowershift.a");
    assert!(
        lib.exists(),
        "{} is missing: `cargo build -p powershift-ffi` first (scripts/test does)",
        lib.display()
    );
    // A library older than a source would test yesterday's code.
    let built = std::fs::metadata(&lib).unwrap().modified().unwrap();
    for krate in ["ffi", "plant", "control", "sim"] {
        for src in walk(&repo().join("crates").join(krate).join("src")) {
            let changed = std::fs::metadata(&src).unwrap().modified().unwrap();
            assert!(
                changed <= built,
                "{} is stale ({} changed since): `cargo build -p powershift-ffi`",
                lib.display(),
                src.display()
            );
        }
    }
    lib
}

fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            out.extend(walk(&p));
        } else {
            out.push(p);
        }
    }
    out
}

fn build(name: &str, extra: &[&str]) -> PathBuf {
    let out = std::env::temp_dir().join(format!("powershift-{name}-{}", std::process::id()));
    let status = Command::new("gcc")
        .args(["-std=c99", "-Wall", "-Wextra", "-pedantic", "-Werror", "-g"])
        .args(extra)
        .arg("-I")
        .arg(repo().join("include"))
        .arg(repo().join("examples/c/shift.c"))
        .arg(staticlib())
        .args(["-lm", "-lpthread", "-ldl", "-o"])
        .arg(&out)
        .status()
        .expect("gcc runs");
    assert!(status.success(), "gcc failed for {name}");
    out
}

fn run(bin: &Path) -> std::collections::BTreeMap<String, String> {
    let out = Command::new(bin).output().unwrap();
    assert!(
        out.status.success(),
        "{}: {}",
        bin.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .filter_map(|l| {
            l.split_once(' ')
                .map(|(k, v)| (k.to_string(), v.to_string()))
        })
        .collect()
}

#[test]
fn the_header_compiles_alone_under_strict_c99() {
    let src = std::env::temp_dir().join(format!("powershift-header-{}.c", std::process::id()));
    std::fs::write(
        &src,
        "#include \"powershift.h\"\nint main(void) { return PS_STATUS_OK; }\n",
    )
    .unwrap();
    let status = Command::new("gcc")
        .args([
            "-std=c99",
            "-Wall",
            "-Wextra",
            "-pedantic",
            "-Werror",
            "-fsyntax-only",
            "-I",
        ])
        .arg(repo().join("include"))
        .arg(&src)
        .status()
        .unwrap();
    assert!(status.success());
}

#[test]
fn the_c_example_agrees_with_the_rust_run_plainly_and_under_sanitizers() {
    let sc = powershift_sim::Scenario::load(&repo().join("scenarios/upshift.toml"), &[]).unwrap();
    let mut ctrl = powershift_sim::run::build_controller(&sc).unwrap();
    let r =
        powershift_sim::simulate_with(&sc, &mut ctrl, &mut powershift_sim::recorder::NullRecorder)
            .unwrap();
    let rust = r.shift.unwrap();
    let adapted = ctrl.adapted().unwrap();
    let expected = [
        ("shift_start_s", rust.shift_start_s),
        ("lockup_s", rust.lockup_s.unwrap()),
        ("shift_duration_s", rust.shift_duration_s.unwrap()),
        ("tracking_rms_rel", rust.tracking_rms_rel),
        ("tracking_max_rel", rust.tracking_max_rel),
        ("tracking_ise_n2m2s", rust.tracking_ise_n2m2s),
        ("lockup_torque_step_nm", rust.lockup_torque_step_nm.unwrap()),
        (
            "lockup_torque_step_predicted_nm",
            rust.lockup_torque_step_predicted_nm.unwrap(),
        ),
        ("friction_energy_j", rust.friction_energy_j),
        ("peak_jerk_m_s3", rust.peak_jerk_m_s3),
        // The adapted state read through the C ABI is the Rust controller's.
        ("adapted_gain_error_1", adapted.gain_error[0]),
        ("adapted_gain_error_2", adapted.gain_error[1]),
    ];
    for (name, flags) in [
        ("plain", &[][..]),
        (
            "sanitized",
            &[
                "-fsanitize=address,undefined",
                "-fno-omit-frame-pointer",
                "-fno-sanitize-recover=all",
            ][..],
        ),
    ] {
        let c = run(&build(name, flags));
        assert_eq!(c["completed"], "1", "{name}");
        for (key, want) in expected {
            let got: f64 = c[key].parse().unwrap();
            assert!(
                (got - want).abs() <= 1e-9 * want.abs().max(1e-12),
                "{name} {key}: C {got} vs Rust {want}"
            );
        }
        let lt = format!(
            "{} {}",
            rust.lock_transitions.clutch1, rust.lock_transitions.clutch2
        );
        assert_eq!(c["lock_transitions"], lt, "{name}");
        assert_eq!(
            c["slip_reversals"],
            rust.slip_reversals.to_string(),
            "{name}"
        );
        let shifts = format!("{} {}", adapted.shifts[0], adapted.shifts[1]);
        assert_eq!(c["adapted_shifts"], shifts, "{name}");
    }
}
