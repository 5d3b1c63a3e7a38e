//! The drivetrain as a hybrid system with an FMI-shaped face.
//!
//! Continuous state ([`State`]): motor speed, wheel speed, the running energy books (notes
//! section 2) and, for a compliant driveline ([`crate::compliant`]), the gear side's speed,
//! the shaft's twist and the damper's heat. Discrete state: the [`Modes`] of the three friction contacts. Inputs:
//! the actuator commands, held constant between controller samples ([`Plant::apply_command`]).
//!
//! The face follows FMI 2.0 Model Exchange:
//! * [`HybridSystem::derivatives`]: `dx/dt` in the present mode;
//! * [`HybridSystem::event_indicators`]: one function per contact that stays `>= 0` while the
//!   mode is consistent and turns negative when it is not (a slip crossing zero, a stuck
//!   clutch asked for more than its capacity, the vehicle stopping or breaking loose, the
//!   power through the final drive changing direction);
//! * [`HybridSystem::event_update`]: the new consistent mode at an event.
//!
//! Lock-up follows the Filippov rule of the notes: at `s = 0` a clutch sticks if the torque
//! it must carry fits its static capacity; that is also exactly the case in which the slipping
//! dynamics on both sides of `s = 0` point back toward zero. Among the consistent modes the
//! one with the most sticking contacts is taken, and the choice is deterministic.

use crate::actuator::FirstOrderLag;
use crate::compliant::{self, ShaftState};
use crate::dynamics::{self, Driveline, Inputs, Solution};
use crate::modes::{ClutchMode, Dir, Modes, VehicleMode};
use crate::params::{Gear, MachineParams, ParamError};
use crate::road::{Resistance, Road};

mod select;

/// Number of continuous states.
pub const N_STATES: usize = 12;
/// Number of event indicators: clutch 1, clutch 2, vehicle, final-drive power flow.
pub const N_EVENTS: usize = 4;

/// Continuous state vector; see the `IDX_*` constants.
pub type State = [f64; N_STATES];

/// Motor speed `w_m` \[rad/s\].
pub const IDX_OMEGA_M: usize = 0;
/// Wheel speed `w_v` \[rad/s\].
pub const IDX_OMEGA_V: usize = 1;
/// Motor work `∫ T_m w_m dt` \[J\].
pub const IDX_E_MOTOR: usize = 2;
/// Friction heat of clutch 1 `∫ T_c1 s_1 dt` \[J\].
pub const IDX_E_FRICTION1: usize = 3;
/// Friction heat of clutch 2 \[J\].
pub const IDX_E_FRICTION2: usize = 4;
/// Final drive loss `∫ (i_f (i_1 T_c1 + i_2 T_c2) - T_d) w_v dt` \[J\], `>= 0`: `(1 - eta)` of
/// the power in when it flows to the wheels, `(1/eta - 1)` of the power out when it flows back.
pub const IDX_E_FINAL_DRIVE: usize = 5;
/// Resistance work `∫ T_v w_v dt` \[J\].
pub const IDX_E_RESISTANCE: usize = 6;
/// Energy throughput `∫ (|T_m w_m| + |T_v w_v| + b |w_v|) dt` \[J\], the scale of the energy
/// balance.
pub const IDX_E_THROUGHPUT: usize = 7;
/// Service brake heat `∫ b |w_v| dt` \[J\], `>= 0`.
pub const IDX_E_BRAKE: usize = 8;
/// Speed of the gear side of the shaft at the wheels `w_g` \[rad/s\]: the transmission's
/// output speed over `i_final`, what the output speed sensor reads. In the rigid driveline
/// it is kept equal to `w_v`.
pub const IDX_OMEGA_G: usize = 9;
/// Shaft twist `φ = ∫ (w_g - w_v) dt` \[rad\] (0 in the rigid driveline).
pub const IDX_TWIST: usize = 10;
/// Shaft damper heat `∫ d_s (w_g - w_v)² dt` \[J\] (0 in the rigid driveline).
pub const IDX_E_DAMPER: usize = 11;

/// Below this slip or speed magnitude \[rad/s\] a contact whose indicator went negative is
/// taken to be at its zero crossing and is projected onto it.
pub const ZERO_SPEED_TOL_RAD_S: f64 = 1e-6;

