//! The controller's own model of its actuators, and their inverse.
//!
//! The controller knows what it commanded and the actuators' first-order model (paper,
//! "Actuator"), so it tracks their outputs `T̂_m, ĉ_1, ĉ_2` with the same exact zero-order-hold
//! update as the plant, without measuring them. Its inverse is the deadbeat command that
//! brings a lag from `x̂` to a wanted value `x*` at the end of one sample `T`:
//!
//! `x' = (x* - x̂ e^(-T/theta)) / (1 - e^(-T/theta))`,
//!
//! clipped to the actuator's range: this is the "inversed actuator dynamics" the paper asks
//! the torque generator to pre-consider.

use powershift_plant::MachineParams;
use powershift_plant::actuator::FirstOrderLag;

/// Model of the motor torque actuator and both clutch actuators.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActuatorModel {
    motor: FirstOrderLag,
    clutch: [FirstOrderLag; 2],
    decay: [f64; 3],
    /// Each lag's mean-value factor over one period ([`FirstOrderLag::mean_factor`]).
    mean_factor: [f64; 3],
    period_s: f64,
    /// A first command has been recorded ([`Self::record`]).
    primed: bool,
}

impl ActuatorModel {
    /// A model for `p`, sampled every `period_s`, with every actuator at zero.
    pub fn new(p: &MachineParams, period_s: f64) -> Self {
        let d = |theta: f64| libm::exp(-period_s / theta);
        Self {
            motor: FirstOrderLag::at_rest(p.theta_m_s, 0.0, 0.0),
            clutch: [
                FirstOrderLag::at_rest(p.theta_c1_s, 0.0, 0.0),
                FirstOrderLag::at_rest(p.theta_c2_s, 0.0, 0.0),
            ],
            decay: [d(p.theta_m_s), d(p.theta_c1_s), d(p.theta_c2_s)],
            mean_factor: [
                FirstOrderLag::mean_factor(period_s, p.theta_m_s),
                FirstOrderLag::mean_factor(period_s, p.theta_c1_s),
                FirstOrderLag::mean_factor(period_s, p.theta_c2_s),
            ],
            period_s,
            primed: false,
        }
    }

    /// Starts every actuator at rest at `x` at time `t_s`.
    pub fn reset(&mut self, t_s: f64, motor_nm: f64, capacity_nm: [f64; 2]) {
        self.motor = FirstOrderLag::at_rest(self.motor.theta_s, t_s, motor_nm);
        for k in 0..2 {
            self.clutch[k] = FirstOrderLag::at_rest(self.clutch[k].theta_s, t_s, capacity_nm[k]);
        }
    }

    /// Modelled motor actuator output at `t_s` \[N·m\].
    pub fn motor_nm(&self, t_s: f64) -> f64 {
        self.motor.value(t_s)
    }

    /// Modelled capacity of clutch `k` at `t_s` \[N·m\].
    pub fn capacity_nm(&self, k: usize, t_s: f64) -> f64 {
        self.clutch[k].value(t_s)
    }

    /// The mean modelled motor torque and capacities over `[a_s, b_s]`, with the commands in
    /// force since before `a_s`: what drove the machine over the sample just ended.
    pub fn mean(&self, a_s: f64, b_s: f64) -> (f64, [f64; 2]) {
        let lags = [&self.motor, &self.clutch[0], &self.clutch[1]];
        let mut out = [0.0; 3];
        for (i, lag) in lags.iter().enumerate() {
            out[i] = if b_s - a_s == self.period_s {
                let xa = lag.value(a_s);
                lag.target + (xa - lag.target) * self.mean_factor[i]
            } else {
                lag.mean(a_s, b_s)
            };
        }
        (out[0], [out[1], out[2]])
    }

    /// Rate of change of clutch `k`'s capacity just after commanding `cmd` at `t_s`.
    pub fn capacity_rate(&self, k: usize, t_s: f64, cmd: f64) -> f64 {
        (cmd - self.clutch[k].value(t_s)) / self.clutch[k].theta_s
    }

    /// Time constant of the motor actuator \[s\].
    pub fn theta_m_s(&self) -> f64 {
        self.motor.theta_s
    }

    /// The capacity command that brings clutch `k` to `target` one sample after `t_s`.
    pub fn deadbeat_capacity(&self, k: usize, t_s: f64, target: f64) -> f64 {
        let e = self.decay[1 + k];
        (target - self.clutch[k].value(t_s) * e) / (1.0 - e)
    }

