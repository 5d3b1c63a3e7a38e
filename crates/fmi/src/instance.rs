//! One FMU instance, in safe Rust: its variables' values, the FMI 2.0 state machine, and the
//! stepping of the closed loop or the controller alone. The C shim (`crates/fmu`) only
//! converts pointers and forwards messages to the importer's logger.
//!
//! States follow the FMI 2.0 co-simulation state machine: `Instantiated` (parameters and
//! inputs may be set) → `fmi2EnterInitializationMode` (which checks every parameter by
//! building the scenario, and refuses with the scenario's own message naming the field, the
//! value and the allowed range) → `Initialization` → `fmi2ExitInitializationMode` → `Step`
//! → `fmi2Terminate` → `Terminated`. A call in the wrong state, a non-finite or out-of-range
//! value, or an unknown value reference is refused with [`Refused`] and changes nothing. A run
//! that cannot go on (the integrator fails) puts the instance in `Failed`, from which only
//! `fmi2Reset` and `fmi2FreeInstance` lead out.

use crate::engine::{Engine, Inputs, RunError, Stepper};
use crate::vars::{Causality, Role, Type, Var, Variant, variables};
use powershift_control::{Controller, Demand, Measurement};
use powershift_plant::{FIELDS, Gear, State};
use powershift_sim::Scenario;
use powershift_sim::recorder::TraceRow;
use powershift_sim::run::{AnyController, build_controller};
use powershift_sim::scenario::ControllerKind;
use powershift_sim::sensors::Readings;
use powershift_sim::session::Session;

/// Why a call was refused: the message for the importer's log.
#[derive(Debug, Clone, PartialEq)]
pub struct Refused(pub String);

impl std::fmt::Display for Refused {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Refused {}

/// The state of an instance in the FMI 2.0 co-simulation state machine.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// After `fmi2Instantiate` or `fmi2Reset`.
    Instantiated,
    /// Between `fmi2EnterInitializationMode` and `fmi2ExitInitializationMode`.
    Initialization,
    /// Stepping.
    Step,
    /// After `fmi2Terminate`.
    Terminated,
    /// The run could not go on.
    Failed,
}

fn gear_of(code: i32) -> Option<Gear> {
    Gear::from_number(i64::from(code))
}

fn demand_of(i: &Inputs) -> Demand {
    Demand {
        drive_torque_nm: i.demand_nm,
        target_gear: gear_of(i.target_gear),
    }
}

/// The closed loop: not started yet, or a running session.
#[derive(Debug, Clone)]
pub enum ClosedLoop {
    /// Before the first sample.
    Fresh(Box<Scenario>),
    /// Running.
    Running(Box<Session<AnyController>>, f64, Box<Readings>),
}

impl Stepper for ClosedLoop {
    fn control(&mut self, t_s: f64, inputs: &Inputs) -> Result<TraceRow, RunError> {
        let d = demand_of(inputs);
        let mut row = match self {
            ClosedLoop::Fresh(sc) => {
                let mut sc = (**sc).clone();
                sc.road.grade_percent = inputs.grade_percent;
                let ctrl = build_controller(&sc)?;
                // The scenario's pickups read the machine for the controller, as in a run.
                let mut readings = Readings::new(&sc.sensors, &sc.machine);
                let mut sense = |t: f64, x: &State| readings.read(t, x);
                let (s, row) = Session::start(&sc, ctrl, &d, &mut sense)?;
                *self = ClosedLoop::Running(
                    Box::new(s),
                    sc.road.rolling_resistance,
                    Box::new(readings),
                );
                row
            }
            ClosedLoop::Running(s, rolling, readings) => {
                s.set_road(powershift_plant::Road {
                    grade_percent: inputs.grade_percent,
                    rolling_resistance: *rolling,
                });
                s.control(&d, &mut |t, x| readings.read(t, x))?
            }
        };
        row.t_s = t_s;
        Ok(row)
    }

    fn integrate(&mut self) -> Result<(), RunError> {
        match self {
            ClosedLoop::Running(s, _, _) => Ok(s.integrate()?),
            ClosedLoop::Fresh(_) => Err(RunError::Internal("the closed loop has not started")),
        }
    }
}

