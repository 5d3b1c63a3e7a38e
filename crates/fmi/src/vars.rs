//! The FMU's variables: one table per variant, from which both `modelDescription.xml` and the
//! instance's get/set are made, so that the two cannot disagree.
//!
//! Value references are the variables' positions in their table. Parameters are the machine
//! (every field of [`powershift_plant::FIELDS`]), the calibration Γ2,1 and Γ2,2, the controller
//! period and, for the closed loop, the start conditions and the rolling resistance; their
//! start values are those of the scenario the FMU was built from (`resources/scenario.toml`).

use powershift_control::{Phase, Reason};
use powershift_plant::{FIELDS, Range};
use powershift_sim::recorder::TraceRow;

/// Which FMU.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variant {
    /// Plant and controller: demand, shift request and grade in, every trace signal out.
    ClosedLoop,
    /// The controller alone: measured speeds, demand and shift request in, commands out.
    ControllerOnly,
}

impl Variant {
    /// The model identifier: the name of the shared library and of the FMU.
    pub fn model_identifier(self) -> &'static str {
        match self {
            Variant::ClosedLoop => "powershift_closed_loop",
            Variant::ControllerOnly => "powershift_controller",
        }
    }
    /// The GUID `fmi2Instantiate` checks; it also tells one variant from the other, since both
    /// FMUs carry the same library.
    pub fn guid(self) -> &'static str {
        match self {
            Variant::ClosedLoop => "{8f1d6c1e-3b0a-4c55-9a55-70e8c2d1a001}",
            Variant::ControllerOnly => "{8f1d6c1e-3b0a-4c55-9a55-70e8c2d1a002}",
        }
    }
    /// The variant of a GUID.
    pub fn of_guid(guid: &str) -> Option<Variant> {
        [Variant::ClosedLoop, Variant::ControllerOnly]
            .into_iter()
            .find(|v| v.guid() == guid)
    }
}

/// FMI type of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Type {
    /// `fmi2Real`.
    Real,
    /// `fmi2Integer`.
    Integer,
}

/// FMI causality.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    /// Fixed parameter: set before initialisation ends.
    Parameter,
    /// Input, held between communication points.
    Input,
    /// Output.
    Output,
}

