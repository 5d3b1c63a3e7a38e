//! The controller's model of the service brake it commands ([`BrakeModel`]).
//!
//! The brake's capacity follows its command through a first-order lag `theta_b` (the plant's
//! model). The estimator ([`crate::estimator`]) takes the modelled brake torque as a known input
//! of the wheels' balance, so the acceleration it gives sees the brake at once, not through a
//! filter. The drive law leads by the motor's settling time `L = theta_m / (1 + G)`: a motor
//! coupled to the wheels through a clamped gear must change its torque by `J_m R Δa_v` with the
//! brake, or its inertia takes part of the drive torque (in gear 1 `eta J_m R_1²` exceeds the
//! vehicle's inertia); so the law is given the acceleration the brake will cause one `L` ahead,
//! `â_v - sign(w_v) (b̂(t + L) - b̂(t)) / J_eq` ([`BrakeModel::lead_correction`]).

use powershift_plant::actuator::FirstOrderLag;

/// The modelled brake.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BrakeModel {
    lag: FirstOrderLag,
    lead_s: f64,
}

impl BrakeModel {
    /// A brake with lag `theta_b_s`, for a drive law that settles in `lead_s`, released at 0.
    pub const fn new(theta_b_s: f64, lead_s: f64) -> Self {
        Self {
            lag: FirstOrderLag::at_rest(theta_b_s, 0.0, 0.0),
            lead_s,
        }
    }

    /// Records the command sent at `t_s`.
    pub fn command(&mut self, t_s: f64, brake_nm: f64) {
        if brake_nm.is_finite() && t_s.is_finite() {
            self.lag.command(t_s.max(self.lag.t0_s), brake_nm);
        }
    }

    /// The modelled brake torque at `t_s` \[N·m\].
    pub fn torque_nm(&self, t_s: f64) -> f64 {
        self.lag.value(t_s.max(self.lag.t0_s))
    }

    /// Its mean over `[a_s, b_s]` \[N·m\].
    pub fn mean_nm(&self, a_s: f64, b_s: f64) -> f64 {
        self.lag
            .mean(a_s.max(self.lag.t0_s), b_s.max(self.lag.t0_s))
    }

    /// The correction the drive law gives the wheels' acceleration at `t_s` for the brake's
    /// change over its lead (module doc), at wheel speed `omega_v` with equivalent inertia
    /// `j_eq_kg_m2` \[rad/s²\]; 0 while the brake is steady or the wheels stand.
    pub fn lead_correction(&self, t_s: f64, omega_v_rad_s: f64, j_eq_kg_m2: f64) -> f64 {
        if self.lag.x0 == self.lag.target || !omega_v_rad_s.is_finite() || omega_v_rad_s == 0.0 {
            return 0.0;
        }
        let change = self.torque_nm(t_s + self.lead_s) - self.torque_nm(t_s);
        -libm::copysign(1.0, omega_v_rad_s) * change / j_eq_kg_m2
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_lead_is_what_the_brake_adds_over_the_drive_laws_settling_time() {
        // A brake step of 10 kN·m at t = 0 on a machine rolling forward, J_eq = 5000 kg·m²,
        // lag 0.1 s, lead 0.02 s: the brake will have added `10 kN·m (1 - exp(-0.2))` by then.
        let mut m = BrakeModel::new(0.1, 0.02);
        assert_eq!(m.lead_correction(0.0, 5.0, 5000.0), 0.0);
        m.command(0.0, 10_000.0);
        let c = m.lead_correction(0.0, 5.0, 5000.0);
        let want = -10_000.0 * (1.0 - (-0.2f64).exp()) / 5000.0;
        assert!((c - want).abs() < 1e-12, "{c} vs {want}");
        // Long after (30 brake lags) the brake is steady: nothing left to lead but `exp(-30)`.
        assert!(m.lead_correction(3.0, 5.0, 5000.0).abs() < 1e-9);
        // Rolling backward, the brake accelerates forward: the sign follows the motion.
        assert!(m.lead_correction(0.0, -5.0, 5000.0) > 0.0);
        // The mean over the first lag is `b (1 - (1 - e^-1))`, the closed form's.
        let mean = m.mean_nm(0.0, 0.1);
        assert!((mean - 10_000.0 * (1.0 - (1.0 - (-1.0f64).exp()))).abs() < 1e-9);
    }
}
