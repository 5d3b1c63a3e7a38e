//! The plant's rigid model, linear within a mode: the equations of `powershift_plant::dynamics`
//! written as affine functions of the node state, and the exact zero-order-hold step of the
//! actuator lags.
//!
//! State at a node ([`NX`] numbers): motor speed `w_m`, wheel speed `w_v`, and the three
//! actuator states, motor torque `T_m` and the capacity actuators `c_1`, `c_2` (the real
//! capacity is `g_k c_k`, `g_k` the clutch's friction gain). Commands over an interval
//! ([`NU`] numbers): `T_m'`, `c_1'`, `c_2'`, held constant (the controller's zero-order hold).
//!
//! Within a mode everything is linear in the state and the commands, except the aerodynamic
//! drag `κ w_v²`, which is linearised around the last iterate `w̄_v` (exact at convergence):
//!
//! * a lag under a held command `u`: `x(τ) = u + (x_k - u) e^(-τ/θ)`, so
//!   `x_{k+1} = a x_k + (1 - a) u` and `∫_0^h x = β x_k + (h - β) u`, `a = e^(-h/θ)`,
//!   `β = θ (1 - a)`: both exact;
//! * both clutches slipping (2 DOF): `J_m Δw_m = ∫T_m - Σ d_j g_j ∫c_j`,
//!   `J_v Δw_v = Σ G_j d_j g_j ∫c_j - ∫T_v` with `G_j = eta R_j`, `d_j` the slip direction;
//! * clutch `i` stuck (1 DOF): `(J_v + G_i J_m R_i) Δw_v = G_i ∫T_m + (G_j - G_i) d_j g_j ∫c_j
//!   - ∫T_v`, `w_m = R_i w_v`;
//! * `∫T_v = h (T_0 + κ (w_v,k² + w_v,k+1²)/2)` (trapezoidal; the drag changes by well under
//!   1e-3 N m within a sample in the shipped shifts).
//!
//! The final drive is taken with power flowing to the wheels (`eta`); the transcription
//! constrains `T_d >= 0` so that this stays true.

use powershift_plant::dynamics::Driveline;
use powershift_plant::{ClutchMode, Dir, MachineParams, Modes, Resistance, Road, VehicleMode};

/// Numbers in a node's state: `w_m, w_v, T_m, c_1, c_2`.
pub const NX: usize = 5;
/// Numbers in an interval's command: `T_m', c_1', c_2'`.
pub const NU: usize = 3;
/// Index of `w_m` in the state.
pub const WM: usize = 0;
/// Index of `w_v` in the state.
pub const WV: usize = 1;
/// Index of `T_m` in the state.
pub const TM: usize = 2;
/// Index of clutch `k`'s capacity actuator state (`k` = 0, 1).
pub const fn cap(k: usize) -> usize {
    3 + k
}

/// What a clutch does over an interval.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Role {
    /// Stuck: its slip is held at zero and it carries whatever that needs, within its static
    /// capacity.
    Stuck,
    /// Slipping in a direction: it transmits `d g c`. A clutch slipping backwards (`Neg`) is
    /// *open*: its capacity is bounded by the open capacity, so that it never carries torque
    /// the wrong way (the slip-direction constraint).
    Slip(Dir),
}

/// The mode of both clutches over an interval (the vehicle rolls forward, power flows to the
/// wheels).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Mode {
    /// Clutch 1, clutch 2.
    pub role: [Role; 2],
}

impl Mode {
    /// The stuck clutch, if one is.
    pub fn stuck(&self) -> Option<usize> {
        (0..2).find(|&k| self.role[k] == Role::Stuck)
    }

    /// The plant's discrete state for this mode.
    pub fn plant_modes(&self) -> Modes {
        let c = |r: Role| match r {
            Role::Stuck => ClutchMode::Stuck,
            Role::Slip(d) => ClutchMode::Slipping(d),
        };
        Modes {
            clutch: [c(self.role[0]), c(self.role[1])],
            vehicle: VehicleMode::Rolling(Dir::Pos),
            gear_held: false,
            flow: Dir::Pos,
        }
    }
}

