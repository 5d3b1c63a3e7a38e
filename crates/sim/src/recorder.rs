//! One trace row per controller sample, and the recorders that keep or write them.
//!
//! The CSV columns, in SI units, are [`COLUMNS`]. `slipk = omega_m - i_k i_final omega_v`;
//! `clutchk_locked` is 1 while clutch k sticks; `phase` is the controller's phase name and
//! `reason` its telemetry reason (empty when there is nothing to say); `friction_energy_j` is
//! the clutch heat since the start and `demand_tracked_nm` the drive torque the controller
//! tracks after its limits. `shift_kind`, `decision` and `kind_reason` are the shift manager's
//! telemetry ([`powershift_control::ShiftInfo`], empty for controllers without one),
//! `resistance_grade_est_percent` its resistance estimate, `grade_percent` the road grade at
//! the machine, `distance_m` the distance driven and `target_speed_m_s` the driver model's
//! target (empty without a driver), `fault_injected` the kind of the injected fault active
//! ([`crate::faults`], empty when none), `brake_cmd_nm` the service brake's command and
//! `brake_torque_nm` its torque at the wheels. A compliant driveline's trace has two more
//! columns, [`SHAFT_COLUMNS`]: the torque the shaft delivers to the wheels `T_s` and its
//! twist `φ`. Numbers are written in
//! Rust's shortest round-trip form, so the file is byte-identical across runs.
//!
//! A [`TraceRow`] keeps the controller's enums (phase, reason, shift telemetry) and the
//! injected fault's kind as they are; only the CSV writes their names.

use crate::faults::FaultKind;
use powershift_control::{Command, Decision, KindReason, Phase, Reason, ShiftKind, Telemetry};
use powershift_plant::model::{
    IDX_E_FRICTION1, IDX_E_FRICTION2, IDX_OMEGA_M, IDX_OMEGA_V, IDX_TWIST,
};
use powershift_plant::{Plant, State};
use std::io::Write;

/// The trace's column names, in order.
pub const COLUMNS: [&str; 35] = [
    "t_s",
    "gear",
    "phase",
    "omega_m_rad_s",
    "omega_v_rad_s",
    "slip1_rad_s",
    "slip2_rad_s",
    "motor_torque_cmd_nm",
    "motor_torque_nm",
    "clutch1_capacity_cmd_nm",
    "clutch2_capacity_cmd_nm",
    "clutch1_capacity_nm",
    "clutch2_capacity_nm",
    "clutch1_torque_nm",
    "clutch2_torque_nm",
    "clutch1_locked",
    "clutch2_locked",
    "drive_torque_nm",
    "drive_torque_demand_nm",
    "resistance_torque_nm",
    "vehicle_speed_m_s",
    "vehicle_accel_m_s2",
    "reason",
    "friction_energy_j",
    "demand_tracked_nm",
    "shift_kind",
    "decision",
    "kind_reason",
    "resistance_grade_est_percent",
    "grade_percent",
    "distance_m",
    "target_speed_m_s",
    "fault_injected",
    "brake_cmd_nm",
    "brake_torque_nm",
];

/// The columns a compliant driveline's trace adds after [`COLUMNS`].
pub const SHAFT_COLUMNS: [&str; 2] = ["shaft_torque_nm", "shaft_twist_rad"];

/// The compliant shaft at one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShaftSignals {
    /// Torque the shaft delivers to the wheels `T_s = k_s φ + d_s (w_g - w_v)` \[N·m\].
    pub torque_nm: f64,
    /// Twist `φ` \[rad\].
    pub twist_rad: f64,
}

