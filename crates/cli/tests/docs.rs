//! The figures in the docs are what the program computes today: every table or output block of
//! figures in `README.md` and `docs/*.md` sits between markers
//!
//! ```text
//! <!-- generated: ID; POWERSHIFT_BLESS=1 cargo test -p powershift --test docs rewrites it -->
//! ...
//! <!-- end: ID -->
//! ```
//!
//! and this test makes it again (running the scenarios, the commands, the studies) and compares
//! it line for line. After a change meant to change them, `POWERSHIFT_BLESS=1 cargo test -p
//! powershift --test docs -- --include-ignored` (in release for the robustness block:
//! `cargo test --release ...`) writes the blocks anew. The robustness figures (20 studies of
//! 1000 samples) are an ignored test that `scripts/test` runs in release.
//!
//! Performance figures are measurements, not computations: they live in
//! `docs/performance.md` alone, and a figure of time or memory quoted anywhere else must be
//! one of its figures. Every relative link of the docs must reach a file of the repository.

use assert_cmd::Command;
use powershift_control::paper::PaperConfig;
use powershift_sim::Scenario;
use powershift_sim::recorder::{COLUMNS, Kind, NullRecorder};
use powershift_sim::shift::ShiftMetrics;
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The documents the blocks may be in.
fn docs() -> Vec<PathBuf> {
    let mut out = vec![repo().join("README.md")];
    let mut d: Vec<PathBuf> = std::fs::read_dir(repo().join("docs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    d.sort();
    out.extend(d);
    out
}

const START: &str = "<!-- generated: ";
const HOW: &str = "; POWERSHIFT_BLESS=1 cargo test -p powershift --test docs rewrites it -->";

/// The blocks of `text`: id, and the byte range of the content between the markers.
fn blocks(text: &str) -> Vec<(String, std::ops::Range<usize>)> {
    let mut out = Vec::new();
    let mut at = 0;
    while let Some(i) = text[at..].find(START) {
        let head = at + i;
        let line_end = head + text[head..].find('\n').expect("a marker ends its line");
        let id = text[head + START.len()..line_end]
            .split(';')
            .next()
            .unwrap()
            .trim()
            .to_string();
        assert!(
            text[head..line_end].ends_with(HOW),
            "the marker of {id} says how to rewrite it"
        );
        let end_marker = format!("<!-- end: {id} -->");
        let marker = line_end
            + 1
            + text[line_end + 1..]
                .find(&end_marker)
                .unwrap_or_else(|| panic!("no end marker for {id}"));
        // The content ends where the end marker's line begins (it may be indented in a list).
        let end = text[..marker]
            .rfind('\n')
            .map_or(0, |i| i + 1)
            .max(line_end + 1);
        out.push((id, line_end + 1..end));
        at = marker + end_marker.len();
    }
    out
}

/// Checks (or, with `POWERSHIFT_BLESS=1`, rewrites) every block whose id `make` knows.
fn check(make: &dyn Fn(&str) -> Option<String>) -> usize {
    let bless = std::env::var("POWERSHIFT_BLESS").as_deref() == Ok("1");
    let mut n = 0;
    for path in docs() {
        let text = std::fs::read_to_string(&path).unwrap();
        let mut new = text.clone();
        // From the last block back, so that earlier ranges stay valid.
        for (id, range) in blocks(&text).into_iter().rev() {
            let Some(made) = make(&id) else { continue };
            n += 1;
            let old = &text[range.clone()];
            if old != made {
                if bless {
                    new.replace_range(range, &made);
                    continue;
                }
                let (k, (a, b)) = old
                    .lines()
                    .chain(std::iter::repeat(""))
                    .zip(made.lines().chain(std::iter::repeat("")))
                    .enumerate()
                    .find(|(_, (a, b))| a != b)
                    .unwrap_or((0, ("", "")));
                panic!(
                    "{}: block {id} is stale at its line {}:\n  doc: {a}\n  now: {b}\n\
                     (POWERSHIFT_BLESS=1 cargo test -p powershift --test docs rewrites it)",
                    path.display(),
                    k + 1
                );
            }
        }
        if bless && new != text {
            std::fs::write(&path, new).unwrap();
        }
    }
    n
}

fn shipped(name: &str, sets: &[String]) -> Scenario {
    Scenario::load(&repo().join("scenarios").join(name), sets).unwrap()
}

fn shift(sc: &Scenario) -> ShiftMetrics {
    powershift_sim::simulate(sc, &mut NullRecorder)
        .unwrap()
        .shift
        .unwrap()
}

fn cli(args: &[&str]) -> String {
    let out = Command::cargo_bin("powershift")
        .unwrap()
        .current_dir(repo())
        .args(args)
        .assert()
        .success();
    String::from_utf8(out.get_output().stdout.clone()).unwrap()
}

/// `x` to `n` significant digits, no exponent.
fn sig(x: f64, n: i32) -> String {
    let d = n - 1 - x.abs().log10().floor() as i32;
    if d >= 0 {
        format!("{x:.*}", d as usize)
    } else {
        let p = 10f64.powi(-d);
        format!("{:.0}", (x / p).round() * p)
    }
}

/// The trace's columns, from the recorder's table.
fn trace_columns() -> String {
    let mut s = String::from("| column | unit | what it is |\n| --- | --- | --- |\n");
    for c in COLUMNS {
        let unit = match (c.kind, c.unit) {
            (Kind::Text(_), _) => "name".to_string(),
            (Kind::Count, _) => "count".to_string(),
            (_, u) => u.to_string(),
        };
        s.push_str(&format!("| `{}` | {unit} | {} |\n", c.name, c.doc));
    }
    s
}

/// A command's output as a `text` block, the temporary folder named as the docs name it.
fn output_block(args: &[&str], tmp: &Path, as_shown: &str) -> String {
    let out = cli(args).replace(&tmp.display().to_string(), as_shown);
    format!("```text\n{out}```\n")
}

/// The README's `powershift run` of the upshift and the cycle lines of the load-and-carry.
fn readme_run(id: &str) -> Option<String> {
    let tmp = tempfile::tempdir().unwrap();
    match id {
        "readme-run-upshift" => {
            let dir = tmp.path().join("upshift");
            let dir = dir.to_str().unwrap();
            Some(output_block(
                &["run", "scenarios/upshift.toml", "--out", dir],
                tmp.path(),
                "out",
            ))
        }
        "readme-run-cycle" => {
            let dir = tmp.path().join("load-and-carry");
            let out = cli(&[
                "run",
                "scenarios/load-and-carry.toml",
                "--no-plot",
                "--out",
                dir.to_str().unwrap(),
            ]);
            let lines: Vec<&str> = out
                .lines()
                .skip_while(|l| !l.starts_with("  cycle:"))
                .take_while(|l| l.starts_with("  cycle:") || l.starts_with("    "))
                .collect();
            Some(format!("```text\n{}\n```\n", lines.join("\n")))
        }
        _ => None,
    }
}

/// docs/presets.md: the shipped upshift and downshift on every preset, the demand scaled by
/// `m r` over the 10 t machine's, the same calibration.
fn presets_table() -> String {
    let mut s = String::from(
        "| preset | shift | demand N m | completed | duration s | RMS % | max % | lock-up step N m | reversals | controller reasons |\n\
         | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    for p in powershift_plant::PRESETS {
        let m = p.params();
        let f = m.mass_kg * m.wheel_radius_m / (9450.0 * 0.615);
        for (name, base) in [("upshift", 10_000.0), ("downshift", 15_000.0)] {
            let demand = (base * f).round();
            let sc = shipped(
                &format!("{name}.toml"),
                &[
                    format!("machine.preset={}", p.name),
                    format!("demand.drive_torque_nm={demand}"),
                ],
            );
            let r = powershift_sim::simulate(&sc, &mut NullRecorder).unwrap();
            let sh = r.shift.unwrap();
            let reasons: Vec<String> = r.reasons.iter().map(|x| x.reason.to_string()).collect();
            let reasons = if reasons.is_empty() {
                "-".to_string()
            } else {
                reasons.join(", ")
            };
            if sh.completed {
                let step = sh.lockup_torque_step_nm.unwrap_or(f64::NAN);
                s.push_str(&format!(
                    "| {} | {name} | {demand:.0} | yes | {:.3} | {:.2} | {:.2} | {step:.0} ({:.1} %) | {} | {reasons} |\n",
                    p.name,
                    sh.shift_duration_s.unwrap_or(f64::NAN),
                    100.0 * sh.tracking_rms_rel,
                    100.0 * sh.tracking_max_rel,
                    100.0 * step.abs() / demand,
                    sh.slip_reversals
                ));
            } else {
                s.push_str(&format!(
                    "| {} | {name} | {demand:.0} | NO: {} | | | | | | {reasons} |\n",
                    p.name,
                    sh.incomplete_reason.as_deref().unwrap_or("")
                ));
            }
        }
    }
    s
}

/// docs/presets.md: the default envelope (108 points, 1 ms, ideal sensors) of each preset, with
/// the shipped scalar `Γ2,2 = -10` and with the default map derived from eq. TorqueDrop for that
/// machine (docs/controller.md, "Calibration maps"): breakpoints `K_R / 0.02` and
/// `10 K_R / 0.02`, `K_R = R eta J_m J_v / (J_v + J_m R² eta)` of the oncoming gear.
fn presets_envelope() -> String {
    use powershift_plant::Gear;
    use powershift_sim::envelope::Tally;
    let mut s = String::from(
        "| preset | shift | `K_R` N m per rad/s² | map breakpoints N m | feasible of 108 | meeting every target, Γ2,2 = -10 | meeting every target, the map |\n\
         | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    let tmp = tempfile::tempdir().unwrap();
    let tally = |scenario: &str, sets: &[String], out: &Path| -> Tally {
        let extra: Vec<&str> = sets.iter().flat_map(|x| ["--set", x.as_str()]).collect();
        envelope_tally(scenario, &extra, out)
    };
    let share = |t: &Tally| {
        format!(
            "{} ({:.0} %)",
            t.feasible_success,
            100.0 * t.feasible_success as f64 / t.feasible.max(1) as f64
        )
    };
    for p in powershift_plant::PRESETS {
        let m = p.params();
        for (shift, on) in [("upshift", Gear::Second), ("downshift", Gear::First)] {
            let r = m.total_ratio(on);
            let (j_m, j_v) = (m.j_m_kg_m2, m.j_v_kg_m2());
            let k_r = r * m.eta * j_m * j_v / (j_v + j_m * r * r * m.eta);
            let (lo, hi) = (k_r / 0.02, 10.0 * k_r / 0.02);
            let preset = format!("machine.preset=\"{}\"", p.name);
            let dir = tmp.path().join(format!("{}-{shift}", p.name));
            let flat = tally(
                &format!("scenarios/{shift}.toml"),
                std::slice::from_ref(&preset),
                &dir.join("flat"),
            );
            let map = tally(
                &format!("scenarios/{shift}-gamma-map.toml"),
                &[
                    preset.clone(),
                    format!("controller.gamma_22_map.demand_nm=[{lo:.1}, {hi:.1}]"),
                ],
                &dir.join("map"),
            );
            assert_eq!(flat.feasible, map.feasible, "{} {shift}", p.name);
            s += &format!(
                "| {} | {shift} | {k_r:.2} | {lo:.0}, {hi:.0} | {} | {} | {} |\n",
                p.name,
                flat.feasible,
                share(&flat),
                share(&map)
            );
        }
    }
    s
}

/// docs/controller.md: the paper's controller against the issue's targets.
fn controller_targets() -> String {
    let up = ("upshift.toml", 10_000.0);
    let down = ("downshift.toml", 15_000.0);
    let row = |what: &str, f: &dyn Fn(&str, f64) -> String| {
        format!("| {what} | {} | {} |\n", f(up.0, up.1), f(down.0, down.1))
    };
    let paper = |name: &str| shift(&shipped(name, &[]));
    let baseline = |name: &str| {
        let mut sc = shipped(name, &[]);
        sc.controller.kind = powershift_sim::scenario::ControllerKind::OpenLoop;
        shift(&sc)
    };
    let mut s = String::from("| target | upshift | downshift |\n| --- | --- | --- |\n");
    s += &row("`tracking_rms_rel <= 1.5 %`", &|n, _| {
        format!("{:.2} %", 100.0 * paper(n).tracking_rms_rel)
    });
    s += &row(
        "`tracking_max_rel <= 5 %` (lock-up instant aside)",
        &|n, _| format!("{:.2} %", 100.0 * paper(n).tracking_max_rel),
    );
    s += &row("`|lockup step| <= 3 %` of demand", &|n, d| {
        let st = paper(n).lockup_torque_step_nm.unwrap().abs();
        format!("{st:.0} N m = {:.1} %", 100.0 * st / d)
    });
    s += &row("step within 10 % of eq. TorqueDrop", &|n, _| {
        let m = paper(n);
        let (a, b) = (
            m.lockup_torque_step_nm.unwrap(),
            m.lockup_torque_step_predicted_nm.unwrap(),
        );
        format!("{:.0} %", 100.0 * ((a - b) / b).abs())
    });
    s += &row("`shift_duration_s <= 1.5`", &|n, _| {
        format!("{:.3} s", paper(n).shift_duration_s.unwrap())
    });
    s += &row(
        "no slip reversal of a loaded clutch, `lock_transitions <= 2` per clutch",
        &|n, _| {
            let m = paper(n);
            format!(
                "{}, {} + {}",
                m.slip_reversals, m.lock_transitions.clutch1, m.lock_transitions.clutch2
            )
        },
    );
    s += &row("10 ms period: completes, RMS ≤ 3 %", &|n, _| {
        let m = shift(&shipped(n, &["controller.period_s=0.01".to_string()]));
        assert!(m.completed, "{n} at 10 ms");
        format!(
            "{:.3} s, {:.2} %",
            m.shift_duration_s.unwrap(),
            100.0 * m.tracking_rms_rel
        )
    });
    s += &row("ISE against the baseline ≥ 20 × smaller", &|n, _| {
        format!(
            "{} ×",
            sig(
                baseline(n).tracking_ise_n2m2s / paper(n).tracking_ise_n2m2s,
                3
            )
        )
    });
    s += &row(
        "lock-up step against the baseline ≥ 5 × smaller",
        &|n, _| {
            let r = baseline(n).lockup_torque_step_nm.unwrap().abs()
                / paper(n).lockup_torque_step_nm.unwrap().abs();
            format!("{r:.0} ×")
        },
    );
    s += &row(
        "±20 % error in modelled `J_m` (and `J_v`, which the controller does not use)",
        &|n, _| {
            let sc = shipped(n, &[]);
            let (mut worst, mut reversals, mut done) = (0.0f64, 0, true);
            for (fm, fv) in [(0.8, 0.8), (0.8, 1.2), (1.2, 0.8), (1.2, 1.2)] {
                let mut model = sc.machine;
                model.j_m_kg_m2 *= fm;
                model.mass_kg *= fv;
                let mut ctl = PaperConfig {
                    model,
                    ..PaperConfig::new(sc.machine, sc.start_gear, sc.controller.period_s)
                }
                .build()
                .unwrap();
                let r = powershift_sim::simulate_with(&sc, &mut ctl, &mut NullRecorder).unwrap();
                let m = r.shift.unwrap();
                done &= m.completed;
                reversals += m.slip_reversals;
                worst = worst.max(m.tracking_rms_rel);
            }
            format!(
                "{}, {reversals} reversals, RMS up to {:.2} %",
                if done { "completes" } else { "NOT completed" },
                100.0 * worst
            )
        },
    );
    s
}

/// docs/controller.md: the step and the rapidity–smoothness trade-off across Γ2,2.
fn controller_gamma() -> String {
    let mut s = String::from(
        "| scenario | Γ2,2 | duration s | RMS % | max % | step N m | eq. TorqueDrop N m | clutch heat J |\n\
         | --- | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    for g in [-5, -10, -20, -40, -60] {
        for name in ["upshift", "downshift"] {
            let m = shift(&shipped(
                &format!("{name}.toml"),
                &[format!("controller.gamma_22={g}")],
            ));
            s.push_str(&format!(
                "| {name} | {g} | {:.3} | {:.2} | {:.2} | {:.0} | {:.0} | {:.0} |\n",
                m.shift_duration_s.unwrap(),
                100.0 * m.tracking_rms_rel,
                100.0 * m.tracking_max_rel,
                m.lockup_torque_step_nm.unwrap(),
                m.lockup_torque_step_predicted_nm.unwrap(),
                m.friction_energy_j
            ));
        }
    }
    s
}

/// The coarse grid of docs/envelope.md's checked table.
const ENVELOPE_COARSE: [&str; 6] = [
    "--grade",
    "5:30:3",
    "--demand",
    "0.2:1:3",
    "--speed",
    "0.8:2.5:2",
];

/// `powershift envelope SCENARIO EXTRA... --out OUT` on two threads, its rows tallied.
fn envelope_tally(scenario: &str, extra: &[&str], out: &Path) -> powershift_sim::envelope::Tally {
    use powershift_sim::envelope::{Record, Tally};
    let o = out.display().to_string();
    let mut args = vec!["envelope", scenario, "--jobs", "2", "--out", o.as_str()];
    args.extend(extra);
    cli(&args);
    let csv = std::fs::read_to_string(out.join("envelope.csv")).unwrap();
    let mut t = Tally::default();
    for line in csv.lines().skip(1) {
        t.add(&Record::parse(line).unwrap());
    }
    t
}

/// docs/envelope.md: the shipped shifts on a coarse envelope, at 1 ms and 10 ms, ideal sensors.
fn envelope_table() -> String {
    let mut s = String::from(
        "| shift | period | points | feasible | feasible meeting every target | infeasible meeting them | worst feasible point (grade, demand, start speed): why |\n\
         | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    let tmp = tempfile::tempdir().unwrap();
    for shift in ["upshift", "downshift"] {
        for (period, sets) in [
            ("1 ms", vec![]),
            ("10 ms", vec!["--set", "controller.period_s=0.01"]),
        ] {
            let out = tmp.path().join(format!("{shift}-{period}"));
            let mut extra: Vec<&str> = ENVELOPE_COARSE.to_vec();
            extra.extend(sets.iter());
            let t = envelope_tally(&format!("scenarios/{shift}.toml"), &extra, &out);
            let worst = t.worst.as_ref().map_or("none".to_string(), |w| {
                format!(
                    "{} %, {:.0} N m, {} m/s: {}",
                    w.grade_percent, w.demand_nm, w.speed_m_s, w.failure
                )
            });
            s += &format!(
                "| {shift} | {period} | {} | {} | {} ({:.0} %) | {} | {worst} |\n",
                t.points,
                t.feasible,
                t.feasible_success,
                100.0 * t.feasible_success as f64 / t.feasible.max(1) as f64,
                t.infeasible_success,
            );
        }
    }
    s
}

/// docs/controller.md: the paper's engagement and the landing at `Γ2,2 = -3` (a lock-up step
/// under 1 % of the demand), ideal and realistic sensors, 1 ms and 10 ms.
fn controller_landing() -> String {
    let mut s = String::from(
        "| scenario | sensors, period | engagement | duration s | RMS % | max % | step N m | eq. TorqueDrop N m | slip reversals |\n\
         | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    for name in ["upshift", "downshift"] {
        for (sensors, period) in [
            ("ideal", 1),
            ("ideal", 10),
            ("realistic", 1),
            ("realistic", 10),
        ] {
            for engagement in ["paper", "landing"] {
                let m = shift(&shipped(
                    &format!("{name}.toml"),
                    &[
                        "controller.gamma_22=-3".to_string(),
                        format!("controller.engagement=\"{engagement}\""),
                        format!("sensors.preset=\"{sensors}\""),
                        format!("controller.period_s={}", f64::from(period) * 1e-3),
                    ],
                ));
                s.push_str(&format!(
                    "| {name} | {sensors}, {period} ms | {engagement} | {:.3} | {:.2} | {:.2} | {:.0} | {:.0} | {} |\n",
                    m.shift_duration_s.unwrap(),
                    100.0 * m.tracking_rms_rel,
                    100.0 * m.tracking_max_rel,
                    m.lockup_torque_step_nm.unwrap(),
                    m.lockup_torque_step_predicted_nm.unwrap(),
                    m.slip_reversals
                ));
            }
        }
    }
    s
}

/// docs/shift-management.md: the shipped cycles' figures.
fn cycles_table() -> String {
    let mut s = String::from(
        "| file | length | shifts (power, interrupted) | refused | tie-up samples | traction interrupted | clutch heat | of it in power shifts | energy balance error |\n\
         | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    for name in ["load-and-carry", "transport"] {
        let sc = shipped(&format!("{name}.toml"), &[]);
        let r = powershift_sim::simulate(&sc, &mut NullRecorder).unwrap();
        let c = r.cycle.unwrap();
        let power: f64 = c
            .shift_log
            .iter()
            .filter(|x| x.kind == "power")
            .map(|x| x.friction_energy_j)
            .sum();
        let sh = &c.shifts;
        s.push_str(&format!(
            "| `scenarios/{name}.toml` | {:.0} s, {:.0} m | {} ({}, {}) | {} | {} | {:.2} s | {:.1} kJ | {:.1} kJ | {:.0e} |\n",
            r.final_time_s,
            c.distance_m,
            sh.total,
            sh.power_upshifts + sh.power_downshifts,
            sh.interrupted_upshifts + sh.interrupted_downshifts,
            c.refusals.iter().map(|x| x.count).sum::<u32>(),
            c.tie_up_moving_samples,
            c.traction_interruption_s,
            (c.clutch1_friction_j + c.clutch2_friction_j) / 1e3,
            power / 1e3,
            r.energy_balance_rel_error
        ));
    }
    s
}

/// docs/controller.md: the estimator's errors against the plant on the realistic pickups, at
/// 1 ms and at 10 ms, beside the filtered difference's (`summary.json`'s `estimator`).
fn estimator_errors() -> String {
    let mut s = String::from(
        "| shift | period | slip error RMS / p95, measured → estimated [rad/s] | slip-rate error RMS / p95, filtered difference → estimator [rad/s²] |\n| --- | --- | --- | --- |\n",
    );
    for file in ["upshift.toml", "downshift.toml"] {
        for period in ["0.001", "0.01"] {
            let sets = [
                "sensors.preset=\"realistic\"".to_string(),
                format!("controller.period_s={period}"),
            ];
            let sc = shipped(file, &sets);
            let e = powershift_sim::simulate(&sc, &mut NullRecorder)
                .unwrap()
                .estimator
                .unwrap();
            let ms = if period == "0.001" { 1 } else { 10 };
            s.push_str(&format!(
                "| {} | {ms} ms | {:.2} / {:.2} → {:.2} / {:.2} | {:.1} / {:.1} → {:.1} / {:.1} |\n",
                file.trim_end_matches(".toml"),
                e.measured_slip_rad_s.rms,
                e.measured_slip_rad_s.p95,
                e.slip_rad_s.rms,
                e.slip_rad_s.p95,
                e.difference_slip_rate_rad_s2.rms,
                e.difference_slip_rate_rad_s2.p95,
                e.slip_rate_rad_s2.rms,
                e.slip_rate_rad_s2.p95,
            ));
        }
    }
    s
}

/// The cheap blocks.
fn make(id: &str) -> Option<String> {
    match id {
        "trace-columns" => Some(trace_columns()),
        "params" => Some(format!("```text\n{}```\n", cli(&["params"]))),
        "presets" => Some(presets_table()),
        "controller-compare" => Some(format!(
            "```text\n{}```\n",
            cli(&[
                "compare",
                "scenarios/upshift.toml",
                "scenarios/downshift.toml",
                "--kinds",
                "paper,open-loop"
            ])
        )),
        "controller-targets" => Some(controller_targets()),
        "controller-gamma" => Some(controller_gamma()),
        "controller-landing" => Some(controller_landing()),
        "cycles" => Some(cycles_table()),
        "estimator-errors" => Some(estimator_errors()),
        "envelope-coarse" => Some(envelope_table()),
        _ => readme_run(id),
    }
}

const ROBUST: [&str; 6] = [
    "robustness-success",
    "robustness-percentiles",
    "robustness-why",
    "robustness-adaptation",
    "robustness-readme",
    "presets-envelope",
];

#[test]
fn every_block_of_figures_in_the_docs_is_what_the_program_gives_today() {
    // Every marker names a block this test (or the robustness test) makes.
    for path in docs() {
        let text = std::fs::read_to_string(&path).unwrap();
        for (id, _) in blocks(&text) {
            assert!(
                make_known(&id),
                "{}: no generator for block {id}",
                path.display()
            );
        }
    }
    let n = check(&make);
    assert!(n >= 9, "only {n} blocks checked");
}

fn make_known(id: &str) -> bool {
    ROBUST.contains(&id)
        || matches!(
            id,
            "trace-columns"
                | "params"
                | "presets"
                | "controller-compare"
                | "controller-targets"
                | "controller-gamma"
                | "controller-landing"
                | "cycles"
                | "estimator-errors"
                | "envelope-coarse"
                | "readme-run-upshift"
                | "readme-run-cycle"
        )
}

/// docs/robustness.md and the README: the Monte Carlo studies (seed 1, the shipped upshift and
/// downshift, the controller at 1 ms and at 10 ms), one group of draws at a time.
fn robustness(id: &str) -> Option<String> {
    use powershift_sim::robust::{
        Limits, Sample, SensorsSpec, Spread, StudyRow, run_study, summarize,
    };
    if !ROBUST.contains(&id) {
        return None;
    }
    // Not a Monte Carlo study, but as slow in a debug build: 16 envelopes of 108 points.
    if id == "presets-envelope" {
        return Some(presets_envelope());
    }
    let none = Spread::NONE;
    let all = Spread::default();
    let (ideal, real) = (SensorsSpec::IDEAL, SensorsSpec::REALISTIC);
    // The single groups are read through the realistic pickups, on time (no latency, no
    // jitter): the estimator is tuned for real readings.
    // The machine and the road drawn, read exactly and on time.
    let machine = Spread {
        latency_s: 0.0,
        jitter_rel: 0.0,
        ..all
    };
    // Only the pickups: each sample's tooth errors, noise, latency and the task's jitter.
    let pickups = Spread {
        latency_s: all.latency_s,
        jitter_rel: all.jitter_rel,
        ..none
    };
    let rows: Vec<(&str, Spread, SensorsSpec)> = vec![
        ("everything (the defaults)", all, real),
        ("the machine and the road, exact sensors", machine, ideal),
        ("the pickups, latency and jitter only", pickups, real),
        (
            "only `J_m`, `J_v` ± 20 %",
            Spread {
                inertia_rel: all.inertia_rel,
                ..none
            },
            real,
        ),
        (
            "only `theta` ± 30 %",
            Spread {
                theta_rel: all.theta_rel,
                ..none
            },
            real,
        ),
        (
            "only `eta` ± 5 %",
            Spread {
                eta_rel: all.eta_rel,
                ..none
            },
            real,
        ),
        (
            "only the clutch friction gains ± 15 %",
            Spread {
                clutch_gain_rel: all.clutch_gain_rel,
                ..none
            },
            real,
        ),
        (
            "only the grade ± 3 % and the rolling resistance ± 0.01",
            Spread {
                grade_percent: all.grade_percent,
                rolling: all.rolling,
                ..none
            },
            real,
        ),
    ];
    const N: u64 = 1000;
    let limits = Limits::default();
    // Each study once: the blocks share them.
    static STUDIES: std::sync::Mutex<Vec<(String, Vec<Sample>)>> =
        std::sync::Mutex::new(Vec::new());
    let study =
        |name: &str, period: &str, spread: &Spread, sensors: &SensorsSpec, n: u64, shifts: u32| {
            let key = format!("{name} {period} {spread:?} {sensors:?} {n} {shifts}");
            let mut done = STUDIES.lock().unwrap();
            if let Some((_, s)) = done.iter().find(|(k, _)| *k == key) {
                return s.clone();
            }
            let idx: Vec<u64> = (0..n).collect();
            let sets = [format!("controller.period_s={period}")];
            let s = run_study(
                &shipped(name, &sets),
                spread,
                sensors,
                1,
                &idx,
                shifts,
                2,
                &|| {},
            );
            done.push((key, s.clone()));
            s
        };
    let rate = |samples: &[Sample]| {
        let ok = samples
            .iter()
            .filter(|s| limits.verdict(s).is_none())
            .count();
        100.0 * ok as f64 / samples.len() as f64
    };
    // Shifts a fault reaction ended, on machines with no fault injected.
    let false_faults = |samples: &[Sample]| {
        samples
            .iter()
            .filter(|s| match &s.outcome {
                Ok(Some(m)) => m
                    .incomplete_reason
                    .as_deref()
                    .is_some_and(|r| r.contains("fault-")),
                Ok(None) => false,
                Err(_) => true,
            })
            .count()
    };
    let shifts = ["upshift.toml", "downshift.toml"];
    let periods = ["0.001", "0.01"];
    match id {
        "robustness-success" => {
            let mut s = String::from(
                "| what varies | upshift 1 ms | downshift 1 ms | upshift 10 ms | downshift 10 ms |\n| --- | --- | --- | --- | --- |\n",
            );
            for (k, (what, spread, sensors)) in rows.iter().enumerate() {
                // The single groups at 1 ms: where the rest of the spread comes from.
                let cells: Vec<String> = periods
                    .iter()
                    .flat_map(|p| shifts.iter().map(move |n| (p, n)))
                    .map(|(p, n)| {
                        if k >= 3 && *p != "0.001" {
                            "".to_string()
                        } else {
                            format!("{:.1} %", rate(&study(n, p, spread, sensors, N, 1)))
                        }
                    })
                    .collect();
                s.push_str(&format!("| {what} | {} |\n", cells.join(" | ")));
            }
            Some(s)
        }
        "robustness-readme" => Some(format!(
            "  with the defaults (machine, road, pickups, latency and jitter drawn) {:.1} % of 1000\n  \
             upshift samples pass and {:.1} % of the downshift's at 1 ms, {:.1} % and {:.1} % at 10 ms;\n  \
             with the pickups alone, {:.1} % and {:.1} % at 1 ms.\n",
            rate(&study(shifts[0], periods[0], &all, &real, N, 1)),
            rate(&study(shifts[1], periods[0], &all, &real, N, 1)),
            rate(&study(shifts[0], periods[1], &all, &real, N, 1)),
            rate(&study(shifts[1], periods[1], &all, &real, N, 1)),
            rate(&study(shifts[0], periods[0], &pickups, &real, N, 1)),
            rate(&study(shifts[1], periods[0], &pickups, &real, N, 1)),
        )),
        "robustness-percentiles" => {
            let mut s = String::from(
                "| study | shift | duration p50 / p95 [s] | tracking RMS p50 / p95 [%] | \\|lock-up step\\| p50 / p95 [N·m] | fault reactions |\n| --- | --- | --- | --- | --- | --- |\n",
            );
            for (what, spread, sensors) in rows.iter().take(3) {
                for p in periods {
                    for n in shifts {
                        let samples = study(n, p, spread, sensors, N, 1);
                        let rows: Vec<StudyRow> = samples.iter().map(StudyRow::of).collect();
                        let sum = summarize(&rows);
                        let cell = |metric: &str, scale: f64, d: usize| {
                            let m = sum.iter().find(|m| m.name == metric).unwrap();
                            format!("{:.d$} / {:.d$}", scale * m.p50, scale * m.p95)
                        };
                        s.push_str(&format!(
                            "| {what}, {} ms | {} | {} | {} | {} | {} |\n",
                            if p == "0.001" { 1 } else { 10 },
                            n.trim_end_matches(".toml"),
                            cell("shift_duration_s", 1.0, 3),
                            cell("tracking_rms_rel", 100.0, 2),
                            cell("abs_lockup_torque_step_nm", 1.0, 0),
                            false_faults(&samples)
                        ));
                    }
                }
            }
            Some(s)
        }
        "robustness-adaptation" => {
            // The friction gains drawn ± 30 %, each machine's shifts in order, the controller
            // powered up each time with the gain errors it learnt.
            let gains = Spread {
                clutch_gain_rel: 0.3,
                ..none
            };
            const SHIFTS: u32 = 6;
            let mut s = String::from("| shift of the machine |");
            for k in 1..=SHIFTS {
                s.push_str(&format!(" {k} |"));
            }
            s.push_str("\n| --- |");
            for _ in 1..=SHIFTS {
                s.push_str(" --- |");
            }
            s.push('\n');
            for n in shifts {
                let samples = study(n, periods[0], &gains, &real, 300, SHIFTS);
                s.push_str(&format!("| {} |", n.trim_end_matches(".toml")));
                for k in 1..=SHIFTS {
                    let these: Vec<Sample> =
                        samples.iter().filter(|x| x.shift == k).cloned().collect();
                    s.push_str(&format!(" {:.1} % |", rate(&these)));
                }
                s.push('\n');
            }
            Some(s)
        }
        _ => {
            // Why the samples of the full spread fail: the first limit each one breaks.
            let mut s = String::from(
                "| first limit broken | upshift 1 ms | downshift 1 ms | upshift 10 ms | downshift 10 ms |\n| --- | --- | --- | --- | --- |\n",
            );
            let causes = |name: &str, p: &str| {
                let mut c = std::collections::BTreeMap::<String, usize>::new();
                for smp in study(name, p, &all, &real, N, 1) {
                    if let Some(v) = limits.verdict(&smp) {
                        let key = if v.starts_with("shift not completed") {
                            if v.contains("fault-") {
                                "a fault reaction ended the shift (no fault injected)".to_string()
                            } else {
                                "no lock-up of the oncoming clutch within the run".to_string()
                            }
                        } else if v.contains("slip reversal") {
                            "a slip reversal of a loaded clutch".to_string()
                        } else {
                            let metric = v.split_whitespace().next().unwrap_or("");
                            let metric = metric.trim_matches('|').to_string();
                            match metric.as_str() {
                                "shift_duration_s" => "shift longer than 2 s".into(),
                                "tracking_rms_rel" => "tracking RMS over 5 %".into(),
                                "tracking_max_rel" => "largest tracking error over 25 %".into(),
                                "lockup_torque_step_nm" | "abs_lockup_torque_step_nm" => {
                                    "lock-up step over 1500 N·m".into()
                                }
                                _ => metric,
                            }
                        };
                        *c.entry(key).or_default() += 1;
                    }
                }
                c
            };
            let cols: Vec<_> = periods
                .iter()
                .flat_map(|p| shifts.iter().map(move |n| causes(n, p)))
                .collect();
            let mut keys: Vec<&String> = cols.iter().flat_map(|c| c.keys()).collect();
            keys.sort();
            keys.dedup();
            for k in keys {
                let cells: Vec<String> = cols
                    .iter()
                    .map(|c| c.get(k).copied().unwrap_or(0).to_string())
                    .collect();
                s.push_str(&format!("| {k} | {} |\n", cells.join(" | ")));
            }
            Some(s)
        }
    }
}

#[test]
#[ignore = "26 studies of 1000 samples and 3600 adapting shifts, and the presets' 16 envelopes: scripts/test runs it in release"]
fn the_robustness_figures_are_what_the_studies_give_today() {
    let n = check(&robustness);
    assert_eq!(n, ROBUST.len(), "robustness blocks checked");
}

#[test]
fn a_figure_of_time_or_memory_outside_performance_md_is_one_of_its_figures() {
    // Measurements drift with the machine and the code: they are stated once, with their
    // date and command, in docs/performance.md; elsewhere they may only be quoted from it.
    let perf = std::fs::read_to_string(repo().join("docs/performance.md")).unwrap();
    let re = |text: &str| -> Vec<String> {
        let words: Vec<&str> = text.split_whitespace().collect();
        let mut out = Vec::new();
        for w in words.windows(2) {
            let unit = w[1].trim_end_matches([',', '.', ')', ';', ':']);
            if matches!(unit, "ns" | "µs" | "MB" | "kB" | "bytes") {
                let num = w[0].trim_start_matches(['(', '~']);
                if num.chars().next().is_some_and(|c| c.is_ascii_digit()) {
                    out.push(format!("{num} {unit}"));
                }
            }
        }
        out
    };
    let known = re(&perf);
    for path in docs() {
        // docs/faults.md is the fault work's to keep (its soak figures are quoted here too).
        if path.ends_with("performance.md") || path.ends_with("faults.md") {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        for f in re(&text) {
            assert!(
                known.contains(&f),
                "{}: `{f}` is a measurement not in docs/performance.md (quote it from there)",
                path.display()
            );
        }
    }
}

#[test]
fn every_relative_link_of_the_docs_reaches_a_file_of_the_repository() {
    for path in docs() {
        let text = std::fs::read_to_string(&path).unwrap();
        let dir = path.parent().unwrap();
        let mut rest = text.as_str();
        while let Some(i) = rest.find("](") {
            rest = &rest[i + 2..];
            let Some(end) = rest.find(')') else { break };
            let target = rest[..end].split('#').next().unwrap();
            rest = &rest[end..];
            if target.is_empty() || target.contains("://") || target.starts_with("mailto:") {
                continue;
            }
            assert!(
                dir.join(target).exists(),
                "{}: link to {target}, which is not in the repository",
                path.display()
            );
        }
        // A path written in backticks as a file beside the docs, outside the repository.
        assert!(
            !text.contains("../shared/"),
            "{}: names a file outside the repository",
            path.display()
        );
    }
}
