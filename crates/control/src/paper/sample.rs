//! What the generator and the selector read of one sample: the measured speeds and slips, the
//! rate estimates, the modelled actuators, and the motor's torque range at the measured speed
//! under its limits and the speed governor ([`crate::limits`]).

use super::Constants;
use crate::actuators::ActuatorModel;

/// Signals of one sample that every phase uses.
#[derive(Debug, Clone, Copy)]
pub(super) struct Sample {
    pub t_s: f64,
    pub omega_m: f64,
    pub omega_v: f64,
    pub slip: [f64; 2],
    /// Measured slip rates: the measured slips differentiated and low-passed.
    pub slip_rate_meas: [f64; 2],
    pub accel_v: f64,
    /// Modelled motor torque after the power limit at the measured speed.
    pub motor_nm: f64,
    /// Modelled clutch capacities.
    pub capacity: [f64; 2],
    /// Largest motor torque available at the measured speed: torque and power limits, and
    /// the speed governor (it fades to zero over the last `GOVERNOR_BAND` of the speed limit).
    pub motor_max_nm: f64,
    /// Most negative motor torque available (torque and power limits).
    pub motor_min_nm: f64,
    /// Whether the speed governor is cutting the available torque.
    pub governed: bool,
}

impl Sample {
    pub fn new(
        k: &Constants,
        act: &ActuatorModel,
        m: &crate::Measurement,
        accel_v: f64,
        slip_rate_meas: [f64; 2],
        guard_ratio: f64,
    ) -> Self {
        let (omega_m, omega_v) = (m.omega_m_rad_s, m.omega_v_rad_s);
        let limit = k.limits.torque_max_at(omega_m);
        // The governor watches the larger of the measured motor speed and the speed the
        // output sensor implies through `guard_ratio` (the gear that carries, or is taking,
        // the drive): a motor speed sensor stuck low cannot blind it.
        let w_gov = libm::fabs(omega_m).max(guard_ratio * libm::fabs(omega_v));
        // ...and leads by the motor's lag: the torque it cuts now acts only that much later, so
        // it watches the speed the gear will have reached by then (the wheels' acceleration
        // through that gear, when it speeds the motor up).
        let lead = 2.0 * k.theta_m * (guard_ratio * accel_v * omega_v.signum()).max(0.0);
        let lead = if lead.is_finite() { lead } else { 0.0 };
        let fade = crate::limits::governor_fade(k.limits.speed_max_rad_s, w_gov + lead);
        // The governor cuts the torque that would speed the motor up further.
        let (motor_min_nm, motor_max_nm) = crate::limits::governed_range(limit, fade, omega_m);
        Self {
            t_s: m.t_s,
            omega_m,
            omega_v,
            slip: [
                omega_m - k.ratio[0] * omega_v,
                omega_m - k.ratio[1] * omega_v,
            ],
            slip_rate_meas,
            accel_v,
            motor_nm: act.motor_nm(m.t_s).clamp(-limit, limit),
            capacity: [act.capacity_nm(0, m.t_s), act.capacity_nm(1, m.t_s)],
            motor_max_nm,
            motor_min_nm,
            governed: fade < 1.0,
        }
    }

    /// Torque of the slipping clutches on the motor shaft, each at its capacity in the
    /// direction of its slip.
    pub fn clutch_torque(&self) -> f64 {
        sgn(self.slip[0]) * self.capacity[0] + sgn(self.slip[1]) * self.capacity[1]
    }
}

pub(super) fn sgn(v: f64) -> f64 {
    if v < 0.0 { -1.0 } else { 1.0 }
}