/// The signals at one controller sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TraceRow {
    /// Time \[s\].
    pub t_s: f64,
    /// Gear the controller considers engaged.
    pub gear: u8,
    /// Controller phase.
    pub phase: Phase,
    /// Controller reason ([`Reason::None`] when there is nothing to say).
    pub reason: Reason,
    /// Motor speed \[rad/s\].
    pub omega_m_rad_s: f64,
    /// Wheel speed \[rad/s\].
    pub omega_v_rad_s: f64,
    /// Slips \[rad/s\].
    pub slip_rad_s: [f64; 2],
    /// Motor torque command \[N·m\].
    pub motor_torque_cmd_nm: f64,
    /// Motor torque delivered (after lag and power limit) \[N·m\].
    pub motor_torque_nm: f64,
    /// Capacity commands \[N·m\].
    pub capacity_cmd_nm: [f64; 2],
    /// Real capacities \[N·m\].
    pub capacity_nm: [f64; 2],
    /// Clutch torques \[N·m\].
    pub clutch_torque_nm: [f64; 2],
    /// Whether each clutch sticks.
    pub locked: [bool; 2],
    /// Drive torque at the wheels \[N·m\].
    pub drive_torque_nm: f64,
    /// Drive-torque demand \[N·m\].
    pub drive_torque_demand_nm: f64,
    /// Resistance at the wheels \[N·m\].
    pub resistance_torque_nm: f64,
    /// Vehicle speed \[m/s\].
    pub vehicle_speed_m_s: f64,
    /// Vehicle acceleration \[m/s²\].
    pub vehicle_accel_m_s2: f64,
    /// Clutch heat of both clutches since the start \[J\].
    pub friction_energy_j: f64,
    /// Drive torque the controller tracks after its limits \[N·m\].
    pub demand_tracked_nm: f64,
    /// Kind of the shift under way ([`ShiftKind::None`] in gear).
    pub shift_kind: ShiftKind,
    /// The shift manager's decision at this sample ([`Decision::None`] when none).
    pub decision: Decision,
    /// Why the present shift has its kind ([`KindReason::None`] when none).
    pub kind_reason: KindReason,
    /// The controller's estimate of the resistance as an equivalent grade \[%\].
    pub resistance_grade_est_percent: f64,
    /// Road grade at the machine \[%\].
    pub grade_percent: f64,
    /// Distance driven since the start \[m\].
    pub distance_m: f64,
    /// The driver model's target speed \[m/s\], if the scenario has a driver.
    pub target_speed_m_s: Option<f64>,
    /// The injected fault active at this sample, if any.
    pub fault_injected: Option<FaultKind>,
    /// Service brake command \[N·m\].
    pub brake_cmd_nm: f64,
    /// Service brake torque at the wheels, opposing forward motion positive \[N·m\].
    pub brake_torque_nm: f64,
    /// The compliant shaft (`None` for the rigid driveline).
    pub shaft: Option<ShaftSignals>,
}

impl TraceRow {
    /// The row of `plant` in state `x` at `t_s`, with the command and telemetry of that sample.
    pub fn new(
        plant: &Plant,
        t_s: f64,
        x: &State,
        cmd: &Command,
        tel: &Telemetry,
        demand_nm: f64,
    ) -> Self {
        let inp = plant.inputs(t_s, x);
        let s = plant.solution(t_s, x);
        let r = plant.params().wheel_radius_m;
        let m = plant.modes();
        Self {
            t_s,
            gear: tel.gear.number(),
            phase: tel.phase,
            reason: tel.reason,
            omega_m_rad_s: x[IDX_OMEGA_M],
            omega_v_rad_s: x[IDX_OMEGA_V],
            slip_rad_s: [plant.slip(x, 0), plant.slip(x, 1)],
            motor_torque_cmd_nm: cmd.motor_torque_nm,
            motor_torque_nm: inp.motor_torque_nm,
            capacity_cmd_nm: cmd.capacity_nm,
            capacity_nm: inp.capacity_nm,
            clutch_torque_nm: s.clutch_torque_nm,
            locked: [m.clutch[0].is_stuck(), m.clutch[1].is_stuck()],
            drive_torque_nm: s.drive_torque_nm,
            drive_torque_demand_nm: demand_nm,
            resistance_torque_nm: s.resistance_nm,
            vehicle_speed_m_s: x[IDX_OMEGA_V] * r,
            vehicle_accel_m_s2: s.accel_v * r,
            friction_energy_j: x[IDX_E_FRICTION1] + x[IDX_E_FRICTION2],
            demand_tracked_nm: tel.demand_tracked_nm,
            shift_kind: tel.shift.kind,
            decision: tel.shift.decision,
            kind_reason: tel.shift.kind_reason,
            resistance_grade_est_percent: tel.shift.resistance_grade_percent,
            grade_percent: 0.0,
            distance_m: 0.0,
            target_speed_m_s: None,
            fault_injected: None,
            brake_cmd_nm: cmd.brake_nm,
            brake_torque_nm: s.brake_torque_nm,
            shaft: plant.is_compliant().then(|| ShaftSignals {
                torque_nm: s.shaft_torque_nm,
                twist_rad: x[IDX_TWIST],
            }),
        }
    }

    /// Every number of the row (the text columns left out).
    pub fn numbers(&self) -> [f64; 26] {
        [
            self.t_s,
            self.omega_m_rad_s,
            self.omega_v_rad_s,
            self.slip_rad_s[0],
            self.slip_rad_s[1],
            self.motor_torque_cmd_nm,
            self.motor_torque_nm,
            self.capacity_cmd_nm[0],
            self.capacity_cmd_nm[1],
            self.capacity_nm[0],
            self.capacity_nm[1],
            self.clutch_torque_nm[0],
            self.clutch_torque_nm[1],
            self.drive_torque_nm,
            self.drive_torque_demand_nm,
            self.resistance_torque_nm,
            self.vehicle_speed_m_s,
            self.vehicle_accel_m_s2,
            self.friction_energy_j,
            self.demand_tracked_nm,
            self.resistance_grade_est_percent,
            self.grade_percent,
            self.distance_m,
            self.target_speed_m_s.unwrap_or(0.0),
            self.brake_cmd_nm,
            self.brake_torque_nm,
        ]
    }

