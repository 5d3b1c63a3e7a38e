//! The `powershift` command as a user types it.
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

/// The trace columns the foundation issue fixes, in order.
const COLUMNS: &str = "t_s,gear,phase,omega_m_rad_s,omega_v_rad_s,slip1_rad_s,slip2_rad_s,\
motor_torque_cmd_nm,motor_torque_nm,clutch1_capacity_cmd_nm,clutch2_capacity_cmd_nm,\
clutch1_capacity_nm,clutch2_capacity_nm,clutch1_torque_nm,clutch2_torque_nm,clutch1_locked,\
clutch2_locked,drive_torque_nm,drive_torque_demand_nm,resistance_torque_nm,vehicle_speed_m_s,\
vehicle_accel_m_s2";

fn run_into(scenario: &str, dir: &Path) -> String {
    let out = powershift()
        .args(["run", scenario, "--out"])
        .arg(dir)
        .assert()
        .success();
    String::from_utf8(out.get_output().stdout.clone()).unwrap()
}

#[test]
fn run_writes_trace_and_summary_and_says_where() {
    let tmp = tempfile::tempdir().unwrap();
    let stdout = run_into("scenarios/hold-uphill.toml", tmp.path());
    assert!(
        stdout.contains("trace.csv") && stdout.contains("summary.json"),
        "{stdout}"
    );
    assert!(stdout.contains("energy balance error"), "{stdout}");
    let trace = std::fs::read_to_string(tmp.path().join("trace.csv")).unwrap();
    let header = trace.lines().next().unwrap();
    assert!(header.starts_with(COLUMNS), "{header}");
    // 3 s at 1 ms: 3001 samples including t = 0.
    assert_eq!(trace.lines().count(), 1 + 3001);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(tmp.path().join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["scenario"]["machine"]["preset"], "wheel-loader-10t");
    assert_eq!(summary["scenario"]["machine"]["j_m_kg_m2"], 1.5);
    assert_eq!(summary["scenario"]["road"]["grade_percent"], 10.0);
    assert!(summary["energy_balance_rel_error"].as_f64().unwrap() < 1e-4);
    assert!(summary["friction_energy_j"].is_number());
    assert!(summary["lock_transitions"]["clutch1"].is_u64());
    assert!(summary["lock_transitions"]["clutch2"].is_u64());
}

#[test]
fn two_runs_are_byte_identical() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    for s in [
        "scenarios/hold-uphill.toml",
        "scenarios/standstill-start.toml",
    ] {
        run_into(s, a.path());
        powershift()
            .args(["run", s, "--force", "--out"])
            .arg(b.path())
            .assert()
            .success();
        for f in ["trace.csv", "summary.json"] {
            let x = std::fs::read(a.path().join(f)).unwrap();
            let y = std::fs::read(b.path().join(f)).unwrap();
            assert!(x == y, "{s}: {f} differs between runs");
        }
        for f in [
            "trace.csv",
            "summary.json",
            "plot.svg",
            "plot.png",
            "plot.csv",
        ] {
            let x = std::fs::read(a.path().join(f)).unwrap();
            let y = std::fs::read(b.path().join(f)).unwrap();
            assert!(x == y, "{s}: {f} differs between runs");
            std::fs::remove_file(a.path().join(f)).unwrap();
        }
    }
}

#[test]
fn existing_outputs_are_kept_unless_forced() {
    let tmp = tempfile::tempdir().unwrap();
    let trace = tmp.path().join("trace.csv");
    std::fs::write(&trace, "mine").unwrap();
    let out = powershift()
        .args(["run", "scenarios/hold-uphill.toml", "--out"])
        .arg(tmp.path())
        .assert()
        .failure();
    let stderr = String::from_utf8(out.get_output().stderr.clone()).unwrap();
    assert!(stderr.contains("--force"), "{stderr}");
    assert_eq!(std::fs::read_to_string(&trace).unwrap(), "mine");
    assert!(!tmp.path().join("summary.json").exists());
    powershift()
        .args(["run", "scenarios/hold-uphill.toml", "--force", "--out"])
        .arg(tmp.path())
        .assert()
        .success();
    assert!(std::fs::read_to_string(&trace).unwrap().starts_with("t_s,"));
}

