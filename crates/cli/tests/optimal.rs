//! `powershift optimal` and `powershift sweep --optimum` as a user types them (on a 10 ms grid,
//! so that they take seconds).
use assert_cmd::Command;
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn powershift() -> Command {
    let mut c = Command::cargo_bin("powershift").unwrap();
    c.current_dir(repo());
    c
}

const COARSE: [&str; 2] = ["--set", "controller.period_s=0.01"];

#[test]
fn optimal_writes_a_run_with_its_figure_and_the_same_bytes_twice() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    for dir in [&a, &b] {
        let out = powershift()
            .args(["optimal", "scenarios/upshift.toml", "--objective", "time"])
            .args(COARSE)
            .arg("--out")
            .arg(dir)
            .assert()
            .success();
        let stdout = String::from_utf8(out.get_output().stdout.clone()).unwrap();
        assert!(stdout.contains("optimum: duration"), "{stdout}");
        assert!(
            stdout.contains("replayed through the simulator"),
            "{stdout}"
        );
    }
    for f in ["trace.csv", "summary.json"] {
        assert_eq!(
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
            "{f} differs between two identical commands"
        );
    }
    for f in ["plot.svg", "plot.png", "plot.csv"] {
        assert!(a.join(f).exists(), "{f}");
    }
    // The trace has the run's columns, the summary the run's shift metrics and the optimum.
    let trace = std::fs::read_to_string(a.join("trace.csv")).unwrap();
    let header = trace.lines().next().unwrap();
    assert_eq!(
        header,
        powershift_sim::recorder::column_names()
            .collect::<Vec<_>>()
            .join(",")
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(a.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["shift"]["completed"], true);
    assert_eq!(s["optimal"]["objective"], "time");
    assert_eq!(s["scenario"]["controller"]["kind"], "optimal-time");
    assert_eq!(
        s["scenario"]["controller"]["before_request"]["kind"],
        "paper"
    );
    let duration = s["shift"]["shift_duration_s"].as_f64().unwrap();
    assert_eq!(s["optimal"]["value"].as_f64().unwrap(), duration);
    assert!(s["shift"]["lockup_torque_step_nm"].as_f64().unwrap().abs() <= 100.0 + 1e-6);
    assert!(s["shift"]["tracking_rms_rel"].as_f64().unwrap() <= 0.005);
    // The replay, by the simulator's own metrics, agrees.
    let r = &s["replay"]["shift"];
    assert!((r["shift_duration_s"].as_f64().unwrap() - duration).abs() < 2e-6);
    // Existing outputs are kept.
    let out = powershift()
        .args(["optimal", "scenarios/upshift.toml", "--objective", "time"])
        .args(COARSE)
        .arg("--out")
        .arg(&a)
        .assert()
        .failure();
    let stderr = String::from_utf8(out.get_output().stderr.clone()).unwrap();
    assert!(stderr.contains("--force"), "{stderr}");
}

#[test]
fn bad_bounds_and_scenarios_fail_with_what_is_wrong_and_write_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("out");
    let cases: [(&[&str], &[&str]); 7] = [
        (
            &[
                "scenarios/upshift.toml",
                "--objective",
                "time",
                "--max-step-nm",
                "-5",
            ],
            &["max_step_nm", "-5", "[0, 1000000]"],
        ),
        (
            // The slowest lock-up allowed (1 rad/s²) has a step of 26 N m in gear 2.
            &[
                "scenarios/upshift.toml",
                "--objective",
                "time",
                "--max-step-nm",
                "10",
            ],
            &["max_step_nm = 10", "[25.99, 1000000]", "slowest lock-up"],
        ),
        (
            &[
                "scenarios/upshift.toml",
                "--objective",
                "time",
                "--max-rms-rel",
                "0",
            ],
            &["max_rms_rel", "0", "(0, 10]"],
        ),
        (
            &[
                "scenarios/downshift.toml",
                "--objective",
                "ise",
                "--duration-s",
                "-1",
            ],
            &["duration_s", "-1"],
        ),
        (
            &["scenarios/hold-uphill.toml", "--objective", "ise"],
            &["has no [shift]"],
        ),
        (
            &["scenarios/upshift.toml", "--objective", "ise", "--front"],
            &["--front", "--objective time"],
        ),
        (
            &[
                "scenarios/upshift.toml",
                "--objective",
                "time",
                "--motor-torque-min-nm",
                "5",
            ],
            &["motor_torque_min_nm", "5", "[-1000, 0]"],
        ),
    ];
    for (args, expected) in cases {
        let out = powershift()
            .arg("optimal")
            .args(args)
            .args(COARSE)
            .arg("--out")
            .arg(&dir)
            .assert()
            .failure();
        let stderr = String::from_utf8(out.get_output().stderr.clone()).unwrap();
        for e in expected {
            assert!(stderr.contains(e), "{args:?}: {stderr:?} lacks {e:?}");
        }
        assert!(!dir.exists(), "{args:?} wrote {}", dir.display());
    }
}

