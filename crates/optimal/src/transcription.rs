//! The direct transcription: one quadratic program per plan (phase boundaries and lock-up
//! node) and linearisation point, solved by clarabel.
//!
//! Variables: the state at every node `k = 0..=K` ([`NX`] numbers), the command held over every
//! interval `k = 0..K` ([`NU`]), and the tracking error `e_k = T_d(k) - T_d*(t_k)` at every
//! node. `K = N + post`: the lock-up node `N` and the shift metrics' window after it.
//!
//! Constraints (each interval has the fixed mode of its phase; a node's consistency
//! constraints are imposed with the mode of each interval it bounds):
//!
//! * the state at node 0 is the plant's at the request;
//! * dynamics: the exact zero-order-hold step of [`crate::model::Model::interval`] (five equalities per
//!   interval);
//! * commands within the actuators' ranges: `T_m' ∈ [T_min, T_max]`, `c_k' ∈ [0, c_max]`; the
//!   oncoming clutch commanded to its clamp after lock-up, as every controller does;
//! * a clutch that slips in direction `d` keeps `d s >= 0`; one that slips backwards is open,
//!   `g c <= c_open`; a stuck one carries `|T| <= peak g c - 0.01 N m`, at the nodes and at the
//!   quarters of each interval (where it does not break away), and its slip is zero at the start of its phase (the 1-DOF step keeps it
//!   zero);
//! * at a phase boundary where a clutch breaks away or its slip crosses zero, its slip rate
//!   just after has the new direction (the plant's break-away condition); a clutch whose slip
//!   crosses zero is empty until it does (commanded to zero, and a plan whose clutch cannot
//!   have emptied by then is not solved);
//! * the power flows to the wheels, `T_d >= 0`; the motor turns below its speed limit;
//! * the motor's power limit `|T_m| w_m <= P`, replaced by its tangent at the last iterate
//!   `w̄_m`: `|T_m| <= P (2 w̄_m - w_m) / w̄_m²`. `P / w` is convex, so the tangent lies below
//!   it and every iterate keeps the true limit at the nodes (sequential convexification);
//! * the shift ends with the off-going clutch open: `g c_o <= c_open` at the window's end;
//! * lock-up at node `N`: the oncoming slip reaches zero there (precisely
//!   [`crate::problem::LOCKUP_LEAD_S`] before it), approached from above at least as fast as
//!   [`crate::problem::LOCKUP_RATE_MIN_RAD_S2`] (`ṡ(N-) <= -1 rad/s²`: a crossing, not a touch), and the drive-torque step `T_d(N+) - T_d(N-)` (the 1-DOF and the 2-DOF
//!   drive torque of the same state: eq. TorqueDrop) is at least `-max_step`;
//! * optionally a band on every sample's tracking error (the 20 ms after lock-up aside, as the
//!   shift metrics' maximum does).
//!
//! Objective: `Σ w_k e_k²` with trapezoidal weights (the shift metrics' ISE, on the same
//! samples) or uniform ones (their RMS), plus a regularisation of the commands' changes,
//! `ρ Σ (u_{k+1} - u_k)²` with `ρ = 1e-8 s`: a full-scale step of a command costs 0.01 N² m² s,
//! which picks one optimum among equals without moving the tracking error measurably.

use crate::model::{Lin, Mode, NU, NX, Role, TM, WM, WV, cap};
use crate::problem::Problem;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, ZeroConeT,
};
use powershift_plant::Dir;

/// The interior point's feasibility and gap tolerances (clarabel's default): the equalities
/// hold to this fraction of a row's scale (speeds in 100 rad/s, torques in 1000 N m). Tighter
/// tolerances end in "almost solved" on some plans.
pub const TOLERANCE: f64 = 1e-8;

/// How far within its static capacity a stuck clutch's torque is held at the nodes and the
/// quarters of the intervals \[N·m\]: between them the torque can exceed a bound it rides, and
/// the plant would break the clutch away.
pub const STUCK_MARGIN_NM: f64 = 0.01;

/// Points inside each interval where a stuck clutch's torque bound is checked besides the
/// nodes (at the quarters).
pub const INNER_CHECKS: usize = 3;

