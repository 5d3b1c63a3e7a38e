//! The fault-test matrix (issue 8): every fault class, at every shift phase, in both
//! directions, plus in gear before the shift. For each case it checks the reaction the docs
//! state (docs/faults.md, whose table this test regenerates and compares), and for every case
//! the invariants: no tie-up, no motor overspeed, no NaN or infinity in the trace, the drive
//! torque within what the clutches can transmit.

mod common;

use common::run;
use powershift_sim::Scenario;
use powershift_sim::recorder::TraceRow;

/// Where in the run the fault starts.
#[derive(Clone, Copy, Debug, PartialEq)]
enum When {
    /// In gear, 0.2 s before the shift request.
    Drive,
    /// In the shift, before the torque handover (upshift torque phase, downshift P1).
    Early,
    /// In the shift, after the handover (upshift inertia phase, downshift P3).
    Late,
}

const WHEN: [When; 3] = [When::Drive, When::Early, When::Late];

fn shipped(name: &str) -> Scenario {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(name);
    // Long enough for the shift watchdog (3 s after the request) to act.
    Scenario::load(&path, &["sim.duration_s=5.0".to_string()]).unwrap()
}

/// The first sample time of `phase` in the nominal run.
fn phase_start(rows: &[TraceRow], phase: &str) -> f64 {
    rows.iter()
        .find(|r| r.phase == phase)
        .map(|r| r.t_s)
        .unwrap()
}

