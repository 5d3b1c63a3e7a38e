//! Driving resistance at the wheels: rolling, grade and aerodynamic drag.
//!
//! `T_v = r (f_r m g cos a · sign(v) + m g sin a + ½ rho c_w A v|v|)` (notes section 1; the
//! paper gives `c_w, A, rho` but neither grade nor rolling coefficient, which are scenario inputs).
//! Rolling resistance is Coulomb-like: while the vehicle moves it opposes the motion with its
//! full value, and at standstill it holds the vehicle with any reaction up to that value
//! (see [`crate::modes::VehicleMode`]).

use crate::modes::Dir;
use crate::params::{MachineParams, Range};

/// The road the machine drives on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Road {
    /// Grade in percent, `100 tan a`; positive is uphill in the driving direction \[%\].
    pub grade_percent: f64,
    /// Rolling resistance coefficient `f_r` \[-\]. Wheel loaders on gravel: 0.02–0.04.
    pub rolling_resistance: f64,
}

impl Default for Road {
    fn default() -> Self {
        Self {
            grade_percent: 0.0,
            rolling_resistance: 0.02,
        }
    }
}

/// Allowed grade \[%\]: ±100 % is a 45° slope.
pub const GRADE_RANGE: Range = Range::closed(-100.0, 100.0);
/// Allowed rolling resistance coefficient \[-\].
pub const ROLLING_RANGE: Range = Range::closed(0.0, 1.0);

/// Resistance terms at the wheels, precomputed for one machine on one road.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Resistance {
    /// Grade torque `r m g sin a` \[N·m\].
    pub grade_nm: f64,
    /// Full rolling resistance torque `r f_r m g cos a` \[N·m\], at least 0.
    pub rolling_nm: f64,
    /// Aerodynamic coefficient `k` in `T_aero = k ω_v |ω_v|`, `k = ½ rho c_w A r³` \[N·m·s²\].
    pub aero_nm_s2: f64,
}

impl Resistance {
    /// Resistance of `machine` on `road`.
    pub fn new(machine: &MachineParams, road: &Road) -> Self {
        let a = libm::atan(road.grade_percent / 100.0);
        let r = machine.wheel_radius_m;
        let w = machine.mass_kg * machine.gravity_m_s2;
        Self {
            grade_nm: r * w * libm::sin(a),
            rolling_nm: r * road.rolling_resistance * w * libm::cos(a),
            aero_nm_s2: 0.5
                * machine.air_density_kg_m3
                * machine.drag_coefficient
                * machine.frontal_area_m2
                * r
                * r
                * r,
        }
    }

    /// Aerodynamic drag torque at wheel speed `omega_v` \[N·m\].
    pub fn aero_nm(&self, omega_v_rad_s: f64) -> f64 {
        self.aero_nm_s2 * omega_v_rad_s * libm::fabs(omega_v_rad_s)
    }

    /// The road's resistance `T_v` while the vehicle rolls in direction `dir` at wheel speed
    /// `omega_v`: grade, the full rolling resistance against the motion, and drag \[N·m\].
    pub fn road_nm(&self, dir: Dir, omega_v_rad_s: f64) -> f64 {
        self.grade_nm + self.rolling_nm * dir.sign() + self.aero_nm(omega_v_rad_s)
    }

    /// The resistance a steady motion at wheel speed `omega_v` overcomes \[N·m\]: rolling the way
    /// the wheels turn ([`Resistance::road_nm`]), and at standstill the grade alone, since the
    /// rolling contact then holds with whatever reaction it needs.
    pub fn steady_nm(&self, omega_v_rad_s: f64) -> f64 {
        if omega_v_rad_s == 0.0 {
            self.grade_nm
        } else {
            self.road_nm(Dir::of(omega_v_rad_s), omega_v_rad_s)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resistance_of_the_paper_machine_on_ten_percent() {
        let m = MachineParams::wheel_loader_10t();
        let road = Road {
            grade_percent: 10.0,
            rolling_resistance: 0.02,
        };
        let res = Resistance::new(&m, &road);
        // sin(atan 0.1) = 0.1/sqrt(1.01), cos = 1/sqrt(1.01)
        let s = 1.0 / (1.01f64).sqrt();
        let w = 9450.0 * 9.81 * 0.615;
        assert!((res.grade_nm - w * 0.1 * s).abs() < 1e-9 * w);
        assert!((res.rolling_nm - w * 0.02 * s).abs() < 1e-9 * w);
        // At 10 m/s the drag force is 0.5 * 1.293 * 0.8 * 0.8 * 100 = 41.376 N.
        let omega = 10.0 / 0.615;
        assert!((res.aero_nm(omega) - 41.376 * 0.615).abs() < 1e-9);
        assert!((res.aero_nm(-omega) + 41.376 * 0.615).abs() < 1e-9);
    }
}