#[test]
fn a_bad_scenario_fails_with_the_field_named_and_writes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let out = powershift()
        .args([
            "run",
            "scenarios/hold-uphill.toml",
            "--set",
            "machine.eta=1.5",
            "--out",
        ])
        .arg(tmp.path().join("o"))
        .assert()
        .failure();
    let stderr = String::from_utf8(out.get_output().stderr.clone()).unwrap();
    assert!(
        stderr.contains("`machine.eta` = 1.5 is outside the allowed range (0, 1]"),
        "{stderr}"
    );
    assert!(!tmp.path().join("o").exists());
}

#[test]
fn every_shipped_scenario_runs_and_closes_its_energy_books() {
    let tmp = tempfile::tempdir().unwrap();
    let mut n = 0;
    for entry in std::fs::read_dir(repo().join("scenarios")).unwrap() {
        let p = entry.unwrap().path();
        if p.extension().is_some_and(|e| e == "toml") {
            let dir = tmp.path().join(p.file_stem().unwrap());
            powershift()
                .arg("run")
                .arg(&p)
                .arg("--out")
                .arg(&dir)
                .assert()
                .success();
            let s: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap())
                    .unwrap();
            let err = s["energy_balance_rel_error"].as_f64().unwrap();
            assert!(err < 1e-4, "{}: {err}", p.display());
            n += 1;
        }
    }
    assert!(n >= 2);
}

#[test]
fn check_prints_the_resolved_calibration_map_in_place_of_the_scalar() {
    let out = powershift()
        .args(["check", "scenarios/downshift-gamma-map.toml"])
        .assert()
        .success();
    let v: serde_json::Value = serde_json::from_slice(&out.get_output().stdout).unwrap();
    let c = &v["controller"];
    assert!(c.get("gamma_22").is_none(), "{c}");
    assert_eq!(
        c["gamma_22_map"]["demand_nm"],
        serde_json::json!([1725.0, 17250.0])
    );
    assert_eq!(c["gamma_22_map"]["speed_m_s"], serde_json::json!([0.0]));
    assert_eq!(
        c["gamma_22_map"]["values"],
        serde_json::json!([[-1.0], [-10.0]])
    );
    assert_eq!(c["gamma_21"], 20.0);
    // Both keys at once are refused naming both.
    let out = powershift()
        .args([
            "check",
            "scenarios/downshift-gamma-map.toml",
            "--set",
            "controller.gamma_22=-5",
        ])
        .assert()
        .failure();
    let stderr = String::from_utf8(out.get_output().stderr.clone()).unwrap();
    assert!(
        stderr.contains("controller.gamma_22 and controller.gamma_22_map"),
        "{stderr}"
    );
}

#[test]
fn check_prints_the_resolved_scenario() {
    let out = powershift()
        .args([
            "check",
            "scenarios/standstill-start.toml",
            "--set",
            "road.grade_percent=7",
        ])
        .assert()
        .success();
    let v: serde_json::Value = serde_json::from_slice(&out.get_output().stdout).unwrap();
    assert_eq!(v["road"]["grade_percent"], 7.0);
    assert_eq!(v["machine"]["clutch_capacity_max_nm"], 1500.0);
}