    /// The row's CSV fields, in the order of [`COLUMNS`]: numbers in [`fmt_f64`]'s form, the
    /// controller's phase, reason and shift telemetry and the fault by their names (empty for
    /// none).
    pub fn fields(&self) -> [String; 35] {
        let f = fmt_f64;
        [
            f(self.t_s),
            self.gear.to_string(),
            self.phase.name().to_string(),
            f(self.omega_m_rad_s),
            f(self.omega_v_rad_s),
            f(self.slip_rad_s[0]),
            f(self.slip_rad_s[1]),
            f(self.motor_torque_cmd_nm),
            f(self.motor_torque_nm),
            f(self.capacity_cmd_nm[0]),
            f(self.capacity_cmd_nm[1]),
            f(self.capacity_nm[0]),
            f(self.capacity_nm[1]),
            f(self.clutch_torque_nm[0]),
            f(self.clutch_torque_nm[1]),
            (self.locked[0] as u8).to_string(),
            (self.locked[1] as u8).to_string(),
            f(self.drive_torque_nm),
            f(self.drive_torque_demand_nm),
            f(self.resistance_torque_nm),
            f(self.vehicle_speed_m_s),
            f(self.vehicle_accel_m_s2),
            self.reason.name().to_string(),
            f(self.friction_energy_j),
            f(self.demand_tracked_nm),
            self.shift_kind.name().to_string(),
            self.decision.name().to_string(),
            self.kind_reason.name().to_string(),
            f(self.resistance_grade_est_percent),
            f(self.grade_percent),
            f(self.distance_m),
            self.target_speed_m_s.map(f).unwrap_or_default(),
            self.fault_injected.map_or("", |k| k.name()).to_string(),
            f(self.brake_cmd_nm),
            f(self.brake_torque_nm),
        ]
    }
}

/// Shortest round-trip text of `v`, in exponent form for very large or small magnitudes.
pub fn fmt_f64(v: f64) -> String {
    let a = v.abs();
    if v != 0.0 && !(1e-5..1e15).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// Receives the rows of a run.
pub trait Recorder {
    /// Takes one row.
    fn record(&mut self, row: &TraceRow) -> std::io::Result<()>;
}

/// Discards every row (for benchmarks and sweeps).
#[derive(Debug, Default)]
pub struct NullRecorder;

impl Recorder for NullRecorder {
    fn record(&mut self, _row: &TraceRow) -> std::io::Result<()> {
        Ok(())
    }
}

/// Keeps every row in memory.
#[derive(Debug, Default)]
pub struct MemoryRecorder {
    /// The rows so far.
    pub rows: Vec<TraceRow>,
}

impl Recorder for MemoryRecorder {
    fn record(&mut self, row: &TraceRow) -> std::io::Result<()> {
        self.rows.push(*row);
        Ok(())
    }
}

/// Writes rows as CSV with a header line.
pub struct CsvRecorder<W: Write> {
    w: csv::Writer<W>,
    shaft: bool,
}

impl<W: Write> CsvRecorder<W> {
    /// A recorder writing to `out`; writes the header at once.
    pub fn new(out: W) -> std::io::Result<Self> {
        Self::with_shaft(out, false)
    }

    /// A recorder writing to `out`, with the [`SHAFT_COLUMNS`] when `shaft` (a compliant
    /// driveline); writes the header at once.
    pub fn with_shaft(out: W, shaft: bool) -> std::io::Result<Self> {
        let mut w = csv::WriterBuilder::new()
            .terminator(csv::Terminator::Any(b'\n'))
            .from_writer(out);
        let extra = if shaft { &SHAFT_COLUMNS[..] } else { &[] };
        w.write_record(COLUMNS.iter().chain(extra))
            .map_err(std::io::Error::other)?;
        Ok(Self { w, shaft })
    }

    /// Flushes and returns the writer.
    pub fn finish(self) -> std::io::Result<W> {
        self.w
            .into_inner()
            .map_err(|e| std::io::Error::other(e.to_string()))
    }
}

impl<W: Write> Recorder for CsvRecorder<W> {
    fn record(&mut self, row: &TraceRow) -> std::io::Result<()> {
        let fields = row.fields();
        let shaft = match (self.shaft, row.shaft) {
            (true, Some(s)) => vec![fmt_f64(s.torque_nm), fmt_f64(s.twist_rad)],
            (true, None) => vec![String::new(); 2],
            (false, _) => Vec::new(),
        };
        self.w
            .write_record(fields.iter().chain(&shaft))
            .map_err(std::io::Error::other)
    }
}
