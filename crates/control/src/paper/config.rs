//! The paper controller's settings ([`PaperConfig`]), validated into its runtime constants.

use super::state::{Normal, State};
use super::{
    BrakeControl, PaperController, ShiftTimes, constants, demand::Tracking, drag::DragCheck,
};
use crate::actuators::ActuatorModel;
use crate::adaptation::{AdaptationConfig, Adapted};
use crate::brake::{BrakeModel, ServiceBrake};
use crate::calibration::{CalibrationMap, MapFields};
use crate::damping::{DriveShaft, ShaftDamping};
use crate::estimator::{Coupling, Estimate, Estimator, EstimatorConfig};
use crate::landing::Engagement;
use crate::limits::MotorLimits;
use crate::monitor::Monitor;
use crate::{Command, ConfigError, Gear};
use powershift_plant::{MachineParams, Range};

/// Default `Γ2,1` \[rad/s²\].
pub const DEFAULT_GAMMA_21: f64 = 20.0;
/// Default `Γ2,2` \[rad/s²\].
pub const DEFAULT_GAMMA_22: f64 = -10.0;
/// Allowed `Γ2,1` \[rad/s²\].
pub const GAMMA_21_RANGE: Range = Range::closed(1.0, 200.0);
/// Allowed `Γ2,2` \[rad/s²\].
pub const GAMMA_22_RANGE: Range = Range::closed(-200.0, -1.0);
/// How `PaperConfig::validate` names the `Γ2,1` map's fields.
pub const GAMMA_21_MAP_FIELDS: MapFields = MapFields {
    demand_nm: "gamma_21_map.demand_nm",
    speed_m_s: "gamma_21_map.speed_m_s",
    values: "gamma_21_map.values",
};
/// How `PaperConfig::validate` names the `Γ2,2` map's fields.
pub const GAMMA_22_MAP_FIELDS: MapFields = MapFields {
    demand_nm: "gamma_22_map.demand_nm",
    speed_m_s: "gamma_22_map.speed_m_s",
    values: "gamma_22_map.values",
};
/// Allowed controller period \[s\].
pub const PERIOD_RANGE: Range = Range::closed(1e-4, 0.1);
pub use crate::adaptation::GAIN_ERROR_RANGE;
/// Allowed largest adaptation step of a gain error in one shift \[-\] (0: no adaptation).
pub const ADAPTATION_STEP_RANGE: Range = Range::closed(0.0, 0.5);
/// Allowed certainty an estimate needs to adapt from, one standard deviation \[-\].
pub const ADAPTATION_TRUST_RANGE: Range = Range::closed(0.0, 0.3);
/// The motor sensor's settings, as [`PaperConfig::validate`] names them.
pub const MOTOR_SENSOR_FIELDS: [&str; 5] = [
    "estimator.motor.pulses_per_rev",
    "estimator.motor.timer_resolution_s",
    "estimator.motor.noise_rad_s",
    "estimator.motor.tooth_error_rel",
    "estimator.motor.latency_s",
];
/// The output sensor's settings, as [`PaperConfig::validate`] names them.
pub const OUTPUT_SENSOR_FIELDS: [&str; 5] = [
    "estimator.output.pulses_per_rev",
    "estimator.output.timer_resolution_s",
    "estimator.output.noise_rad_s",
    "estimator.output.tooth_error_rel",
    "estimator.output.latency_s",
];

/// Settings of the paper's controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperConfig {
    /// The controller's model of the machine (nominal parameters and limits).
    pub model: MachineParams,
    /// The gear engaged at start.
    pub gear: Gear,
    /// Sample period \[s\].
    pub period_s: f64,
    /// `Γ2,1` \[rad/s²\], > 0.
    pub gamma_21: f64,
    /// `Γ2,2` \[rad/s²\], < 0.
    pub gamma_22: f64,
    /// `Γ2,1` as a map over the demand and the vehicle speed at the shift's request
    /// ([`crate::calibration`]); `None`: the flat map of [`Self::gamma_21`].
    pub gamma_21_map: Option<CalibrationMap>,
    /// `Γ2,2` as a map over the demand and the vehicle speed at the shift's request; `None`:
    /// the flat map of [`Self::gamma_22`].
    pub gamma_22_map: Option<CalibrationMap>,
    /// The estimator: the speed sensors as the controller knows them, and its tuning. Default:
    /// ideal sensors ([`EstimatorConfig::IDEAL`]).
    pub estimator: EstimatorConfig,
    /// The clutches' adapted friction-gain errors at power-up, `g_k` of
    /// [`crate::estimator`] (what a TCU keeps in non-volatile memory). Default 0.
    pub gain_error: [f64; 2],
    /// How the gains adapt from shift to shift ([`crate::adaptation`]). Default
    /// [`AdaptationConfig::DEFAULT`].
    pub adaptation: AdaptationConfig,
    /// How the drive shaft's compliance is treated when the model has one
    /// ([`crate::damping`]); no effect with a rigid model. Default [`ShaftDamping::Off`], the
    /// paper's controller as it is.
    pub shaft_damping: ShaftDamping,
    /// The inertia phases' law ([`crate::landing`]). Default [`Engagement::Paper`], the paper's.
    pub engagement: Engagement,
}

