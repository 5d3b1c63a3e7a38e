//! Accelerations and contact torques of the drivetrain in a given mode (notes section 1).
//!
//! Two speeds, motor `w_m` and wheels `w_v`:
//!
//! * both clutches slipping (2 DOF, paper eq. cp4_dwe/cp4_dwv, cp4_td):
//!   `J_m dw_m = T_m - T_c1 - T_c2`, `J_v dw_v = T_d - T_v`,
//!   `T_d = eta i_f (i_1 T_c1 + i_2 T_c2)`;
//! * clutch k stuck, clutch j slipping (1 DOF, `w_m = R_k w_v`):
//!   `(J_v + eta J_m R_k²) dw_v = eta i_f (i_k T_m + (i_j - i_k) T_cj) - T_v` and the stuck
//!   clutch carries `T_ck = T_m - T_cj - J_m R_k dw_v`; with `T_cj = 0` this is the paper's
//!   eq. cp4_tc1_engage;
//! * vehicle held at standstill: `dw_v = 0` and the rolling contact carries the reaction;
//! * the service brake is a Coulomb friction at the wheels, like the rolling resistance and
//!   in parallel with it: while the vehicle rolls it opposes the motion with its capacity
//!   `b`, `J_v dw_v = T_d - T_v - b sign(w_v)`, and at standstill the two together hold any
//!   reaction up to `f_r m g r cos a + b` (the paper has no brake);
//! * the final drive's efficiency follows the direction of the power flow (the mode's
//!   `flow`): `eta` when the gearbox drives the wheels, `1/eta` when the wheels drive the
//!   gearbox (coasting, rolling back under a forward torque), so that the final drive always
//!   dissipates; the paper's constant factor is the forward case;
//! * both clutches stuck (tie-up, standstill only): nothing moves; the split of the motor
//!   torque between the clutches is statically indeterminate, and is resolved by taking the
//!   rolling reaction as zero: `T_c1 + T_c2 = T_m`, `eta i_f (i_1 T_c1 + i_2 T_c2) = T_grade`.

use crate::modes::{ClutchMode, Dir, Modes, VehicleMode};
use crate::params::{Gear, MachineParams};
use crate::road::Resistance;

/// Relative tolerance on torque bounds (stick/hold tests). It absorbs rounding when a
/// controller commands exactly the torque a clutch must carry.
pub const TORQUE_TOL_REL: f64 = 1e-9;
/// Band of gearbox torque (motor side) around zero within which either direction of the
/// power flow through the final drive is consistent \[N·m\]. The final drive's efficiency
/// changes from `eta` to `1/eta` at zero torque, and near zero the two directions can each
/// imply the other: the band stops the mode selection from switching at every step
/// ("more than 64 events within one step" near standstill with the demand crossing zero).
/// Inside it the loss term may have the wrong sign by at most `(1/eta - eta) FLOW_TOL_NM |w|`
/// of power, which the energy books account for exactly.
pub const FLOW_TOL_NM: f64 = 0.5;
/// Absolute tolerance on torque bounds \[N·m\].
pub const TORQUE_TOL_ABS_NM: f64 = 1e-6;

/// Constants of the drivetrain derived once from [`MachineParams`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Driveline {
    /// Motor inertia \[kg·m²\].
    pub j_m: f64,
    /// Vehicle inertia at the wheels \[kg·m²\].
    pub j_v: f64,
    /// Total ratios `R_k = i_k i_f`.
    pub ratio: [f64; 2],
    /// Clutch-to-wheel torque gains with power flowing to the wheels, `K_k = eta i_f i_k`.
    pub gain: [f64; 2],
    /// Clutch-to-wheel torque gains with power flowing back from the wheels,
    /// `K_k = i_f i_k / eta`.
    pub gain_back: [f64; 2],
    /// Final drive ratio.
    pub i_final: f64,
    /// Final drive efficiency.
    pub eta: f64,
    /// Static over kinetic ratio of the clutches.
    pub peak: f64,
    /// Gear-side inertia at the wheels `J_g` (compliant driveline only) \[kg·m²\].
    pub j_g: f64,
    /// Shaft stiffness at the wheels `k_s`; 0 for the rigid driveline \[N·m/rad\].
    pub k_s: f64,
    /// Shaft damping at the wheels `d_s` \[N·m·s/rad\].
    pub d_s: f64,
}

