//! The controller's model of the service brake it commands ([`BrakeModel`]).

use super::law::BRAKE_OFF_NM;

/// The controller's model of the brake it commands, for the drive law's feed-forward: the
/// brake changes the wheels' acceleration, and a motor coupled to them through a clamped gear
/// must change its torque by `J_m R Δa_v` with it, or its inertia takes part of the drive torque
/// (in gear 1 `eta J_m R_1²` exceeds the vehicle's inertia). The measured acceleration estimate
/// sees the brake only through its filter, and the motor follows with its lag: while the brake
/// acts, the law is given the acceleration the modelled inputs cause, in place of the filtered
/// one, `â_v + ((D̂ - D̂_f) - sign(w_v) (b̂(t + L) - b̂_f)) / (J_v + eta J_m R²)`, with `b̂` the
/// brake's first-order lag, `D̂` the wheel torque of the modelled motor torque (which rises
/// with the feed-forward as the brake comes in), `_f` each filtered as the estimate filters,
/// and `L` the drive law's settling time `theta_m / (1 + G)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BrakeModel {
    theta_b_s: f64,
    tau_s: f64,
    lead_s: f64,
    /// The command in force \[N·m\].
    cmd_nm: f64,
    /// The modelled capacity at `t_s` \[N·m\].
    b_nm: f64,
    /// It filtered as the acceleration estimate \[N·m\].
    filtered_nm: f64,
    /// The modelled motor's wheel torque filtered as the acceleration estimate \[N·m\].
    drive_filtered_nm: f64,
    t_s: f64,
    primed: bool,
    /// The drive torque's filter starts afresh at the next correction.
    drive_fresh: bool,
    /// The last step and its two decay factors (brake lag, estimate filter), taken again only
    /// when the step changes.
    last_dt_s: f64,
    decay_b: f64,
    alpha: f64,
    /// `exp(-L/theta_b)`.
    lead_decay: f64,
}

impl BrakeModel {
    /// A model of a brake with lag `theta_b_s`, seen through an acceleration estimate filtered
    /// with `tau_s`, for a drive law that settles in `lead_s`.
    pub const fn new(theta_b_s: f64, tau_s: f64, lead_s: f64) -> Self {
        Self {
            theta_b_s,
            tau_s,
            lead_s,
            cmd_nm: 0.0,
            b_nm: 0.0,
            filtered_nm: 0.0,
            drive_filtered_nm: 0.0,
            t_s: 0.0,
            primed: false,
            drive_fresh: true,
            last_dt_s: f64::NAN,
            decay_b: 0.0,
            alpha: 0.0,
            lead_decay: f64::NAN,
        }
    }

    /// Whether the brake is commanded, or its modelled torque (or the estimate's view of it)
    /// has not yet decayed: only then is there a correction to compute.
    pub fn is_active(&self) -> bool {
        self.cmd_nm != 0.0 || self.b_nm != 0.0 || self.filtered_nm != 0.0
    }

    /// Advances the model to `t_s` while it is not active ([`Self::is_active`]): nothing to
    /// correct, and nothing to filter. When the brake comes in, the drive torque's filtered
    /// value starts at the drive torque then (steady before the brake, as the estimate sees it).
    pub fn idle(&mut self, t_s: f64) {
        if t_s.is_finite() {
            self.t_s = t_s;
            self.primed = true;
            self.drive_fresh = true;
        }
    }

    /// Records the command sent at this sample.
    pub fn command(&mut self, brake_nm: f64) {
        if brake_nm.is_finite() {
            self.cmd_nm = brake_nm;
        }
    }

    /// Advances the model to `t_s` and returns the correction to the measured acceleration
    /// estimate \[rad/s²\] at wheel speed `omega_v` with equivalent inertia `j_eq_kg_m2`, the
    /// modelled motor torque giving `drive_nm` at the wheels (0 while the machine stands or the
    /// brake is, and was, off).
    pub fn accel_correction(
        &mut self,
        t_s: f64,
        omega_v_rad_s: f64,
        j_eq_kg_m2: f64,
        drive_nm: f64,
    ) -> f64 {
        if !t_s.is_finite() {
            return 0.0;
        }
        let drive_nm = if drive_nm.is_finite() { drive_nm } else { 0.0 };
        if !self.primed {
            self.primed = true;
            self.t_s = t_s;
        }
        if self.drive_fresh {
            self.drive_fresh = false;
            self.drive_filtered_nm = drive_nm;
        }
        let dt = t_s - self.t_s;
        if dt > 0.0 {
            if dt != self.last_dt_s {
                self.last_dt_s = dt;
                self.decay_b = libm::exp(-dt / self.theta_b_s);
                self.alpha = 1.0 - libm::exp(-dt / self.tau_s);
            }
            let alpha = self.alpha;
            self.b_nm = self.cmd_nm + (self.b_nm - self.cmd_nm) * self.decay_b;
            self.filtered_nm += alpha * (self.b_nm - self.filtered_nm);
            self.drive_filtered_nm += alpha * (drive_nm - self.drive_filtered_nm);
            self.t_s = t_s;
        }
        if self.cmd_nm == 0.0 && self.b_nm + self.filtered_nm < BRAKE_OFF_NM {
            // Let go and settled: the estimate is the measured one again, exactly.
            self.b_nm = 0.0;
            self.filtered_nm = 0.0;
            return 0.0;
        }
        if !omega_v_rad_s.is_finite() || omega_v_rad_s == 0.0 || j_eq_kg_m2 <= 0.0 {
            return 0.0;
        }
        if self.lead_decay.is_nan() {
            self.lead_decay = libm::exp(-self.lead_s / self.theta_b_s);
        }
        let ahead = self.cmd_nm + (self.b_nm - self.cmd_nm) * self.lead_decay;
        let brake = libm::copysign(1.0, omega_v_rad_s) * (self.filtered_nm - ahead);
        (brake + drive_nm - self.drive_filtered_nm) / j_eq_kg_m2
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_brake_model_corrects_the_filtered_estimate_by_what_the_brake_will_have_added() {
        // A brake step of 10 kN·m at t = 0 on a machine rolling forward, J_eq = 5000 kg·m²:
        // at once, the filtered estimate has seen nothing and the brake (lag 0.1 s) will have
        // added `10 kN·m (1 - exp(-L/theta_b))` after the lead L: the correction is that over J_eq.
        let mut m = BrakeModel::new(0.1, 0.02, 0.02);
        assert_eq!(m.accel_correction(0.0, 5.0, 5000.0, 0.0), 0.0);
        m.command(10_000.0);
        let c = m.accel_correction(0.0, 5.0, 5000.0, 0.0);
        let want = -10_000.0 * (1.0 - (-0.2f64).exp()) / 5000.0;
        assert!((c - want).abs() < 1e-12, "{c} vs {want}");
        // Long after (30 brake lags), the estimate has caught up with a steady brake: no
        // correction left but the lag's `exp(-30)`.
        let mut c = 0.0;
        for k in 1..=3000 {
            c = m.accel_correction(k as f64 * 1e-3, 5.0, 5000.0, 0.0);
        }
        assert!(c.abs() < 1e-9, "{c}");
        // Rolling backward, the brake accelerates forward: the sign follows the motion.
        let mut m = BrakeModel::new(0.1, 0.02, 0.02);
        m.command(10_000.0);
        assert!(m.accel_correction(0.0, -5.0, 5000.0, 0.0) > 0.0);
    }
}
