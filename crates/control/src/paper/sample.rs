//! What the generator and the selector read of one sample: the estimated speeds, slips and slip
//! rates ([`crate::estimator`]), the modelled actuators with the clutches' estimated friction
//! gains, and the motor's torque range at the estimated speed under its limits and the speed
//! governor ([`crate::limits`]).

use super::Constants;
use crate::actuators::ActuatorModel;
use crate::damping::ShaftFeed;
use crate::estimator::Estimate;

/// Signals of one sample that every phase uses.
#[derive(Debug, Clone, Copy)]
pub(super) struct Sample {
    pub t_s: f64,
    pub omega_m: f64,
    pub omega_v: f64,
    pub slip: [f64; 2],
    /// Their standard deviations.
    pub slip_sd: [f64; 2],
    /// Whether each clutch is stuck in the estimator's model.
    pub stuck: [bool; 2],
    /// ...and has been for longer than its lock-up is in doubt ([`crate::estimator::Stuck`]).
    pub stuck_sure: [bool; 2],
    /// Estimated slip rates.
    pub slip_rate: [f64; 2],
    /// The wheels' acceleration the laws are given.
    pub accel_v: f64,
    /// Modelled motor torque after the power limit at the estimated speed.
    pub motor_nm: f64,
    /// Modelled clutch capacities.
    pub capacity: [f64; 2],
    /// Estimated friction gains: a clutch slipping at capacity `c` transmits `gain c`.
    pub gain: [f64; 2],
    /// The estimated disturbance of the motor's acceleration \[rad/s²\]: what the motor laws
    /// take off their acceleration feed-forward (a disturbance observer).
    pub motor_dist: f64,
    /// Largest motor torque available at the measured speed: torque and power limits, and
    /// the speed governor (it fades to zero over the last `GOVERNOR_BAND` of the speed limit).
    pub motor_max_nm: f64,
    /// Most negative motor torque available (torque and power limits).
    pub motor_min_nm: f64,
    /// Whether the speed governor is cutting the available torque.
    pub governed: bool,
    /// The drive shaft, when the model has one and its compliance is treated
    /// ([`crate::damping`]): what the drive laws use instead of the rigid inertia term.
    pub shaft: Option<ShaftFeed>,
}

impl Sample {
    pub fn new(
        k: &Constants,
        act: &ActuatorModel,
        t_s: f64,
        e: &Estimate,
        stuck: Option<crate::estimator::Stuck>,
        measured_m: Option<f64>,
        accel_v: f64,
        guard_ratio: f64,
    ) -> Self {
        let (mut stuck_now, mut sure) = ([false; 2], [false; 2]);
        if let Some(st) = stuck {
            stuck_now[st.gear.index()] = true;
            sure[st.gear.index()] = t_s - st.since_s >= st.doubt_s;
        }
        let (omega_m, omega_v) = (e.omega_m_rad_s, e.omega_v_rad_s);
        // The motor's limits at the faster of the estimated and the trusted measured speed:
        // the estimate lags a true change by its filter, and the power limit must hold anyway.
        let w_m = match measured_m.filter(|w| w.is_finite()) {
            Some(w) if libm::fabs(w) > libm::fabs(omega_m) => w,
            _ => omega_m,
        };
        let limit = k.limits.torque_max_at(w_m);
        // The governor watches the larger of the measured motor speed and the speed the
        // output sensor implies through `guard_ratio` (the gear that carries, or is taking,
        // the drive): a motor speed sensor stuck low cannot blind it.
        let w_gov = libm::fabs(w_m).max(guard_ratio * libm::fabs(omega_v));
        // ...and leads by the motor's lag: the torque it cuts now acts only that much later, so
        // it watches the speed the gear will have reached by then (the wheels' acceleration
        // through that gear, when it speeds the motor up).
        let lead = 2.0 * k.theta_m * (guard_ratio * accel_v * omega_v.signum()).max(0.0);
        let lead = if lead.is_finite() { lead } else { 0.0 };
        let fade = crate::limits::governor_fade(k.limits.speed_max_rad_s, w_gov + lead);
        // The governor cuts the torque that would speed the motor up further.
        let (motor_min_nm, motor_max_nm) = crate::limits::governed_range(limit, fade, w_m);
        Self {
            t_s,
            omega_m,
            omega_v,
            slip: e.slip_rad_s,
            slip_sd: e.slip_sd_rad_s,
            stuck: stuck_now,
            stuck_sure: sure,
            slip_rate: e.slip_rate_rad_s2,
            accel_v,
            motor_nm: act.motor_nm(t_s).clamp(-limit, limit),
            capacity: [act.capacity_nm(0, t_s), act.capacity_nm(1, t_s)],
            gain: e.gain,
            motor_dist: e.motor_disturbance_rad_s2,
            motor_max_nm,
            motor_min_nm,
            governed: fade < 1.0,
            shaft: None,
        }
    }

    /// Torque of the slipping clutches on the motor shaft, each at its capacity times its gain
    /// in the direction of its slip.
    pub fn clutch_torque(&self) -> f64 {
        sgn(self.slip[0]) * self.gain[0] * self.capacity[0]
            + sgn(self.slip[1]) * self.gain[1] * self.capacity[1]
    }

    /// What clutch `k` transmits while it slips: its modelled capacity times its gain \[N·m\].
    pub fn transmitted(&self, k: usize) -> f64 {
        self.gain[k] * self.capacity[k]
    }
}

pub(super) fn sgn(v: f64) -> f64 {
    if v < 0.0 { -1.0 } else { 1.0 }
}