/// The interface an integrator with event location needs (FMI 2.0 Model Exchange shaped).
pub trait HybridSystem<const N: usize, const M: usize> {
    /// Time derivatives of the continuous state in the present discrete mode.
    fn derivatives(&self, t_s: f64, x: &[f64; N], dx: &mut [f64; N]);
    /// Event indicators: all `>= 0` while the discrete mode is consistent.
    fn event_indicators(&self, t_s: f64, x: &[f64; N], g: &mut [f64; M]);
    /// Chooses the new discrete mode at an event; may project `x` onto new constraints.
    fn event_update(&mut self, t_s: f64, x: &mut [f64; N]);
    /// Removes rounding drift from the algebraic constraints of the present mode.
    fn project(&self, _x: &mut [f64; N]) {}
}

/// Actuator commands: the controller's outputs as the plant receives them.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ActuatorCommand {
    /// Motor torque command `T_m'` \[N·m\].
    pub motor_torque_nm: f64,
    /// Clutch capacity commands `c_k'` \[N·m\].
    pub capacity_nm: [f64; 2],
    /// Service brake command `b'`, a torque capacity at the wheels \[N·m\]; 0 releases it.
    pub brake_nm: f64,
}

/// An error of the plant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PlantError {
    /// Invalid machine parameters.
    Param(ParamError),
    /// A non-finite actuator command.
    NonFiniteCommand {
        /// Which command: `motor_torque`, `clutch1_capacity`, `clutch2_capacity` or `brake`.
        field: &'static str,
    },
}

impl core::fmt::Display for PlantError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            PlantError::Param(e) => write!(f, "machine.{e}"),
            PlantError::NonFiniteCommand { field } => {
                write!(f, "the controller commanded a non-finite {field}")
            }
        }
    }
}

impl core::error::Error for PlantError {
    fn source(&self) -> Option<&(dyn core::error::Error + 'static)> {
        match self {
            PlantError::Param(e) => Some(e),
            PlantError::NonFiniteCommand { .. } => None,
        }
    }
}

/// The drivetrain: parameters, actuators and discrete mode.
#[derive(Debug, Clone)]
pub struct Plant {
    params: MachineParams,
    driveline: Driveline,
    resistance: Resistance,
    motor: FirstOrderLag,
    clutch: [FirstOrderLag; 2],
    brake: FirstOrderLag,
    modes: Modes,
    lock_transitions: [u32; 2],
    events: u64,
}

impl Plant {
    /// A plant for `params` on `road`, with actuators at rest at zero.
    pub fn new(params: MachineParams, road: &Road) -> Result<Self, PlantError> {
        params.validate().map_err(PlantError::Param)?;
        Ok(Self {
            driveline: Driveline::new(&params),
            resistance: Resistance::new(&params, road),
            motor: FirstOrderLag::at_rest(params.theta_m_s, 0.0, 0.0),
            clutch: [
                FirstOrderLag::at_rest(params.theta_c1_s, 0.0, 0.0),
                FirstOrderLag::at_rest(params.theta_c2_s, 0.0, 0.0),
            ],
            brake: FirstOrderLag::at_rest(params.theta_b_s, 0.0, 0.0),
            modes: Modes {
                clutch: [ClutchMode::Slipping(Dir::Pos); 2],
                vehicle: VehicleMode::Rolling(Dir::Pos),
                flow: Dir::Pos,
                gear_held: false,
            },
            lock_transitions: [0; 2],
            events: 0,
            params,
        })
    }

    /// The machine parameters.
    pub fn params(&self) -> &MachineParams {
        &self.params
    }
    /// Derived drivetrain constants.
    pub fn driveline(&self) -> &Driveline {
        &self.driveline
    }
    /// Resistance terms of the road.
    pub fn resistance(&self) -> &Resistance {
        &self.resistance
    }
    /// Present discrete mode.
    pub fn modes(&self) -> Modes {
        self.modes
    }
    /// Number of stuck/slipping changes of each clutch so far.
    pub fn lock_transitions(&self) -> [u32; 2] {
        self.lock_transitions
    }
    /// Number of events handled so far.
    pub fn event_count(&self) -> u64 {
        self.events
    }