/// The controller alone.
#[derive(Debug, Clone)]
pub struct ControllerOnly(pub AnyController);

impl Stepper for ControllerOnly {
    fn control(&mut self, t_s: f64, i: &Inputs) -> Result<TraceRow, RunError> {
        let m = Measurement {
            t_s,
            omega_m_rad_s: i.omega_m_rad_s,
            omega_v_rad_s: i.omega_v_rad_s,
        };
        let (cmd, tel) = self.0.step(&m, &demand_of(i));
        Ok(TraceRow {
            t_s,
            gear: tel.gear.number(),
            phase: tel.phase,
            reason: tel.reason,
            omega_m_rad_s: i.omega_m_rad_s,
            omega_v_rad_s: i.omega_v_rad_s,
            slip_rad_s: [0.0; 2],
            slip_rate_rad_s2: [0.0; 2],
            motor_torque_cmd_nm: cmd.motor_torque_nm,
            motor_torque_nm: 0.0,
            capacity_cmd_nm: cmd.capacity_nm,
            capacity_nm: [0.0; 2],
            clutch_torque_nm: [0.0; 2],
            locked: [false; 2],
            drive_torque_nm: 0.0,
            drive_torque_demand_nm: i.demand_nm,
            resistance_torque_nm: 0.0,
            vehicle_speed_m_s: 0.0,
            vehicle_accel_m_s2: 0.0,
            friction_energy_j: 0.0,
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
            brake_torque_nm: 0.0,
            shaft: None,
            measured_rad_s: [i.omega_m_rad_s, i.omega_v_rad_s],
            measured_slip_rad_s: [0.0; 2],
            estimate: tel.estimate,
        })
    }

    fn integrate(&mut self) -> Result<(), RunError> {
        Ok(())
    }
}

// One run per instance, stepped in place: boxing the larger variant would buy nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
enum Run {
    Closed(Engine<ClosedLoop>),
    Ctrl(Engine<ControllerOnly>),
}

/// One instance.
#[derive(Debug, Clone)]
pub struct Instance {
    variant: Variant,
    vars: Vec<Var>,
    values: Vec<f64>,
    start_values: Vec<f64>,
    text: String,
    mode: Mode,
    start_time_s: f64,
    run: Option<Run>,
}

impl Instance {
    /// An instance of `variant` whose defaults are the scenario `text` (the FMU's
    /// `resources/scenario.toml`).
    pub fn new(variant: Variant, text: &str) -> Result<Instance, Refused> {
        Self::from_source(variant, text, "resources/scenario.toml")
    }

    /// An instance of `variant` whose defaults are the scenario `text`, which refusals name as
    /// `source` (the user's file when `powershift fmu` packs one).
    pub fn from_source(variant: Variant, text: &str, source: &str) -> Result<Instance, Refused> {
        let sc = Scenario::from_toml_str(text, "fmu", &[])
            .map_err(|e| Refused(format!("{source}: {e}")))?;
        if sc.controller.kind != ControllerKind::Paper {
            return Err(Refused(format!(
                "{source}: the FMU carries the paper's controller (controller.kind = \"paper\"), \
                 this scenario's is {:?}; pass --set controller.kind=paper, or another --scenario",
                sc.controller.kind.name()
            )));
        }
        // What the FMU cannot carry is refused, not dropped: a scenario's faults, driver or
        // grade table would otherwise silently not happen.
        let not_carried = [
            (
                !sc.faults.is_empty(),
                "[[faults]] (inject sensor faults through the measured-speed inputs of the controller-only FMU)",
            ),
            (sc.driver.is_some(), "[driver] (the demand is an input)"),
            (
                sc.grade_profile.is_some(),
                "a grade table (the grade is an input)",
            ),
        ];
        if let Some((_, what)) = not_carried.iter().find(|(present, _)| *present) {
            return Err(Refused(format!("{source}: the FMU does not carry {what}")));
        }
        let vars = variables(variant);
        let values: Vec<f64> = vars.iter().map(|v| start_value(v, &sc)).collect();
        Ok(Instance {
            variant,
            start_values: values.clone(),
            values,
            vars,
            text: text.to_string(),
            mode: Mode::Instantiated,
            start_time_s: 0.0,
            run: None,
        })
    }