/// Weight of the commands' changes in the objective \[s\] (see the module docs).
pub const REGULARISATION: f64 = 1e-8;

/// Where the phases start and end: intervals `[b[p], b[p+1])` are in phase `p`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Plan {
    /// `[0, end of phase 1, end of phase 2, lock-up node N]`; the last phase runs from `N`
    /// for the window after lock-up.
    pub b: [usize; 4],
}

impl Plan {
    /// The lock-up node.
    pub fn lockup(&self) -> usize {
        self.b[3]
    }
    /// Whether the boundaries are in order with a non-empty approach phase and a stuck
    /// first phase.
    pub fn is_valid(&self) -> bool {
        let b = self.b;
        b[0] == 0 && b[1] >= 1 && b[1] <= b[2] && b[2] < b[3]
    }
}

/// What the objective weighs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Weights {
    /// The paper's goal integral `∫ (T_d - T_d*)² dt`, trapezoidal on the samples.
    Ise,
    /// The mean square error over the samples (the shift metrics' RMS, squared).
    Rms,
}

/// Bounds a solution keeps besides the machine's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    /// Largest |drive-torque step| at lock-up \[N·m\].
    pub max_step_nm: f64,
    /// Largest |tracking error| of a sample over the demand, if bounded.
    pub max_error_rel: Option<f64>,
}

/// Speeds to linearise around, at every node.
#[derive(Debug, Clone, PartialEq)]
pub struct Linearisation {
    /// `w̄_m` \[rad/s\].
    pub omega_m: Vec<f64>,
    /// `w̄_v` \[rad/s\].
    pub omega_v: Vec<f64>,
    /// Whether the power limit is imposed (its tangent); the first iterate may leave it out.
    pub power: bool,
}

/// A solved transcription.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// Its plan.
    pub plan: Plan,
    /// State at every node.
    pub x: Vec<[f64; NX]>,
    /// Command over every interval.
    pub u: Vec<[f64; NU]>,
    /// Tracking error at every node \[N·m\].
    pub e: Vec<f64>,
    /// `Σ w e²` of its weights (the regularisation left out).
    pub objective: f64,
    /// The ISE on the nodes, trapezoidal \[N²·m²·s\].
    pub ise_n2m2s: f64,
    /// RMS tracking error over the mean |demand| \[-\].
    pub rms_rel: f64,
    /// Drive-torque step at lock-up, by eq. TorqueDrop at the lock-up instant \[N·m\].
    pub step_nm: f64,
    /// Slip rate of the oncoming clutch just before lock-up (at its instant,
    /// [`crate::problem::LOCKUP_LEAD_S`] before the node) \[rad/s²\].
    pub slip_rate_rad_s2: f64,
    /// Interior-point iterations.
    pub iterations: u32,
}

/// Why a transcription has no solution.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Failure {
    /// The plan is not in order.
    InvalidPlan,
    /// No trajectory meets the constraints (or the solver could not find one).
    Infeasible(SolverStatus),
}

/// Sparse rows `Σ v x (= or <=) b`.
#[derive(Default)]
struct Rows {
    i: Vec<usize>,
    j: Vec<usize>,
    v: Vec<f64>,
    b: Vec<f64>,
}

impl Rows {
    fn push(&mut self, terms: &[(usize, f64)], rhs: f64) {
        let r = self.b.len();
        for &(j, v) in terms {
            if v != 0.0 {
                self.i.push(r);
                self.j.push(j);
                self.v.push(v);
            }
        }
        self.b.push(rhs);
    }
}

/// Variable indices of a transcription with `k_nodes - 1` intervals.
#[derive(Debug, Clone, Copy)]
struct Layout {
    k: usize,
}

impl Layout {
    fn x(&self, node: usize, i: usize) -> usize {
        node * NX + i
    }
    fn u(&self, interval: usize, i: usize) -> usize {
        (self.k + 1) * NX + interval * NU + i
    }
    fn e(&self, node: usize) -> usize {
        (self.k + 1) * NX + self.k * NU + node
    }
    fn n(&self) -> usize {
        (self.k + 1) * (NX + 1) + self.k * NU
    }
    /// The terms of an affine form at `node`, and its constant.
    fn lin(&self, node: usize, f: &Lin, scale: f64) -> (Vec<(usize, f64)>, f64) {
        (
            (0..NX).map(|i| (self.x(node, i), scale * f.c[i])).collect(),
            scale * f.k,
        )
    }
}