    /// State at vehicle speed `speed_m_s` with gear `gear` engaged (`w_m = R_k w_v`) and the
    /// energy books at zero.
    pub fn initial_state(&self, speed_m_s: f64, gear: Gear) -> State {
        let omega_v = speed_m_s / self.params.wheel_radius_m;
        let mut x = [0.0; N_STATES];
        x[IDX_OMEGA_V] = omega_v;
        x[IDX_OMEGA_G] = omega_v;
        x[IDX_OMEGA_M] = self.driveline.ratio[gear.index()] * omega_v;
        x
    }

    /// Starts the plant at time `t_s` in state `x`, with every actuator at rest at `cmd`
    /// (the machine has been holding this command for long), and selects the consistent mode.
    /// A compliant driveline starts with its shaft twisted to the torque of the steady motion
    /// ([`Plant::equilibrium_twist_rad`]), so that a steady start does not ring.
    pub fn start(
        &mut self,
        t_s: f64,
        x: &mut State,
        cmd: &ActuatorCommand,
    ) -> Result<(), PlantError> {
        let cmd = self.clamp_command(cmd)?;
        self.motor = FirstOrderLag::at_rest(self.params.theta_m_s, t_s, cmd.motor_torque_nm);
        for k in 0..2 {
            self.clutch[k] =
                FirstOrderLag::at_rest(self.clutch[k].theta_s, t_s, cmd.capacity_nm[k]);
        }
        self.brake = FirstOrderLag::at_rest(self.brake.theta_s, t_s, cmd.brake_nm);
        for k in 0..2 {
            self.modes.clutch[k] = ClutchMode::Slipping(Dir::of(self.slip(x, k)));
        }
        self.modes.vehicle = VehicleMode::Rolling(Dir::of(x[IDX_OMEGA_V]));
        self.select_mode(t_s, x);
        if self.is_compliant() {
            // The mode decides the twist and the twist the mode: twice settles both, since at
            // the equilibrium twist the torques are the rigid model's.
            for _ in 0..2 {
                x[IDX_TWIST] = self.equilibrium_twist_rad(t_s, x);
                self.select_mode(t_s, x);
            }
        }
        // The initial mode is where the run starts, not a transition.
        self.lock_transitions = [0; 2];
        Ok(())
    }

    /// Applies a new actuator command at `t_s` (zero-order hold until the next call).
    ///
    /// The motor command is clipped to `±motor_torque_max_nm`, the capacities to
    /// `[0, clutch_capacity_max_nm]` and the brake to `[0, brake_torque_max_nm]`, as a real
    /// actuator saturates.
    pub fn apply_command(&mut self, t_s: f64, cmd: &ActuatorCommand) -> Result<(), PlantError> {
        let cmd = self.clamp_command(cmd)?;
        self.motor.command(t_s, cmd.motor_torque_nm);
        for k in 0..2 {
            self.clutch[k].command(t_s, cmd.capacity_nm[k]);
        }
        self.brake.command(t_s, cmd.brake_nm);
        Ok(())
    }

    /// The error [`Plant::apply_command`] would give for `cmd`, without applying it.
    pub fn check_command(&self, cmd: &ActuatorCommand) -> Result<(), PlantError> {
        self.clamp_command(cmd).map(|_| ())
    }

    /// Changes the actuators' time constants from `t_s` on, `[theta_m, theta_c1, theta_c2]`
    /// \[s\] (fault injection: a slower actuator). Each lag keeps its value at `t_s` and goes on
    /// toward its command with the new time constant; non-positive or non-finite values are
    /// ignored.
    pub fn set_actuator_lags(&mut self, t_s: f64, theta_s: [f64; 3]) {
        let ok = |t: f64| t.is_finite() && t > 0.0;
        let [c1, c2] = &mut self.clutch;
        let lags = [&mut self.motor, c1, c2];
        for (lag, theta) in lags.into_iter().zip(theta_s) {
            if ok(theta) && theta != lag.theta_s {
                let target = lag.target;
                lag.command(t_s, target);
                lag.theta_s = theta;
            }
        }
    }

