//! One trace row per controller sample, the table of the trace's columns, and the recorders
//! that keep or write the rows.
//!
//! [`COLUMNS`] is the one table of the trace: each column's name, unit, meaning and how it is
//! read from a [`TraceRow`]. The CSV writer, the MDF4 writer (`mdf.rs`), the figures and
//! the documentation's column list all read it; a new signal is one field of [`TraceRow`] and
//! one line of the table. The compliant driveline's two columns (`shaft_torque_nm`,
//! `shaft_twist_rad`) are empty for a rigid one.
//!
//! A [`TraceRow`] keeps the controller's enums (phase, reason, shift telemetry) and the
//! injected fault's kind as they are; only the writers name them. Numbers are written in Rust's
//! shortest round-trip form ([`push_f64`], the text of `format!("{v}")`, or of `{v:e}` for very
//! large or small magnitudes), so every number reads back to the very `f64` and the file is
//! byte-identical across runs.

use crate::faults::{FaultKind, FaultSpec};
use powershift_control::{
    Command, Decision, Estimated, KindReason, Phase, Reason, ShiftKind, Telemetry,
};
use powershift_plant::dynamics::Solution;
use powershift_plant::model::{
    IDX_E_FRICTION1, IDX_E_FRICTION2, IDX_OMEGA_M, IDX_OMEGA_V, IDX_TWIST,
};
use powershift_plant::modes::VehicleMode;
use powershift_plant::{Plant, State};
use std::io::Write;

/// One cell of a trace row, as a column reads it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value {
    /// A number.
    Real(f64),
    /// A number that may be absent (written as an empty field).
    Maybe(Option<f64>),
    /// A whole number (a gear, a 0/1 flag).
    Count(u32),
    /// A name from the column's vocabulary (empty for none).
    Text(&'static str),
}

/// The names a text column can take, in code order: the code of a name is its index (so the
/// controller's enums keep their C and FMI codes). The injected fault's names depend on the
/// scenario's faults.
pub type Vocabulary = fn(&[FaultSpec]) -> Vec<&'static str>;

/// What kind of values a column holds.
#[derive(Debug, Clone, Copy)]
pub enum Kind {
    /// Numbers ([`Value::Real`] or [`Value::Maybe`]).
    Real,
    /// Whole numbers ([`Value::Count`]).
    Count,
    /// Names ([`Value::Text`]) from a vocabulary.
    Text(Vocabulary),
}

/// One column of the trace.
#[derive(Debug, Clone, Copy)]
pub struct Column {
    /// Its name in `trace.csv` and `trace.mf4`.
    pub name: &'static str,
    /// Its unit (empty for a name or a count without one).
    pub unit: &'static str,
    /// What it is, in a few words.
    pub doc: &'static str,
    /// What it holds.
    pub kind: Kind,
    /// Its value in a row.
    pub value: fn(&TraceRow) -> Value,
}

impl Column {
    /// Whether the column holds numbers (the ones [`TraceRow::numbers`] returns).
    pub const fn is_real(&self) -> bool {
        matches!(self.kind, Kind::Real)
    }
}

fn names<T: Copy>(all: &[T], name: fn(T) -> &'static str) -> Vec<&'static str> {
    all.iter().map(|v| name(*v)).collect()
}

/// The injected faults' names of a scenario: none (empty) first, then each kind once, in the
/// order the scenario lists them.
pub fn fault_vocabulary(faults: &[FaultSpec]) -> Vec<&'static str> {
    let mut out = vec![""];
    for f in faults {
        if !out.contains(&f.kind.name()) {
            out.push(f.kind.name());
        }
    }
    out
}

const fn real(
    name: &'static str,
    unit: &'static str,
    doc: &'static str,
    value: fn(&TraceRow) -> Value,
) -> Column {
    Column {
        name,
        unit,
        doc,
        kind: Kind::Real,
        value,
    }
}

const fn count(name: &'static str, doc: &'static str, value: fn(&TraceRow) -> Value) -> Column {
    Column {
        name,
        unit: "",
        doc,
        kind: Kind::Count,
        value,
    }
}

