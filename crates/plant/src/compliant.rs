//! Accelerations and contact torques of the compliant driveline in a given mode.
//!
//! Four mechanical states: motor `w_m`, gear side of the shaft `w_g` (the final drive's
//! output, at the wheels: clutch k's output turns at `R_k w_g`), vehicle `w_v` and the shaft's
//! twist `φ` (`dφ/dt = w_g - w_v`). The shaft torque is `T_s = k_s φ + d_s (w_g - w_v)`, and
//! the final drive's output `T_d = K_1 T_c1 + K_2 T_c2` with `K_k = eta R_k` (power to the
//! wheels) or `R_k / eta` (power back from them), as in the rigid model:
//!
//! * both clutches slipping: `J_m dw_m = T_m - T_c1 - T_c2`, `J_g dw_g = T_d - T_s`,
//!   `T_ck = c_k sign(s_k)`, `s_k = w_m - R_k w_g`;
//! * clutch k stuck, clutch j slipping (`w_m = R_k w_g`):
//!   `(J_g + K_k J_m R_k) dw_g = K_k T_m + (K_j - K_k) T_cj - T_s`, and the stuck clutch
//!   carries `T_ck = T_m - T_cj - J_m R_k dw_g`: the rigid model's law with the shaft torque
//!   in place of the vehicle's load (`J_v dw_v + T_v`), which it becomes as `k_s → ∞`
//!   (with `J_v + J_g` at the wheels);
//! * both clutches stuck (tie-up): the gear side stands (`w_m = w_g = 0`, since `R_1 ≠ R_2`),
//!   and the split is determinate: `T_c1 + T_c2 = T_m`, `K_1 T_c1 + K_2 T_c2 = T_s`;
//! * vehicle rolling: `J_v dw_v = T_s - T_v - b sign(w_v)`; held at standstill: `dw_v = 0`,
//!   the rolling contact and the brake take the reaction `T_s - T_grade` (the gear side may
//!   still turn and twist the shaft);
//! * gear side held by the final drive ([`Modes::gear_held`], both clutches slipping,
//!   `w_g = 0`): `dw_g = 0`, the final drive's output carries `T_d = T_s`, consistent while
//!   `T_s` lies between `eta G` and `G / eta` for the gearbox torque `G = i_f (i_1 T_c1 + i_2
//!   T_c2)` ([`held_gear_margin`]).

use crate::dynamics::{Driveline, Inputs, Solution};
use crate::modes::{ClutchMode, Dir, Modes, VehicleMode};
use crate::road::Resistance;

/// The shaft's continuous state: speeds on both sides at the wheels and the twist.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ShaftState {
    /// Gear side `w_g` \[rad/s\].
    pub omega_g: f64,
    /// Vehicle side `w_v` \[rad/s\].
    pub omega_v: f64,
    /// Twist `φ` \[rad\].
    pub twist_rad: f64,
}

impl ShaftState {
    /// Shaft torque `T_s = k_s φ + d_s (w_g - w_v)` \[N·m\].
    #[inline]
    pub fn torque_nm(&self, d: &Driveline) -> f64 {
        d.k_s * self.twist_rad + d.d_s * (self.omega_g - self.omega_v)
    }
}

/// Solves the compliant driveline's dynamics in mode `m` at shaft state `w` under `inp`.
pub fn solve(d: &Driveline, res: &Resistance, m: &Modes, w: &ShaftState, inp: &Inputs) -> Solution {
    let t_m = inp.motor_torque_nm;
    let gain = match m.flow {
        Dir::Pos => d.gain,
        Dir::Neg => d.gain_back,
    };
    let slip_torque = |k: usize| match m.clutch[k] {
        ClutchMode::Slipping(dir) => inp.capacity_nm[k] * dir.sign(),
        ClutchMode::Stuck => 0.0,
    };
    let t_s = w.torque_nm(d);
    let (accel_m, accel_g, tc) = match (m.clutch[0].is_stuck(), m.clutch[1].is_stuck()) {
        (false, false) if m.gear_held => {
            let tc = [slip_torque(0), slip_torque(1)];
            ((t_m - tc[0] - tc[1]) / d.j_m, 0.0, tc)
        }
        (true, true) => {
            let t1 = (t_s - gain[1] * t_m) / (gain[0] - gain[1]);
            (0.0, 0.0, [t1, t_m - t1])
        }
        (false, false) => {
            let tc = [slip_torque(0), slip_torque(1)];
            let td = gain[0] * tc[0] + gain[1] * tc[1];
            ((t_m - tc[0] - tc[1]) / d.j_m, (td - t_s) / d.j_g, tc)
        }
        (stuck0, _) => {
            let k = if stuck0 { 0 } else { 1 };
            let j = 1 - k;
            let tcj = slip_torque(j);
            let a_g = (gain[k] * t_m + (gain[j] - gain[k]) * tcj - t_s)
                / (d.j_g + gain[k] * d.j_m * d.ratio[k]);
            let a_m = d.ratio[k] * a_g;
            let mut tc = [0.0; 2];
            tc[k] = t_m - tcj - d.j_m * a_m;
            tc[j] = tcj;
            (a_m, a_g, tc)
        }
    };
    // Held, the mesh passes the shaft's torque on, whatever its ratio (within the band).
    let td = if m.gear_held {
        t_s
    } else {
        gain[0] * tc[0] + gain[1] * tc[1]
    };
    let base = Solution {
        accel_m,
        accel_g,
        clutch_torque_nm: tc,
        shaft_torque_nm: t_s,
        drive_torque_nm: td,
        ..Solution::default()
    };
    match m.vehicle {
        VehicleMode::Rolling(dir) => {
            let road = res.road_nm(dir, w.omega_v);
            let brake = inp.brake_nm * dir.sign();
            Solution {
                accel_v: (t_s - road - brake) / d.j_v,
                resistance_nm: road,
                brake_torque_nm: brake,
                ..base
            }
        }
        VehicleMode::Held => {
            let hold = t_s - res.grade_nm;
            // The rolling resistance takes the reaction first, the brake the rest.
            let beyond = (libm::fabs(hold) - res.rolling_nm).max(0.0);
            let brake = libm::copysign(beyond.min(inp.brake_nm), hold);
            Solution {
                accel_v: 0.0,
                hold_nm: hold,
                resistance_nm: t_s - brake,
                brake_torque_nm: brake,
                ..base
            }
        }
    }
}