    fn clamp_command(&self, cmd: &ActuatorCommand) -> Result<ActuatorCommand, PlantError> {
        let finite = |v: f64, field| {
            if v.is_finite() {
                Ok(v)
            } else {
                Err(PlantError::NonFiniteCommand { field })
            }
        };
        let t_max = self.params.motor_torque_max_nm;
        let c_max = self.params.clutch_capacity_max_nm;
        Ok(ActuatorCommand {
            motor_torque_nm: finite(cmd.motor_torque_nm, "motor_torque")?.clamp(-t_max, t_max),
            capacity_nm: [
                finite(cmd.capacity_nm[0], "clutch1_capacity")?.clamp(0.0, c_max),
                finite(cmd.capacity_nm[1], "clutch2_capacity")?.clamp(0.0, c_max),
            ],
            brake_nm: finite(cmd.brake_nm, "brake")?.clamp(0.0, self.params.brake_torque_max_nm),
        })
    }

    /// Changes the road at `t_s` (a co-simulation input; the caller checks its ranges) and
    /// reselects the consistent mode, since a step in the load can make a stuck clutch break
    /// away or a slipping vehicle stop at once.
    pub fn set_road(&mut self, t_s: f64, x: &mut State, road: &Road) {
        self.resistance = Resistance::new(&self.params, road);
        self.select_mode(t_s, x);
    }

    /// Slip of clutch `k`, `s_k = w_m - R_k w_g` \[rad/s\] (`w_g = w_v` in the rigid driveline).
    #[inline]
    pub fn slip(&self, x: &State, k: usize) -> f64 {
        x[IDX_OMEGA_M] - self.driveline.ratio[k] * self.gear_speed(x)
    }

    /// Whether the driveline is compliant ([`MachineParams::is_compliant`]).
    #[inline]
    pub fn is_compliant(&self) -> bool {
        self.driveline.k_s > 0.0
    }

    /// Speed of the gear side of the shaft at the wheels, `w_g` \[rad/s\]: `x[IDX_OMEGA_G]` in
    /// a compliant driveline, the wheel speed in the rigid one.
    #[inline]
    pub fn gear_speed(&self, x: &State) -> f64 {
        if self.is_compliant() {
            x[IDX_OMEGA_G]
        } else {
            x[IDX_OMEGA_V]
        }
    }

    /// The output speed a speed sensor on the transmission's output reads, at the wheels
    /// \[rad/s\]: the gear side of the shaft (the wheel speed in the rigid driveline).
    #[inline]
    pub fn output_speed(&self, x: &State) -> f64 {
        self.gear_speed(x)
    }

    fn shaft_state(x: &State) -> ShaftState {
        ShaftState {
            omega_g: x[IDX_OMEGA_G],
            omega_v: x[IDX_OMEGA_V],
            twist_rad: x[IDX_TWIST],
        }
    }

    /// The solution of mode `m` in state `x` under `inp`, rigid or compliant.
    #[inline]
    fn solve_at(&self, m: &Modes, x: &State, inp: &Inputs) -> Solution {
        if self.is_compliant() {
            compliant::solve(
                &self.driveline,
                &self.resistance,
                m,
                &Self::shaft_state(x),
                inp,
            )
        } else {
            dynamics::solve(&self.driveline, &self.resistance, m, x[IDX_OMEGA_V], inp)
        }
    }

    /// Twist of the compliant shaft in the steady motion of the present mode at `t_s`: the
    /// whole driveline moving as one body (the rigid model with `J_v + J_g` at the wheels), the
    /// shaft carrying what the vehicle side needs, `T_s = J_v dw/dt + T_v + b`; `φ = T_s / k_s`.
    /// 0 for the rigid driveline.
    pub fn equilibrium_twist_rad(&self, t_s: f64, x: &State) -> f64 {
        if !self.is_compliant() {
            return 0.0;
        }
        let inp = self.inputs(t_s, x);
        let mut rigid = self.driveline;
        rigid.j_v += rigid.j_g;
        let s = dynamics::solve(&rigid, &self.resistance, &self.modes, x[IDX_OMEGA_V], &inp);
        let t_s_nm = self.driveline.j_v * s.accel_v + s.resistance_nm + s.brake_torque_nm;
        t_s_nm / self.driveline.k_s
    }

    /// Potential energy of the shaft's spring, `½ k_s φ²` \[J\] (0 for the rigid driveline).
    pub fn spring_energy_j(&self, x: &State) -> f64 {
        0.5 * self.driveline.k_s * x[IDX_TWIST] * x[IDX_TWIST]
    }