#[test]
fn the_readme_main_command_runs_the_upshift_and_reports_the_shift() {
    let tmp = tempfile::tempdir().unwrap();
    let stdout = run_into("scenarios/upshift.toml", tmp.path());
    assert!(stdout.contains("upshift 1 -> 2: lock-up at"), "{stdout}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(tmp.path().join("summary.json")).unwrap())
            .unwrap();
    let shift = &summary["shift"];
    assert_eq!(shift["completed"], true);
    for key in [
        "shift_start_s",
        "lockup_s",
        "shift_duration_s",
        "tracking_rms_rel",
        "tracking_max_rel",
        "tracking_ise_n2m2s",
        "lockup_torque_step_nm",
        "lockup_torque_step_predicted_nm",
        "friction_energy_j",
        "peak_jerk_m_s3",
    ] {
        assert!(shift[key].is_number(), "{key}: {}", shift[key]);
    }
    assert_eq!(summary["scenario"]["controller"]["kind"], "paper");
    assert_eq!(summary["scenario"]["controller"]["gamma_22"], -10.0);
}

#[test]
fn compare_prints_the_metrics_of_every_run_side_by_side() {
    let out = powershift()
        .args([
            "compare",
            "scenarios/upshift.toml",
            "scenarios/downshift.toml",
            "--kinds",
            "paper,open-loop",
        ])
        .assert()
        .success();
    let stdout = String::from_utf8(out.get_output().stdout.clone()).unwrap();
    let header = stdout.lines().next().unwrap();
    for col in [
        "upshift [paper]",
        "upshift [open-loop]",
        "downshift [paper]",
        "downshift [open-loop]",
    ] {
        assert!(header.contains(col), "{header}");
    }
    assert!(
        stdout.lines().any(|l| l.starts_with("tracking_ise_n2m2s")),
        "{stdout}"
    );
    powershift()
        .args(["compare", "scenarios/upshift.toml", "--kinds", "magic"])
        .assert()
        .failure();
}

#[test]
fn a_shift_that_does_not_complete_is_said_plainly() {
    let tmp = tempfile::tempdir().unwrap();
    let out = powershift()
        .args([
            "run",
            "scenarios/downshift.toml",
            "--set",
            "start.speed_m_s=7",
            "--set",
            "road.grade_percent=0",
            "--out",
        ])
        .arg(tmp.path())
        .assert()
        .success();
    let stdout = String::from_utf8(out.get_output().stdout.clone()).unwrap();
    assert!(stdout.contains("NOT COMPLETED"), "{stdout}");
    assert!(stdout.contains("refused-downshift-overspeed"), "{stdout}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(tmp.path().join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["shift"]["completed"], false);
    assert!(summary["shift"]["lockup_s"].is_null());
    assert!(
        summary["shift"]["incomplete_reason"]
            .as_str()
            .unwrap()
            .contains("did not lock up")
    );
}

#[test]
fn run_draws_the_figures_unless_told_not_to_and_report_reads_the_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let a = tmp.path().join("a");
    let b = tmp.path().join("b");
    powershift()
        .args(["run", "scenarios/upshift.toml", "--out"])
        .arg(&a)
        .assert()
        .success();
    assert!(a.join("plot.svg").exists() && a.join("plot.png").exists());
    powershift()
        .args(["run", "scenarios/downshift.toml", "--no-plot", "--out"])
        .arg(&b)
        .assert()
        .success();
    assert!(!b.join("plot.svg").exists() && !b.join("plot.png").exists());
    let html = tmp.path().join("report.html");
    powershift()
        .arg("report")
        .arg(&a)
        .arg(&b)
        .arg("--out")
        .arg(&html)
        .assert()
        .success();
    let text = std::fs::read_to_string(&html).unwrap();
    assert_eq!(text.matches("<tr class=\"run\">").count(), 2);
    // A missing run folder is an error naming it, and nothing is written.
    let bad = tmp.path().join("bad.html");
    let out = powershift()
        .arg("report")
        .arg(tmp.path().join("nope"))
        .arg("--out")
        .arg(&bad)
        .assert()
        .failure();
    assert!(String::from_utf8_lossy(&out.get_output().stderr).contains("nope"));
    assert!(!bad.exists());
}

#[test]
fn report_keeps_an_existing_file_and_rejects_malformed_run_folders() {
    let tmp = tempfile::tempdir().unwrap();
    let a = tmp.path().join("a");
    powershift()
        .args(["run", "scenarios/hold-uphill.toml", "--out"])
        .arg(&a)
        .assert()
        .success();
    let html = tmp.path().join("r.html");
    std::fs::write(&html, "mine").unwrap();
    let out = powershift()
        .arg("report")
        .arg(&a)
        .arg("--out")
        .arg(&html)
        .assert()
        .failure();
    assert!(String::from_utf8_lossy(&out.get_output().stderr).contains("--force"));
    assert_eq!(std::fs::read_to_string(&html).unwrap(), "mine");
    powershift()
        .arg("report")
        .arg(&a)
        .arg("--out")
        .arg(&html)
        .arg("--force")
        .assert()
        .success();
    // A summary that is not one, and a trace without samples, are errors that say so.
    let bad = tmp.path().join("bad");
    std::fs::create_dir_all(&bad).unwrap();
    std::fs::copy(a.join("trace.csv"), bad.join("trace.csv")).unwrap();
    std::fs::write(bad.join("summary.json"), "{}").unwrap();
    let out = powershift()
        .arg("report")
        .arg(&bad)
        .arg("--out")
        .arg(tmp.path().join("x.html"))
        .assert()
        .failure();
    assert!(String::from_utf8_lossy(&out.get_output().stderr).contains("not a summary written by"));
    std::fs::copy(a.join("summary.json"), bad.join("summary.json")).unwrap();
    let header = std::fs::read_to_string(a.join("trace.csv"))
        .unwrap()
        .lines()
        .next()
        .unwrap()
        .to_string();
    std::fs::write(bad.join("trace.csv"), format!("{header}\n")).unwrap();
    let out = powershift()
        .arg("report")
        .arg(&bad)
        .arg("--out")
        .arg(tmp.path().join("x.html"))
        .assert()
        .failure();
    assert!(String::from_utf8_lossy(&out.get_output().stderr).contains("no sample"));
    assert!(!tmp.path().join("x.html").exists());
}

#[test]
fn a_forced_run_without_figures_removes_the_stale_ones() {
    let tmp = tempfile::tempdir().unwrap();
    powershift()
        .args(["run", "scenarios/hold-uphill.toml", "--out"])
        .arg(tmp.path())
        .assert()
        .success();
    assert!(tmp.path().join("plot.png").exists() && tmp.path().join("plot.csv").exists());
    powershift()
        .args([
            "run",
            "scenarios/hold-uphill.toml",
            "--force",
            "--no-plot",
            "--set",
            "road.grade_percent=5",
            "--out",
        ])
        .arg(tmp.path())
        .assert()
        .success();
    for f in ["plot.png", "plot.svg", "plot.csv"] {
        assert!(!tmp.path().join(f).exists(), "{f} left behind");
    }
}

#[test]
fn sweep_writes_its_table_fronts_and_figure() {
    let tmp = tempfile::tempdir().unwrap();
    let out = powershift()
        .args([
            "sweep",
            "scenarios/upshift.toml",
            "--grid",
            "controller.gamma_22=-5:-60:4",
            "--jobs",
            "2",
            "--out",
        ])
        .arg(tmp.path())
        .assert()
        .success();
    let stdout = String::from_utf8_lossy(&out.get_output().stdout).to_string();
    assert!(
        stdout.contains("4 points") && stdout.contains("pareto.svg"),
        "{stdout}"
    );
    let csv = std::fs::read_to_string(tmp.path().join("sweep.csv")).unwrap();
    assert_eq!(csv.lines().count(), 5);
    let svg = std::fs::read_to_string(tmp.path().join("pareto.svg")).unwrap();
    assert!(svg.contains("numbered front points"));
    assert!(tmp.path().join("pareto.png").exists());
    // The front of duration against step holds every point: a larger |Γ2,2| is faster and
    // rougher, so no point beats another in both.
    let pareto = std::fs::read_to_string(tmp.path().join("pareto.csv")).unwrap();
    assert_eq!(
        pareto.lines().filter(|l| l.starts_with("step,")).count(),
        4,
        "{pareto}"
    );
    // A typo in the base scenario fails at once.
    powershift()
        .args([
            "sweep",
            "scenarios/upshift.toml",
            "--grid",
            "controller.gamma_22=-5:-60:4",
            "--set",
            "road.slope=1",
            "--out",
        ])
        .arg(tmp.path().join("x"))
        .assert()
        .failure();
}

/// Runs `powershift sweep` on a 3 × 3 grid (one value of Γ2,2 is out of range, so some rows are
/// failures whose message is part of the bytes) into `dir`, with `extra` arguments.
fn small_sweep(dir: &std::path::Path, extra: &[&str]) {
    powershift()
        .args([
            "sweep",
            "scenarios/upshift.toml",
            "--grid",
            "controller.gamma_21=10:40:3",
            "--grid",
            "controller.gamma_22=-60:10:3",
            "--jobs",
            "2",
        ])
        .args(extra)
        .arg("--out")
        .arg(dir)
        .assert()
        .success();
}

#[test]
fn three_merged_shards_give_the_bytes_of_one_unsharded_sweep() {
    let tmp = tempfile::tempdir().unwrap();
    let whole = tmp.path().join("whole");
    small_sweep(&whole, &[]);
    let csv = std::fs::read_to_string(whole.join("sweep.csv")).unwrap();
    assert!(
        csv.lines().any(|l| !l.ends_with(",\"\"")),
        "no failed row:\n{csv}"
    );
    let shard = |k: usize| tmp.path().join(format!("shard-{k}"));
    for k in 1..=3 {
        small_sweep(&shard(k), &["--shard", &format!("{k}/3")]);
        assert!(!shard(k).join("pareto.csv").exists());
    }
    // Given in any order.
    let merged = tmp.path().join("merged");
    powershift()
        .arg("merge")
        .args([shard(3), shard(1), shard(2)])
        .arg("--out")
        .arg(&merged)
        .assert()
        .success();
    for f in ["sweep.csv", "pareto.csv", "pareto.svg"] {
        let a = std::fs::read(whole.join(f)).unwrap();
        let b = std::fs::read(merged.join(f)).unwrap();
        assert!(
            a == b,
            "{f} differs between the whole sweep and the merged shards"
        );
    }

    let fails = |dirs: &[std::path::PathBuf], want: &str| {
        let out = powershift()
            .arg("merge")
            .args(dirs)
            .arg("--out")
            .arg(tmp.path().join("never"))
            .assert()
            .failure();
        let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
        assert!(err.contains(want), "wanted {want:?} in {err}");
        assert!(
            !tmp.path().join("never").exists(),
            "a failed merge wrote files"
        );
    };
    fails(&[shard(1), shard(3)], "missing shard(s): 2/3");
    fails(&[shard(1), shard(2), shard(2), shard(3)], "given twice");
    // A shard of another sweep (another grid) never merges.
    let other = tmp.path().join("other");
    powershift()
        .args([
            "sweep",
            "scenarios/upshift.toml",
            "--grid",
            "controller.gamma_21=10:40:3",
            "--grid",
            "controller.gamma_22=-60:-10:3",
            "--shard",
            "2/3",
            "--out",
        ])
        .arg(&other)
        .assert()
        .success();
    fails(&[shard(1), other, shard(3)], "not the same study");
    // A shard cut short (a row lost) is found.
    let cut = tmp.path().join("cut");
    std::fs::create_dir_all(&cut).unwrap();
    std::fs::copy(shard(2).join("shard.toml"), cut.join("shard.toml")).unwrap();
    let rows = std::fs::read_to_string(shard(2).join("sweep.csv")).unwrap();
    let kept: Vec<&str> = rows.lines().take(rows.lines().count() - 1).collect();
    std::fs::write(cut.join("sweep.csv"), kept.join("\n") + "\n").unwrap();
    fails(&[shard(1), cut, shard(3)], "is in no shard's sweep.csv");
}

#[test]
fn robust_writes_samples_summary_and_histograms_and_refuses_bad_spreads() {
    let tmp = tempfile::tempdir().unwrap();
    let out = powershift()
        .args([
            "robust",
            "scenarios/upshift.toml",
            "--samples",
            "6",
            "--seed",
            "3",
            "--out",
        ])
        .arg(tmp.path())
        .assert()
        .success();
    let stdout = String::from_utf8_lossy(&out.get_output().stdout).to_string();
    assert!(stdout.contains("success rate"), "{stdout}");
    let csv = std::fs::read_to_string(tmp.path().join("samples.csv")).unwrap();
    assert_eq!(csv.lines().count(), 7);
    let summary = std::fs::read_to_string(tmp.path().join("summary.csv")).unwrap();
    assert!(summary.starts_with("metric,samples,p50,p95,p99,worst,worst_seed\n"));
    let svg = std::fs::read_to_string(tmp.path().join("histograms.svg")).unwrap();
    assert!(svg.contains("shift_duration_s"));
    // The second sample reruns alone from the seed in its row, to the same row.
    let row = csv.lines().nth(2).unwrap();
    let seed = row.split(',').nth(1).unwrap();
    // With the study's seed and size it finds the index too, and needs no --out.
    let rerun = powershift()
        .args([
            "robust",
            "scenarios/upshift.toml",
            "--seed",
            "3",
            "--samples",
            "6",
        ])
        .args(["--rerun", seed])
        .assert()
        .success();
    let again = String::from_utf8_lossy(&rerun.get_output().stdout).to_string();
    assert_eq!(again.lines().nth(1).unwrap(), row);
    // A spread that could make an inertia negative is refused, naming flag, value and range.
    let bad = powershift()
        .args([
            "robust",
            "scenarios/upshift.toml",
            "--inertia-rel",
            "1.5",
            "--out",
        ])
        .arg(tmp.path().join("bad"))
        .assert()
        .failure();
    let err = String::from_utf8_lossy(&bad.get_output().stderr).to_string();
    assert!(
        err.contains("inertia_rel = 1.5") && err.contains("[0, 0.9]"),
        "{err}"
    );
    assert!(!tmp.path().join("bad").exists());
}

#[test]
fn three_merged_monte_carlo_shards_give_the_bytes_of_one_study() {
    let tmp = tempfile::tempdir().unwrap();
    let study = |dir: &std::path::Path, extra: &[&str]| {
        powershift()
            .args([
                "robust",
                "scenarios/downshift.toml",
                "--samples",
                "8",
                "--seed",
                "5",
            ])
            .args(extra)
            .arg("--out")
            .arg(dir)
            .assert()
            .success();
    };
    let whole = tmp.path().join("whole");
    study(&whole, &[]);
    let shard = |k: usize| tmp.path().join(format!("shard-{k}"));
    for k in 1..=3 {
        study(&shard(k), &["--shard", &format!("{k}/3")]);
        assert!(!shard(k).join("summary.csv").exists());
    }
    let merged = tmp.path().join("merged");
    powershift()
        .arg("merge")
        .args([shard(2), shard(3), shard(1)])
        .arg("--out")
        .arg(&merged)
        .assert()
        .success();
    for f in ["samples.csv", "summary.csv", "histograms.svg"] {
        let a = std::fs::read(whole.join(f)).unwrap();
        let b = std::fs::read(merged.join(f)).unwrap();
        assert!(
            a == b,
            "{f} differs between the whole study and the merged shards"
        );
    }
    // A shard of another seed is another study.
    let other = tmp.path().join("other");
    powershift()
        .args([
            "robust",
            "scenarios/downshift.toml",
            "--samples",
            "8",
            "--seed",
            "6",
        ])
        .args(["--shard", "2/3", "--out"])
        .arg(&other)
        .assert()
        .success();
    let out = powershift()
        .arg("merge")
        .args([shard(1), other, shard(3)])
        .arg("--out")
        .arg(tmp.path().join("never"))
        .assert()
        .failure();
    let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
    assert!(err.contains("not the same study"), "{err}");
}

/// Review findings: mistakes a user makes with sweep, robust and merge fail at once, say what
/// is wrong, and write nothing.
#[test]
fn sweep_robust_and_merge_mistakes_fail_up_front_and_write_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let fails = |args: &[&str], out: &std::path::Path, want: &str| {
        let o = powershift()
            .args(args)
            .arg("--out")
            .arg(out)
            .assert()
            .failure();
        let err = String::from_utf8_lossy(&o.get_output().stderr).to_string();
        assert!(err.contains(want), "wanted {want:?} in {err}");
        assert!(
            !out.exists() || out.read_dir().unwrap().next().is_none(),
            "{} written",
            out.display()
        );
    };
    // A grid key that is no scenario key is refused before any point runs.
    fails(
        &[
            "sweep",
            "scenarios/downshift.toml",
            "--grid",
            "controller.nosuch=1:2:3",
        ],
        &tmp.path().join("a"),
        "--grid: unknown key `controller.nosuch`",
    );
    // A malformed grid names --grid, not --set.
    fails(
        &[
            "sweep",
            "scenarios/downshift.toml",
            "--grid",
            "controller.gamma_22=-5:-60:0",
        ],
        &tmp.path().join("b"),
        "--grid controller.gamma_22=-5:-60:0: N must be",
    );
    // An efficiency spread that would draw eta above 1 is refused.
    fails(
        &[
            "robust",
            "scenarios/upshift.toml",
            "--samples",
            "3",
            "--eta-rel",
            "0.5",
        ],
        &tmp.path().join("c"),
        "would draw eta up to 1.35",
    );
    // Merging shards of two kinds, an unsharded folder, or into a shard is refused.
    let s1 = tmp.path().join("s1");
    powershift()
        .args([
            "sweep",
            "scenarios/upshift.toml",
            "--grid",
            "controller.gamma_22=-5:-60:2",
        ])
        .args(["--shard", "1/2", "--out"])
        .arg(&s1)
        .assert()
        .success();
    let r2 = tmp.path().join("r2");
    powershift()
        .args([
            "robust",
            "scenarios/upshift.toml",
            "--samples",
            "2",
            "--shard",
            "2/2",
            "--out",
        ])
        .arg(&r2)
        .assert()
        .success();
    let merge = |dirs: &[&std::path::Path], out: &std::path::Path, want: &str| {
        let o = powershift()
            .arg("merge")
            .args(dirs)
            .arg("--out")
            .arg(out)
            .arg("--force")
            .assert()
            .failure();
        let err = String::from_utf8_lossy(&o.get_output().stderr).to_string();
        assert!(err.contains(want), "wanted {want:?} in {err}");
    };
    merge(&[&s1, &r2], &tmp.path().join("m"), "not the same study");
    let plain = tmp.path().join("plain");
    std::fs::create_dir_all(&plain).unwrap();
    merge(&[&plain], &tmp.path().join("m"), "has no shard.toml");
    merge(&[&s1, &r2], &s1, "is one of the shard folders");
    assert!(!tmp.path().join("m").exists());
}