/// An affine function of a node's state, `c · x + k`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Lin {
    /// Coefficients of `w_m, w_v, T_m, c_1, c_2`.
    pub c: [f64; NX],
    /// Constant.
    pub k: f64,
}

impl Lin {
    /// The state component `i`.
    pub fn var(i: usize) -> Lin {
        let mut c = [0.0; NX];
        c[i] = 1.0;
        Lin { c, k: 0.0 }
    }
    /// A constant.
    pub fn constant(k: f64) -> Lin {
        Lin { c: [0.0; NX], k }
    }
    /// `self + a · o`.
    pub fn plus(self, a: f64, o: Lin) -> Lin {
        let mut c = self.c;
        for i in 0..NX {
            c[i] += a * o.c[i];
        }
        Lin {
            c,
            k: self.k + a * o.k,
        }
    }
    /// `a · self`.
    pub fn times(self, a: f64) -> Lin {
        Lin::default().plus(a, self)
    }
    /// Its value at `x`.
    pub fn at(&self, x: &[f64; NX]) -> f64 {
        self.k + (0..NX).map(|i| self.c[i] * x[i]).sum::<f64>()
    }
}

/// Torques, accelerations and slip rates at a node in a mode, as affine functions of the
/// node's state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NodeForms {
    /// Torque of each clutch, motor side positive \[N·m\].
    pub clutch_torque: [Lin; 2],
    /// Drive torque at the wheels \[N·m\].
    pub drive: Lin,
    /// `dw_m/dt` \[rad/s²\].
    pub accel_m: Lin,
    /// `dw_v/dt` \[rad/s²\].
    pub accel_v: Lin,
    /// Slip rate of each clutch, `ds_k/dt` \[rad/s²\].
    pub slip_rate: [Lin; 2],
    /// Road resistance at the wheels \[N·m\].
    pub resistance: Lin,
}

/// The machine and road as the transcription needs them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Model {
    /// The machine.
    pub params: MachineParams,
    /// Derived drivetrain constants (the plant's own).
    pub driveline: Driveline,
    /// Road resistance terms (the plant's own).
    pub resistance: Resistance,
    /// Friction gains `g_k` (real capacity over actuator state).
    pub gain_friction: [f64; 2],
    /// Actuator time constants `θ_m, θ_c1, θ_c2` \[s\].
    pub theta_s: [f64; 3],
}

impl Model {
    /// The model of `params` on `road`.
    pub fn new(params: &MachineParams, road: &Road) -> Model {
        Model {
            params: *params,
            driveline: Driveline::new(params),
            resistance: Resistance::new(params, road),
            gain_friction: [params.clutch1_gain, params.clutch2_gain],
            theta_s: [params.theta_m_s, params.theta_c1_s, params.theta_c2_s],
        }
    }

    /// Resistance `T_v` rolling forward, linearised around `w̄_v`:
    /// `T_0 + κ (2 w̄ w_v - w̄²)`.
    pub fn resistance_at(&self, w_bar: f64) -> Lin {
        let r = &self.resistance;
        let kappa = r.aero_nm_s2;
        Lin::constant(r.grade_nm + r.rolling_nm - kappa * w_bar * w_bar)
            .plus(2.0 * kappa * w_bar, Lin::var(WV))
    }

    /// Slip of clutch `k`, `w_m - R_k w_v`.
    pub fn slip(&self, k: usize) -> Lin {
        Lin::var(WM).plus(-self.driveline.ratio[k], Lin::var(WV))
    }

    /// The torque a slipping clutch `k` transmits in direction `d`: `d g_k c_k`.
    fn slipping_torque(&self, k: usize, d: Dir) -> Lin {
        Lin::var(cap(k)).times(d.sign() * self.gain_friction[k])
    }