const fn text(
    name: &'static str,
    doc: &'static str,
    vocabulary: Vocabulary,
    value: fn(&TraceRow) -> Value,
) -> Column {
    Column {
        name,
        unit: "",
        doc,
        kind: Kind::Text(vocabulary),
        value,
    }
}

use Value::{Count, Maybe, Real, Text};

/// The trace's columns, in order: one line a column.
pub const COLUMNS: &[Column] = &[
    real("t_s", "s", "time", |r| Real(r.t_s)),
    count("gear", "gear the controller considers engaged", |r| {
        Count(r.gear.into())
    }),
    text(
        "phase",
        "the controller's phase",
        |_| names(Phase::ALL, Phase::name),
        |r| Text(r.phase.name()),
    ),
    real("omega_m_rad_s", "rad/s", "motor speed", |r| {
        Real(r.omega_m_rad_s)
    }),
    real("omega_v_rad_s", "rad/s", "wheel speed", |r| {
        Real(r.omega_v_rad_s)
    }),
    real(
        "slip1_rad_s",
        "rad/s",
        "slip of clutch 1, omega_m - i_1 i_final w_g, w_g the gear side of the drive shaft at the wheels (omega_v in the rigid driveline)",
        |r| Real(r.slip_rad_s[0]),
    ),
    real(
        "slip2_rad_s",
        "rad/s",
        "slip of clutch 2, omega_m - i_2 i_final w_g, w_g the gear side of the drive shaft at the wheels (omega_v in the rigid driveline)",
        |r| Real(r.slip_rad_s[1]),
    ),
    real(
        "motor_torque_cmd_nm",
        "N·m",
        "motor torque the controller commands",
        |r| Real(r.motor_torque_cmd_nm),
    ),
    real(
        "motor_torque_nm",
        "N·m",
        "motor torque delivered (after its lag and power limit)",
        |r| Real(r.motor_torque_nm),
    ),
    real(
        "clutch1_capacity_cmd_nm",
        "N·m",
        "capacity command of clutch 1",
        |r| Real(r.capacity_cmd_nm[0]),
    ),
    real(
        "clutch2_capacity_cmd_nm",
        "N·m",
        "capacity command of clutch 2",
        |r| Real(r.capacity_cmd_nm[1]),
    ),
    real("clutch1_capacity_nm", "N·m", "capacity of clutch 1", |r| {
        Real(r.capacity_nm[0])
    }),
    real("clutch2_capacity_nm", "N·m", "capacity of clutch 2", |r| {
        Real(r.capacity_nm[1])
    }),
    real(
        "clutch1_torque_nm",
        "N·m",
        "torque clutch 1 carries",
        |r| Real(r.clutch_torque_nm[0]),
    ),
    real(
        "clutch2_torque_nm",
        "N·m",
        "torque clutch 2 carries",
        |r| Real(r.clutch_torque_nm[1]),
    ),
    count("clutch1_locked", "1 while clutch 1 sticks", |r| {
        Count(r.locked[0].into())
    }),
    count("clutch2_locked", "1 while clutch 2 sticks", |r| {
        Count(r.locked[1].into())
    }),
    real(
        "drive_torque_nm",
        "N·m",
        "drive torque at the wheels",
        |r| Real(r.drive_torque_nm),
    ),
    real(
        "drive_torque_demand_nm",
        "N·m",
        "drive-torque demand at the wheels",
        |r| Real(r.drive_torque_demand_nm),
    ),
    real(
        "resistance_torque_nm",
        "N·m",
        "road resistance at the wheels (or the reaction that holds the machine at standstill)",
        |r| Real(r.resistance_torque_nm),
    ),
    real("vehicle_speed_m_s", "m/s", "vehicle speed", |r| {
        Real(r.vehicle_speed_m_s)
    }),
    real("vehicle_accel_m_s2", "m/s²", "vehicle acceleration", |r| {
        Real(r.vehicle_accel_m_s2)
    }),
    text(
        "reason",
        "the controller's telemetry reason (empty when there is nothing to say)",
        |_| names(Reason::ALL, Reason::name),
        |r| Text(r.reason.name()),
    ),
    real(
        "friction_energy_j",
        "J",
        "clutch heat of both clutches since the start",
        |r| Real(r.friction_energy_j),
    ),
    real(
        "demand_tracked_nm",
        "N·m",
        "drive torque the controller tracks after its limits",
        |r| Real(r.demand_tracked_nm),
    ),
    text(
        "shift_kind",
        "kind of the shift under way (power, interrupted; empty in gear)",
        |_| names(ShiftKind::ALL, ShiftKind::name),
        |r| Text(r.shift_kind.name()),
    ),
    text(
        "decision",
        "the shift manager's decision at this sample",
        |_| names(Decision::ALL, Decision::name),
        |r| Text(r.decision.name()),
    ),
    text(
        "kind_reason",
        "why the present shift has its kind",
        |_| names(KindReason::ALL, KindReason::name),
        |r| Text(r.kind_reason.name()),
    ),
    real(
        "resistance_grade_est_percent",
        "%",
        "the shift manager's resistance estimate as an equivalent grade",
        |r| Real(r.resistance_grade_est_percent),
    ),
    real("grade_percent", "%", "road grade at the machine", |r| {
        Real(r.grade_percent)
    }),
    real("distance_m", "m", "distance driven since the start", |r| {
        Real(r.distance_m)
    }),
    real(
        "target_speed_m_s",
        "m/s",
        "the driver model's target speed (empty without a driver)",
        |r| Maybe(r.target_speed_m_s),
    ),
    text(
        "fault_injected",
        "kind of the injected fault active (empty when none; docs/faults.md)",
        fault_vocabulary,
        |r| Text(r.fault_injected.map_or("", |k| k.name())),
    ),
    real(
        "brake_cmd_nm",
        "N·m",
        "service brake the controller asks for",
        |r| Real(r.brake_cmd_nm),
    ),
    real(
        "brake_torque_nm",
        "N·m",
        "service brake torque at the wheels, opposing forward motion positive",
        |r| Real(r.brake_torque_nm),
    ),
    real(
        "shaft_torque_nm",
        "N·m",
        "torque the compliant shaft delivers to the wheels, `T_s = k_s φ + d_s (w_g - w_v)` (empty for a rigid driveline)",
        |r| Maybe(r.shaft.map(|s| s.torque_nm)),
    ),
    real(
        "shaft_twist_rad",
        "rad",
        "the compliant shaft's twist `φ` (empty for a rigid driveline)",
        |r| Maybe(r.shaft.map(|s| s.twist_rad)),
    ),
    real(
        "slip1_rate_rad_s2",
        "rad/s²",
        "slip rate of clutch 1, the time derivative of slip1_rad_s (dw_m/dt - i_1 i_final dw_g/dt)",
        |r| Real(r.slip_rate_rad_s2[0]),
    ),
    real(
        "slip2_rate_rad_s2",
        "rad/s²",
        "slip rate of clutch 2, the time derivative of slip2_rad_s (dw_m/dt - i_2 i_final dw_g/dt)",
        |r| Real(r.slip_rate_rad_s2[1]),
    ),
    real(
        "measured_omega_m_rad_s",
        "rad/s",
        "motor speed as the controller read it, through its pickup (and any injected sensor fault)",
        |r| Real(r.measured_rad_s[0]),
    ),
    real(
        "measured_omega_v_rad_s",
        "rad/s",
        "wheel speed as the controller read it: the output pickup over the final drive (the gear side of a compliant drive shaft)",
        |r| Real(r.measured_rad_s[1]),
    ),
    real(
        "measured_slip1_rad_s",
        "rad/s",
        "slip of clutch 1 as the controller's readings give it: the motor reading less i_1 i_final times the output reading",
        |r| Real(r.measured_slip_rad_s[0]),
    ),
    real(
        "measured_slip2_rad_s",
        "rad/s",
        "slip of clutch 2 as the controller's readings give it: the motor reading less i_2 i_final times the output reading",
        |r| Real(r.measured_slip_rad_s[1]),
    ),
    real(
        "est_omega_m_rad_s",
        "rad/s",
        "the controller's estimate of the motor speed (empty without an estimator)",
        |r| Maybe(r.estimate.map(|e| e.omega_m_rad_s)),
    ),
    real(
        "est_omega_v_rad_s",
        "rad/s",
        "the controller's estimate of the wheel speed (empty without an estimator)",
        |r| Maybe(r.estimate.map(|e| e.omega_v_rad_s)),
    ),
    real(
        "est_slip1_rad_s",
        "rad/s",
        "the controller's estimate of the slip of clutch 1 (empty without an estimator)",
        |r| Maybe(r.estimate.map(|e| e.slip_rad_s[0])),
    ),
    real(
        "est_slip2_rad_s",
        "rad/s",
        "the controller's estimate of the slip of clutch 2 (empty without an estimator)",
        |r| Maybe(r.estimate.map(|e| e.slip_rad_s[1])),
    ),
    real(
        "est_slip1_rate_rad_s2",
        "rad/s²",
        "the controller's estimate of the slip rate of clutch 1 (empty without an estimator)",
        |r| Maybe(r.estimate.map(|e| e.slip_rate_rad_s2[0])),
    ),
    real(
        "est_slip2_rate_rad_s2",
        "rad/s²",
        "the controller's estimate of the slip rate of clutch 2 (empty without an estimator)",
        |r| Maybe(r.estimate.map(|e| e.slip_rate_rad_s2[1])),
    ),
    real(
        "est_load_nm",
        "N·m",
        "the controller's estimate of the road load at the wheels (empty without an estimator)",
        |r| Maybe(r.estimate.map(|e| e.load_nm)),
    ),
    real(
        "est_clutch1_gain",
        "-",
        "the friction gain of clutch 1 the controller uses, capacity per commanded capacity (empty without an estimator)",
        |r| Maybe(r.estimate.map(|e| e.gain[0])),
    ),
    real(
        "est_clutch2_gain",
        "-",
        "the friction gain of clutch 2 the controller uses (empty without an estimator)",
        |r| Maybe(r.estimate.map(|e| e.gain[1])),
    ),
];