/// The command's standard error, after a failure.
fn failing(args: &[&str]) -> String {
    let out = powershift().args(args).assert().failure();
    String::from_utf8_lossy(&out.get_output().stderr).to_string()
}

#[test]
fn operating_system_errors_are_words_with_the_user_s_path() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("a-file");
    std::fs::write(&file, "x").unwrap();
    let f = file.to_str().unwrap();
    let e = failing(&["run", "scenarios/upshift.toml", "--out", f]);
    assert!(e.contains(&format!("{f} is a file, not a folder")), "{e}");
    let e = failing(&["run", "no/such/scenario.toml"]);
    assert!(
        e.contains("cannot read scenario no/such/scenario.toml: no such file or folder"),
        "{e}"
    );
    let dir = tmp.path().to_str().unwrap();
    let e = failing(&["report", dir, "--out", &format!("{dir}/r.html")]);
    assert!(e.contains(&format!("{dir} is not a run folder")), "{e}");
    let e = failing(&[
        "fmu",
        "--scenario",
        "scenarios/load-and-carry.toml",
        "--out",
        &format!("{dir}/x.fmu"),
    ]);
    assert!(
        e.contains("scenarios/load-and-carry.toml: the FMU carries the paper's controller"),
        "{e}"
    );
    assert!(
        !e.contains("os error") && !e.contains("resources/scenario.toml"),
        "{e}"
    );
    // A second run into the folder names every file it would overwrite.
    let out = tmp.path().join("run");
    run_into("scenarios/hold-uphill.toml", &out);
    let e = failing(&[
        "run",
        "scenarios/hold-uphill.toml",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        e.contains(
            "already holds trace.csv, summary.json, plot.svg, plot.png, plot.csv; pass --force"
        ),
        "{e}"
    );
}