    /// Torques and accelerations at a node in `mode`, the drag linearised around `w̄_v`.
    pub fn node(&self, mode: &Mode, w_bar: f64) -> NodeForms {
        let d = &self.driveline;
        let tv = self.resistance_at(w_bar);
        let tm = Lin::var(TM);
        let g = d.gain;
        let (tc, a_m, a_v) = match mode.stuck() {
            None => {
                let tc = [0, 1].map(|k| match mode.role[k] {
                    Role::Slip(dir) => self.slipping_torque(k, dir),
                    Role::Stuck => unreachable!("no clutch is stuck"),
                });
                let a_m = tm.plus(-1.0, tc[0]).plus(-1.0, tc[1]).times(1.0 / d.j_m);
                let a_v = tc[0]
                    .times(g[0])
                    .plus(g[1], tc[1])
                    .plus(-1.0, tv)
                    .times(1.0 / d.j_v);
                (tc, a_m, a_v)
            }
            Some(i) => {
                let j = 1 - i;
                let tj = match mode.role[j] {
                    Role::Slip(dir) => self.slipping_torque(j, dir),
                    Role::Stuck => Lin::default(),
                };
                let j_eff = d.j_v + g[i] * d.j_m * d.ratio[i];
                let a_v = tm
                    .times(g[i])
                    .plus(g[j] - g[i], tj)
                    .plus(-1.0, tv)
                    .times(1.0 / j_eff);
                let a_m = a_v.times(d.ratio[i]);
                let ti = tm.plus(-1.0, tj).plus(-d.j_m, a_m);
                let mut tc = [Lin::default(); 2];
                tc[i] = ti;
                tc[j] = tj;
                (tc, a_m, a_v)
            }
        };
        NodeForms {
            clutch_torque: tc,
            drive: tc[0].times(g[0]).plus(g[1], tc[1]),
            accel_m: a_m,
            accel_v: a_v,
            slip_rate: [0, 1].map(|k| a_m.plus(-d.ratio[k], a_v)),
            resistance: tv,
        }
    }

    /// The time derivative of the affine form `form` along the motion in `mode` under a held
    /// command: its part over the state, and its coefficients on the command.
    pub fn derivative(&self, form: &Lin, mode: &Mode, w_bar: f64) -> (Lin, [f64; NU]) {
        let f = self.node(mode, w_bar);
        let mut dx = Lin::constant(0.0)
            .plus(form.c[WM], f.accel_m)
            .plus(form.c[WV], f.accel_v);
        let mut du = [0.0; NU];
        for (n, idx) in [TM, cap(0), cap(1)].into_iter().enumerate() {
            let th = self.theta_s[n];
            dx = dx.plus(-form.c[idx] / th, Lin::var(idx));
            du[n] = form.c[idx] / th;
        }
        (dx, du)
    }

    /// Eq. TorqueDrop's gain of clutch `k`: the drive-torque step per unit of slip rate just
    /// before its lock-up, `R eta J_m J_v / (J_v + J_m R² eta)` \[N·m·s²\].
    pub fn torque_drop_gain(&self, k: usize) -> f64 {
        let d = &self.driveline;
        let r = d.ratio[k];
        r * d.eta * d.j_m * d.j_v / (d.j_v + d.j_m * r * r * d.eta)
    }

    /// `a = e^(-τ/θ)` and `β = θ (1 - a)` of actuator `n` (0 motor, 1 and 2 the clutches)
    /// over `tau_s`.
    pub fn lag(&self, n: usize, tau_s: f64) -> (f64, f64) {
        let theta = self.theta_s[n];
        let a = (-tau_s / theta).exp();
        (a, theta * (1.0 - a))
    }

