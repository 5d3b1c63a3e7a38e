//! The FMUs in FMPy, a real external FMI client: `tests/fmu/check_fmus.py` validates both
//! FMUs, simulates the closed loop over the upshift and compares it with `powershift run`, and
//! replays the native run's controller inputs into the controller-only FMU.
//!
//! The test needs a Python with FMPy: `scripts/test` makes a virtual environment with it and
//! sets `POWERSHIFT_FMPY_PYTHON` and `POWERSHIFT_REQUIRE_FMPY=1`, so that under the project's
//! test command this test always runs (and fails if FMPy could not be installed). A bare
//! `cargo test` without that Python skips it and says so.
use assert_cmd::Command;
use powershift_control::{Command as Cmd, Controller, Demand, Measurement, Telemetry};
use powershift_sim::recorder::NullRecorder;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn powershift() -> Command {
    Command::cargo_bin("powershift").unwrap()
}

/// The native controller, logging every step it takes (the pre-roll included).
struct Logged {
    inner: powershift_sim::run::AnyController,
    rows: Vec<(Measurement, Demand, Cmd, Telemetry)>,
}

impl Controller for Logged {
    fn step(&mut self, m: &Measurement, d: &Demand) -> (Cmd, Telemetry) {
        let (c, t) = self.inner.step(m, d);
        self.rows.push((*m, *d, c, t));
        (c, t)
    }
}

#[test]
fn both_fmus_validate_and_match_the_native_run_in_fmpy() {
    let Some(python) = std::env::var_os("POWERSHIFT_FMPY_PYTHON") else {
        assert!(
            std::env::var_os("POWERSHIFT_REQUIRE_FMPY").is_none(),
            "POWERSHIFT_REQUIRE_FMPY is set but POWERSHIFT_FMPY_PYTHON is not"
        );
        eprintln!("skipped: POWERSHIFT_FMPY_PYTHON is not set (scripts/test sets it)");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let scenario = root().join("scenarios/upshift.toml");
    for (flag, file) in [
        (None, "closed.fmu"),
        (Some("--controller-only"), "ctrl.fmu"),
    ] {
        let mut c = powershift();
        c.args(["fmu", "--out"])
            .arg(d.join(file))
            .arg("--scenario")
            .arg(&scenario);
        if let Some(f) = flag {
            c.arg(f);
        }
        c.assert().success();
    }
    powershift()
        .args(["run", "--no-plot", "--out"])
        .arg(d.join("native"))
        .arg(&scenario)
        .assert()
        .success();

    let sc = powershift_sim::Scenario::load(&scenario, &[]).unwrap();
    let mut ctrl = Logged {
        inner: powershift_sim::run::build_controller(&sc).unwrap(),
        rows: Vec::new(),
    };
    powershift_sim::simulate_with(&sc, &mut ctrl, &mut NullRecorder).unwrap();
    let f = powershift_sim::recorder::fmt_f64;
    let mut csv = String::from(
        "t_s,omega_m_rad_s,omega_v_rad_s,demand_nm,target_gear,motor_torque_cmd_nm,\
         clutch1_capacity_cmd_nm,clutch2_capacity_cmd_nm,phase\n",
    );
    for (m, dm, c, t) in &ctrl.rows {
        csv.push_str(&format!(
            "{},{},{},{},{},{},{},{},{}\n",
            f(m.t_s),
            f(m.omega_m_rad_s),
            f(m.omega_v_rad_s),
            f(dm.drive_torque_nm),
            dm.target_gear.map_or(0, |g| g.number()),
            f(c.motor_torque_nm),
            f(c.capacity_nm[0]),
            f(c.capacity_nm[1]),
            t.phase.code()
        ));
    }
    std::fs::write(d.join("replay.csv"), csv).unwrap();

    let out = std::process::Command::new(python)
        .arg(root().join("tests/fmu/check_fmus.py"))
        .arg(d.join("closed.fmu"))
        .arg(d.join("ctrl.fmu"))
        .arg(d.join("native/trace.csv"))
        .arg(d.join("replay.csv"))
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    println!("{text}{}", String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "check_fmus.py failed:\n{text}");
}

#[test]
fn the_readme_holds_the_fmu_snippet_that_scripts_test_runs() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let snippet = std::fs::read_to_string(root().join("examples/fmu/simulate.py")).unwrap();
    assert!(
        readme.contains(&snippet),
        "README.md must hold examples/fmu/simulate.py verbatim (scripts/test runs that file)"
    );
}

#[test]
fn fmu_refuses_a_bad_scenario_and_a_missing_library_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.fmu");
    for (args, says) in [
        (["--set", "controller.gamma_22=5"], "controller.gamma_22"),
        (["--lib", "/nonexistent/lib.so"], "/nonexistent/lib.so"),
    ] {
        let o = powershift()
            .arg("fmu")
            .args(args)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains(says), "{args:?}: {err}");
    }
    assert!(!out.exists());
}

#[test]
fn the_same_inputs_give_the_same_fmu_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.fmu"), dir.path().join("b.fmu"));
    for f in [&a, &b] {
        powershift()
            .args(["fmu", "--out"])
            .arg(f)
            .assert()
            .success();
    }
    assert_eq!(std::fs::read(a).unwrap(), std::fs::read(b).unwrap());
}