impl PaperConfig {
    /// Default calibration for `model` starting in `gear` at `period_s`.
    pub fn new(model: MachineParams, gear: Gear, period_s: f64) -> Self {
        Self {
            model,
            gear,
            period_s,
            gamma_21: DEFAULT_GAMMA_21,
            gamma_22: DEFAULT_GAMMA_22,
            gamma_21_map: None,
            gamma_22_map: None,
            estimator: EstimatorConfig::IDEAL,
            gain_error: [0.0; 2],
            adaptation: AdaptationConfig::DEFAULT,
            shaft_damping: ShaftDamping::Off,
            engagement: Engagement::Paper,
        }
    }

    /// The estimator's settings for model `p`: with a compliant shaft the controller treats,
    /// default tunings become [`Tuning::COMPLIANT`](crate::estimator::Tuning::COMPLIANT).
    fn estimator_config(&self, p: &MachineParams) -> EstimatorConfig {
        let mut cfg = self.estimator;
        let treated = p.is_compliant() && self.shaft_damping != ShaftDamping::Off;
        if treated && cfg.tuning == crate::estimator::Tuning::DEFAULT {
            cfg.tuning = crate::estimator::Tuning::COMPLIANT;
        }
        cfg
    }

    /// The `Γ2,1` and `Γ2,2` maps in force: the given maps, or the scalars' flat ones.
    pub fn gamma_maps(&self) -> [CalibrationMap; 2] {
        [
            self.gamma_21_map
                .unwrap_or(CalibrationMap::flat(self.gamma_21)),
            self.gamma_22_map
                .unwrap_or(CalibrationMap::flat(self.gamma_22)),
        ]
    }