    /// Actuator outputs at `t_s`: the motor torque after the power limit at the present motor
    /// speed, the real clutch capacities (actuator state times the friction gain) and the
    /// brake's capacity.
    #[inline]
    pub fn inputs(&self, t_s: f64, x: &State) -> Inputs {
        let mut t_m = self.motor.value(t_s);
        let w = libm::fabs(x[IDX_OMEGA_M]);
        let p_max = self.params.motor_power_max_w;
        if w * libm::fabs(t_m) > p_max {
            t_m = libm::copysign(p_max / w, t_m);
        }
        Inputs {
            motor_torque_nm: t_m,
            capacity_nm: [
                self.params.clutch1_gain * self.clutch[0].value(t_s),
                self.params.clutch2_gain * self.clutch[1].value(t_s),
            ],
            brake_nm: self.brake.value(t_s),
        }
    }

    /// Motor torque actuator output before the power limit, at `t_s` \[N·m\].
    pub fn motor_actuator_nm(&self, t_s: f64) -> f64 {
        self.motor.value(t_s)
    }

    /// Accelerations and torques at `t_s` in the present mode.
    #[inline]
    pub fn solution(&self, t_s: f64, x: &State) -> Solution {
        let inp = self.inputs(t_s, x);
        self.solve_at(&self.modes, x, &inp)
    }

    /// Accelerations and torques at `t_s` as they would be in mode `m` (for instance the mode
    /// just before an event).
    pub fn solution_in(&self, m: &Modes, t_s: f64, x: &State) -> Solution {
        let inp = self.inputs(t_s, x);
        self.solve_at(m, x, &inp)
    }

    /// Kinetic energy of motor and vehicle, and of the gear side in a compliant driveline \[J\].
    pub fn kinetic_energy_j(&self, x: &State) -> f64 {
        let e = 0.5 * self.driveline.j_m * x[IDX_OMEGA_M] * x[IDX_OMEGA_M]
            + 0.5 * self.driveline.j_v * x[IDX_OMEGA_V] * x[IDX_OMEGA_V];
        if self.is_compliant() {
            e + 0.5 * self.driveline.j_g * x[IDX_OMEGA_G] * x[IDX_OMEGA_G]
        } else {
            e
        }
    }

    /// Evaluates the dynamics of a candidate mode (used by the mode selection).
    fn solve_mode(&self, m: &Modes, x: &State, inp: &Inputs) -> Solution {
        self.solve_at(m, x, inp)
    }

    fn select_mode(&mut self, t_s: f64, x: &mut State) {
        let new = select::select(self, t_s, x);
        for k in 0..2 {
            if new.clutch[k].is_stuck() != self.modes.clutch[k].is_stuck() {
                self.lock_transitions[k] += 1;
            }
        }
        self.modes = new;
        self.project(x);
    }
}

impl HybridSystem<N_STATES, N_EVENTS> for Plant {
    #[inline]
    fn derivatives(&self, t_s: f64, x: &State, dx: &mut State) {
        let inp = self.inputs(t_s, x);
        let s = self.solve_at(&self.modes, x, &inp);
        let (w_m, w_v) = (x[IDX_OMEGA_M], x[IDX_OMEGA_V]);
        // The gear side of the shaft: the clutches' outputs and the final drive turn with it.
        let w_g = self.gear_speed(x);
        let d = &self.driveline;
        let p_motor = inp.motor_torque_nm * w_m;
        let p_res = s.resistance_nm * w_v;
        // The brake's torque opposes the motion while rolling and does no work while held.
        let p_brake = match self.modes.vehicle {
            VehicleMode::Rolling(_) => s.brake_torque_nm * w_v,
            VehicleMode::Held => 0.0,
        };
        let gearbox_nm = d.i_final
            * (self.params.i_1 * s.clutch_torque_nm[0] + self.params.i_2 * s.clutch_torque_nm[1]);
        dx[IDX_OMEGA_M] = s.accel_m;
        dx[IDX_OMEGA_V] = s.accel_v;
        dx[IDX_E_MOTOR] = p_motor;
        // A stuck clutch does no friction work; its slip is zero up to rounding.
        let heat = |k: usize| match self.modes.clutch[k] {
            ClutchMode::Stuck => 0.0,
            ClutchMode::Slipping(_) => s.clutch_torque_nm[k] * (w_m - d.ratio[k] * w_g),
        };
        dx[IDX_E_FRICTION1] = heat(0);
        dx[IDX_E_FRICTION2] = heat(1);
        // Power into the final drive minus power out of it: >= 0 in either flow direction.
        dx[IDX_E_FINAL_DRIVE] = (gearbox_nm - s.drive_torque_nm) * w_g;
        dx[IDX_E_RESISTANCE] = p_res;
        dx[IDX_E_THROUGHPUT] = libm::fabs(p_motor) + libm::fabs(p_res) + libm::fabs(p_brake);
        dx[IDX_E_BRAKE] = p_brake;
        if self.is_compliant() {
            let rate = x[IDX_OMEGA_G] - w_v;
            dx[IDX_OMEGA_G] = s.accel_g;
            dx[IDX_TWIST] = rate;
            dx[IDX_E_DAMPER] = d.d_s * rate * rate;
        } else {
            dx[IDX_OMEGA_G] = s.accel_v;
            dx[IDX_TWIST] = 0.0;
            dx[IDX_E_DAMPER] = 0.0;
        }
    }