    /// Motor actuator output one sample after `t_s` if `cmd` is commanded at `t_s`.
    pub fn predict_motor(&self, t_s: f64, cmd: f64) -> f64 {
        cmd + (self.motor.value(t_s) - cmd) * self.decay[0]
    }

    /// Clutch `k`'s capacity one sample after `t_s` if `cmd` is commanded at `t_s`.
    pub fn predict_capacity(&self, k: usize, t_s: f64, cmd: f64) -> f64 {
        let e = self.decay[1 + k];
        cmd + (self.clutch[k].value(t_s) - cmd) * e
    }

    /// The motor's acceleration with no clutch stuck, `(T_m - T_c)/J_m` \[rad/s²\], each
    /// clutch transmitting `gain_k` times its modelled capacity in the direction of its
    /// measured slip: what the monitor's response check compares the measured motor speed with.
    pub fn free_motor_accel(
        &self,
        m: &crate::Measurement,
        ratio: [f64; 2],
        j_m: f64,
        gain: [f64; 2],
    ) -> f64 {
        let t_c = self.slipping_torques_nm(m, ratio, gain);
        (self.motor_nm(m.t_s) - (t_c[0] + t_c[1])) / j_m
    }

    /// Each clutch's torque on the motor with both slipping \[N·m\]: `gain_k` times its
    /// modelled capacity, in the direction of its measured slip `w_m - R_k w_v`.
    pub fn slipping_torques_nm(
        &self,
        m: &crate::Measurement,
        ratio: [f64; 2],
        gain: [f64; 2],
    ) -> [f64; 2] {
        core::array::from_fn(|k| {
            let s = m.omega_m_rad_s - ratio[k] * m.omega_v_rad_s;
            let c = gain[k] * self.capacity_nm(k, m.t_s);
            if s < 0.0 { -c } else { c }
        })
    }

    /// What the model predicts at this sample for the monitor's response and release checks:
    /// [`Self::free_motor_accel`] with each clutch's `(gain, its standard deviation)`, how
    /// uncertain that is, and whether the clutch of `released` (the gear being left,
    /// whose clutch has been let go) has less than `open_below_nm` of modelled capacity. The
    /// oncoming clutch is not checked: before it engages the motor is brought to its speed on
    /// purpose, and may linger near it.
    pub fn response_model(
        &self,
        m: &crate::Measurement,
        ratio: [f64; 2],
        j_m: f64,
        gain: [(f64, f64); 2],
        released: crate::Gear,
        open_below_nm: f64,
    ) -> crate::monitor::ResponseModel {
        let mut open = [false; 2];
        let k = released.index();
        open[k] = self.capacity_nm(k, m.t_s) < open_below_nm;
        // Each clutch's gain uncertainty times its capacity, over the motor's inertia.
        let mut var = 0.0;
        for (c, &(_, sd)) in gain.iter().enumerate() {
            let t = sd * self.capacity_nm(c, m.t_s);
            var += t * t;
        }
        crate::monitor::ResponseModel {
            motor_accel_rad_s2: self.free_motor_accel(m, ratio, j_m, gain.map(|g| g.0)),
            motor_accel_sd_rad_s2: libm::sqrt(var) / j_m,
            open,
            frozen_only: false,
        }
    }

    /// Records the command sent at `t_s`, the bookkeeping every controller does after its
    /// step: the first one starts every actuator at rest at it (the machine is taken to start
    /// in equilibrium with the controller's first command), later ones start the lags toward
    /// it.
    pub fn record(&mut self, t_s: f64, cmd: &crate::Command) {
        if self.primed {
            self.command(t_s, cmd.motor_torque_nm, cmd.capacity_nm);
        } else {
            self.reset(t_s, cmd.motor_torque_nm, cmd.capacity_nm);
            self.primed = true;
        }
    }

    /// Records the commands sent at `t_s`.
    pub fn command(&mut self, t_s: f64, motor_nm: f64, capacity_nm: [f64; 2]) {
        self.motor.command(t_s, motor_nm);
        for k in 0..2 {
            self.clutch[k].command(t_s, capacity_nm[k]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deadbeat_command_lands_on_the_target_after_one_sample() {
        let p = MachineParams::wheel_loader_10t();
        let mut m = ActuatorModel::new(&p, 1e-3);
        m.reset(0.0, 0.0, [300.0, 0.0]);
        let cmd = m.deadbeat_capacity(0, 0.0, 280.0);
        m.command(0.0, 0.0, [cmd, 0.0]);
        assert!((m.capacity_nm(0, 1e-3) - 280.0).abs() < 1e-9);
    }
}