impl Problem {
    /// The mode of interval `k` under `plan`.
    pub fn mode(&self, plan: &Plan, k: usize) -> Mode {
        let p = plan.b.iter().rposition(|&b| b <= k).unwrap_or(0);
        self.phases[p]
    }

    /// The mode a node is seen in (the plant's mode at that sample: that of the interval it
    /// starts, the last interval's for the last node).
    pub fn row_mode(&self, plan: &Plan, node: usize) -> Mode {
        let last = plan.lockup() + self.post - 1;
        self.mode(plan, node.min(last))
    }

    /// Number of intervals of `plan` (lock-up node plus the window after it).
    pub fn intervals(&self, plan: &Plan) -> usize {
        plan.lockup() + self.post
    }

    /// What the lock-up, [`crate::problem::LOCKUP_LEAD_S`] before node `N`, adds to the wheel
    /// speed by node `N`: `LOCKUP_LEAD_S (a_v,stuck - a_v,slipping)` at node `N`'s state.
    pub fn lockup_lead(&self, plan: &Plan, w_bar: f64) -> Lin {
        let n = plan.lockup();
        let before = self.mode(plan, n - 1);
        let after = self.mode(plan, n);
        let a1 = self.model.node(&after, w_bar).accel_v;
        let a0 = self.model.node(&before, w_bar).accel_v;
        a1.plus(-1.0, a0).times(crate::problem::LOCKUP_LEAD_S)
    }

    /// The terms of an affine form of the state at fraction `frac` of interval `k`, over its
    /// start node, its command and its end node: the lags exact (`x(τ) = a x_k + (1 - a) u`),
    /// the speeds interpolated between the nodes. Returns the terms and the constant.
    fn inner_terms(
        &self,
        lay: &Layout,
        k: usize,
        frac: f64,
        form: &Lin,
    ) -> (Vec<(usize, f64)>, f64) {
        let mut t = Vec::with_capacity(2 * NX + NU);
        for i in [WM, WV] {
            t.push((lay.x(k, i), (1.0 - frac) * form.c[i]));
            t.push((lay.x(k + 1, i), frac * form.c[i]));
        }
        for (n, idx) in [TM, cap(0), cap(1)].into_iter().enumerate() {
            let (a, _) = self.model.lag(n, frac * self.h);
            t.push((lay.x(k, idx), a * form.c[idx]));
            t.push((lay.u(k, n), (1.0 - a) * form.c[idx]));
        }
        (t, form.k)
    }

    /// The nodes where a slipping clutch's slip changes direction under `plan`, with the clutch
    /// (the downshift's oncoming clutch between its second and third phases; the upshift's
    /// off-going one if its second phase is not empty).
    pub fn crossings(&self, plan: &Plan) -> Vec<(usize, usize)> {
        let mut out = Vec::new();
        for ph in 1..3 {
            let b = plan.b[ph];
            if b == 0 || plan.b[ph + 1] == b {
                continue;
            }
            let before = self.mode(plan, b - 1);
            let after = self.phases[ph];
            for c in 0..2 {
                if let (Role::Slip(x), Role::Slip(y)) = (before.role[c], after.role[c])
                    && x != y
                {
                    out.push((b, c));
                }
            }
        }
        out
    }

    /// Whether every clutch whose slip changes direction can be empty there: its capacity,
    /// commanded to zero from the request, has decayed to nothing (1e-9 N m). A clutch that
    /// carries torque as its slip reverses is the slip reversal the constraints exclude, and
    /// even the open capacity would make the sample at the node ambiguous by `2 eta R c`.
    pub fn crossings_are_empty(&self, plan: &Plan) -> bool {
        self.crossings(plan).iter().all(|&(b, c)| {
            let (a, _) = self.model.lag(1 + c, b as f64 * self.h);
            self.model.gain_friction[c] * self.x0[cap(c)] * a <= 1e-9
        })
    }