/// Where a variable's value comes from or goes to.
#[derive(Debug, Clone, Copy)]
pub enum Role {
    /// A scenario key, applied as `--set KEY=VALUE` when the instance is initialised.
    Setting(&'static str),
    /// A machine field (the scenario key `machine.NAME`).
    Machine(&'static str),
    /// The drive-torque demand input \[N·m\].
    Demand,
    /// The target gear input: 0 for no request, 1 or 2.
    TargetGear,
    /// The grade input \[%\].
    Grade,
    /// The measured motor speed input \[rad/s\].
    OmegaM,
    /// The measured output speed input, referred to the wheels \[rad/s\].
    OmegaV,
    /// An output read from the present [`TraceRow`].
    Trace(fn(&TraceRow) -> f64),
    /// An entry of a calibration map ([`crate::map_vars`]).
    Map(crate::map_vars::MapVar),
}

/// One variable.
#[derive(Debug, Clone)]
pub struct Var {
    /// Name in `modelDescription.xml`.
    pub name: String,
    /// FMI type.
    pub ty: Type,
    /// FMI causality.
    pub causality: Causality,
    /// SI unit, or `""`.
    pub unit: &'static str,
    /// Allowed values (inclusive bounds go to `min`/`max`; the description says which are
    /// open).
    pub range: Option<Range>,
    /// What it is.
    pub description: String,
    /// Its role.
    pub role: Role,
}

fn setting(name: &'static str, ty: Type, unit: &'static str, range: Range, doc: &str) -> Var {
    Var {
        name: name.to_string(),
        ty,
        causality: Causality::Parameter,
        unit,
        range: Some(range),
        description: doc.to_string(),
        role: Role::Setting(name),
    }
}

fn input(name: &str, ty: Type, unit: &'static str, range: Range, doc: &str, role: Role) -> Var {
    Var {
        name: name.to_string(),
        ty,
        causality: Causality::Input,
        unit,
        range: Some(range),
        description: doc.to_string(),
        role,
    }
}

fn output(name: &str, ty: Type, unit: &'static str, doc: &str, f: fn(&TraceRow) -> f64) -> Var {
    Var {
        name: name.to_string(),
        ty,
        causality: Causality::Output,
        unit,
        range: None,
        description: doc.to_string(),
        role: Role::Trace(f),
    }
}

/// The table of phase codes, for descriptions and docs: `code=name` pairs.
pub fn phase_table() -> String {
    Phase::ALL
        .iter()
        .map(|p| format!("{}={}", p.code(), p.name()))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The table of reason codes: `code=name` pairs (`(none)`: nothing to say).
pub fn reason_table() -> String {
    Reason::ALL
        .iter()
        .map(|r| match r.name() {
            "" => format!("{}=(none)", r.code()),
            n => format!("{}={n}", r.code()),
        })
        .collect::<Vec<_>>()
        .join(", ")
}

fn phase_code(r: &TraceRow) -> f64 {
    f64::from(r.phase.code())
}

fn reason_code(r: &TraceRow) -> f64 {
    f64::from(r.reason.code())
}

/// Name, unit, description and accessor of an output.
type OutputSpec = (
    &'static str,
    &'static str,
    &'static str,
    fn(&TraceRow) -> f64,
);

/// The parameters both variants share: the machine, the calibration and the period.
fn common_parameters() -> Vec<Var> {
    let mut v: Vec<Var> = FIELDS
        .iter()
        .map(|f| Var {
            name: format!("machine.{}", f.name),
            ty: Type::Real,
            causality: Causality::Parameter,
            unit: f.unit,
            range: Some(f.range),
            description: format!("{} (allowed {})", f.doc, f.range),
            role: Role::Machine(f.name),
        })
        .collect();
    v.push(setting(
        "controller.gamma_21",
        Type::Real,
        "rad/s2",
        powershift_control::paper::GAMMA_21_RANGE,
        "calibration Γ2,1: slip-rate target of the downshift's first clutch [1, 200]",
    ));
    v.push(setting(
        "controller.gamma_22",
        Type::Real,
        "rad/s2",
        powershift_control::paper::GAMMA_22_RANGE,
        "calibration Γ2,2: slip-rate target at lock-up of the oncoming clutch [-200, -1]",
    ));
    v.extend(crate::map_vars::map_parameters().into_iter().map(|p| Var {
        name: p.name,
        ty: if p.integer { Type::Integer } else { Type::Real },
        causality: Causality::Parameter,
        unit: p.unit,
        range: p.range,
        description: p.description,
        role: Role::Map(p.entry),
    }));
    for (name, k) in [
        ("controller.gain_error_1", 1),
        ("controller.gain_error_2", 2),
    ] {
        v.push(setting(
            name,
            Type::Real,
            "",
            powershift_control::adaptation::GAIN_ERROR_RANGE,
            &format!(
                "clutch {k}'s friction-gain error learnt before, what a TCU keeps in non-volatile memory \
                 (the C ABI's ps_controller_adapted reads it after a run) [-0.5, 0.5]"
            ),
        ));
    }
    v.push(setting(
        "controller.period_s",
        Type::Real,
        "s",
        powershift_sim::scenario::PERIOD_RANGE,
        "controller period: the FMU steps its controller at multiples of it [1e-4, 0.1]",
    ));
    v.push(setting(
        "controller.engagement",
        Type::Integer,
        "",
        Range::closed(0.0, 1.0),
        "the inertia phases' law: 0 the paper's, 1 the landing (a bang of the motor, then a planned landing at Γ2,2)",
    ));
    v.push(setting(
        "start.gear",
        Type::Integer,
        "",
        Range::closed(1.0, 2.0),
        "gear engaged at the start, 1 or 2",
    ));
    v
}

/// The variables of `variant`, in value-reference order.
pub fn variables(variant: Variant) -> Vec<Var> {
    let mut v = common_parameters();
    let demand = || {
        input(
            "drive_torque_demand_nm",
            Type::Real,
            "N.m",
            powershift_sim::scenario::DEMAND_RANGE,
            "drive-torque demand at the wheels T_d*",
            Role::Demand,
        )
    };
    let target = || {
        input(
            "target_gear",
            Type::Integer,
            "",
            Range::closed(0.0, 2.0),
            "shift request: the gear wanted, 1 or 2; 0 keeps the present gear",
            Role::TargetGear,
        )
    };
    let phase = || {
        output(
            "phase",
            Type::Integer,
            "",
            &format!("controller phase code: {}", phase_table()),
            phase_code,
        )
    };
    let reason = || {
        output(
            "reason",
            Type::Integer,
            "",
            &format!("controller reason code: {}", reason_table()),
            reason_code,
        )
    };
    let gear = || {
        output(
            "gear",
            Type::Integer,
            "",
            "gear the controller considers engaged",
            |r| f64::from(r.gear),
        )
    };
    let brake_cmd = || {
        output(
            "brake_cmd_nm",
            Type::Real,
            "N.m",
            "service brake command, a torque capacity at the wheels",
            |r| r.brake_cmd_nm,
        )
    };
    match variant {
        Variant::ClosedLoop => {
            v.push(setting(
                "start.speed_m_s",
                Type::Real,
                "m/s",
                powershift_sim::scenario::SPEED_RANGE,
                "vehicle speed at the start [-20, 60]",
            ));
            v.push(setting(
                "road.rolling_resistance",
                Type::Real,
                "1",
                powershift_plant::road::ROLLING_RANGE,
                "rolling resistance coefficient f_r [0, 1]",
            ));
            v.push(setting(
                "sim.max_step_s",
                Type::Real,
                "s",
                Range::closed(1e-7, powershift_sim::scenario::PERIOD_RANGE.hi),
                "largest integrator step inside a controller period [1e-7, controller.period_s]",
            ));
            v.push(demand());
            v.push(target());
            v.push(input(
                "grade_percent",
                Type::Real,
                "%",
                powershift_plant::road::GRADE_RANGE,
                "road grade, 100 tan(alpha), uphill positive [-100, 100]",
                Role::Grade,
            ));
            v.push(output(
                "t_s",
                Type::Real,
                "s",
                "time of the last controller sample",
                |r| r.t_s,
            ));
            v.push(gear());
            v.push(phase());
            let reals: [OutputSpec; 18] = [
                ("omega_m_rad_s", "rad/s", "motor speed", |r| r.omega_m_rad_s),
                ("omega_v_rad_s", "rad/s", "wheel speed", |r| r.omega_v_rad_s),
                ("slip1_rad_s", "rad/s", "slip of clutch 1", |r| {
                    r.slip_rad_s[0]
                }),
                ("slip2_rad_s", "rad/s", "slip of clutch 2", |r| {
                    r.slip_rad_s[1]
                }),
                ("motor_torque_cmd_nm", "N.m", "motor torque command", |r| {
                    r.motor_torque_cmd_nm
                }),
                ("motor_torque_nm", "N.m", "motor torque delivered", |r| {
                    r.motor_torque_nm
                }),
                (
                    "clutch1_capacity_cmd_nm",
                    "N.m",
                    "clutch 1 capacity command",
                    |r| r.capacity_cmd_nm[0],
                ),
                (
                    "clutch2_capacity_cmd_nm",
                    "N.m",
                    "clutch 2 capacity command",
                    |r| r.capacity_cmd_nm[1],
                ),
                ("clutch1_capacity_nm", "N.m", "clutch 1 capacity", |r| {
                    r.capacity_nm[0]
                }),
                ("clutch2_capacity_nm", "N.m", "clutch 2 capacity", |r| {
                    r.capacity_nm[1]
                }),
                ("clutch1_torque_nm", "N.m", "clutch 1 torque", |r| {
                    r.clutch_torque_nm[0]
                }),
                ("clutch2_torque_nm", "N.m", "clutch 2 torque", |r| {
                    r.clutch_torque_nm[1]
                }),
                (
                    "drive_torque_nm",
                    "N.m",
                    "drive torque at the wheels",
                    |r| r.drive_torque_nm,
                ),
                (
                    "resistance_torque_nm",
                    "N.m",
                    "resistance at the wheels",
                    |r| r.resistance_torque_nm,
                ),
                ("vehicle_speed_m_s", "m/s", "vehicle speed", |r| {
                    r.vehicle_speed_m_s
                }),
                ("vehicle_accel_m_s2", "m/s2", "vehicle acceleration", |r| {
                    r.vehicle_accel_m_s2
                }),
                (
                    "friction_energy_j",
                    "J",
                    "clutch heat of both clutches since the start",
                    |r| r.friction_energy_j,
                ),
                (
                    "demand_tracked_nm",
                    "N.m",
                    "drive torque the controller tracks after its limits",
                    |r| r.demand_tracked_nm,
                ),
            ];
            for (name, unit, doc, f) in reals {
                v.push(output(name, Type::Real, unit, doc, f));
            }
            v.push(output(
                "clutch1_locked",
                Type::Integer,
                "",
                "1 while clutch 1 sticks",
                |r| f64::from(u8::from(r.locked[0])),
            ));
            v.push(output(
                "clutch2_locked",
                Type::Integer,
                "",
                "1 while clutch 2 sticks",
                |r| f64::from(u8::from(r.locked[1])),
            ));
            v.push(reason());
            v.push(brake_cmd());
            v.push(output(
                "brake_torque_nm",
                Type::Real,
                "N.m",
                "service brake torque at the wheels, opposing forward motion positive",
                |r| r.brake_torque_nm,
            ));
        }
        Variant::ControllerOnly => {
            v.push(input(
                "omega_m_rad_s",
                Type::Real,
                "rad/s",
                Range::closed(-1e4, 1e4),
                "measured motor speed",
                Role::OmegaM,
            ));
            v.push(input(
                "omega_v_rad_s",
                Type::Real,
                "rad/s",
                Range::closed(-1e4, 1e4),
                "measured output speed referred to the wheels (output shaft speed / i_final)",
                Role::OmegaV,
            ));
            v.push(demand());
            v.push(target());
            v.push(output(
                "motor_torque_cmd_nm",
                Type::Real,
                "N.m",
                "motor torque command",
                |r| r.motor_torque_cmd_nm,
            ));
            v.push(output(
                "clutch1_capacity_cmd_nm",
                Type::Real,
                "N.m",
                "clutch 1 capacity command",
                |r| r.capacity_cmd_nm[0],
            ));
            v.push(output(
                "clutch2_capacity_cmd_nm",
                Type::Real,
                "N.m",
                "clutch 2 capacity command",
                |r| r.capacity_cmd_nm[1],
            ));
            v.push(output(
                "demand_tracked_nm",
                Type::Real,
                "N.m",
                "drive torque the controller tracks after its limits",
                |r| r.demand_tracked_nm,
            ));
            v.push(output(
                "t_s",
                Type::Real,
                "s",
                "time of the last controller sample",
                |r| r.t_s,
            ));
            v.push(gear());
            v.push(phase());
            v.push(reason());
            v.push(brake_cmd());
        }
    }
    v
}