    #[inline]
    fn event_indicators(&self, t_s: f64, x: &State, g: &mut [f64; N_EVENTS]) {
        let inp = self.inputs(t_s, x);
        let s = self.solve_at(&self.modes, x, &inp);
        for k in 0..2 {
            g[k] = match self.modes.clutch[k] {
                ClutchMode::Slipping(dir) => dir.sign() * self.slip(x, k),
                ClutchMode::Stuck => {
                    dynamics::with_tolerance(self.driveline.peak * inp.capacity_nm[k])
                        - libm::fabs(s.clutch_torque_nm[k])
                }
            };
        }
        g[2] = match self.modes.vehicle {
            VehicleMode::Rolling(dir) => dir.sign() * x[IDX_OMEGA_V],
            // In a tie-up the rigid transmission holds the vehicle; the clutch indicators watch
            // it. Behind a compliant shaft the vehicle's own contact holds it.
            VehicleMode::Held if self.modes.tie_up() && !self.is_compliant() => 1.0,
            VehicleMode::Held => {
                let inp = self.inputs(t_s, x);
                select::held_margin(self, &self.modes, x, &inp)
            }
        };
        // The power into the final drive keeps the sign of the flow direction.
        let gearbox_nm = self.driveline.ratio[0] * s.clutch_torque_nm[0]
            + self.driveline.ratio[1] * s.clutch_torque_nm[1];
        // With the band of `FLOW_TOL_NM` the selection allows (see there).
        // Near standstill the tolerance is held at its value at `ZERO_SPEED_TOL_RAD_S`, so
        // that a speed passing through zero (the vehicle indicator's event) does not also flip
        // this one at the same instant.
        let w = self.gear_speed(x);
        g[3] = if self.modes.gear_held {
            compliant::held_gear_margin(&self.driveline, &s)
        } else {
            self.modes.flow.sign() * gearbox_nm * w
                + dynamics::FLOW_TOL_NM * libm::fabs(w).max(ZERO_SPEED_TOL_RAD_S)
        };
    }

    fn event_update(&mut self, t_s: f64, x: &mut State) {
        self.events += 1;
        self.select_mode(t_s, x);
    }

    #[inline]
    fn project(&self, x: &mut State) {
        if matches!(self.modes.vehicle, VehicleMode::Held) {
            x[IDX_OMEGA_V] = 0.0;
        }
        if self.is_compliant() {
            // A tie-up stops the gear side: w_m = R_1 w_g = R_2 w_g; so does the final drive's
            // mesh when it holds.
            if self.modes.tie_up() || self.modes.gear_held {
                x[IDX_OMEGA_G] = 0.0;
            }
            for k in 0..2 {
                if self.modes.clutch[k].is_stuck() {
                    x[IDX_OMEGA_M] = self.driveline.ratio[k] * x[IDX_OMEGA_G];
                }
            }
            return;
        }
        for k in 0..2 {
            if self.modes.clutch[k].is_stuck() {
                x[IDX_OMEGA_M] = self.driveline.ratio[k] * x[IDX_OMEGA_V];
            }
        }
        x[IDX_OMEGA_G] = x[IDX_OMEGA_V];
    }
}