impl Driveline {
    /// Derives the constants of `p`.
    pub fn new(p: &MachineParams) -> Self {
        let r = [p.total_ratio(Gear::First), p.total_ratio(Gear::Second)];
        Self {
            j_m: p.j_m_kg_m2,
            j_v: p.j_v_kg_m2(),
            ratio: r,
            gain: [p.eta * r[0], p.eta * r[1]],
            gain_back: [r[0] / p.eta, r[1] / p.eta],
            i_final: p.i_final,
            eta: p.eta,
            peak: p.static_kinetic_ratio,
            j_g: p.j_gear_kg_m2,
            k_s: p.shaft_stiffness_nm_per_rad,
            d_s: p.shaft_damping_nm_s_per_rad,
        }
    }
}

/// Torques acting at one instant (actuator outputs).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Inputs {
    /// Motor torque delivered to the shaft \[N·m\].
    pub motor_torque_nm: f64,
    /// Kinetic capacity of each clutch, `>= 0` \[N·m\].
    pub capacity_nm: [f64; 2],
    /// Service brake capacity at the wheels, `>= 0` \[N·m\].
    pub brake_nm: f64,
}

/// Accelerations and torques in one mode at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Solution {
    /// `dw_m/dt` \[rad/s²\].
    pub accel_m: f64,
    /// `dw_v/dt` \[rad/s²\].
    pub accel_v: f64,
    /// `dw_g/dt` of the gear side of the shaft \[rad/s²\]; `accel_v` in the rigid driveline.
    pub accel_g: f64,
    /// Torque the shaft delivers to the wheels `T_s` \[N·m\]; `drive_torque_nm` in the rigid
    /// driveline.
    pub shaft_torque_nm: f64,
    /// Torque transmitted by each clutch, motor side positive \[N·m\].
    pub clutch_torque_nm: [f64; 2],
    /// Reaction of the rolling contact while the vehicle is held \[N·m\] (0 otherwise).
    pub hold_nm: f64,
    /// Road resistance at the wheels `T_v` (grade, rolling, air; the brake apart) \[N·m\].
    pub resistance_nm: f64,
    /// Service brake torque at the wheels, in the sense of `T_v` (opposing forward motion
    /// positive) \[N·m\]; while held, the part of the reaction beyond the rolling resistance.
    pub brake_torque_nm: f64,
    /// Drive torque at the wheels `T_d` \[N·m\]: the final drive's output (in the compliant
    /// driveline the torque into the gear side of the shaft, `T_d - T_s = J_g dw_g/dt`).
    pub drive_torque_nm: f64,
}

impl Solution {
    /// The rigid driveline's solution, whose gear side is the wheels and whose shaft carries
    /// the drive torque.
    fn rigid(self) -> Self {
        Self {
            accel_g: self.accel_v,
            shaft_torque_nm: self.drive_torque_nm,
            ..self
        }
    }
}

/// Solves the dynamics of mode `m` of the rigid driveline at wheel speed `omega_v` under `inp`
/// (the compliant driveline's are `compliant::solve`).
pub fn solve(d: &Driveline, res: &Resistance, m: &Modes, omega_v: f64, inp: &Inputs) -> Solution {
    solve_rigid(d, res, m, omega_v, inp).rigid()
}