    /// The oncoming slip's rate at the lock-up instant, `LOCKUP_LEAD_S` before node `N`, to
    /// first order back from the node: its part over node `N`'s state and its coefficients on
    /// the last command before the node.
    pub fn lockup_rate(&self, plan: &Plan, w_bar: f64) -> (Lin, [f64; NU]) {
        let n = plan.lockup();
        let before = self.mode(plan, n - 1);
        let rate = self.model.node(&before, w_bar).slip_rate[self.on()];
        let (dx, du) = self.model.derivative(&rate, &before, w_bar);
        let lead = crate::problem::LOCKUP_LEAD_S;
        (rate.plus(-lead, dx), du.map(|c| -lead * c))
    }

    /// The state at node `k` of `s` as the plant has it: at the lock-up node, locked (the wheel
    /// speed advanced by [`Problem::lockup_lead`], the motor at the oncoming gear's speed).
    pub fn node_state(&self, s: &Solution, k: usize) -> [f64; NX] {
        let mut x = s.x[k];
        if k == s.plan.lockup() {
            x[WV] += self.lockup_lead(&s.plan, x[WV]).at(&s.x[k]);
            x[WM] = self.model.driveline.ratio[self.on()] * x[WV];
        }
        x
    }

    /// The linearisation of a trajectory that stays at the request's speeds, without the power
    /// limit: the first iterate.
    pub fn first_linearisation(&self, plan: &Plan) -> Linearisation {
        let n = self.intervals(plan) + 1;
        Linearisation {
            omega_m: vec![self.x0[WM]; n],
            omega_v: vec![self.x0[WV]; n],
            power: false,
        }
    }