    /// The linear equations of one interval of length `tau_s` in `mode`, over the vector
    /// `[x_k (NX), u_k (NU), x_end (NX)]`: each is `(coefficients, right-hand side)` with
    /// `coefficients · v = rhs`. Three lag updates, then the two speed equations. The drag is
    /// linearised around `w̄_v` at both ends.
    pub fn interval(
        &self,
        mode: &Mode,
        tau_s: f64,
        w_bar: [f64; 2],
    ) -> [([f64; 2 * NX + NU], f64); NX] {
        const U: usize = NX;
        const E: usize = NX + NU;
        let mut rows = [([0.0; 2 * NX + NU], 0.0); NX];
        // Lags: x_end - a x_k - (1 - a) u = 0.
        let lag_idx = [TM, cap(0), cap(1)];
        let mut integral = [[0.0; 2 * NX + NU]; 3];
        for n in 0..3 {
            let (a, beta) = self.lag(n, tau_s);
            let r = &mut rows[2 + n].0;
            r[E + lag_idx[n]] = 1.0;
            r[lag_idx[n]] = -a;
            r[U + n] = -(1.0 - a);
            // ∫ x = beta x_k + (tau - beta) u
            integral[n][lag_idx[n]] = beta;
            integral[n][U + n] = tau_s - beta;
        }
        let d = &self.driveline;
        let g = d.gain;
        let r = &self.resistance;
        let kappa = r.aero_nm_s2;
        // ∫T_v = tau (T0 + κ/2 (2 w̄0 w0 - w̄0² + 2 w̄1 w1 - w̄1²)): coefficients and constant.
        let mut int_tv = [0.0; 2 * NX + NU];
        int_tv[WV] = tau_s * kappa * w_bar[0];
        int_tv[E + WV] = tau_s * kappa * w_bar[1];
        let int_tv_k = tau_s
            * (r.grade_nm + r.rolling_nm
                - 0.5 * kappa * (w_bar[0] * w_bar[0] + w_bar[1] * w_bar[1]));
        // Integral of the torque a slipping clutch transmits: d g ∫c.
        let slip_int = |k: usize| -> [f64; 2 * NX + NU] {
            let mut v = [0.0; 2 * NX + NU];
            if let Role::Slip(dir) = mode.role[k] {
                let s = dir.sign() * self.gain_friction[k];
                for (i, x) in integral[1 + k].iter().enumerate() {
                    v[i] = s * x;
                }
            }
            v
        };
        let tc_int = [slip_int(0), slip_int(1)];
        match mode.stuck() {
            None => {
                // J_m (w_m,end - w_m,k) - ∫T_m + Σ ∫T_cj = 0
                let rm = &mut rows[0].0;
                rm[E + WM] = d.j_m;
                rm[WM] = -d.j_m;
                for i in 0..2 * NX + NU {
                    rm[i] += -integral[0][i] + tc_int[0][i] + tc_int[1][i];
                }
                // J_v (w_v,end - w_v,k) - Σ G_j ∫T_cj + ∫T_v = 0
                let rv = &mut rows[1].0;
                rv[E + WV] = d.j_v;
                rv[WV] = -d.j_v;
                for i in 0..2 * NX + NU {
                    rv[i] += -g[0] * tc_int[0][i] - g[1] * tc_int[1][i] + int_tv[i];
                }
                rows[1].1 = -int_tv_k;
            }
            Some(i) => {
                let j = 1 - i;
                // w_m,end - R_i w_v,end = 0
                let rm = &mut rows[0].0;
                rm[E + WM] = 1.0;
                rm[E + WV] = -d.ratio[i];
                // J_eff (w_v,end - w_v,k) - G_i ∫T_m - (G_j - G_i) ∫T_cj + ∫T_v = 0
                let j_eff = d.j_v + g[i] * d.j_m * d.ratio[i];
                let rv = &mut rows[1].0;
                rv[E + WV] = j_eff;
                rv[WV] = -j_eff;
                for n in 0..2 * NX + NU {
                    rv[n] += -g[i] * integral[0][n] - (g[j] - g[i]) * tc_int[j][n] + int_tv[n];
                }
                rows[1].1 = -int_tv_k;
            }
        }
        rows
    }

    /// The state `tau_s` into an interval in `mode` from `x_k` under `u` (what the
    /// transcription's equations give; the drag linearised at both ends of the step).
    pub fn advance(&self, mode: &Mode, x: &[f64; NX], u: &[f64; NU], tau_s: f64) -> [f64; NX] {
        if tau_s == 0.0 {
            return *x;
        }
        // The drag linearised at the start, then at the end that gives.
        let first = self.advance_around(mode, x, u, tau_s, [x[WV], x[WV]]);
        self.advance_around(mode, x, u, tau_s, [x[WV], first[WV]])
    }