/// The compliant shaft at one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShaftSignals {
    /// Torque the shaft delivers to the wheels `T_s = k_s φ + d_s (w_g - w_v)` \[N·m\].
    pub torque_nm: f64,
    /// Twist `φ` \[rad\].
    pub twist_rad: f64,
}

/// Number of numeric columns ([`Kind::Real`]): the length of [`TraceRow::numbers`].
pub const NUMBERS: usize = {
    let mut n = 0;
    let mut i = 0;
    while i < COLUMNS.len() {
        if COLUMNS[i].is_real() {
            n += 1;
        }
        i += 1;
    }
    n
};

/// The trace's column names, in order.
pub fn column_names() -> impl Iterator<Item = &'static str> {
    COLUMNS.iter().map(|c| c.name)
}

/// The column called `name`, with its index.
pub fn column(name: &str) -> Option<(usize, &'static Column)> {
    COLUMNS.iter().enumerate().find(|(_, c)| c.name == name)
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
    /// Slip rates, `dw_m/dt - R_k dw_g/dt` \[rad/s²\].
    pub slip_rate_rad_s2: [f64; 2],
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
    /// The speeds the controller read, `[w_m, w_v]` through its sensor models (and any
    /// injected sensor fault) \[rad/s\].
    pub measured_rad_s: [f64; 2],
    /// The slips as the controller's readings give them, `w_m - R_k w_v` \[rad/s\].
    pub measured_slip_rad_s: [f64; 2],
    /// The controller's estimator's view (`None` for a controller without one).
    pub estimate: Option<Estimated>,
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
        let (drive_torque_nm, resistance_torque_nm, brake_torque_nm) =
            held_torques(plant, &inp, &s);
        Self {
            t_s,
            gear: tel.gear.number(),
            phase: tel.phase,
            reason: tel.reason,
            omega_m_rad_s: x[IDX_OMEGA_M],
            omega_v_rad_s: x[IDX_OMEGA_V],
            slip_rad_s: [plant.slip(x, 0), plant.slip(x, 1)],
            slip_rate_rad_s2: {
                let ratio = plant.driveline().ratio;
                [0, 1].map(|k| s.accel_m - ratio[k] * s.accel_g)
            },
            motor_torque_cmd_nm: cmd.motor_torque_nm,
            motor_torque_nm: inp.motor_torque_nm,
            capacity_cmd_nm: cmd.capacity_nm,
            capacity_nm: inp.capacity_nm,
            clutch_torque_nm: s.clutch_torque_nm,
            locked: [m.clutch[0].is_stuck(), m.clutch[1].is_stuck()],
            drive_torque_nm,
            drive_torque_demand_nm: demand_nm,
            resistance_torque_nm,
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
            brake_torque_nm,
            measured_rad_s: [x[IDX_OMEGA_M], x[IDX_OMEGA_V]],
            measured_slip_rad_s: [plant.slip(x, 0), plant.slip(x, 1)],
            estimate: tel.estimate,
            shaft: plant.is_compliant().then(|| ShaftSignals {
                torque_nm: s.shaft_torque_nm,
                twist_rad: x[IDX_TWIST],
            }),
        }
    }

    /// Every number of the row, in the order of [`COLUMNS`] (the text and count columns left
    /// out; an absent number is 0).
    pub fn numbers(&self) -> [f64; NUMBERS] {
        let mut out = [0.0; NUMBERS];
        let reals = COLUMNS.iter().filter(|c| c.is_real());
        for (slot, c) in out.iter_mut().zip(reals) {
            *slot = match (c.value)(self) {
                Real(v) => v,
                Maybe(v) => v.unwrap_or(0.0),
                Count(n) => f64::from(n),
                Text(_) => f64::NAN,
            };
        }
        out
    }

    /// The row's CSV fields, in the order of [`COLUMNS`]: numbers in [`push_f64`]'s form, the
    /// names as they are (empty for none).
    pub fn fields(&self) -> Vec<String> {
        COLUMNS
            .iter()
            .map(|c| {
                let mut b = Vec::new();
                push_value(&mut b, (c.value)(self));
                String::from_utf8(b).unwrap_or_default()
            })
            .collect()
    }
}