#[test]
fn a_reader_that_goes_away_does_not_stop_the_run() {
    // `powershift run ... | head -1`: the pipe closes after the first line.
    let tmp = tempfile::tempdir().unwrap();
    let mut child = std::process::Command::new(assert_cmd::cargo::cargo_bin("powershift"))
        .current_dir(repo())
        .args(["run", "scenarios/upshift.toml", "--out"])
        .arg(tmp.path())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "exit {:?}: {stderr}", out.status);
    assert!(!stderr.contains("panicked"), "{stderr}");
    for f in ["trace.csv", "summary.json", "plot.png"] {
        assert!(tmp.path().join(f).exists(), "{f} not written");
    }
}

#[test]
fn a_shipped_scenario_runs_with_another_controller_kind_and_a_key_can_be_unset() {
    let tmp = tempfile::tempdir().unwrap();
    for (i, args) in [
        vec!["--set", "controller.kind=open-loop"],
        vec!["--controller", "hold"],
        vec!["--set", "controller.gamma_21="],
    ]
    .iter()
    .enumerate()
    {
        let dir = tmp.path().join(format!("r{i}"));
        let out = powershift()
            .args(["run", "scenarios/upshift.toml", "--no-plot", "--out"])
            .arg(&dir)
            .args(args)
            .assert()
            .success();
        let stderr = String::from_utf8_lossy(&out.get_output().stderr).to_string();
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap())
                .unwrap();
        match i {
            0 => {
                assert_eq!(summary["scenario"]["controller"]["kind"], "open-loop");
                assert!(stderr.contains("controller.gamma_21 = 20.0"), "{stderr}");
            }
            1 => assert_eq!(summary["scenario"]["controller"]["kind"], "hold"),
            _ => assert_eq!(
                summary["scenario"]["controller"]["gamma_21"],
                powershift_control::paper::DEFAULT_GAMMA_21
            ),
        }
    }
    // A setting of another kind given on the command line too is refused, and says the way.
    let e = failing(&[
        "run",
        "scenarios/upshift.toml",
        "--set",
        "controller.kind=open-loop",
        "--set",
        "controller.gamma_21=5",
    ]);
    assert!(e.contains("--set controller.gamma_21="), "{e}");
    let e = failing(&[
        "run",
        "scenarios/upshift.toml",
        "--set",
        "controler.gamma_21=",
    ]);
    assert!(e.contains("no key `controler.gamma_21` to unset"), "{e}");
}

