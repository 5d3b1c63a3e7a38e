//! The fault classes of the fault matrices (`fault_matrix.rs`, `fault_matrix_dense.rs`) and
//! the regression tests, each a `[[faults]]` entry without its `start_s`.

/// The fault classes: (name, TOML entry without start_s, by direction). `ON` is the engaged
/// clutch in gear and the oncoming one in a shift; `DUR` the end of a 0.2 s burst.
pub fn faults(up: bool) -> Vec<(&'static str, String)> {
    let (on, off) = if up { (2, 1) } else { (1, 2) };
    let e = |s: &str| s.to_string();
    vec![
        (
            "motor sensor stuck",
            e(r#"kind = "sensor-stuck", sensor = "motor""#),
        ),
        (
            "output sensor stuck",
            e(r#"kind = "sensor-stuck", sensor = "output""#),
        ),
        (
            "output sensor reads 0",
            e(r#"kind = "sensor-dropout", sensor = "output""#),
        ),
        (
            "output sensor reads NaN",
            e(r#"kind = "sensor-dropout", sensor = "output", reading = "nan""#),
        ),
        (
            "motor sensor reads NaN",
            e(r#"kind = "sensor-dropout", sensor = "motor", reading = "nan""#),
        ),
        (
            "motor noise burst (30 rad/s, 0.2 s)",
            e(r#"kind = "sensor-noise", sensor = "motor", std_rad_s = 30.0, DUR"#),
        ),
        (
            "output offset +0.5 rad/s",
            e(r#"kind = "sensor-offset", sensor = "output", offset_rad_s = 0.5"#),
        ),
        (
            "motor pulse count +10 %",
            e(r#"kind = "sensor-scale", sensor = "motor", factor = 1.1"#),
        ),
        (
            "engaged/oncoming clutch at 30 %",
            e(r#"kind = "clutch-capacity", clutch = ON, fraction = 0.3"#),
        ),
        (
            "engaged/oncoming clutch lost",
            e(r#"kind = "clutch-capacity", clutch = ON, fraction = 0.0"#),
        ),
        (
            "off-going clutch lost",
            format!(r#"kind = "clutch-capacity", clutch = {off}, fraction = 0.0"#),
        ),
        (
            "off-going clutch stuck",
            format!(r#"kind = "clutch-stuck", clutch = {off}"#),
        ),
        (
            "motor derated to 50 %",
            e(r#"kind = "motor-derate", fraction = 0.5"#),
        ),
        (
            "motor derated to 20 %",
            e(r#"kind = "motor-derate", fraction = 0.2"#),
        ),
        (
            "oncoming clutch 3x slower",
            format!(r#"kind = "slow-actuator", actuator = "clutch{on}", factor = 3.0"#),
        ),
        (
            "motor 10x slower",
            e(r#"kind = "slow-actuator", actuator = "motor", factor = 10.0"#),
        ),
        (
            "off-going clutch 10x slower",
            format!(r#"kind = "slow-actuator", actuator = "clutch{off}", factor = 10.0"#),
        ),
    ]
}

/// The `[[faults]]` section of a class's `entry` starting at `start_s` (written in full, so the
/// fault starts at that very sample), with `ON` resolved to clutch `on` and `DUR` to the end of
/// a 0.2 s burst.
pub fn section(entry: &str, start_s: f64, on: u8) -> String {
    let entry = entry
        .replace("ON", &on.to_string())
        .replace("DUR", &format!("end_s = {:?}", start_s + 0.2));
    format!(
        "\n[[faults]]\nstart_s = {start_s:?}\n{}\n",
        entry.replace(", ", "\n")
    )
}

/// Two faults at once, one on each speed sensor: (name, the two entries).
pub fn sensor_pairs() -> Vec<(&'static str, [&'static str; 2])> {
    vec![
        (
            "both sensors stuck",
            [
                r#"kind = "sensor-stuck", sensor = "motor""#,
                r#"kind = "sensor-stuck", sensor = "output""#,
            ],
        ),
        (
            "both sensors read 0",
            [
                r#"kind = "sensor-dropout", sensor = "motor""#,
                r#"kind = "sensor-dropout", sensor = "output""#,
            ],
        ),
        (
            "both sensors read NaN",
            [
                r#"kind = "sensor-dropout", sensor = "motor", reading = "nan""#,
                r#"kind = "sensor-dropout", sensor = "output", reading = "nan""#,
            ],
        ),
        (
            "motor stuck, output reads 0",
            [
                r#"kind = "sensor-stuck", sensor = "motor""#,
                r#"kind = "sensor-dropout", sensor = "output""#,
            ],
        ),
    ]
}

/// A shipped scenario (`scenarios/NAME`) with the faults `faults` (entries as in the classes,
/// each with its start), run as `powershift run` runs it (the fault-free twin compared), and
/// the same scenario without the faults.
pub struct FaultRun {
    pub summary: powershift_sim::RunSummary,
    pub rows: Vec<powershift_sim::recorder::TraceRow>,
    pub nominal: powershift_sim::RunSummary,
    pub nominal_rows: Vec<powershift_sim::recorder::TraceRow>,
}

impl FaultRun {
    pub fn new(name: &str, faults: &[(&str, f64)]) -> Self {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
        let text = std::fs::read_to_string(dir.join(name)).unwrap();
        let nominal = powershift_sim::Scenario::from_toml_str(&text, name, &[]).unwrap();
        let mut with = text.clone();
        for (entry, start) in faults {
            // No placeholders in these entries: the clutch is named.
            with.push_str(&section(entry, *start, 0));
        }
        let sc = powershift_sim::Scenario::from_toml_str(&with, name, &[]).unwrap();
        let (summary, rows) = super::run(&sc);
        let (nominal, nominal_rows) = super::run(&nominal);
        Self {
            summary,
            rows,
            nominal,
            nominal_rows,
        }
    }

    pub fn fault(&self) -> powershift_sim::metrics::FaultResponse {
        self.summary.fault_response.unwrap()
    }

    /// The strict invariants: no tie-up, no overspeed, no NaN, within the clutches' bound.
    pub fn assert_strict(&self) {
        assert!(
            self.summary.invariants.strict_hold(),
            "{:?}",
            self.summary.invariants
        );
    }

    /// Target: no drive torque more than 10 % above the demand for more than 20 ms.
    pub fn assert_no_surge(&self) {
        let s = self.summary.drive_checks.surge;
        assert_eq!(s.episodes.count, 0, "{s:?}");
    }

    /// Target: the peak |acceleration| from the fault on (the service brake aside) at most
    /// the nominal shift's, or the fault-free run's from then on, plus 1 m/s².
    pub fn assert_accel_bounded(&self) {
        let f = self.fault();
        let shift = self
            .nominal
            .shift
            .as_ref()
            .map_or(0.0, |s| s.peak_accel_m_s2);
        let after = self
            .nominal_rows
            .iter()
            .filter(|r| r.t_s >= f.start_s)
            .map(|r| r.vehicle_accel_m_s2.abs())
            .fold(0.0, f64::max);
        let bound = shift.max(after) + 1.0;
        assert!(
            f.peak_accel_brake_aside_m_s2 <= bound,
            "{} m/s² against {bound}",
            f.peak_accel_brake_aside_m_s2
        );
    }

    /// Target: no loss of tracking by more than 20 % for more than 0.5 s that no reason
    /// explains.
    pub fn assert_no_unexplained_tracking_loss(&self) {
        let l = self.summary.drive_checks.unexplained_tracking_loss;
        assert_eq!(l.count, 0, "{l:?}");
    }

    /// Target: the fault is named within 0.3 s of its start.
    pub fn assert_named_within(&self, s: f64) {
        let f = self.fault();
        assert!(
            f.detection_latency_s.is_some_and(|l| l <= s + 1e-9),
            "{:?} after {:?} s",
            f.detected_as,
            f.detection_latency_s
        );
    }
}

/// The shifts of the fault matrices.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Base {
    /// The paper's power upshift (`upshift.toml`).
    Up,
    /// The paper's power downshift (`downshift.toml`).
    Down,
    /// The automatic controller's interrupted upshift on the flat (the first shift of
    /// `load-and-carry.toml`): "before handover" is its synchronisation, "after" its engagement.
    Interrupted,
}

/// Every base, in the matrices' order.
pub const BASES: [Base; 3] = [Base::Up, Base::Down, Base::Interrupted];

impl Base {
    /// Its name in the matrices' tables.
    pub fn name(self) -> &'static str {
        match self {
            Base::Up => "up",
            Base::Down => "down",
            Base::Interrupted => "interrupted up",
        }
    }

    /// Its scenario file in `scenarios/`.
    pub fn file(self) -> &'static str {
        match self {
            Base::Up => "upshift.toml",
            Base::Down => "downshift.toml",
            Base::Interrupted => "load-and-carry.toml",
        }
    }

    /// The clutch engaged before the shift and the oncoming one.
    pub fn clutches(self) -> (u8, u8) {
        match self {
            Base::Down => (2, 1),
            Base::Up | Base::Interrupted => (1, 2),
        }
    }
}
