//! `powershift envelope` as a user types it: the files it writes, the same bytes at any thread
//! count and from merged shards, its summary, and its errors.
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

/// A small grid: 2 grades × 2 demands × 2 speeds.
const GRID: [&str; 6] = [
    "--grade",
    "10:20:2",
    "--demand",
    "0.2:0.8:2",
    "--speed",
    "1:2:2",
];

fn envelope(dir: &Path, extra: &[&str]) -> String {
    let out = powershift()
        .args(["envelope", "scenarios/downshift.toml"])
        .args(GRID)
        .args(extra)
        .arg("--out")
        .arg(dir)
        .assert()
        .success();
    String::from_utf8(out.get_output().stdout.clone()).unwrap()
}

const FILES: [&str; 10] = [
    "envelope.csv",
    "envelope.toml",
    "map-success.svg",
    "map-success.png",
    "map-rms.svg",
    "map-rms.png",
    "map-step.svg",
    "map-step.png",
    "map-duration.svg",
    "map-duration.png",
];

#[test]
fn one_thread_two_threads_and_merged_shards_write_the_same_bytes() {
    let tmp = tempfile::tempdir().unwrap();
    let one = tmp.path().join("one");
    let stdout = envelope(&one, &["--jobs", "1"]);
    assert!(stdout.contains("8 points"), "{stdout}");
    assert!(stdout.contains("feasible at the request"), "{stdout}");
    let csv = std::fs::read_to_string(one.join("envelope.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 8);
    let two = tmp.path().join("two");
    envelope(&two, &["--jobs", "2"]);
    let mut shards = Vec::new();
    for k in 1..=2 {
        let d = tmp.path().join(format!("s{k}"));
        envelope(&d, &["--jobs", "2", "--shard", &format!("{k}/2")]);
        assert!(d.join("shard.toml").exists() && !d.join("map-rms.png").exists());
        shards.push(d);
    }
    let merged = tmp.path().join("merged");
    powershift()
        .arg("merge")
        .args(&shards)
        .arg("--out")
        .arg(&merged)
        .assert()
        .success();
    for f in FILES {
        let a = std::fs::read(one.join(f)).unwrap();
        for d in [&two, &merged] {
            assert!(
                a == std::fs::read(d.join(f)).unwrap(),
                "{f} differs in {}",
                d.display()
            );
        }
    }
}

#[test]
fn the_summary_names_the_worst_feasible_point_with_the_command_that_reruns_it() {
    let tmp = tempfile::tempdir().unwrap();
    let stdout = envelope(tmp.path(), &["--set", "controller.period_s=0.01"]);
    // "N points, F feasible at the request; S of the feasible meet the targets": a worst point
    // is named whenever a feasible one misses them.
    let counts: Vec<usize> = stdout
        .lines()
        .find(|l| l.contains("feasible at the request"))
        .unwrap()
        .split(|c: char| !c.is_ascii_digit())
        .filter_map(|w| w.parse().ok())
        .collect();
    let (feasible, met) = (counts[1], counts[2]);
    let rerun = stdout.lines().find(|l| l.contains("rerun it:"));
    assert_eq!(rerun.is_some(), met < feasible, "{stdout}");
    if let Some(line) = rerun {
        assert!(
            line.contains(
                "powershift run scenarios/downshift.toml --set 'controller.period_s=0.01'"
            ) && line.contains("--set road.grade_percent=")
                && line.contains("--set demand.drive_torque_nm=")
                && line.contains("--set start.speed_m_s="),
            "{line}"
        );
    }
}

#[test]
fn a_bad_range_is_refused_naming_the_flag_value_and_range_and_writes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("bad");
    let a = powershift()
        .args([
            "envelope",
            "scenarios/upshift.toml",
            "--speed",
            "0:2.5:3",
            "--out",
        ])
        .arg(&out)
        .assert()
        .failure();
    let err = String::from_utf8(a.get_output().stderr.clone()).unwrap();
    assert!(
        err.contains("--speed") && err.contains("0:2.5:3") && err.contains("(0, 60]"),
        "{err}"
    );
    assert!(!out.exists());
}

/// A downhill range is typed as a user would, with its minus after a space: it is the range,
/// not an unknown flag, and a negative start speed is the range's error, not clap's.
#[test]
fn a_negative_range_is_a_value_not_a_flag() {
    let dir = tempfile::tempdir().unwrap();
    let run = |grade: &[&str], out: &Path| {
        powershift()
            .args(["envelope", "scenarios/downshift.toml"])
            .args(grade)
            .args(["--demand", "0.2:0.8:2", "--speed", "1:2:2", "--out"])
            .arg(out)
            .assert()
            .success();
        std::fs::read_to_string(out.join("envelope.csv")).unwrap()
    };
    let spaced = run(&["--grade", "-10:0:2"], &dir.path().join("spaced"));
    let joined = run(&["--grade=-10:0:2"], &dir.path().join("joined"));
    assert_eq!(spaced, joined);
    assert!(spaced.lines().nth(1).unwrap().contains(",-10,") || spaced.contains(",-10.0,"));
    let out = powershift()
        .args([
            "envelope",
            "scenarios/downshift.toml",
            "--speed",
            "-1:2:2",
            "--out",
        ])
        .arg(dir.path().join("bad"))
        .assert()
        .failure();
    let err = String::from_utf8(out.get_output().stderr.clone()).unwrap();
    assert!(err.contains("--speed") && err.contains("-1"), "{err}");
    assert!(!err.contains("unexpected argument"), "{err}");
}