/// The drive torque, the road's reaction and the brake's torque at the wheels that the plant
/// really has: those of its solution, except while the machine is held at standstill.
///
/// Held, nothing moves and no power flows: the final drive's torque ratio is not `eta` (or
/// `1/eta`) but whatever its gear mesh's static friction makes it, anywhere between the two,
/// and the plant holds the machine if some ratio in that range leaves a reaction the rolling
/// resistance and the brake can take (`powershift_plant::model`'s `held_margin`). The solution
/// still computes the drive torque at the mode's one efficiency; where that would ask the road
/// for more than it can supply, the mesh takes the rest: the reaction is the road's limit, and
/// the drive torque the grade's torque plus it. The dynamics are untouched (nothing moves).
fn held_torques(plant: &Plant, inp: &powershift_plant::Inputs, s: &Solution) -> (f64, f64, f64) {
    let m = plant.modes();
    if m.vehicle != VehicleMode::Held || m.tie_up() {
        return (s.drive_torque_nm, s.resistance_nm, s.brake_torque_nm);
    }
    let rolling = plant.resistance().rolling_nm;
    let limit = rolling + inp.brake_nm;
    if s.hold_nm.abs() <= limit {
        return (s.drive_torque_nm, s.resistance_nm, s.brake_torque_nm);
    }
    let grade = s.drive_torque_nm - s.hold_nm;
    let hold = s.hold_nm.clamp(-limit, limit);
    let drive = grade + hold;
    // The rolling resistance takes the reaction first, the brake the rest (as the plant).
    let brake = ((hold.abs() - rolling).max(0.0))
        .min(inp.brake_nm)
        .copysign(hold);
    (drive, drive - brake, brake)
}