#[test]
fn sweep_draws_the_optimums_front_and_rejects_a_malformed_one() {
    let tmp = tempfile::tempdir().unwrap();
    let front = tmp.path().join("front.csv");
    std::fs::write(
        &front,
        format!(
            "{}\nstep,100,0.005,0.544,-100,0.0045,2099\nstep,200,0.005,0.543,-200,0.0044,2000\n\
             rms,100,0.001,0.56,-100,0.001,100\nrms,100,0.005,0.544,-100,0.0045,2099\n",
            powershift_optimal::front::HEADER
        ),
    )
    .unwrap();
    let out = tmp.path().join("sweep");
    powershift()
        .args([
            "sweep",
            "scenarios/upshift.toml",
            "--grid",
            "controller.gamma_22=-10:-30:2",
        ])
        .args(COARSE)
        .arg("--out")
        .arg(&out)
        .arg("--optimum")
        .arg(&front)
        .assert()
        .success();
    let svg = std::fs::read_to_string(out.join("pareto.svg")).unwrap();
    assert!(
        svg.contains("optimum: minimum time, RMS &lt;= 0.50 %"),
        "no step curve"
    );
    assert!(
        svg.contains("optimum: minimum time, |step| &lt;= 100 N m"),
        "no RMS curve"
    );
    std::fs::write(&front, "curve,step\n").unwrap();
    let bad = powershift()
        .args([
            "sweep",
            "scenarios/upshift.toml",
            "--grid",
            "controller.gamma_22=-10:-30:2",
        ])
        .args(COARSE)
        .arg("--out")
        .arg(tmp.path().join("bad"))
        .arg("--optimum")
        .arg(&front)
        .assert()
        .failure();
    let stderr = String::from_utf8(bad.get_output().stderr.clone()).unwrap();
    assert!(
        stderr.contains("header") && stderr.contains("front.csv"),
        "{stderr}"
    );
    assert!(
        !tmp.path().join("bad").exists(),
        "a bad --optimum writes nothing"
    );
}

#[test]
fn sweep_draws_a_compared_sweeps_front_and_rejects_a_malformed_one() {
    let tmp = tempfile::tempdir().unwrap();
    let sweep = |out: &Path, extra: &[&str]| {
        powershift()
            .args([
                "sweep",
                "scenarios/upshift.toml",
                "--grid",
                "controller.gamma_22=-10:-30:2",
            ])
            .args(COARSE)
            .args(extra)
            .arg("--out")
            .arg(out)
            .assert()
    };
    let paper = tmp.path().join("paper");
    sweep(&paper, &[]).success();
    let csv = paper.join("pareto.csv");
    let landing = tmp.path().join("landing");
    let compare = format!("paper={}", csv.display());
    sweep(
        &landing,
        &[
            "--set",
            "controller.engagement=\"landing\"",
            "--compare",
            &compare,
        ],
    )
    .success();
    let svg = std::fs::read_to_string(landing.join("pareto.svg")).unwrap();
    assert!(svg.contains("paper: front"), "no compared front");
    assert!(svg.contains("this sweep&apos;s front") || svg.contains("this sweep's front"));
    // A malformed argument or file is refused before anything is written, naming it.
    std::fs::write(
        tmp.path().join("bad.csv"),
        "front,point,shift_duration_s,y\nstep,0,x,1\n",
    )
    .unwrap();
    let bad_file = format!("paper={}", tmp.path().join("bad.csv").display());
    for (arg, says) in [("paper", "LABEL=PARETO_CSV"), (bad_file.as_str(), "line 2")] {
        let out = tmp.path().join("bad");
        let a = sweep(&out, &["--compare", arg]).failure();
        let stderr = String::from_utf8(a.get_output().stderr.clone()).unwrap();
        assert!(
            stderr.contains("--compare") && stderr.contains(says),
            "{stderr}"
        );
        assert!(!out.exists(), "a bad --compare writes nothing");
    }
}