    fn advance_around(
        &self,
        mode: &Mode,
        x: &[f64; NX],
        u: &[f64; NU],
        tau_s: f64,
        w_bar: [f64; 2],
    ) -> [f64; NX] {
        let rows = self.interval(mode, tau_s, w_bar);
        let mut end = [0.0; NX];
        // Lags first (rows 2..5 give them explicitly).
        for n in 0..3 {
            let (row, _) = &rows[2 + n];
            let idx = [TM, cap(0), cap(1)][n];
            let known: f64 = (0..NX).map(|i| row[i] * x[i]).sum::<f64>()
                + (0..NU).map(|i| row[NX + i] * u[i]).sum::<f64>();
            end[idx] = -known / row[NX + NU + idx];
        }
        // Then w_v from row 1 (its only unknown at the end is w_v), then w_m from row 0.
        let partial = |row: &[f64; 2 * NX + NU], end: &[f64; NX], skip: &[usize]| -> f64 {
            let mut s: f64 = (0..NX).map(|i| row[i] * x[i]).sum::<f64>()
                + (0..NU).map(|i| row[NX + i] * u[i]).sum::<f64>();
            for i in 0..NX {
                if !skip.contains(&i) {
                    s += row[NX + NU + i] * end[i];
                }
            }
            s
        };
        let (rv, bv) = &rows[1];
        end[WV] = (bv - partial(rv, &end, &[WM, WV])) / rv[NX + NU + WV];
        let (rm, bm) = &rows[0];
        end[WM] = (bm - partial(rm, &end, &[WM])) / rm[NX + NU + WM];
        end
    }