/// Appends `v` as Rust writes it: `format!("{v}")` for zero and magnitudes in `[1e-5, 1e15)`,
/// `format!("{v:e}")` otherwise (and for NaN and infinities). The digits are the shortest that
/// read back to `v` (the `zmij` crate's Schubfach, with Rust's rule for a tie between two
/// shortest candidates: the one away from zero, where `zmij` takes the even one), so the text
/// is byte for byte Rust's and parses to the very `v`.
pub fn push_f64(out: &mut Vec<u8>, v: f64) {
    let a = v.abs();
    let fixed = v == 0.0 || (1e-5..1e15).contains(&a);
    // zmij writes the fixed form for decimal exponents -5..=15, the exponent form ("1.5e+16",
    // "2e-6") outside; Rust's `{:e}` is wanted from 1e15 on, so [1e15, 1e16) goes to the std.
    if !a.is_finite() || (1e15..1e16).contains(&a) {
        let _ = write!(out, "{v:e}");
        return;
    }
    let mut buf = zmij::Buffer::new();
    let s = buf.format_finite(v).as_bytes();
    let start = out.len();
    if fixed {
        out.extend_from_slice(s.strip_suffix(b".0").unwrap_or(s));
    } else {
        match s.iter().position(|&c| c == b'e') {
            Some(i) if s.get(i + 1) == Some(&b'+') => {
                out.extend_from_slice(&s[..=i]);
                out.extend_from_slice(&s[i + 2..]);
            }
            _ => out.extend_from_slice(s),
        }
    }
    round_tie_away(v, &mut out[start..]);
}