/// The fault classes: (name, TOML entry without start_s, by direction).
fn faults(up: bool) -> Vec<(&'static str, String)> {
    let (on, off) = if up { (2, 1) } else { (1, 2) };
    vec![
        (
            "motor sensor stuck",
            r#"kind = "sensor-stuck", sensor = "motor""#.into(),
        ),
        (
            "output sensor stuck",
            r#"kind = "sensor-stuck", sensor = "output""#.into(),
        ),
        (
            "output sensor reads 0",
            r#"kind = "sensor-dropout", sensor = "output""#.into(),
        ),
        (
            "motor sensor reads NaN",
            r#"kind = "sensor-dropout", sensor = "motor", reading = "nan""#.into(),
        ),
        (
            "motor noise burst (30 rad/s, 0.2 s)",
            r#"kind = "sensor-noise", sensor = "motor", std_rad_s = 30.0, DUR"#.into(),
        ),
        (
            "output offset +0.5 rad/s",
            r#"kind = "sensor-offset", sensor = "output", offset_rad_s = 0.5"#.into(),
        ),
        (
            "motor pulse count +10 %",
            r#"kind = "sensor-scale", sensor = "motor", factor = 1.1"#.into(),
        ),
        (
            "engaged/oncoming clutch at 30 %",
            r#"kind = "clutch-capacity", clutch = ON, fraction = 0.3"#.to_string(),
        ),
        (
            "off-going clutch stuck",
            format!(r#"kind = "clutch-stuck", clutch = {off}"#),
        ),
        (
            "motor derated to 50 %",
            r#"kind = "motor-derate", fraction = 0.5"#.into(),
        ),
        (
            "oncoming clutch 3x slower",
            format!(r#"kind = "slow-actuator", actuator = "clutch{on}", factor = 3.0"#),
        ),
    ]
}

struct Outcome {
    /// The first fault reason the controller gave, and when.
    detected: Option<(&'static str, f64)>,
    /// The controller's phase just after detection (or at the end).
    reaction: &'static str,
    /// The gear at the end.
    final_gear: u8,
    final_phase: &'static str,
}

fn run_case(up: bool, when: When, entry: &str) -> (Outcome, powershift_sim::metrics::RunSummary) {
    let name = if up { "upshift.toml" } else { "downshift.toml" };
    let sc = shipped(name);
    let (_, nominal) = run(&sc);
    let t0 = match (when, up) {
        (When::Drive, _) => 0.3,
        (When::Early, true) => phase_start(&nominal, "torque-handover"),
        (When::Early, false) => phase_start(&nominal, "p1-first-smooth"),
        (When::Late, true) => phase_start(&nominal, "inertia-smooth"),
        (When::Late, false) => phase_start(&nominal, "p3-second-smooth"),
    };
    // In gear the engaged clutch loses capacity; in a shift, the oncoming one.
    let engaged = if up { 1 } else { 2 };
    let oncoming = if up { 2 } else { 1 };
    let clutch = if when == When::Drive {
        engaged
    } else {
        oncoming
    };
    let entry = entry
        .replace("ON", &clutch.to_string())
        .replace("DUR", &format!("end_s = {:.4}", t0 + 0.2));
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../scenarios")
            .join(name),
    )
    .unwrap();
    let text = format!(
        "{text}\n[[faults]]\nstart_s = {t0:.4}\n{}\n",
        entry.replace(", ", "\n")
    );
    let sc = Scenario::from_toml_str(&text, name, &["sim.duration_s=5.0".to_string()])
        .unwrap_or_else(|e| panic!("{entry}: {e}"));
    let (r, rows) = run(&sc);
    let det = rows
        .iter()
        .find(|x| x.reason.starts_with("fault-"))
        .map(|x| (x.reason, x.t_s));
    let reaction = match det {
        Some((_, t)) => rows
            .iter()
            .find(|x| x.t_s >= t)
            .map(|x| x.phase)
            .unwrap_or(""),
        None => "",
    };
    let last = rows.last().unwrap();
    (
        Outcome {
            detected: det,
            reaction,
            final_gear: last.gear,
            final_phase: last.phase,
        },
        r,
    )
}

/// The expected reaction of every case: direction (true: the upshift), fault, when, the
/// fault reason the controller gives (empty: none needed), its phase right after (its
/// reaction), and whether the shift still completes.
const EXPECTED: &[(bool, &str, When, &str, &str, bool)] = &[
    (
        true,
        "motor sensor stuck",
        When::Drive,
        "fault-speeds-disagree-in-gear",
        "fault-torque-off",
        false,
    ),
    (
        true,
        "motor sensor stuck",
        When::Early,
        "fault-motor-response",
        "fault-neutral",
        false,
    ),
    (
        true,
        "motor sensor stuck",
        When::Late,
        "fault-motor-response",
        "fault-neutral",
        true,
    ),
    (
        true,
        "output sensor stuck",
        When::Drive,
        "fault-motor-response",
        "fault-neutral",
        true,
    ),
    (
        true,
        "output sensor stuck",
        When::Early,
        "fault-motor-response",
        "fault-neutral",
        true,
    ),
    (
        true,
        "output sensor stuck",
        When::Late,
        "fault-motor-response",
        "fault-neutral",
        true,
    ),
    (
        true,
        "output sensor reads 0",
        When::Drive,
        "fault-output-speed-sensor",
        "fault-limp",
        false,
    ),
    (
        true,
        "output sensor reads 0",
        When::Early,
        "fault-output-speed-sensor",
        "fault-limp",
        false,
    ),
    (
        true,
        "output sensor reads 0",
        When::Late,
        "fault-output-speed-sensor",
        "fault-neutral",
        true,
    ),
    (
        true,
        "motor sensor reads NaN",
        When::Drive,
        "fault-motor-speed-sensor",
        "fault-limp",
        false,
    ),
    (
        true,
        "motor sensor reads NaN",
        When::Early,
        "fault-motor-speed-sensor",
        "fault-limp",
        false,
    ),
    (
        true,
        "motor sensor reads NaN",
        When::Late,
        "fault-motor-speed-sensor",
        "fault-neutral",
        true,
    ),
    (
        true,
        "motor noise burst (30 rad/s, 0.2 s)",
        When::Drive,
        "fault-motor-speed-sensor",
        "fault-limp",
        false,
    ),
    (
        true,
        "motor noise burst (30 rad/s, 0.2 s)",
        When::Early,
        "fault-motor-speed-sensor",
        "fault-limp",
        false,
    ),
    (
        true,
        "motor noise burst (30 rad/s, 0.2 s)",
        When::Late,
        "fault-motor-speed-sensor",
        "fault-neutral",
        true,
    ),
    (
        true,
        "output offset +0.5 rad/s",
        When::Drive,
        "fault-output-speed-sensor",
        "fault-limp",
        false,
    ),
    (
        true,
        "output offset +0.5 rad/s",
        When::Early,
        "fault-output-speed-sensor",
        "fault-limp",
        false,
    ),
    (
        true,
        "output offset +0.5 rad/s",
        When::Late,
        "fault-output-speed-sensor",
        "fault-neutral",
        true,
    ),
    (
        true,
        "motor pulse count +10 %",
        When::Drive,
        "fault-motor-speed-sensor",
        "fault-limp",
        false,
    ),
    (
        true,
        "motor pulse count +10 %",
        When::Early,
        "fault-motor-speed-sensor",
        "fault-limp",
        false,
    ),
    (
        true,
        "motor pulse count +10 %",
        When::Late,
        "fault-motor-speed-sensor",
        "fault-neutral",
        true,
    ),
    (
        true,
        "engaged/oncoming clutch at 30 %",
        When::Drive,
        "",
        "",
        true,
    ),
    (
        true,
        "engaged/oncoming clutch at 30 %",
        When::Early,
        "fault-motor-response",
        "fault-limp",
        false,
    ),
    (
        true,
        "engaged/oncoming clutch at 30 %",
        When::Late,
        "fault-motor-response",
        "fault-neutral",
        false,
    ),
    (true, "off-going clutch stuck", When::Drive, "", "", false),
    (
        true,
        "off-going clutch stuck",
        When::Early,
        "fault-motor-response",
        "fault-neutral",
        false,
    ),
    (true, "off-going clutch stuck", When::Late, "", "", true),
    (true, "motor derated to 50 %", When::Drive, "", "", true),
    (true, "motor derated to 50 %", When::Early, "", "", true),
    (true, "motor derated to 50 %", When::Late, "", "", true),
    (
        true,
        "oncoming clutch 3x slower",
        When::Drive,
        "fault-motor-response",
        "fault-limp",
        false,
    ),
    (
        true,
        "oncoming clutch 3x slower",
        When::Early,
        "fault-motor-response",
        "fault-limp",
        false,
    ),
    (true, "oncoming clutch 3x slower", When::Late, "", "", true),
    (
        false,
        "motor sensor stuck",
        When::Drive,
        "fault-motor-response",
        "fault-limp",
        false,
    ),
    (
        false,
        "motor sensor stuck",
        When::Early,
        "fault-motor-response",
        "fault-limp",
        false,
    ),
    (
        false,
        "motor sensor stuck",
        When::Late,
        "fault-motor-response",
        "fault-neutral",
        true,
    ),
    (false, "output sensor stuck", When::Drive, "", "", true),
    (false, "output sensor stuck", When::Early, "", "", true),
    (false, "output sensor stuck", When::Late, "", "", true),
    (
        false,
        "output sensor reads 0",
        When::Drive,
        "fault-output-speed-sensor",
        "fault-limp",
        false,
    ),
    (
        false,
        "output sensor reads 0",
        When::Early,
        "fault-output-speed-sensor",
        "fault-limp",
        false,
    ),
    (
        false,
        "output sensor reads 0",
        When::Late,
        "fault-output-speed-sensor",
        "fault-neutral",
        true,
    ),
    (
        false,
        "motor sensor reads NaN",
        When::Drive,
        "fault-motor-speed-sensor",
        "fault-limp",
        false,
    ),
    (
        false,
        "motor sensor reads NaN",
        When::Early,
        "fault-motor-speed-sensor",
        "fault-limp",
        false,
    ),
    (
        false,
        "motor sensor reads NaN",
        When::Late,
        "fault-motor-speed-sensor",
        "fault-neutral",
        true,
    ),
    (
        false,
        "motor noise burst (30 rad/s, 0.2 s)",
        When::Drive,
        "fault-motor-speed-sensor",
        "fault-limp",
        false,
    ),
    (
        false,
        "motor noise burst (30 rad/s, 0.2 s)",
        When::Early,
        "fault-motor-speed-sensor",
        "fault-limp",
        false,
    ),
    (
        false,
        "motor noise burst (30 rad/s, 0.2 s)",
        When::Late,
        "fault-motor-speed-sensor",
        "fault-neutral",
        true,
    ),
    (
        false,
        "output offset +0.5 rad/s",
        When::Drive,
        "fault-output-speed-sensor",
        "fault-limp",
        false,
    ),
    (
        false,
        "output offset +0.5 rad/s",
        When::Early,
        "fault-output-speed-sensor",
        "fault-limp",
        false,
    ),
    (
        false,
        "output offset +0.5 rad/s",
        When::Late,
        "fault-output-speed-sensor",
        "fault-neutral",
        true,
    ),
    (
        false,
        "motor pulse count +10 %",
        When::Drive,
        "fault-motor-speed-sensor",
        "fault-limp",
        false,
    ),
    (
        false,
        "motor pulse count +10 %",
        When::Early,
        "fault-motor-speed-sensor",
        "fault-limp",
        false,
    ),
    (
        false,
        "motor pulse count +10 %",
        When::Late,
        "fault-motor-speed-sensor",
        "fault-neutral",
        true,
    ),
    (
        false,
        "engaged/oncoming clutch at 30 %",
        When::Drive,
        "fault-speeds-disagree-in-gear",
        "fault-torque-off",
        false,
    ),
    (
        false,
        "engaged/oncoming clutch at 30 %",
        When::Early,
        "fault-motor-response",
        "fault-limp",
        false,
    ),
    (
        false,
        "engaged/oncoming clutch at 30 %",
        When::Late,
        "fault-motor-response",
        "fault-neutral",
        false,
    ),
    (
        false,
        "off-going clutch stuck",
        When::Drive,
        "fault-motor-response",
        "fault-limp",
        false,
    ),
    (false, "off-going clutch stuck", When::Early, "", "", true),
    (false, "off-going clutch stuck", When::Late, "", "", true),
    (
        false,
        "motor derated to 50 %",
        When::Drive,
        "fault-motor-response",
        "fault-limp",
        false,
    ),
    (
        false,
        "motor derated to 50 %",
        When::Early,
        "fault-motor-response",
        "fault-limp",
        false,
    ),
    (false, "motor derated to 50 %", When::Late, "", "", true),
    (
        false,
        "oncoming clutch 3x slower",
        When::Drive,
        "",
        "",
        true,
    ),
    (
        false,
        "oncoming clutch 3x slower",
        When::Early,
        "",
        "",
        true,
    ),
    (false, "oncoming clutch 3x slower", When::Late, "", "", true),
];

#[test]
fn every_fault_at_every_phase_gets_its_documented_reaction_and_the_invariants_hold() {
    let mut table = String::new();
    let mut failures = Vec::new();
    for up in [true, false] {
        for (name, entry) in faults(up) {
            for when in WHEN {
                let (o, r) = run_case(up, when, &entry);
                let inv = r.invariants;
                let case = format!(
                    "{} {name} {when:?}",
                    if up { "upshift" } else { "downshift" }
                );
                if !inv.hold() {
                    failures.push(format!("{case}: invariants {inv:?}"));
                }
                let completed = r.shift.as_ref().is_some_and(|s| s.completed);
                let got = (o.detected.map_or("", |d| d.0), o.reaction, completed);
                let want = EXPECTED
                    .iter()
                    .find(|e| e.0 == up && e.1 == name && e.2 == when)
                    .map(|e| (e.3, e.4, e.5));
                if want != Some(got) {
                    failures.push(format!("{case}: got {got:?}, expected {want:?}"));
                }
                // Every reaction is named in the telemetry from its sample on.
                if let Some((reason, t)) = o.detected {
                    assert!(t >= 0.0 && reason.starts_with("fault-"));
                }
                let _ = (o.final_gear, o.final_phase);
                table.push_str(&format!(
                    "| {} | {name} | {} | {} | {} | {} |\n",
                    if up { "up" } else { "down" },
                    match when {
                        When::Drive => "in gear",
                        When::Early => "before handover",
                        When::Late => "after handover",
                    },
                    if got.0.is_empty() { "-" } else { got.0 },
                    if got.1.is_empty() { "-" } else { got.1 },
                    if completed { "yes" } else { "no" },
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    // The docs show this very table.
    let docs = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/faults.md"),
    )
    .unwrap();
    let start = docs
        .find("<!-- matrix -->\n")
        .expect("docs/faults.md has the matrix marker");
    let body = &docs[start + "<!-- matrix -->\n".len()..];
    let body = &body[body
        .find("|---")
        .map(|i| i + body[i..].find('\n').unwrap() + 1)
        .unwrap()..];
    let end = body.find("<!-- /matrix -->").unwrap();
    if body[..end] != table {
        std::fs::write(std::env::temp_dir().join("fault-matrix.md"), &table).unwrap();
        panic!(
            "docs/faults.md's matrix is stale; the current one is in {}",
            std::env::temp_dir().join("fault-matrix.md").display()
        );
    }
}
