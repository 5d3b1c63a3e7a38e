//! The range and rate checks (module doc of [`super`]): each speed finite and within three
//! times what the motor can reach, and its change since the last sample within what the
//! drivetrain can do.

use super::{Fault, RATE_FLOOR_RAD_S, RATE_MARGIN};
use powershift_plant::{Gear, MachineParams};

/// The range and rate checks' bounds and the last sample they accepted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct RangeRate {
    /// Gear 2's total ratio: the output speed is referred to the motor through it.
    ratio_2: f64,
    /// Largest plausible speed magnitude \[rad/s\].
    w_max: f64,
    /// Largest plausible motor acceleration, `RATE_MARGIN (T_max + 2 c_max) / J_m` \[rad/s²\].
    motor_rate_max: f64,
    /// Largest plausible wheel acceleration \[rad/s²\].
    output_rate_max: f64,
    /// The last sample accepted (time, motor speed, output speed).
    last: Option<(f64, f64, f64)>,
}

impl RangeRate {
    pub fn new(p: &MachineParams) -> Self {
        let r1 = p.total_ratio(Gear::First);
        let c2 = 2.0 * p.clutch_capacity_max_nm;
        let weight = p.mass_kg * p.gravity_m_s2 * p.wheel_radius_m;
        Self {
            ratio_2: p.total_ratio(Gear::Second),
            w_max: 3.0 * p.motor_speed_max_rad_s,
            motor_rate_max: RATE_MARGIN * (p.motor_torque_max_nm + c2) / p.j_m_kg_m2,
            output_rate_max: RATE_MARGIN * (c2 * r1 / p.eta + weight) / p.j_v_kg_m2(),
            last: None,
        }
    }

    /// The time of the last sample accepted.
    pub fn last_t_s(&self) -> Option<f64> {
        self.last.map(|l| l.0)
    }

    /// The last sample accepted (time, motor speed, output speed).
    pub fn last(&self) -> Option<(f64, f64, f64)> {
        self.last
    }

    /// The rate check's bound on the motor speed \[rad/s²\].
    pub fn motor_rate_max(&self) -> f64 {
        self.motor_rate_max
    }

    /// The rate check's bound on the output speed \[rad/s²\].
    pub fn output_rate_max(&self) -> f64 {
        self.output_rate_max
    }

    /// Checks one sample; a sample that passes becomes the last one.
    pub fn check(&mut self, t_s: f64, omega_m: f64, omega_v: f64) -> Option<Fault> {
        let motor_ok = omega_m.is_finite() && libm::fabs(omega_m) <= self.w_max;
        let output_ok = omega_v.is_finite() && libm::fabs(omega_v * self.ratio_2) <= self.w_max;
        let mut fault = match (motor_ok, output_ok) {
            (false, _) => Some(Fault::MotorSensor),
            (true, false) => Some(Fault::OutputSensor),
            _ => None,
        };
        if fault.is_none() && t_s.is_finite() {
            if let Some((t0, wm0, wv0)) = self.last {
                let dt = t_s - t0;
                if dt > 0.0 {
                    if libm::fabs(omega_m - wm0) > self.motor_rate_max * dt + RATE_FLOOR_RAD_S {
                        fault = Some(Fault::MotorSensor);
                    } else if libm::fabs(omega_v - wv0)
                        > self.output_rate_max * dt + RATE_FLOOR_RAD_S / self.ratio_2
                    {
                        fault = Some(Fault::OutputSensor);
                    }
                }
            }
            if fault.is_none() {
                self.last = Some((t_s, omega_m, omega_v));
            }
        }
        fault
    }
}