fn solve_rigid(d: &Driveline, res: &Resistance, m: &Modes, omega_v: f64, inp: &Inputs) -> Solution {
    let t_m = inp.motor_torque_nm;
    let gain = match m.flow {
        Dir::Pos => d.gain,
        Dir::Neg => d.gain_back,
    };
    let slip_torque = |k: usize| match m.clutch[k] {
        ClutchMode::Slipping(dir) => inp.capacity_nm[k] * dir.sign(),
        ClutchMode::Stuck => 0.0,
    };
    if m.tie_up() {
        let t1 = (res.grade_nm - gain[1] * t_m) / (gain[0] - gain[1]);
        let t2 = t_m - t1;
        return Solution {
            accel_m: 0.0,
            accel_v: 0.0,
            clutch_torque_nm: [t1, t2],
            hold_nm: 0.0,
            resistance_nm: res.grade_nm,
            brake_torque_nm: 0.0,
            drive_torque_nm: gain[0] * t1 + gain[1] * t2,
            ..Solution::default()
        };
    }
    let stuck = if m.clutch[0].is_stuck() {
        Some(0)
    } else if m.clutch[1].is_stuck() {
        Some(1)
    } else {
        None
    };
    match m.vehicle {
        VehicleMode::Rolling(dir) => {
            let road = res.road_nm(dir, omega_v);
            let brake = inp.brake_nm * dir.sign();
            let ext = road + brake;
            match stuck {
                None => {
                    let tc = [slip_torque(0), slip_torque(1)];
                    let td = gain[0] * tc[0] + gain[1] * tc[1];
                    Solution {
                        accel_m: (t_m - tc[0] - tc[1]) / d.j_m,
                        accel_v: (td - ext) / d.j_v,
                        clutch_torque_nm: tc,
                        hold_nm: 0.0,
                        resistance_nm: road,
                        brake_torque_nm: brake,
                        drive_torque_nm: td,
                        ..Solution::default()
                    }
                }
                Some(k) => {
                    let j = 1 - k;
                    let tcj = slip_torque(j);
                    let a_v = (gain[k] * t_m + (gain[j] - gain[k]) * tcj - ext)
                        / (d.j_v + gain[k] * d.j_m * d.ratio[k]);
                    let a_m = d.ratio[k] * a_v;
                    let tck = t_m - tcj - d.j_m * a_m;
                    let mut tc = [0.0; 2];
                    tc[k] = tck;
                    tc[j] = tcj;
                    Solution {
                        accel_m: a_m,
                        accel_v: a_v,
                        clutch_torque_nm: tc,
                        hold_nm: 0.0,
                        resistance_nm: road,
                        brake_torque_nm: brake,
                        drive_torque_nm: gain[0] * tc[0] + gain[1] * tc[1],
                        ..Solution::default()
                    }
                }
            }
        }
        VehicleMode::Held => {
            let mut tc = [slip_torque(0), slip_torque(1)];
            let a_m = match stuck {
                None => (t_m - tc[0] - tc[1]) / d.j_m,
                Some(k) => {
                    tc[k] = t_m - tc[1 - k];
                    0.0
                }
            };
            let td = gain[0] * tc[0] + gain[1] * tc[1];
            let hold = td - res.grade_nm;
            // The rolling resistance takes the reaction first, the brake the rest.
            let beyond = (libm::fabs(hold) - res.rolling_nm).max(0.0);
            let brake = libm::copysign(beyond.min(inp.brake_nm), hold);
            Solution {
                accel_m: a_m,
                accel_v: 0.0,
                clutch_torque_nm: tc,
                hold_nm: hold,
                resistance_nm: td - brake,
                brake_torque_nm: brake,
                drive_torque_nm: td,
                ..Solution::default()
            }
        }
    }
}

