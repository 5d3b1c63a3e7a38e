//! The "hold the engaged gear" controller.
//!
//! It clamps the clutch of the engaged gear, opens the other, and tracks the drive-torque
//! demand with the motor. With clutch k stuck the wheels receive
//! `T_d = eta R_k (T_m - J_m R_k dw_v)` (paper eq. cp4_tc1_desired times `eta i_f i_k`), so the
//! motor command is
//!
//! `T_m' = T_d* / (eta R_k) + J_m R_k â_v`
//!
//! (`eta R_k` becomes `R_k / eta` when the demand brakes the moving machine: the power then
//! flows back through the final drive, [`crate::limits::wheel_gain`]),
//!
//! where `â_v` is the controller's own estimate of the wheel acceleration from the output
//! speed sensor ([`crate::estimate::RateEstimator`]), bounded to the motor torque limit. It
//! ignores shift requests and says so in its telemetry.

use crate::estimate::RateEstimator;
use crate::{Command, ConfigError, Controller, Demand, Gear, Measurement, Reason, Telemetry};
use powershift_plant::MachineParams;

/// Time constant of the acceleration estimate's low-pass filter \[s\].
pub const ACCEL_FILTER_TAU_S: f64 = 0.02;

/// Settings of [`HoldGear`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HoldConfig {
    /// The controller's model of the machine (nominal parameters).
    pub model: MachineParams,
    /// The gear to hold.
    pub gear: Gear,
    /// Whether to add the motor-inertia term `J_m R_k â_v` to the motor command. Default true.
    pub inertia_compensation: bool,
}

impl HoldConfig {
    /// Checks the model (the hold controller has no setting with a range).
    pub fn validate(&self) -> Result<(), ConfigError> {
        crate::check_config(&self.model, &[])
    }

    /// Validates the settings into a runnable controller.
    pub fn build(&self) -> Result<HoldGear, ConfigError> {
        self.validate()?;
        let r = self.model.total_ratio(self.gear);
        Ok(HoldGear {
            gear: self.gear,
            ratio: r,
            eta: self.model.eta,
            j_m: if self.inertia_compensation {
                self.model.j_m_kg_m2
            } else {
                0.0
            },
            t_max: self.model.motor_torque_max_nm,
            c_clamp: self.model.clutch_capacity_max_nm,
            accel: RateEstimator::new(ACCEL_FILTER_TAU_S),
            last: Command::default(),
        })
    }
}

/// Runtime form of the hold-gear controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HoldGear {
    gear: Gear,
    ratio: f64,
    eta: f64,
    j_m: f64,
    t_max: f64,
    c_clamp: f64,
    accel: RateEstimator,
    last: Command,
}

impl Controller for HoldGear {
    fn step(&mut self, m: &Measurement, d: &Demand) -> (Command, Telemetry) {
        let mut tel = Telemetry {
            accel_v_est_rad_s2: self.accel.rate(),
            demand_tracked_nm: d.drive_torque_nm,
            ..Telemetry::drive(self.gear)
        };
        if !m.is_finite() {
            return crate::guard::hold(self.last, tel, Reason::MeasurementNotFinite);
        }
        let a_v = self.accel.update(m.t_s, m.omega_v_rad_s);
        tel.accel_v_est_rad_s2 = a_v;
        if !d.is_finite() {
            return crate::guard::hold(self.last, tel, Reason::DemandNotFinite);
        }
        if d.target_gear.is_some_and(|g| g != self.gear) {
            tel.reason = Reason::ShiftNotSupported;
        }
        let gain =
            crate::limits::wheel_gain(self.eta, self.ratio, d.drive_torque_nm, m.omega_v_rad_s);
        let t_m = d.drive_torque_nm / gain + self.j_m * self.ratio * a_v;
        let mut cmd = Command {
            motor_torque_nm: t_m.clamp(-self.t_max, self.t_max),
            capacity_nm: [0.0; 2],
            brake_nm: 0.0,
        };
        cmd.capacity_nm[self.gear.index()] = self.c_clamp;
        self.last = cmd;
        (cmd, tel)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Phase;

    fn ctrl() -> HoldGear {
        HoldConfig {
            model: MachineParams::wheel_loader_10t(),
            gear: Gear::First,
            inertia_compensation: true,
        }
        .build()
        .unwrap()
    }

    #[test]
    fn steady_command_delivers_the_demand_through_gear_one() {
        let mut c = ctrl();
        let m = Measurement {
            t_s: 0.0,
            omega_m_rad_s: 100.0,
            omega_v_rad_s: 100.0 / 57.7046,
        };
        let (cmd, tel) = c.step(
            &m,
            &Demand {
                drive_torque_nm: 10_000.0,
                target_gear: None,
            },
        );
        let p = MachineParams::wheel_loader_10t();
        let expected = 10_000.0 / (p.eta * p.i_1 * p.i_final);
        assert!((cmd.motor_torque_nm - expected).abs() < 1e-9);
        assert_eq!(cmd.capacity_nm, [p.clutch_capacity_max_nm, 0.0]);
        assert_eq!(tel.phase, Phase::Drive);
    }

    #[test]
    fn nan_measurement_holds_the_last_command_and_says_why() {
        let mut c = ctrl();
        let d = Demand {
            drive_torque_nm: 5_000.0,
            target_gear: None,
        };
        let ok = Measurement {
            t_s: 0.0,
            omega_m_rad_s: 50.0,
            omega_v_rad_s: 50.0 / 57.7,
        };
        let (good, _) = c.step(&ok, &d);
        let bad = Measurement {
            t_s: 0.001,
            omega_m_rad_s: f64::NAN,
            omega_v_rad_s: 1.0,
        };
        let (cmd, tel) = c.step(&bad, &d);
        assert_eq!(cmd, good);
        assert_eq!(tel.reason, Reason::MeasurementNotFinite);
        let (cmd, tel) = c.step(
            &ok,
            &Demand {
                drive_torque_nm: f64::INFINITY,
                target_gear: None,
            },
        );
        assert_eq!(cmd, good);
        assert_eq!(tel.reason, Reason::DemandNotFinite);
    }

    #[test]
    fn absurd_demand_is_bounded_by_the_motor_limit() {
        let mut c = ctrl();
        let m = Measurement {
            t_s: 0.0,
            omega_m_rad_s: 10.0,
            omega_v_rad_s: 0.2,
        };
        let (cmd, _) = c.step(
            &m,
            &Demand {
                drive_torque_nm: 1e12,
                target_gear: Some(Gear::Second),
            },
        );
        assert_eq!(cmd.motor_torque_nm, 1000.0);
    }
}