    /// The variant.
    pub fn variant(&self) -> Variant {
        self.variant
    }
    /// The variables, in value-reference order.
    pub fn vars(&self) -> &[Var] {
        &self.vars
    }
    /// The start values, in value-reference order.
    pub fn start_values(&self) -> &[f64] {
        &self.start_values
    }
    /// The present state.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    fn var(&self, vr: u32, ty: Type) -> Result<(usize, &Var), Refused> {
        let i = vr as usize;
        match self.vars.get(i) {
            Some(v) if v.ty == ty => Ok((i, v)),
            Some(v) => Err(Refused(format!(
                "value reference {vr} is {} of type {:?}, not {ty:?}",
                v.name, v.ty
            ))),
            None => Err(Refused(format!(
                "value reference {vr} does not exist (0..{})",
                self.vars.len()
            ))),
        }
    }

    /// `fmi2SetReal` / `fmi2SetInteger` of one variable.
    pub fn set(&mut self, vr: u32, ty: Type, value: f64) -> Result<(), Refused> {
        let mode = self.mode;
        let (i, v) = self.var(vr, ty)?;
        match v.causality {
            Causality::Output => return Err(Refused(format!("{} is an output", v.name))),
            Causality::Parameter if !matches!(mode, Mode::Instantiated | Mode::Initialization) => {
                return Err(Refused(format!(
                    "{} is a fixed parameter: set it before fmi2ExitInitializationMode",
                    v.name
                )));
            }
            _ if matches!(mode, Mode::Terminated | Mode::Failed) => {
                return Err(Refused(format!(
                    "{} cannot be set after the run ended",
                    v.name
                )));
            }
            _ => {}
        }
        // A measured speed of the controller alone goes to the controller as it is, NaN
        // included: the controller's own plausibility checks are the documented reaction
        // (a latched sensor fault, `fault-motor-speed-sensor`), and a sensor fault can be
        // injected this way.
        let measured = matches!(v.role, Role::OmegaM | Role::OmegaV);
        if measured && !value.is_finite() {
            self.values[i] = value;
            return Ok(());
        }
        if !value.is_finite() {
            return Err(Refused(format!(
                "{} = {value}: not a finite number; the value is left at {}",
                v.name, self.values[i]
            )));
        }
        if v.causality == Causality::Input
            && let Some(r) = v.range
            && !r.contains(value)
        {
            return Err(Refused(format!(
                "{} = {value} is outside its range {r}; the value is left at {}",
                v.name, self.values[i]
            )));
        }
        self.values[i] = value;
        Ok(())
    }

    /// `fmi2GetReal` / `fmi2GetInteger` of one variable.
    pub fn get(&mut self, vr: u32, ty: Type) -> Result<f64, Refused> {
        let (i, v) = self.var(vr, ty)?;
        let Role::Trace(f) = v.role else {
            return Ok(self.values[i]);
        };
        let name = v.name.clone();
        if self.mode == Mode::Initialization {
            // Initial outputs (they are InitialUnknowns): those of the first sample with the
            // parameters and inputs as they are now, from a copy, so that parameters and
            // inputs may still change before fmi2ExitInitializationMode.
            let mut c = self.clone();
            c.exit_initialization()?;
            return c.get(vr, ty);
        }
        let inputs = self.inputs();
        let row = match &mut self.run {
            Some(Run::Closed(e)) => e.row(&inputs),
            Some(Run::Ctrl(e)) => e.row(&inputs),
            None => {
                return Err(Refused(format!(
                    "{name} is an output: it is available after fmi2ExitInitializationMode"
                )));
            }
        };
        match row {
            Ok(r) => Ok(f(&r)),
            Err(e) => {
                self.mode = Mode::Failed;
                Err(Refused(format!("the run cannot go on: {e}")))
            }
        }
    }

    fn inputs(&self) -> Inputs {
        let mut i = Inputs::default();
        for (v, x) in self.vars.iter().zip(&self.values) {
            match v.role {
                Role::Demand => i.demand_nm = *x,
                Role::TargetGear => i.target_gear = *x as i32,
                Role::Grade => i.grade_percent = *x,
                Role::OmegaM => i.omega_m_rad_s = *x,
                Role::OmegaV => i.omega_v_rad_s = *x,
                _ => {}
            }
        }
        i
    }

    /// The scenario of the present parameters: the FMU's scenario with each parameter applied
    /// as `--set`, so that it is checked exactly as a scenario file is.
    pub fn scenario(&self) -> Result<Scenario, Refused> {
        // The two gain errors are one scenario key, an array; given only when one is not 0,
        // so that a scenario of another kind of controller is not refused for them.
        let param = |k: &str| {
            self.vars
                .iter()
                .zip(&self.values)
                .find(|(v, _)| matches!(v.role, Role::Setting(s) if s == k))
                .map_or(0.0, |(_, x)| *x)
        };
        let gain_error = [
            param("controller.gain_error_1"),
            param("controller.gain_error_2"),
        ];
        let mut sets: Vec<String> = self
            .vars
            .iter()
            .zip(&self.values)
            .filter_map(|(v, x)| match (v.role, v.ty) {
                (Role::Setting("controller.gain_error_1" | "controller.gain_error_2"), _) => None,
                (Role::Setting("controller.engagement"), _) => None,
                // The scalars go with their maps (`map_vars::sets`).
                (Role::Setting("controller.gamma_21" | "controller.gamma_22"), _) => None,
                (Role::Machine(name), _) => Some(format!("machine.{name}={x:?}")),
                (Role::Setting(key), Type::Integer) => Some(format!("{key}={}", *x as i64)),
                (Role::Setting(key), Type::Real) => Some(format!("{key}={x:?}")),
                _ => None,
            })
            .collect();
        let map_param = |e| {
            self.vars
                .iter()
                .zip(&self.values)
                .find(|(v, _)| matches!(v.role, Role::Map(m) if m == e))
                .map_or(0.0, |(_, x)| *x)
        };
        sets.extend(crate::map_vars::sets(map_param, param));
        if gain_error != [0.0; 2] {
            sets.push(format!(
                "controller.gain_error=[{:?}, {:?}]",
                gain_error[0], gain_error[1]
            ));
        }
        // The engagement is a name in a scenario; given only when not the default, for the same
        // reason. A code out of range is refused by the scenario's own check of the name.
        let engagement = param("controller.engagement");
        if engagement != 0.0 {
            let name = match engagement as i64 {
                1 => "landing".to_string(),
                n => format!("code {n}"),
            };
            sets.push(format!("controller.engagement={name:?}"));
        }
        Scenario::from_toml_str(&self.text, "fmu", &sets).map_err(|e| Refused(e.to_string()))
    }

    /// `fmi2SetupExperiment`: the start time.
    pub fn setup_experiment(&mut self, start_time_s: f64) -> Result<(), Refused> {
        self.expect(Mode::Instantiated, "fmi2SetupExperiment")?;
        if !start_time_s.is_finite() {
            return Err(Refused(format!("startTime = {start_time_s} is not finite")));
        }
        self.start_time_s = start_time_s;
        Ok(())
    }

    fn expect(&self, mode: Mode, call: &str) -> Result<(), Refused> {
        if self.mode == mode {
            Ok(())
        } else {
            Err(Refused(format!(
                "{call} is not allowed in state {:?} (it needs {mode:?})",
                self.mode
            )))
        }
    }

    /// `fmi2EnterInitializationMode`: checks every parameter.
    pub fn enter_initialization(&mut self) -> Result<(), Refused> {
        self.expect(Mode::Instantiated, "fmi2EnterInitializationMode")?;
        let sc = self.scenario()?;
        if self.variant == Variant::ControllerOnly
            && !Engine::<ControllerOnly>::aligned(0.0, sc.controller.period_s, self.start_time_s)
        {
            return Err(Refused(format!(
                "startTime = {} is not a multiple of controller.period_s = {}: the controller \
                 samples at k * period",
                self.start_time_s, sc.controller.period_s
            )));
        }
        self.mode = Mode::Initialization;
        Ok(())
    }

    /// `fmi2ExitInitializationMode`: builds the run; the first sample is computed when its
    /// outputs are read or the first step is taken, with the inputs set by then.
    pub fn exit_initialization(&mut self) -> Result<(), Refused> {
        self.expect(Mode::Initialization, "fmi2ExitInitializationMode")?;
        let sc = self.scenario()?;
        let period = sc.controller.period_s;
        let t0 = self.start_time_s;
        self.run = Some(match self.variant {
            Variant::ClosedLoop => {
                Run::Closed(Engine::new(ClosedLoop::Fresh(Box::new(sc)), t0, period, t0))
            }
            Variant::ControllerOnly => {
                let ctrl = build_controller(&sc).map_err(|e| Refused(e.to_string()))?;
                Run::Ctrl(Engine::new(ControllerOnly(ctrl), 0.0, period, t0))
            }
        });
        self.mode = Mode::Step;
        Ok(())
    }

    /// `fmi2DoStep(t, h)`.
    pub fn do_step(&mut self, t_s: f64, h_s: f64) -> Result<(), Refused> {
        self.expect(Mode::Step, "fmi2DoStep")?;
        if !(h_s.is_finite() && h_s > 0.0) {
            return Err(Refused(format!(
                "communicationStepSize = {h_s}: it must be a finite number above 0"
            )));
        }
        let inputs = self.inputs();
        let r = match &mut self.run {
            Some(Run::Closed(e)) => step(e, t_s, h_s, &inputs),
            Some(Run::Ctrl(e)) => step(e, t_s, h_s, &inputs),
            None => Err(Refused("internal: no run".into())),
        };
        if let Err(Refused(m)) = &r
            && m.starts_with("the run cannot go on")
        {
            self.mode = Mode::Failed;
        }
        r
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> Result<(), Refused> {
        if matches!(self.mode, Mode::Step | Mode::Failed) {
            self.mode = Mode::Terminated;
            Ok(())
        } else {
            self.expect(Mode::Step, "fmi2Terminate")
        }
    }

    /// `fmi2Reset`: back to the state after instantiation, with the start values.
    pub fn reset(&mut self) {
        self.values = self.start_values.clone();
        self.mode = Mode::Instantiated;
        self.start_time_s = 0.0;
        self.run = None;
    }
}