    /// Solves the transcription of `plan` around `lin`.
    pub fn solve(
        &self,
        plan: &Plan,
        bounds: &Bounds,
        weights: Weights,
        lin: &Linearisation,
    ) -> Result<Solution, Failure> {
        if !plan.is_valid() || !self.crossings_are_empty(plan) {
            return Err(Failure::InvalidPlan);
        }
        let kk = self.intervals(plan);
        let lay = Layout { k: kk };
        let m = &self.model;
        let p = &m.params;
        let d = &m.driveline;
        let n_lock = plan.lockup();
        let on = self.on();
        let mut eq = Rows::default();
        let mut le = Rows::default();

        // Initial state.
        for i in 0..NX {
            eq.push(&[(lay.x(0, i), 1.0)], self.x0[i]);
        }
        // Dynamics and commands.
        // The lock-up happens LOCKUP_LEAD_S before node N: the wheels then accelerate as
        // stuck for that long, so the first interval after it starts from
        // w_v(N) + LOCKUP_LEAD_S (a_v,stuck - a_v,slipping), both at node N.
        let lead = self.lockup_lead(plan, lin.omega_v[n_lock]);
        for k in 0..kk {
            let mode = self.mode(plan, k);
            let mut rows = m.interval(&mode, self.h, [lin.omega_v[k], lin.omega_v[k + 1]]);
            let mut shift = 0.0;
            if k == n_lock {
                let c_wv = rows[1].0[WV];
                for i in 0..NX {
                    rows[1].0[i] += c_wv * lead.c[i];
                }
                shift = c_wv * lead.k;
            }
            for (r, (c, rhs)) in rows.iter().enumerate() {
                let mut t = Vec::with_capacity(2 * NX + NU);
                for i in 0..NX {
                    t.push((lay.x(k, i), c[i]));
                    t.push((lay.x(k + 1, i), c[NX + NU + i]));
                }
                for i in 0..NU {
                    t.push((lay.u(k, i), c[NX + i]));
                }
                eq.push(&t, if r == 1 { *rhs - shift } else { *rhs });
            }
            // A stuck clutch holds its torque between the nodes too: checked at the quarters
            // of the interval, where the lags are exact in the node and the command.
            if let Some(i) = mode.stuck() {
                let hold = d.peak * m.gain_friction[i];
                for q in 1..INNER_CHECKS + 1 {
                    let frac = q as f64 / (INNER_CHECKS + 1) as f64;
                    let wv = (1.0 - frac) * lin.omega_v[k] + frac * lin.omega_v[k + 1];
                    let f = m.node(&mode, wv);
                    for sgn in [1.0, -1.0] {
                        let form = f.clutch_torque[i].times(sgn).plus(-hold, Lin::var(cap(i)));
                        let (t, c0) = self.inner_terms(&lay, k, frac, &form);
                        le.push(&t, -c0 - STUCK_MARGIN_NM);
                    }
                }
            }
            le.push(&[(lay.u(k, 0), 1.0)], p.motor_torque_max_nm);
            le.push(&[(lay.u(k, 0), -1.0)], -self.limits.motor_torque_min_nm);
            for c in 0..2 {
                le.push(&[(lay.u(k, 1 + c), 1.0)], p.clutch_capacity_max_nm);
                le.push(&[(lay.u(k, 1 + c), -1.0)], 0.0);
            }
            if k >= n_lock {
                // After lock-up the oncoming clutch is clamped.
                eq.push(&[(lay.u(k, 1 + on), 1.0)], p.clutch_capacity_max_nm);
            }
            // A clutch whose slip will change direction stays empty until it does.
            for (b, c) in self.crossings(plan) {
                if k < b {
                    eq.push(&[(lay.u(k, 1 + c), 1.0)], 0.0);
                }
            }
        }
        // Node constraints, in the mode of each interval the node bounds.
        for node in 0..=kk {
            let mut modes: Vec<Mode> = Vec::with_capacity(2);
            if node < kk {
                modes.push(self.mode(plan, node));
            }
            if node > 0 {
                let before = self.mode(plan, node - 1);
                if !modes.contains(&before) {
                    modes.push(before);
                }
            }
            for mode in &modes {
                let f = m.node(mode, lin.omega_v[node]);
                for c in 0..2 {
                    match mode.role[c] {
                        Role::Slip(dir) => {
                            // At the lock-up node the oncoming slip has just crossed zero.
                            if !(node == n_lock && c == on) {
                                let (t, k) = lay.lin(node, &m.slip(c), -dir.sign());
                                le.push(&t, -k);
                            }
                            if dir == Dir::Neg {
                                le.push(
                                    &[(lay.x(node, cap(c)), m.gain_friction[c])],
                                    self.limits.open_capacity_nm,
                                );
                            }
                        }
                        Role::Stuck => {
                            let hold = d.peak * m.gain_friction[c];
                            // Where the clutch breaks away its torque reaches its capacity.
                            let breaks = node < kk && self.mode(plan, node).role[c] != Role::Stuck;
                            let margin = if breaks { 0.0 } else { STUCK_MARGIN_NM };
                            for s in [1.0, -1.0] {
                                let (mut t, k) = lay.lin(node, &f.clutch_torque[c], s);
                                t.push((lay.x(node, cap(c)), -hold));
                                le.push(&t, -k - margin);
                            }
                        }
                    }
                }
                // Power to the wheels.
                let (t, k) = lay.lin(node, &f.drive, -1.0);
                le.push(&t, -k);
            }
            // Motor speed limit; the vehicle rolls forward.
            le.push(&[(lay.x(node, WM), 1.0)], p.motor_speed_max_rad_s);
            le.push(&[(lay.x(node, WV), -1.0)], 0.0);
            // Power limit, tangent at w̄_m.
            let wb = lin.omega_m[node];
            if lin.power && wb > 0.0 {
                let pw = p.motor_power_max_w;
                for s in [1.0, -1.0] {
                    le.push(
                        &[(lay.x(node, TM), s), (lay.x(node, WM), pw / (wb * wb))],
                        2.0 * pw / wb,
                    );
                }
            }
            // Tracking error.
            let f = m.node(&self.row_mode(plan, node), lin.omega_v[node]);
            let (mut t, k) = lay.lin(node, &f.drive, -1.0);
            t.push((lay.e(node), 1.0));
            eq.push(&t, -k - self.demand(node));
            if let Some(band) = bounds.max_error_rel {
                let aside = (powershift_sim::shift::LOCKUP_ASIDE_S / self.h).ceil() as usize;
                if !(node >= n_lock && node < n_lock + aside) {
                    let lim = band * self.demand(node).abs();
                    le.push(&[(lay.e(node), 1.0)], lim);
                    le.push(&[(lay.e(node), -1.0)], lim);
                }
            }
        }
        // Stuck phases start at zero slip; break-aways and crossings leave in the new
        // direction.
        for ph in 1..4 {
            let b = plan.b[ph];
            let ends = if ph == 3 { kk } else { plan.b[ph + 1] };
            if b >= ends || b == 0 {
                continue;
            }
            let before = self.mode(plan, b - 1);
            let after = self.phases[ph];
            let f = m.node(&after, lin.omega_v[b]);
            for c in 0..2 {
                match (before.role[c], after.role[c]) {
                    (_, Role::Stuck) if before.role[c] != Role::Stuck => {
                        // Lock-up a hair before the node: s(N) = LOCKUP_LEAD_S ṡ(N-).
                        let rate = m.node(&before, lin.omega_v[b]).slip_rate[c];
                        let lead = m.slip(c).plus(-crate::problem::LOCKUP_LEAD_S, rate);
                        let (t, k) = lay.lin(b, &lead, 1.0);
                        eq.push(&t, -k);
                    }
                    (Role::Stuck, Role::Slip(dir)) => {
                        let (t, k) = lay.lin(b, &f.slip_rate[c], -dir.sign());
                        le.push(&t, -k);
                    }
                    (Role::Slip(a), Role::Slip(dir)) if a != dir => {
                        let (t, k) = lay.lin(b, &f.slip_rate[c], -dir.sign());
                        le.push(&t, -k);
                    }
                    _ => {}
                }
            }
        }
        // The shift ends with the off-going clutch open: empty by the end of the window.
        let o = self.off();
        le.push(
            &[(lay.x(kk, cap(o)), m.gain_friction[o])],
            self.limits.open_capacity_nm,
        );
        // Lock-up, LOCKUP_LEAD_S before node N: the slip rate there (first order back from
        // the node) at least LOCKUP_RATE_MIN fast, and the step it gives by eq. TorqueDrop
        // within the bound.
        let (rate_x, rate_u) = self.lockup_rate(plan, lin.omega_v[n_lock]);
        let rate_terms = |scale: f64| {
            let (mut t, k) = lay.lin(n_lock, &rate_x, scale);
            for (i, cu) in rate_u.iter().enumerate() {
                t.push((lay.u(n_lock - 1, i), scale * cu));
            }
            (t, k)
        };
        let (t, k) = rate_terms(1.0);
        le.push(&t, -k - crate::problem::LOCKUP_RATE_MIN_RAD_S2);
        let gain = m.torque_drop_gain(on);
        let (t, k) = rate_terms(-gain);
        le.push(&t, bounds.max_step_nm - k);

        // Objective.
        let n = lay.n();
        let w = self.weights(kk, weights);
        let (mut pi, mut pj, mut pv) = (Vec::new(), Vec::new(), Vec::new());
        for (node, wk) in w.iter().enumerate() {
            pi.push(lay.e(node));
            pj.push(lay.e(node));
            pv.push(2.0 * wk);
        }
        let rho = 2.0
            * std::env::var("REG")
                .ok()
                .and_then(|s| s.parse().ok())
                .unwrap_or(REGULARISATION);
        for k in 0..kk.saturating_sub(1) {
            for c in 0..NU {
                let (a, b) = (lay.u(k, c), lay.u(k + 1, c));
                pi.extend([a, b, a]);
                pj.extend([a, b, b]);
                pv.extend([rho, rho, -rho]);
            }
        }
        // Scaling: every variable in units of its typical size (speeds 100 rad/s, torques and
        // errors 1000 N m), every row by its largest coefficient.
        let scale: Vec<f64> = (0..n)
            .map(|j| {
                if j < (kk + 1) * NX {
                    [100.0, 10.0, 1000.0, 1000.0, 1000.0][j % NX]
                } else {
                    1000.0
                }
            })
            .collect();
        // The objective over (1000 N m)² times the window's weight: of order one.
        let norm = 1e6 * w.iter().sum::<f64>();
        for ((i, j), v) in pi.iter().zip(&pj).zip(pv.iter_mut()) {
            *v *= scale[*i] * scale[*j] / norm;
        }
        let pmat = CscMatrix::new_from_triplets(n, n, pi, pj, pv);
        let q = vec![0.0; n];
        let n_eq = eq.b.len();
        let mut ai = eq.i;
        let mut aj = eq.j;
        let mut av = eq.v;
        ai.extend(le.i.iter().map(|r| r + n_eq));
        aj.extend(le.j);
        av.extend(le.v);
        let mut b = eq.b;
        b.extend(le.b);
        let mut row_max = vec![0.0f64; b.len()];
        for ((i, j), v) in ai.iter().zip(&aj).zip(av.iter_mut()) {
            *v *= scale[*j];
            row_max[*i] = row_max[*i].max(v.abs());
        }
        for (i, v) in ai.iter().zip(av.iter_mut()) {
            *v /= row_max[*i];
        }
        for (bi, m) in b.iter_mut().zip(&row_max) {
            if *m > 0.0 {
                *bi /= m;
            }
        }
        let amat = CscMatrix::new_from_triplets(b.len(), n, ai, aj, av);
        let cones = [ZeroConeT(n_eq), NonnegativeConeT(b.len() - n_eq)];
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .max_iter(400)
            .tol_feas(TOLERANCE)
            .tol_gap_abs(TOLERANCE)
            .tol_gap_rel(TOLERANCE)
            .build()
            .expect("valid clarabel settings");
        let mut solver = DefaultSolver::new(&pmat, &q, &amat, &b, &cones, settings)
            .expect("the transcription's dimensions agree");
        solver.solve();
        let sol = &solver.solution;
        if sol.status != SolverStatus::Solved {
            return Err(Failure::Infeasible(sol.status));
        }
        let v = |j: usize| sol.x[j] * scale[j];
        let x: Vec<[f64; NX]> = (0..=kk)
            .map(|node| std::array::from_fn(|i| v(lay.x(node, i))))
            .collect();
        let u: Vec<[f64; NU]> = (0..kk)
            .map(|k| std::array::from_fn(|i| v(lay.u(k, i))))
            .collect();
        let e: Vec<f64> = (0..=kk).map(|node| v(lay.e(node))).collect();
        Ok(self.finish(*plan, x, u, e, weights, sol.iterations))
    }

