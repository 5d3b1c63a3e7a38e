//! Sequential convexification: the transcription solved around its own last iterate until the
//! speeds it linearises around stop moving.
//!
//! The first iterate leaves the power limit out and linearises the drag at the request's speed
//! (or starts from a given trajectory, mapped onto the plan); each later one imposes the power
//! limit's tangent at the last iterate's motor speed, which lies inside the true limit, so every
//! iterate after the first keeps `|T_m| w_m <= P` at the nodes. The loop stops when no node's
//! speed moved by more than [`SPEED_TOL_RAD_S`] and the objective by more than
//! [`OBJECTIVE_TOL_REL`], or after [`MAX_ITERATIONS`].

use crate::model::{WM, WV};
use crate::problem::Problem;
use crate::transcription::{Bounds, Failure, Linearisation, Plan, Solution, Weights};

/// Speed change between iterates below which the linearisation has converged \[rad/s\].
pub const SPEED_TOL_RAD_S: f64 = 1e-5;
/// Relative objective change below which the linearisation has converged.
pub const OBJECTIVE_TOL_REL: f64 = 1e-7;
/// Most iterates of one solve.
pub const MAX_ITERATIONS: usize = 12;

/// A converged solution with its linearisation history.
#[derive(Debug, Clone, PartialEq)]
pub struct Converged {
    /// The last iterate.
    pub solution: Solution,
    /// Iterates solved.
    pub iterates: usize,
    /// Largest speed change of the last iterate \[rad/s\].
    pub last_change_rad_s: f64,
}

impl Problem {
    /// The transcription of `plan` solved by sequential convexification, starting around
    /// `start` (a solution of another plan, mapped onto this one) or from scratch.
    pub fn solve_scp(
        &self,
        plan: &Plan,
        bounds: &Bounds,
        weights: Weights,
        start: Option<&Solution>,
    ) -> Result<Converged, Failure> {
        if !plan.is_valid() || !self.crossings_are_empty(plan) {
            return Err(Failure::InvalidPlan);
        }
        let mut lin = match start {
            Some(s) => self.remap(s, plan),
            None => self.first_linearisation(plan),
        };
        let mut best: Option<Converged> = None;
        for it in 1..=MAX_ITERATIONS {
            let sol = self.solve(plan, bounds, weights, &lin)?;
            let change = lin
                .omega_m
                .iter()
                .zip(&lin.omega_v)
                .zip(&sol.x)
                .map(|((wm, wv), x)| (wm - x[WM]).abs().max((wv - x[WV]).abs()))
                .fold(0.0, f64::max);
            let objective_settled = best.as_ref().is_some_and(|b| {
                (b.solution.objective - sol.objective).abs()
                    <= OBJECTIVE_TOL_REL * b.solution.objective.abs() + 1e-9
            });
            let done = lin.power && (change <= SPEED_TOL_RAD_S || objective_settled);
            lin = Linearisation {
                omega_m: sol.x.iter().map(|x| x[WM]).collect(),
                omega_v: sol.x.iter().map(|x| x[WV]).collect(),
                power: true,
            };
            best = Some(Converged {
                solution: sol,
                iterates: it,
                last_change_rad_s: change,
            });
            if done {
                break;
            }
        }
        Ok(best.expect("at least one iterate"))
    }

    /// The speeds of `s` (a solution of another plan, possibly on another grid) mapped onto
    /// `plan`: each phase stretched onto the same phase, linearly in time.
    pub fn remap(&self, s: &Solution, plan: &Plan) -> Linearisation {
        let n_new = self.intervals(plan) + 1;
        let n_old = s.x.len();
        let old_end = n_old - 1;
        let new_end = n_new - 1;
        let bounds = |b: &[usize; 4], end: usize| [b[0], b[1], b[2], b[3], end];
        let ob = bounds(&s.plan.b, old_end);
        let nb = bounds(&plan.b, new_end);
        // The old solution's grid step may differ (a coarse solve): map by node fractions.
        let at = |pos: f64, i: usize| -> f64 {
            let lo = (pos.floor() as usize).min(old_end);
            let hi = (lo + 1).min(old_end);
            let f = pos - lo as f64;
            s.x[lo][i] * (1.0 - f) + s.x[hi][i] * f
        };
        let mut omega_m = Vec::with_capacity(n_new);
        let mut omega_v = Vec::with_capacity(n_new);
        for k in 0..n_new {
            let p = (0..4).rposition(|p| nb[p] <= k).unwrap_or(0);
            let (a, b) = (nb[p], nb[p + 1]);
            let f = if b > a {
                (k - a) as f64 / (b - a) as f64
            } else {
                0.0
            };
            let pos = ob[p] as f64 + f * (ob[p + 1] as f64 - ob[p] as f64);
            omega_m.push(at(pos, WM));
            omega_v.push(at(pos, WV));
        }
        Linearisation {
            omega_m,
            omega_v,
            power: true,
        }
    }
}