/// Rust's digits where zmij's differ: when `v` lies exactly halfway between two shortest
/// candidates, zmij takes the even one and Rust the one away from zero. `s` is zmij's text of
/// `v` (sign, digits, point, exponent).
fn round_tie_away(v: f64, s: &mut [u8]) {
    // Almost every number is no such midpoint, which its bits tell without reading the text.
    let Some((d, q)) = midpoint(v) else {
        return;
    };
    let (mantissa, exp10) = match s.iter().position(|&c| c == b'e') {
        Some(i) => match std::str::from_utf8(&s[i + 1..]).map(str::parse::<i32>) {
            Ok(Ok(e)) => (i, e),
            _ => return,
        },
        None => (s.len(), 0),
    };
    let (mut digits, mut after_point, mut point) = (0u64, 0i32, false);
    for &c in &s[..mantissa] {
        match c {
            b'.' => point = true,
            b'0'..=b'9' => {
                after_point += i32::from(point);
                digits = digits
                    .saturating_mul(10)
                    .saturating_add(u64::from(c - b'0'));
            }
            _ => {}
        }
    }
    // zmij took `d` (even, so its last digit is at most 8): Rust takes `d + 1`.
    if digits == d && exp10 - after_point == q {
        s[mantissa - 1] += 1;
    }
}

/// The `(d, q)` with `|v| = (d + 1/2) 10^q` exactly and `d` of 16 or 17 digits, if any: only
/// then can two shortest candidates, `d` and `d + 1` at `10^q`, tie (with fewer digits they
/// are too far apart for both to read back to `v`).
fn midpoint(v: f64) -> Option<(u64, i32)> {
    let bits = v.abs().to_bits();
    let (biased, frac) = ((bits >> 52) as i32, bits & ((1u64 << 52) - 1));
    let (m, e) = if biased == 0 {
        (frac, -1074)
    } else {
        (frac | (1 << 52), biased - 1075)
    };
    if m == 0 {
        return None;
    }
    // 2 |v| = m_odd 2^twos must equal (2 d + 1) 5^q 2^q, 2 d + 1 odd: so q = twos, and
    // 2 d + 1 = m_odd 5^-q (q < 0) or m_odd / 5^q (q >= 0).
    let tz = m.trailing_zeros() as i32;
    let (m_odd, q) = (u128::from(m >> tz), e + 1 + tz);
    const MAX: u128 = 2 * 100_000_000_000_000_000; // 2 d + 1 for d below 10^17
    let odd = if q < 0 {
        if q < -40 {
            return None;
        }
        let mut x = m_odd;
        for _ in 0..-q {
            x *= 5;
            if x > MAX {
                return None;
            }
        }
        x
    } else {
        let mut x = m_odd;
        for _ in 0..q {
            if x % 5 != 0 {
                return None;
            }
            x /= 5;
        }
        x
    };
    let d = (odd - 1) / 2;
    (1_000_000_000_000_000..100_000_000_000_000_000)
        .contains(&d)
        .then_some((d as u64, q))
}

/// `v` as [`push_f64`] writes it.
pub fn fmt_f64(v: f64) -> String {
    let mut b = Vec::with_capacity(24);
    push_f64(&mut b, v);
    String::from_utf8(b).unwrap_or_default()
}