#[test]
fn a_recording_period_thins_the_trace_and_mdf_writes_an_mdf4_file() {
    let tmp = tempfile::tempdir().unwrap();
    let stdout = String::from_utf8(
        powershift()
            .args([
                "run",
                "scenarios/hold-uphill.toml",
                "--trace-every",
                "10",
                "--mdf",
                "--out",
            ])
            .arg(tmp.path())
            .assert()
            .success()
            .get_output()
            .stdout
            .clone(),
    )
    .unwrap();
    assert!(stdout.contains("301 rows, every 10th sample"), "{stdout}");
    let trace = std::fs::read_to_string(tmp.path().join("trace.csv")).unwrap();
    let times: Vec<&str> = trace
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap())
        .collect();
    assert_eq!(times.len(), 301);
    assert_eq!(&times[..3], ["0", "0.01", "0.02"]);
    let mdf = std::fs::read(tmp.path().join("trace.mf4")).unwrap();
    assert!(mdf.starts_with(b"MDF     4.10"), "an MDF 4.10 file");
    // A later run without --mdf removes it: it would no longer match the trace.
    powershift()
        .args(["run", "scenarios/hold-uphill.toml", "--force", "--out"])
        .arg(tmp.path())
        .assert()
        .success();
    assert!(!tmp.path().join("trace.mf4").exists());
}
