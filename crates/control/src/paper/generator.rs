//! The torque generator: motor and clutch commands for the phase the selector chose.

use super::{Constants, constants};
use crate::Gear;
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

fn sgn(v: f64) -> f64 {
    if v < 0.0 { -1.0 } else { 1.0 }
}

/// Capacity that delivers `drive_nm` at the wheels through gear `g` alone, `T_d / (eta R_g)`.
pub(super) fn tracking_capacity(k: &Constants, g: Gear, drive_nm: f64) -> f64 {
    drive_nm / (k.eta * k.ratio[g.index()])
}

/// Drive law in gear `g`: `T_d*/(eta R_g) + J_m R_g â_v`, bounded by the motor.
pub(super) fn drive_motor(k: &Constants, s: &Sample, g: Gear, drive_nm: f64) -> f64 {
    let r = k.ratio[g.index()];
    let gain = crate::limits::wheel_gain(k.eta, r, drive_nm, s.omega_v);
    (drive_nm / gain + k.j_m * r * s.accel_v).clamp(s.motor_min_nm, s.motor_max_nm)
}

/// The drive law with the motor lag compensated: the command leads the target by
/// `DRIVE_LEAD_GAIN` times the modelled error, `T_m' = T* + G (T* - T̂_m)`, so that the motor
/// settles with `theta_m / (1 + G)` instead of `theta_m` (after a lock-up, for instance).
pub(super) fn drive_motor_led(k: &Constants, s: &Sample, g: Gear, drive_nm: f64) -> f64 {
    let target = drive_motor(k, s, g, drive_nm);
    (target + constants::DRIVE_LEAD_GAIN * (target - s.motor_nm))
        .clamp(s.motor_min_nm, s.motor_max_nm)
}

/// Critically damped slip law toward `omega0`: `u = -(s - Ω0)/(4 theta_m²)`.
pub(super) fn critically_damped(k: &Constants, slip: f64, omega0: f64) -> f64 {
    -(slip - omega0) / (4.0 * k.theta_m * k.theta_m)
}

/// Critically damped slip law of natural frequency `wn` toward `omega0`, with slip-rate
/// feedback: `u = -wn² (s - Ω0) - (2 wn - 1/theta_m) ṡ`. With `wn = 1/(2 theta_m)` the rate
/// term vanishes and this is [`critically_damped`], whose damping comes from the motor lag.
pub(super) fn critically_damped_at(
    k: &Constants,
    slip: f64,
    rate: f64,
    omega0: f64,
    wn: f64,
) -> f64 {
    -wn * wn * (slip - omega0) - (2.0 * wn - 1.0 / k.theta_m) * rate
}

/// Motor command realising `s'' + s'/theta_m = u` for the slip of the clutch of gear `g`
/// (eq. ddws inverted): `T_m' = T_c + J_m R â_v + theta_m (J_m u + T_c')`, bounded by the
/// motor's limits (it may brake: the slip laws need that when the demand falls during a
/// shift). `cap_cmd` are the capacity commands of this sample, from which `T_c'` follows
/// through the actuator model.
pub(super) fn slip_motor(
    k: &Constants,
    act: &ActuatorModel,
    s: &Sample,
    g: Gear,
    u: f64,
    cap_cmd: [f64; 2],
) -> f64 {
    let r = k.ratio[g.index()];
    let mut tc_rate = 0.0;
    for (c, cmd) in cap_cmd.iter().enumerate() {
        tc_rate += sgn(s.slip[c]) * act.capacity_rate(c, s.t_s, *cmd);
    }
    let t = s.clutch_torque() + k.j_m * r * s.accel_v + k.theta_m * (k.j_m * u + tc_rate);
    t.clamp(s.motor_min_nm, s.motor_max_nm)
}

/// Bounds a motor command to the shift range.
pub(super) fn bound_shift_motor(s: &Sample, t: f64) -> f64 {
    t.clamp(
        constants::SHIFT_MOTOR_TORQUE_MIN_NM.min(s.motor_max_nm),
        s.motor_max_nm,
    )
}

/// The controller's estimate of the rate of the slip of the clutch of gear `g`, from the
/// motor balance `J_m w_m' = T_m - T_c`: `ṡ = (T̂_m - T_c)/J_m - R â_v`.
pub(super) fn slip_rate(k: &Constants, s: &Sample, g: Gear) -> f64 {
    (s.motor_nm - s.clutch_torque()) / k.j_m - k.ratio[g.index()] * s.accel_v
}