    /// The plant's own solution (`powershift_plant::dynamics::solve`) at state `x` in `mode`:
    /// what the trace rows report.
    pub fn plant_solution(&self, mode: &Mode, x: &[f64; NX]) -> powershift_plant::Solution {
        let inp = powershift_plant::Inputs {
            motor_torque_nm: x[TM],
            capacity_nm: [
                self.gain_friction[0] * x[cap(0)],
                self.gain_friction[1] * x[cap(1)],
            ],
            brake_nm: 0.0,
        };
        powershift_plant::dynamics::solve(
            &self.driveline,
            &self.resistance,
            &mode.plant_modes(),
            x[WV],
            &inp,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model(grade: f64) -> Model {
        let mut p = MachineParams::wheel_loader_10t();
        p.clutch2_gain = 0.9;
        Model::new(
            &p,
            &Road {
                grade_percent: grade,
                rolling_resistance: 0.02,
            },
        )
    }

    const MODES: [Mode; 6] = [
        Mode {
            role: [Role::Stuck, Role::Slip(Dir::Pos)],
        },
        Mode {
            role: [Role::Slip(Dir::Pos), Role::Slip(Dir::Pos)],
        },
        Mode {
            role: [Role::Slip(Dir::Neg), Role::Slip(Dir::Pos)],
        },
        Mode {
            role: [Role::Slip(Dir::Neg), Role::Stuck],
        },
        Mode {
            role: [Role::Stuck, Role::Slip(Dir::Neg)],
        },
        Mode {
            role: [Role::Slip(Dir::Pos), Role::Stuck],
        },
    ];

    #[test]
    fn node_forms_are_the_plants_equations() {
        let m = model(10.0);
        let x = [170.0, 3.1, 420.0, 130.0, 310.0];
        for mode in MODES {
            let f = m.node(&mode, x[WV]);
            let s = m.plant_solution(&mode, &x);
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * (1.0 + b.abs());
            assert!(close(f.accel_m.at(&x), s.accel_m), "{mode:?}");
            assert!(close(f.accel_v.at(&x), s.accel_v), "{mode:?}");
            assert!(close(f.drive.at(&x), s.drive_torque_nm), "{mode:?}");
            assert!(close(f.resistance.at(&x), s.resistance_nm), "{mode:?}");
            for k in 0..2 {
                assert!(close(f.clutch_torque[k].at(&x), s.clutch_torque_nm[k]));
            }
        }
    }

    /// The state after one interval of `h` from `x0` under `u` in `mode`: the transcription's
    /// and a fine RK4 integration of the plant's own right-hand side (`dynamics::solve`) with
    /// the lags in closed form.
    fn both_ends(m: &Model, mode: &Mode, h: f64) -> ([f64; NX], [f64; NX]) {
        let mut x = [170.0, 3.1, 420.0, 130.0, 310.0];
        if let Some(i) = mode.stuck() {
            x[WM] = m.driveline.ratio[i] * x[WV];
        }
        let u = [-300.0, 0.0, 900.0];
        let end = m.advance(mode, &x, &u, h);
        let lag = |t: f64| -> [f64; NX] {
            let mut y = x;
            for (k, idx) in [TM, cap(0), cap(1)].into_iter().enumerate() {
                y[idx] = u[k] + (x[idx] - u[k]) * (-t / m.theta_s[k]).exp();
            }
            y
        };
        let rhs = |t: f64, w: [f64; 2]| -> [f64; 2] {
            let mut y = lag(t);
            y[WM] = w[0];
            y[WV] = w[1];
            let s = m.plant_solution(mode, &y);
            [s.accel_m, s.accel_v]
        };
        let n = 2000;
        let dt = h / n as f64;
        let mut w = [x[WM], x[WV]];
        for i in 0..n {
            let t = i as f64 * dt;
            let k1 = rhs(t, w);
            let k2 = rhs(
                t + dt / 2.0,
                [w[0] + dt / 2.0 * k1[0], w[1] + dt / 2.0 * k1[1]],
            );
            let k3 = rhs(
                t + dt / 2.0,
                [w[0] + dt / 2.0 * k2[0], w[1] + dt / 2.0 * k2[1]],
            );
            let k4 = rhs(t + dt, [w[0] + dt * k3[0], w[1] + dt * k3[1]]);
            for c in 0..2 {
                w[c] += dt / 6.0 * (k1[c] + 2.0 * k2[c] + 2.0 * k3[c] + k4[c]);
            }
        }
        let mut fine = lag(h);
        fine[WM] = w[0];
        fine[WV] = w[1];
        (end, fine)
    }

    /// The interval equations are exact but for the trapezoidal drag, whose error is third
    /// order in the step: without drag the transcription agrees with a fine integration of the
    /// plant to rounding, with drag the error falls eightfold when the step halves and is below
    /// 1e-11 rad/s at the shipped 1 ms period (after a 720 N m jump of the motor command).
    #[test]
    fn interval_step_is_exact_but_for_a_third_order_drag_term() {
        let mut no_drag = MachineParams::wheel_loader_10t();
        no_drag.drag_coefficient = 0.0;
        let road = Road {
            grade_percent: 10.0,
            rolling_resistance: 0.02,
        };
        let plain = Model::new(&no_drag, &road);
        let m = model(10.0);
        for mode in MODES {
            let (end, fine) = both_ends(&plain, &mode, 0.01);
            for i in 0..NX {
                assert!(
                    (end[i] - fine[i]).abs() < 1e-11 * (1.0 + fine[i].abs()),
                    "{mode:?} {i}"
                );
            }
            let err = |h| {
                let (end, fine) = both_ends(&m, &mode, h);
                (end[WV] - fine[WV]).abs()
            };
            let (e4, e2, e1) = (err(0.004), err(0.002), err(0.001));
            assert!(e1 < 1e-11, "{mode:?}: {e1:e} rad/s at 1 ms");
            let order = (e4 / e2).log2();
            assert!(
                (2.7..3.3).contains(&order),
                "{mode:?}: order {order} ({e4:e}, {e2:e})"
            );
        }
    }
}
