//! The pre-roll: the run starts in equilibrium (notes, "Initial conditions").
//!
//! Before `t = 0` the controller is stepped for [`SETTLE_S`] on the measurements of the steady
//! motion the machine would have if it delivered the demand exactly (wheel acceleration
//! `a* = (T_d*(0) - T_v)/J_v`, or standing still when it starts at standstill), so that its
//! estimates have converged; at `t = 0` the actuators start at rest at its command. The
//! controller sees only those measurements, never the plant's state.

use crate::scenario::Scenario;
use powershift_control::{Command, Controller, Demand, Measurement};
use powershift_plant::model::IDX_OMEGA_V;
use powershift_plant::{Plant, State};

/// Length of the pre-roll that lets the controller's estimates converge before `t = 0` \[s\].
pub const SETTLE_S: f64 = 0.2;

/// Steps `ctrl` on the measurements of steady motion at the start conditions, for
/// [`SETTLE_S`] up to (not including) `t = 0`, and returns its last command.
///
/// The speeds fed are those the machine's sensors would have read had it been delivering the
/// demand exactly: the wheel acceleration `a* = (T_d*(0) - T_v)/J_v`. This is the initial
/// condition of the experiment (a machine that has been driving steadily), computed by the
/// simulator; the controller receives only speeds, as always.
pub(crate) fn settle(
    sc: &Scenario,
    plant: &Plant,
    x: &State,
    ctrl: &mut dyn Controller,
) -> Option<Command> {
    let period = sc.controller.period_s;
    let n = (SETTLE_S / period).round() as usize;
    let omega_v0 = x[IDX_OMEGA_V];
    let accel = steady_wheel_accel(plant, omega_v0, sc.demand.value(0.0));
    let ratio = plant.driveline().ratio[sc.start_gear.index()];
    let d = Demand {
        drive_torque_nm: sc.demand.value(0.0),
        target_gear: None,
    };
    let mut last = None;
    for j in 0..n {
        let t = -((n - j) as f64) * period;
        let omega_v = omega_v0 + accel * t;
        let (cmd, _) = ctrl.step(
            &Measurement {
                t_s: t,
                omega_m_rad_s: ratio * omega_v,
                omega_v_rad_s: omega_v,
            },
            &d,
        );
        last = Some(cmd);
    }
    last
}

/// The wheel acceleration of the steady motion that delivers `demand_nm` at wheel speed
/// `omega_v0` (zero at standstill): `a* = (T_d* - T_v)/J_v`, the pre-roll's motion.
pub fn steady_wheel_accel(plant: &Plant, omega_v0: f64, demand_nm: f64) -> f64 {
    if omega_v0 == 0.0 {
        return 0.0;
    }
    (demand_nm - plant.resistance().steady_nm(omega_v0)) / plant.driveline().j_v
}
