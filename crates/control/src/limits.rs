//! The motor's limits as the controller sees them.
//!
//! Torque `|T_m| <= motor_torque_max_nm`, power `|T_m w_m| <= motor_power_max_w` and speed
//! `|w_m| <= motor_speed_max_rad_s` (documented on [`powershift_plant::MachineParams`]). The
//! controller bounds every motor command by [`MotorLimits::torque_max_at`] at the measured
//! speed, so that it never asks for what the motor cannot give.

use crate::Reason;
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

    /// Whether the power limit, not the torque limit, bounds the motor at `omega_m` (above the
    /// corner speed `P_max / T_max`).
    #[inline]
    pub fn power_bound_at(&self, omega_m_rad_s: f64) -> bool {
        libm::fabs(omega_m_rad_s) * self.torque_max_nm > self.power_max_w
    }

    /// The drive torques at the wheels the engaged gear (total ratio `r`, efficiency `eta`) can
    /// deliver with its clutch stuck, `(lo, hi)` \[N·m\]: `T_d = K (T_m - J_m r â_v)` with `K` the
    /// flow-dependent gain ([`wheel_gain`]) and `|T_m|` at most [`MotorLimits::torque_max_at`]
    /// the measured motor speed; in steady state above the corner speed, `hi = eta P_max / w_v`.
    #[inline]
    pub fn drive_range_nm(&self, k: &DriveInGear) -> (f64, f64) {
        let t_max = self.torque_max_at(k.omega_m_rad_s);
        let inertia = k.j_m_kg_m2 * k.ratio * k.accel_v_rad_s2;
        let w = k.omega_v_rad_s;
        let hi = wheel_gain(k.eta, k.ratio, 1.0, w) * (t_max - inertia);
        let lo = wheel_gain(k.eta, k.ratio, -1.0, w) * (-t_max - inertia);
        (lo.min(hi), hi.max(lo))
    }

    /// `tracked_nm` bounded to [`MotorLimits::drive_range_nm`], with what bounded it: `None`
    /// when it is within the range, else [`Reason::DemandBoundedByMotorPower`] above the
    /// corner speed and [`Reason::DemandBoundedByMotor`] below it. A bound only ever brings the
    /// tracked torque toward zero: a range that excludes zero (an acceleration estimate whose
    /// inertia term exceeds the motor's torque) bounds it at zero, never beyond the demand.
    pub fn bound_drive(&self, k: &DriveInGear, tracked_nm: f64) -> (f64, Option<Reason>) {
        let (lo, hi) = self.drive_range_nm(k);
        let bounded = if tracked_nm > hi.max(0.0) {
            hi.max(0.0)
        } else if tracked_nm < lo.min(0.0) {
            lo.min(0.0)
        } else {
            return (tracked_nm, None);
        };
        let why = if self.power_bound_at(k.omega_m_rad_s) {
            Reason::DemandBoundedByMotorPower
        } else {
            Reason::DemandBoundedByMotor
        };
        (bounded, Some(why))
    }
}

/// The state of the machine in gear that [`MotorLimits::drive_range_nm`] needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriveInGear {
    /// Total ratio of the engaged gear \[-\].
    pub ratio: f64,
    /// Driveline efficiency \[-\].
    pub eta: f64,
    /// Motor inertia \[kg·m²\].
    pub j_m_kg_m2: f64,
    /// Measured motor speed \[rad/s\].
    pub omega_m_rad_s: f64,
    /// Measured wheel speed \[rad/s\].
    pub omega_v_rad_s: f64,
    /// Estimated wheel acceleration \[rad/s²\].
    pub accel_v_rad_s2: f64,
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
    fn in_gear_the_drive_is_bounded_by_the_power_above_the_corner_and_the_torque_below() {
        let p = MachineParams::wheel_loader_10t();
        let l = MotorLimits::of(&p);
        let r = p.i_2 * p.i_final;
        let at = |omega_v: f64| DriveInGear {
            ratio: r,
            eta: p.eta,
            j_m_kg_m2: p.j_m_kg_m2,
            omega_m_rad_s: r * omega_v,
            omega_v_rad_s: omega_v,
            accel_v_rad_s2: 0.0,
        };
        let corner_v = p.motor_power_max_w / p.motor_torque_max_nm / r;
        // Steady, above the corner speed: `eta P_max / w_v`, named the power bound.
        let w = 2.0 * corner_v;
        let (t, why) = l.bound_drive(&at(w), 1e6);
        assert!((t - p.eta * p.motor_power_max_w / w).abs() <= 1e-9 * t);
        assert_eq!(why, Some(Reason::DemandBoundedByMotorPower));
        // Below it: `eta R T_max`, the torque bound; a demand within reach is left alone.
        let w = 0.5 * corner_v;
        let (t, why) = l.bound_drive(&at(w), 1e6);
        assert!((t - p.eta * r * p.motor_torque_max_nm).abs() <= 1e-9 * t);
        assert_eq!(why, Some(Reason::DemandBoundedByMotor));
        assert_eq!(l.bound_drive(&at(w), 0.5 * t), (0.5 * t, None));
        // An acceleration estimate that no motor torque could follow never raises the tracked
        // torque above the demand: its range excludes zero, and the bound is zero.
        for a in [-1e4, 1e4] {
            let k = DriveInGear {
                accel_v_rad_s2: a,
                ..at(w)
            };
            let (lo, hi) = l.drive_range_nm(&k);
            assert!(lo > 0.0 || hi < 0.0, "{a}: ({lo}, {hi})");
            for demand in [-3000.0, 3000.0] {
                let (t, _) = l.bound_drive(&k, demand);
                assert!(
                    t.abs() <= demand.abs() && t * demand >= 0.0,
                    "{a}, {demand}: {t}"
                );
            }
        }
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
