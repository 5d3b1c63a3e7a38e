//! The motor's limits as the controller sees them.
//!
//! Torque `|T_m| <= motor_torque_max_nm`, power `|T_m w_m| <= motor_power_max_w` and speed
//! `|w_m| <= motor_speed_max_rad_s` (documented on [`powershift_plant::MachineParams`]). The
//! controller bounds every motor command by [`MotorLimits::torque_max_at`] at the measured
//! speed, so that it never asks for what the motor cannot give.

use powershift_plant::MachineParams;

/// The speed governor's band, a fraction of the speed limit: over its first half the motor
/// torque that would speed the motor up fades to zero, over its second half it turns into
/// braking, the full torque limit at the speed limit itself (so that a downhill grade cannot
/// push the motor past it).
pub const GOVERNOR_BAND: f64 = 0.05;

/// Motor limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorLimits {
    /// Torque limit \[N·m\].
    pub torque_max_nm: f64,
    /// Power limit \[W\].
    pub power_max_w: f64,
    /// Speed limit \[rad/s\].
    pub speed_max_rad_s: f64,
}

impl MotorLimits {
    /// The limits of machine `p`.
    pub fn of(p: &MachineParams) -> Self {
        Self {
            torque_max_nm: p.motor_torque_max_nm,
            power_max_w: p.motor_power_max_w,
            speed_max_rad_s: p.motor_speed_max_rad_s,
        }
    }

    /// Largest torque magnitude available at motor speed `omega_m` \[N·m\].
    #[inline]
    pub fn torque_max_at(&self, omega_m_rad_s: f64) -> f64 {
        let w = libm::fabs(omega_m_rad_s);
        if w * self.torque_max_nm > self.power_max_w {
            self.power_max_w / w
        } else {
            self.torque_max_nm
        }
    }
}

/// The speed governor's factor on the torque that would speed the motor up, at the governed
/// speed `omega_gov_rad_s` (the larger of the measured motor speed and the one the output
/// implies through the coupled gear): 1 below `w_max - band`, 0 at `w_max - band/2`, -1 (full
/// braking) at `w_max` and above, linear between; `band` is
/// [`GOVERNOR_BAND`] of `w_max`. A governor that only cut the driving
/// torque would let a downhill grade push the motor past its limit.
#[inline]
pub fn governor_fade(speed_max_rad_s: f64, omega_gov_rad_s: f64) -> f64 {
    let band = GOVERNOR_BAND * speed_max_rad_s;
    ((speed_max_rad_s - 0.5 * band - omega_gov_rad_s) / (0.5 * band)).clamp(-1.0, 1.0)
}

/// The motor torque range `(min, max)` under the governor's `fade` ([`governor_fade`]), with
/// `limit` the torque available at the motor's speed `omega_m`: the governor cuts (and, for a
/// negative fade, turns into braking) only the torque that would speed the motor up further.
#[inline]
pub fn governed_range(limit: f64, fade: f64, omega_m_rad_s: f64) -> (f64, f64) {
    if omega_m_rad_s >= 0.0 {
        (-limit, limit * fade)
    } else {
        (-limit * fade, limit)
    }
}

/// Torque gain from the engaged clutch to the wheels through total ratio `r`, for a drive
/// torque `drive_nm` at wheel speed `omega_v`: `eta r` while the gearbox drives the wheels,
/// `r / eta` while the wheels drive the gearbox (braking while moving, or a forward torque
/// while rolling back), as the plant's final drive has it, so that it always dissipates.
#[inline]
pub fn wheel_gain(eta: f64, r: f64, drive_nm: f64, omega_v_rad_s: f64) -> f64 {
    if drive_nm * omega_v_rad_s < 0.0 {
        r / eta
    } else {
        eta * r
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn corner_speed_separates_torque_and_power_limits() {
        let l = MotorLimits::of(&MachineParams::wheel_loader_10t());
        let corner = l.power_max_w / l.torque_max_nm;
        assert_eq!(l.torque_max_at(0.5 * corner), l.torque_max_nm);
        assert!((l.torque_max_at(2.0 * corner) - 0.5 * l.torque_max_nm).abs() < 1e-9);
    }

    #[test]
    fn the_governor_fades_the_torque_over_its_band_and_brakes_at_the_limit() {
        let w = 400.0;
        let band = GOVERNOR_BAND * w;
        assert_eq!(governor_fade(w, w - band - 1.0), 1.0);
        assert!((governor_fade(w, w - 0.75 * band) - 0.5).abs() < 1e-12);
        assert!(governor_fade(w, w - 0.5 * band).abs() < 1e-12);
        assert_eq!(governor_fade(w, w), -1.0);
        assert_eq!(governor_fade(w, 2.0 * w), -1.0);
    }
}