fn push_value(out: &mut Vec<u8>, v: Value) {
    match v {
        Real(x) => push_f64(out, x),
        Maybe(Some(x)) => push_f64(out, x),
        Maybe(None) => {}
        Count(n) => {
            let mut b = itoa::Buffer::new();
            out.extend_from_slice(b.format(n).as_bytes());
        }
        Text(s) => out.extend_from_slice(s.as_bytes()),
    }
}

/// Appends the CSV header line (the column names, comma-separated, `\n`-terminated).
pub fn push_header(out: &mut Vec<u8>) {
    for (i, c) in COLUMNS.iter().enumerate() {
        if i > 0 {
            out.push(b',');
        }
        out.extend_from_slice(c.name.as_bytes());
    }
    out.push(b'\n');
}

/// Appends `row` as one CSV line. No field needs quoting: numbers, and names made of letters,
/// digits and `-`.
pub fn push_row(out: &mut Vec<u8>, row: &TraceRow) {
    for (i, c) in COLUMNS.iter().enumerate() {
        if i > 0 {
            out.push(b',');
        }
        push_value(out, (c.value)(row));
    }
    out.push(b'\n');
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

/// Writes rows as CSV with a header line, each row straight into the writer (give it a
/// `BufWriter` for a file).
///
/// Many columns keep their value from one sample to the next (a clamped capacity, a constant
/// demand, the grade): a number whose bits are the last row's is copied from the last row's
/// text instead of being formatted again.
pub struct CsvRecorder<W: Write> {
    out: W,
    line: Vec<u8>,
    rows: u64,
    /// For each column, the bits of its last number and the text they gave (none before the
    /// first row).
    last: Vec<Option<(u64, [u8; 32], u8)>>,
}

impl<W: Write> CsvRecorder<W> {
    /// A recorder writing to `out`; writes the header at once.
    pub fn new(mut out: W) -> std::io::Result<Self> {
        let mut line = Vec::with_capacity(1024);
        push_header(&mut line);
        out.write_all(&line)?;
        Ok(Self {
            out,
            line,
            rows: 0,
            last: vec![None; COLUMNS.len()],
        })
    }

    /// Rows written so far.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Flushes and returns the writer.
    pub fn finish(mut self) -> std::io::Result<W> {
        self.out.flush()?;
        Ok(self.out)
    }
}

impl<W: Write> Recorder for CsvRecorder<W> {
    fn record(&mut self, row: &TraceRow) -> std::io::Result<()> {
        self.line.clear();
        for (i, (c, last)) in COLUMNS.iter().zip(&mut self.last).enumerate() {
            if i > 0 {
                self.line.push(b',');
            }
            let v = match (c.value)(row) {
                Real(x) | Maybe(Some(x)) => x,
                other => {
                    push_value(&mut self.line, other);
                    continue;
                }
            };
            match last {
                Some((bits, text, len)) if *bits == v.to_bits() => {
                    self.line.extend_from_slice(&text[..usize::from(*len)]);
                }
                _ => {
                    let start = self.line.len();
                    push_f64(&mut self.line, v);
                    let text = &self.line[start..];
                    let mut copy = [0; 32];
                    copy[..text.len()].copy_from_slice(text);
                    *last = Some((v.to_bits(), copy, text.len() as u8));
                }
            }
        }
        self.line.push(b'\n');
        self.rows += 1;
        self.out.write_all(&self.line)
    }
}

/// Passes every row to each of its recorders, in order.
pub struct Tee<'a>(pub Vec<&'a mut dyn Recorder>);

impl Recorder for Tee<'_> {
    fn record(&mut self, row: &TraceRow) -> std::io::Result<()> {
        for r in &mut self.0 {
            r.record(row)?;
        }
        Ok(())
    }
}

/// Passes on every `n`-th row (the samples at `t = 0, n T, 2 n T, ...`, `T` the controller
/// period): a recording period of `n` samples for long runs.
pub struct EveryNth<R> {
    inner: R,
    n: u64,
    seen: u64,
}

impl<R: Recorder> EveryNth<R> {
    /// Every `n`-th row to `inner` (`n = 1`: every row; 0 is taken as 1).
    pub fn new(inner: R, n: u64) -> Self {
        Self {
            inner,
            n: n.max(1),
            seen: 0,
        }
    }