    /// Checks every setting against its range, and the model.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if let Some(m) = &self.gamma_21_map {
            m.check(GAMMA_21_RANGE, GAMMA_21_MAP_FIELDS)?;
        }
        if let Some(m) = &self.gamma_22_map {
            m.check(GAMMA_22_RANGE, GAMMA_22_MAP_FIELDS)?;
        }
        let [motor, output] = &self.estimator.sensors;
        let m = motor.settings(&MOTOR_SENSOR_FIELDS);
        let o = output.settings(&OUTPUT_SENSOR_FIELDS);
        crate::check_config(
            &self.model,
            &[
                ("gamma_21", self.gamma_21, GAMMA_21_RANGE),
                ("gamma_22", self.gamma_22, GAMMA_22_RANGE),
                ("period_s", self.period_s, PERIOD_RANGE),
                ("gain_error[0]", self.gain_error[0], GAIN_ERROR_RANGE),
                ("gain_error[1]", self.gain_error[1], GAIN_ERROR_RANGE),
                (
                    "adaptation.step_max",
                    self.adaptation.step_max,
                    ADAPTATION_STEP_RANGE,
                ),
                (
                    "adaptation.trusted_sd",
                    self.adaptation.trusted_sd,
                    ADAPTATION_TRUST_RANGE,
                ),
                (
                    "adaptation.untrusted_sd",
                    self.adaptation.untrusted_sd,
                    Range::closed(self.adaptation.trusted_sd, ADAPTATION_TRUST_RANGE.hi),
                ),
                m[0],
                m[1],
                m[2],
                m[3],
                m[4],
                o[0],
                o[1],
                o[2],
                o[3],
                o[4],
            ],
        )
    }

    /// Validates the settings into a runnable controller.
    pub fn build(&self) -> Result<PaperController, ConfigError> {
        self.validate()?;
        let p = &self.model;
        let theta_m = p.theta_m_s;
        let maps = self.gamma_maps();
        // Until a shift's request reads the maps, the lightest demand's at the lowest speed.
        let (gamma_21, gamma_22) = (maps[0].at(0.0, 0.0), maps[1].at(0.0, 0.0));
        Ok(PaperController {
            maps,
            k: Constants {
                ratio: [p.total_ratio(Gear::First), p.total_ratio(Gear::Second)],
                eta: p.eta,
                j_m: p.j_m_kg_m2,
                j_v: p.j_v_kg_m2(),
                theta_m,
                theta_c: [p.theta_c1_s, p.theta_c2_s],
                clamp_nm: p.clutch_capacity_max_nm,
                wheel_radius_m: p.wheel_radius_m,
                limits: MotorLimits::of(p),
                period_s: self.period_s,
                gamma_21,
                gamma_22,
                engagement: self.engagement,
                omega0_first: 0.0,
                omega0_second: 0.0,
            }
            .with_gammas(gamma_21, gamma_22),
            act: ActuatorModel::new(p, self.period_s),
            compliant_model: p.is_compliant(),
            shaft: DriveShaft::new(
                p,
                self.period_s,
                self.estimator.sensors[1],
                self.shaft_damping,
                (1.0 + constants::DRIVE_LEAD_GAIN) / theta_m,
            ),
            est: Estimator::new(
                p,
                self.period_s,
                self.estimator_config(p),
                Coupling::Locked(self.gear),
                self.gain_error,
            ),
            now: Estimate::default(),
            t_last_s: None,
            t_first_s: None,
            settled: false,
            state: State::Normal(Normal::Drive),
            gear: self.gear,
            times: ShiftTimes {
                phase_s: 0.0,
                request_s: 0.0,
                retry_after_s: f64::NEG_INFINITY,
            },
            tracking: Tracking::NEW,
            last_slip_rad_s: [0.0; 2],
            last: Command::default(),
            monitor: Monitor::new(p),
            drag: DragCheck::for_model(p),
            adapted: Adapted::new(self.gain_error),
            adaptation: self.adaptation,
            shift_clean: false,
            brake: BrakeControl {
                law: ServiceBrake::new(p.brake_torque_max_nm, p.theta_b_s, p.motor_speed_max_rad_s),
                own: true,
                holding: false,
                model: BrakeModel::new(p.theta_b_s, theta_m / (1.0 + constants::DRIVE_LEAD_GAIN)),
            },
            held_disturbance_rad_s2: None,
            fault_load_nm: None,
        })
    }
}

/// Constants of one controller, derived once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Constants {
    pub(super) ratio: [f64; 2],
    pub(super) eta: f64,
    pub(super) j_m: f64,
    /// The wheels' inertia, vehicle mass included \[kg·m²\].
    pub(super) j_v: f64,
    pub(super) theta_m: f64,
    pub(super) theta_c: [f64; 2],
    pub(super) clamp_nm: f64,
    pub(super) wheel_radius_m: f64,
    pub(super) limits: MotorLimits,
    pub(super) period_s: f64,
    /// `Γ2,1` \[rad/s²\]: the landing's arrival rate at the cross-shift slip (the present
    /// shift's, read from its map at the request).
    pub(super) gamma_21: f64,
    /// `Γ2,2` \[rad/s²\]: the slip rate at lock-up (the present shift's).
    pub(super) gamma_22: f64,
    /// The inertia phases' law.
    pub(super) engagement: Engagement,
    /// `Ω0` of the first smooth phase, `Ω2,1 + 2 theta_m Γ2,1`.
    pub(super) omega0_first: f64,
    /// `Ω0` of the second smooth phase, `Ω_f + 2 theta_m Γ2,2`.
    pub(super) omega0_second: f64,
}

impl Constants {
    /// These constants with `Γ2,1` and `Γ2,2` set (the maps' values at a shift's request) and
    /// the smooth phases' `Ω0` that follow from them.
    pub(super) fn with_gammas(self, gamma_21: f64, gamma_22: f64) -> Self {
        Self {
            gamma_21,
            gamma_22,
            omega0_first: constants::CROSS_SHIFT_SLIP_RAD_S + 2.0 * self.theta_m * gamma_21,
            omega0_second: constants::FORCED_SLIP_RAD_S + 2.0 * self.theta_m * gamma_22,
            ..self
        }
    }
}