fn step<S: Stepper>(e: &mut Engine<S>, t_s: f64, h_s: f64, inputs: &Inputs) -> Result<(), Refused> {
    let now = e.time_s();
    if (t_s - now).abs() > 1e-9 * now.abs().max(h_s).max(1.0) {
        return Err(Refused(format!(
            "currentCommunicationPoint = {t_s}, but the instance is at {now}"
        )));
    }
    e.step(h_s, inputs)
        .map_err(|m| Refused(format!("the run cannot go on: {m}")))
}

fn start_value(v: &Var, sc: &Scenario) -> f64 {
    match v.role {
        Role::Machine(name) => FIELDS
            .iter()
            .find(|f| f.name == name)
            .map_or(f64::NAN, |f| (f.get)(&sc.machine)),
        Role::Setting(key) => match key {
            "controller.gamma_21" => sc.controller.gamma_21,
            "controller.gamma_22" => sc.controller.gamma_22,
            "controller.period_s" => sc.controller.period_s,
            "controller.gain_error_1" => sc.controller.gain_error[0],
            "controller.gain_error_2" => sc.controller.gain_error[1],
            "controller.engagement" => match sc.controller.engagement {
                powershift_control::landing::Engagement::Paper => 0.0,
                powershift_control::landing::Engagement::Landing => 1.0,
            },
            "start.gear" => f64::from(sc.start_gear.number()),
            "start.speed_m_s" => sc.start_speed_m_s,
            "road.rolling_resistance" => sc.road.rolling_resistance,
            "sim.max_step_s" => sc.max_step_s,
            _ => f64::NAN,
        },
        Role::Demand => sc.demand.value(0.0),
        Role::Grade => sc.road.grade_percent,
        Role::Map(mv) => crate::map_vars::start_value(mv, sc),
        Role::TargetGear | Role::OmegaM | Role::OmegaV | Role::Trace(_) => 0.0,
    }
}