/// How far the shaft torque of solution `s` lies inside the band the held gear side can carry,
/// `[eta G, G / eta]` (ordered) for the gearbox torque `G` \[N·m\]; negative outside.
pub fn held_gear_margin(d: &Driveline, s: &Solution) -> f64 {
    let g = d.ratio[0] * s.clutch_torque_nm[0] + d.ratio[1] * s.clutch_torque_nm[1];
    let (a, b) = (d.eta * g, g / d.eta);
    let (lo, hi) = (a.min(b), a.max(b));
    let tol = crate::dynamics::with_tolerance(libm::fabs(g)) - libm::fabs(g);
    (s.shaft_torque_nm - lo).min(hi - s.shaft_torque_nm) + tol
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::{Gear, MachineParams};
    use crate::road::Road;
    use crate::shaft::ShaftGeometry;

    fn setup(grade: f64) -> (MachineParams, Driveline, Resistance) {
        let p = ShaftGeometry::wheel_loader_10t().apply(&MachineParams::wheel_loader_10t());
        let r = Resistance::new(
            &p,
            &Road {
                grade_percent: grade,
                rolling_resistance: 0.02,
            },
        );
        (p, Driveline::new(&p), r)
    }

    const STUCK1: Modes = Modes {
        clutch: [ClutchMode::Stuck, ClutchMode::Slipping(Dir::Neg)],
        vehicle: VehicleMode::Rolling(Dir::Pos),
        flow: Dir::Pos,
        gear_held: false,
    };

    #[test]
    fn every_balance_holds_with_a_stuck_clutch() {
        let (p, d, res) = setup(10.0);
        let w = ShaftState {
            omega_g: 3.3,
            omega_v: 3.2,
            twist_rad: 0.01,
        };
        let inp = Inputs {
            motor_torque_nm: 300.0,
            capacity_nm: [1500.0, 40.0],
            brake_nm: 0.0,
        };
        let s = solve(&d, &res, &STUCK1, &w, &inp);
        let tc = s.clutch_torque_nm;
        // Motor, gear side, vehicle, kinematics.
        assert!((d.j_m * s.accel_m - (300.0 - tc[0] - tc[1])).abs() < 1e-9);
        assert!((d.j_g * s.accel_g - (s.drive_torque_nm - s.shaft_torque_nm)).abs() < 1e-9);
        assert!((d.j_v * s.accel_v - (s.shaft_torque_nm - s.resistance_nm)).abs() < 1e-9);
        assert!((s.accel_m - d.ratio[0] * s.accel_g).abs() < 1e-12);
        let t_s = p.shaft_stiffness_nm_per_rad * 0.01 + p.shaft_damping_nm_s_per_rad * 0.1;
        assert!((s.shaft_torque_nm - t_s).abs() < 1e-9);
        assert_eq!(tc[1], -40.0);
        let _ = Gear::First;
    }

    #[test]
    fn stuck_clutch_law_is_the_paper_one_with_the_shaft_as_load() {
        // T_c1 = (T_m J_1' + J_m R_1 T_s) / (J_1' + eta J_m R_1^2) with J_1' = J_g, the
        // paper's eq. cp4_tc1_engage with J_v -> J_g and T_v -> T_s.
        let (p, d, res) = setup(0.0);
        let w = ShaftState {
            omega_g: 2.0,
            omega_v: 2.0,
            twist_rad: 0.02,
        };
        let t_m = 450.0;
        let inp = Inputs {
            motor_torque_nm: t_m,
            capacity_nm: [1500.0, 0.0],
            brake_nm: 0.0,
        };
        let s = solve(&d, &res, &STUCK1, &w, &inp);
        let r1 = p.i_1 * p.i_final;
        let t_s = p.shaft_stiffness_nm_per_rad * 0.02;
        let j_g = p.j_gear_kg_m2;
        let law = (t_m * j_g + p.j_m_kg_m2 * r1 * t_s) / (j_g + r1 * r1 * p.eta * p.j_m_kg_m2);
        assert!((s.clutch_torque_nm[0] - law).abs() < 1e-9 * law.abs());
    }

    #[test]
    fn tie_up_split_balances_motor_and_shaft() {
        let (_, d, res) = setup(5.0);
        let m = Modes {
            clutch: [ClutchMode::Stuck; 2],
            vehicle: VehicleMode::Rolling(Dir::Pos),
            flow: Dir::Pos,
            gear_held: false,
        };
        let w = ShaftState {
            omega_g: 0.0,
            omega_v: 0.4,
            twist_rad: -0.003,
        };
        let inp = Inputs {
            motor_torque_nm: 100.0,
            capacity_nm: [1500.0; 2],
            brake_nm: 0.0,
        };
        let s = solve(&d, &res, &m, &w, &inp);
        let tc = s.clutch_torque_nm;
        assert!((tc[0] + tc[1] - 100.0).abs() < 1e-9);
        assert!((d.gain[0] * tc[0] + d.gain[1] * tc[1] - s.shaft_torque_nm).abs() < 1e-6);
        assert_eq!((s.accel_m, s.accel_g), (0.0, 0.0));
    }
}