    /// The objective's weights on the nodes of a transcription with `kk` intervals.
    fn weights(&self, kk: usize, weights: Weights) -> Vec<f64> {
        (0..=kk)
            .map(|node| match weights {
                Weights::Ise if node == 0 || node == kk => 0.5 * self.h,
                _ => self.h,
            })
            .collect()
    }

    /// A solution's figures, from its trajectory.
    fn finish(
        &self,
        plan: Plan,
        x: Vec<[f64; NX]>,
        u: Vec<[f64; NU]>,
        e: Vec<f64>,
        weights: Weights,
        iterations: u32,
    ) -> Solution {
        let kk = e.len() - 1;
        let w = self.weights(kk, weights);
        let objective = w.iter().zip(&e).map(|(w, e)| w * e * e).sum();
        let ise: f64 = (0..kk)
            .map(|k| 0.5 * self.h * (e[k] * e[k] + e[k + 1] * e[k + 1]))
            .sum();
        let mean: f64 = (0..=kk).map(|k| self.demand(k).abs()).sum::<f64>() / (kk + 1) as f64;
        let ms: f64 = e.iter().map(|e| e * e).sum::<f64>() / (kk + 1) as f64;
        let n = plan.lockup();
        let (rate_x, rate_u) = self.lockup_rate(&plan, x[n][WV]);
        let rate = rate_x.at(&x[n]) + (0..NU).map(|i| rate_u[i] * u[n - 1][i]).sum::<f64>();
        Solution {
            plan,
            objective,
            ise_n2m2s: ise,
            rms_rel: if mean > 0.0 { ms.sqrt() / mean } else { 0.0 },
            step_nm: self.model.torque_drop_gain(self.on()) * rate,
            slip_rate_rad_s2: rate,
            iterations,
            x,
            u,
            e,
        }
    }
}