    /// The recorder the rows went to.
    pub fn into_inner(self) -> R {
        self.inner
    }
}

impl<R: Recorder> Recorder for EveryNth<R> {
    fn record(&mut self, row: &TraceRow) -> std::io::Result<()> {
        let keep = self.seen.is_multiple_of(self.n);
        self.seen += 1;
        if keep { self.inner.record(row) } else { Ok(()) }
    }
}

impl<R: Recorder + ?Sized> Recorder for &mut R {
    fn record(&mut self, row: &TraceRow) -> std::io::Result<()> {
        (**self).record(row)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rust's own text, the reference [`push_f64`] must equal.
    fn std_text(v: f64) -> String {
        let a = v.abs();
        if v != 0.0 && !(1e-5..1e15).contains(&a) {
            format!("{v:e}")
        } else {
            format!("{v}")
        }
    }

    fn splitmix(x: &mut u64) -> u64 {
        *x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = *x;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    #[test]
    fn numbers_are_written_as_rust_writes_them() {
        // Random bit patterns, magnitudes of a trace, and exact binary fractions (where two
        // shortest candidates can tie).
        let mut x = 7;
        let mut ties = 0;
        for i in 0..400_000u64 {
            let z = splitmix(&mut x);
            let v = match i % 5 {
                0 => f64::from_bits(z),
                1 => (z as f64 / u64::MAX as f64 - 0.5) * 1e4,
                2 => (z >> 11) as f64 * 1e-3 * if z & 1 == 0 { 1.0 } else { -1.0 },
                3 => (z >> 11) as f64 * 2f64.powi(-((z % 80) as i32)),
                _ => (z >> 20) as f64 * 2f64.powi((z % 120) as i32 - 60),
            };
            let mut b = Vec::new();
            push_f64(&mut b, v);
            let want = std_text(v);
            assert_eq!(String::from_utf8(b).unwrap(), want, "{v:?}");
            let mut plain = zmij::Buffer::new();
            if plain.format(v).trim_end_matches(".0") != want && v.is_finite() && want.len() < 24 {
                ties += usize::from(!want.contains('e'));
            }
        }
        // The tie rule was exercised, not only the plain path.
        assert!(ties > 100, "{ties} ties");
        for v in [
            0.0,
            -0.0,
            1.0,
            -1.0,
            1e-5,
            9.999_999_999_999_999e-6,
            1e15,
            999_999_999_999_999.9,
            1e16,
            1.5e15,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MIN_POSITIVE,
            5e-324,
            f64::MAX,
            0.1,
            0.3,
            // Exact binary fractions halfway between two 17-digit candidates.
            2_397_453_438_244.0 + 1.0 / 32.0,
            -(8_825_915_273_981.0 + 1.0 / 16.0),
        ] {
            assert_eq!(fmt_f64(v), std_text(v), "{v:?}");
        }
    }

    #[test]
    fn every_column_has_a_unique_name_and_a_unit_or_a_reason_not_to() {
        let mut seen = std::collections::BTreeSet::new();
        for c in COLUMNS {
            assert!(seen.insert(c.name), "{} twice", c.name);
            assert!(!c.doc.is_empty(), "{} has no description", c.name);
            match c.kind {
                Kind::Real => assert!(!c.unit.is_empty(), "{} has no unit", c.name),
                Kind::Count | Kind::Text(_) => assert!(c.unit.is_empty(), "{}", c.name),
            }
        }
        assert_eq!(NUMBERS, COLUMNS.iter().filter(|c| c.is_real()).count());
    }

    #[test]
    fn a_text_column_s_names_are_distinct_and_none_needs_quoting() {
        for c in COLUMNS {
            if let Kind::Text(vocabulary) = c.kind {
                let words = vocabulary(&[]);
                let distinct: std::collections::BTreeSet<_> = words.iter().collect();
                assert_eq!(distinct.len(), words.len(), "{}: a name twice", c.name);
                for w in words {
                    assert!(
                        w.chars().all(|ch| ch.is_ascii_alphanumeric() || ch == '-'),
                        "{}: {w:?}",
                        c.name
                    );
                }
            }
        }
    }
}