/// Torque bound with the stick tolerance: `bound + TORQUE_TOL_ABS_NM + TORQUE_TOL_REL·bound`.
#[inline]
pub fn with_tolerance(bound_nm: f64) -> f64 {
    bound_nm + TORQUE_TOL_ABS_NM + TORQUE_TOL_REL * bound_nm
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::road::Road;

    fn setup(grade: f64) -> (MachineParams, Driveline, Resistance) {
        let p = MachineParams::wheel_loader_10t();
        let r = Resistance::new(
            &p,
            &Road {
                grade_percent: grade,
                rolling_resistance: 0.02,
            },
        );
        (p, Driveline::new(&p), r)
    }

    #[test]
    fn stuck_clutch_torque_is_paper_eq_cp4_tc1_engage() {
        let (p, d, res) = setup(10.0);
        let m = Modes {
            clutch: [ClutchMode::Stuck, ClutchMode::Slipping(Dir::Neg)],
            vehicle: VehicleMode::Rolling(Dir::Pos),
            flow: Dir::Pos,
            gear_held: false,
        };
        let omega_v = 2.0 / p.wheel_radius_m;
        let t_m = 300.0;
        let inp = Inputs {
            motor_torque_nm: t_m,
            capacity_nm: [1500.0, 0.0],
            brake_nm: 0.0,
        };
        let s = solve(&d, &res, &m, omega_v, &inp);
        // Paper eq. cp4_tc1_engage, written from its own symbols.
        let (j_v, j_m, eta) = (p.j_v_kg_m2(), p.j_m_kg_m2, p.eta);
        let r1 = p.i_1 * p.i_final;
        let t_v = res.grade_nm + res.rolling_nm + res.aero_nm(omega_v);
        let paper = (t_m * j_v + j_m * t_v * r1) / (j_v + r1 * r1 * eta * j_m);
        assert!((s.clutch_torque_nm[0] - paper).abs() < 1e-9 * paper.abs());
        // Paper's 1-DOF equation for gear 1.
        let a_v = (t_m * r1 * eta - t_v) / (j_v + j_m * r1 * r1 * eta);
        assert!((s.accel_v - a_v).abs() < 1e-12);
        // Paper eq. cp4_tc1_desired: T_c1 = T_m - J_m dw_v i_f i_1.
        assert!((s.clutch_torque_nm[0] - (t_m - j_m * a_v * r1)).abs() < 1e-9);
    }

    #[test]
    fn stuck_clutch_with_slipping_partner_keeps_both_balances() {
        // Clutch 2 stuck, clutch 1 slipping positively (a downshift cross-shift).
        let (_, d, res) = setup(25.0);
        let m = Modes {
            clutch: [ClutchMode::Slipping(Dir::Pos), ClutchMode::Stuck],
            vehicle: VehicleMode::Rolling(Dir::Pos),
            flow: Dir::Pos,
            gear_held: false,
        };
        let inp = Inputs {
            motor_torque_nm: 500.0,
            capacity_nm: [120.0, 1500.0],
            brake_nm: 0.0,
        };
        let s = solve(&d, &res, &m, 3.0, &inp);
        // Motor balance, vehicle balance and kinematics hold at once.
        let tc = s.clutch_torque_nm;
        assert!((d.j_m * s.accel_m - (500.0 - tc[0] - tc[1])).abs() < 1e-9);
        assert!((d.j_v * s.accel_v - (s.drive_torque_nm - s.resistance_nm)).abs() < 1e-9);
        assert!((s.accel_m - d.ratio[1] * s.accel_v).abs() < 1e-12);
        assert_eq!(tc[0], 120.0);
    }

    #[test]
    fn tie_up_balances_motor_and_grade() {
        let (_, d, res) = setup(20.0);
        let m = Modes {
            clutch: [ClutchMode::Stuck; 2],
            vehicle: VehicleMode::Held,
            flow: Dir::Pos,
            gear_held: false,
        };
        let inp = Inputs {
            motor_torque_nm: 200.0,
            capacity_nm: [1500.0; 2],
            brake_nm: 0.0,
        };
        let s = solve(&d, &res, &m, 0.0, &inp);
        let tc = s.clutch_torque_nm;
        assert!((tc[0] + tc[1] - 200.0).abs() < 1e-9);
        assert!((d.gain[0] * tc[0] + d.gain[1] * tc[1] - res.grade_nm).abs() < 1e-6);
        assert_eq!((s.accel_m, s.accel_v), (0.0, 0.0));
    }
}
