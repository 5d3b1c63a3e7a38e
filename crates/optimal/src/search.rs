//! The search over what the transcription keeps fixed: the phase boundaries and the lock-up
//! node.
//!
//! For a lock-up node `N` the two interior boundaries (the off-going clutch's break-away, and
//! the end of the second phase) are chosen by a pattern search on the objective: from a guess,
//! each boundary is moved by a step in either direction while that lowers the objective, the
//! step halving down to one node. An infeasible plan counts as infinitely bad. The guesses come
//! from the physics: the off-going clutch cannot be open before its capacity, commanded to zero
//! from the request, has decayed to the open capacity, nor break away before it has decayed to
//! the torque it carries; the downshift's oncoming slip cannot cross zero before the motor,
//! at its torque or power limit less the torque the off-going clutch carries, has caught up
//! with the low gear.
//!
//! * Minimum time: the least `N` whose best plan keeps the RMS within its bound, by bisection
//!   on `N` (the feasible set grows with `N`); each test starts from the plan and trajectory of
//!   the nearest feasible `N`.
//! * Minimum ISE at a given duration: the best plan at that `N`. With the duration free, the
//!   least ISE over the lock-up nodes the run has room for, and the shortest shift within 1 %
//!   (plus 1 N² m² s) of it.
//!
//! On a grid of 5 ms or finer the search first runs on a grid of about 10 ms (the same problem, commands
//! held for 10 ms) and then refines around its result, node by node, on the fine grid.

use crate::model::{WV, cap};
use crate::problem::Problem;
use crate::scp::Converged;
use crate::transcription::{Bounds, Failure, Plan, Solution, Weights};
use std::collections::HashMap;

/// Relative ISE within which a shorter shift counts as reaching the least ISE (with
/// [`ISE_TIE_ABS`]).
pub const ISE_TIE_REL: f64 = 0.01;
/// Absolute ISE within which a shorter shift counts as reaching the least ISE \[N²·m²·s\].
pub const ISE_TIE_ABS: f64 = 1.0;
/// Points of the scan of the second boundary ([`Search::best_at`]).
pub const SCAN: usize = 8;
/// Grid step of the coarse search that starts a fine one \[s\].
pub const COARSE_STEP_S: f64 = 0.01;

/// Counts of what a search did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Effort {
    /// Plans whose transcription was solved (each by sequential convexification).
    pub plans: usize,
    /// Quadratic programs solved.
    pub qps: usize,
}

/// A search over plans of one problem with one objective.
pub struct Search<'a> {
    problem: &'a Problem,
    bounds: Bounds,
    weights: Weights,
    cache: HashMap<Plan, Option<Converged>>,
    /// Whether [`Search::best_at`] scans the second boundary over its range before its local
    /// search (on the coarse grid; the fine one starts from the coarse plan).
    pub scan: bool,
    /// What it did.
    pub effort: Effort,
}

/// Boundaries as the pattern search moves them: the first break-away node and the length of
/// the second phase.
type Coords = (usize, usize);

impl<'a> Search<'a> {
    /// A search of `problem` under `bounds`, weighing the errors by `weights`.
    pub fn new(problem: &'a Problem, bounds: Bounds, weights: Weights) -> Self {
        Search {
            problem,
            bounds,
            weights,
            cache: HashMap::new(),
            scan: true,
            effort: Effort::default(),
        }
    }

    /// The converged solution of `plan`, started around `near` (cached).
    pub fn eval(&mut self, plan: Plan, near: Option<&Solution>) -> Option<Solution> {
        if let Some(c) = self.cache.get(&plan) {
            return c.as_ref().map(|c| c.solution.clone());
        }
        let r = self
            .problem
            .solve_scp(&plan, &self.bounds, self.weights, near);
        self.effort.plans += 1;
        let r = match r {
            Ok(c) => {
                self.effort.qps += c.iterates;
                Some(c)
            }
            Err(Failure::InvalidPlan) => None,
            Err(Failure::Infeasible(_)) => {
                self.effort.qps += 1;
                None
            }
        };
        let out = r.as_ref().map(|c| c.solution.clone());
        self.cache.insert(plan, r);
        out
    }

    /// The smallest gap between the two interior boundaries: the downshift's oncoming slip
    /// needs a second phase to cross zero in.
    fn gap_min(&self) -> usize {
        usize::from(!self.problem.is_upshift())
    }

    /// The earliest node at which the first phase may end.
    pub fn k1_min(&self) -> usize {
        let p = self.problem;
        if !p.is_upshift() {
            return 1;
        }
        // The off-going clutch must be open (real capacity at most the open capacity) when
        // its slip turns backwards: its capacity, commanded to zero, decays with its lag.
        let o = p.off();
        let c = p.model.gain_friction[o] * p.x0[cap(o)];
        let open = p.limits.open_capacity_nm;
        if c <= open {
            return 1;
        }
        if open <= 0.0 {
            return usize::MAX / 4;
        }
        let theta = p.model.theta_s[1 + o];
        ((theta * (c / open).ln() / p.h - 1e-9).ceil() as usize).max(1)
    }

    fn plan(&self, n: usize, (k1, gap): Coords) -> Plan {
        Plan {
            b: [0, k1, k1 + gap, n],
        }
    }

    fn valid(&self, n: usize, (k1, gap): Coords) -> bool {
        k1 >= self.k1_min() && gap >= self.gap_min() && k1 + gap < n
    }

    /// The guess of the physics for the boundaries and the lock-up node (see the module docs).
    pub fn guess(&self) -> (Coords, usize) {
        let p = self.problem;
        let m = &p.model;
        let h = p.h;
        let k1_min = self.k1_min();
        if p.is_upshift() {
            let k1 = k1_min;
            return ((k1, 0), k1 + (0.3 / h).ceil() as usize);
        }
        let o = p.off();
        let f = m.node(&p.phases[0], p.x0[WV]);
        let carried = f.clutch_torque[o].at(&p.x0).abs().max(1.0);
        let c = m.gain_friction[o] * p.x0[cap(o)];
        let theta_c = m.theta_s[1 + o];
        let k1 = if c > carried {
            (theta_c * (c / carried).ln() / h).ceil() as usize
        } else {
            1
        }
        .max(k1_min);
        let d = &m.driveline;
        let w_low = d.ratio[p.on()] * p.x0[WV];
        let prm = &m.params;
        // The motor at its torque or power limit, less what the off-going clutch carries,
        // from its speed at the request up to the low gear's (plus its lag).
        let mut w = p.x0[crate::model::WM];
        let mut t_sync = m.theta_s[0];
        let dt = 1e-3;
        while w < w_low && t_sync < 3.0 {
            let avail = prm
                .motor_torque_max_nm
                .min(prm.motor_power_max_w / w.max(1.0));
            let accel = (avail - carried) / d.j_m;
            if accel <= 0.0 {
                t_sync = 3.0;
                break;
            }
            w += accel * dt;
            t_sync += dt;
        }
        let gap = ((t_sync / h).ceil() as usize).max(1);
        ((k1, gap), k1 + gap + (0.15 / h).ceil() as usize)
    }

    /// The best plan at lock-up node `n` by pattern search from `start`, moving boundaries by
    /// `step0` nodes at first; stops early once `good(solution)`.
    pub fn best_at(
        &mut self,
        n: usize,
        start: Coords,
        near: Option<&Solution>,
        step0: usize,
        good: &dyn Fn(&Solution) -> bool,
    ) -> Option<Solution> {
        let scan = self.scan;
        let mut cur = (start.0.max(self.k1_min()), start.1.max(self.gap_min()));
        if cur.0 + cur.1 >= n {
            // Keep the approach phase: shorten the second phase first, then the first.
            let room = n.saturating_sub(1);
            cur.1 = cur.1.min(room.saturating_sub(cur.0)).max(self.gap_min());
            if cur.0 + cur.1 >= n {
                return None;
            }
        }
        let mut best = self.eval(self.plan(n, cur), near);
        if best.as_ref().is_some_and(good) {
            return best;
        }
        if scan {
            // A scan of the second boundary over its whole range, then of the first near its
            // guess: the landscape has infeasible stretches a local search cannot cross.
            let gmin = self.gap_min();
            let room = n - 1 - cur.0;
            for j in 0..=SCAN {
                let cand = (cur.0, gmin + (room - gmin) * j / SCAN);
                if cand == cur || !self.valid(n, cand) {
                    continue;
                }
                let nearest = best.clone().or_else(|| near.cloned());
                if let Some(s) = self.eval(self.plan(n, cand), nearest.as_ref())
                    && best.as_ref().is_none_or(|b| s.objective < b.objective)
                {
                    let done = good(&s);
                    cur = cand;
                    best = Some(s);
                    if done {
                        return best;
                    }
                }
            }
        }
        if best.is_none() {
            // Look for a feasible plan further out along each boundary.
            let mut d = step0.max(1);
            'outer: while d <= n {
                for cand in [
                    (cur.0, cur.1 + d),
                    (cur.0, cur.1.saturating_sub(d)),
                    (cur.0 + d, cur.1),
                    (cur.0.saturating_sub(d), cur.1),
                ] {
                    if self.valid(n, cand)
                        && let Some(s) = self.eval(self.plan(n, cand), near)
                    {
                        cur = cand;
                        best = Some(s);
                        break 'outer;
                    }
                }
                d *= 2;
            }
        }
        let mut best = best?;
        if good(&best) {
            return Some(best);
        }
        let mut step = step0.max(1);
        loop {
            let mut improved = false;
            for (dk, dg) in [(1i64, 0i64), (-1, 0), (0, 1), (0, -1)] {
                let cand = (
                    cur.0 as i64 + dk * step as i64,
                    cur.1 as i64 + dg * step as i64,
                );
                if cand.0 < 0 || cand.1 < 0 {
                    continue;
                }
                let cand = (cand.0 as usize, cand.1 as usize);
                if !self.valid(n, cand) {
                    continue;
                }
                let near = best.clone();
                if let Some(s) = self.eval(self.plan(n, cand), Some(&near))
                    && s.objective < best.objective * (1.0 - 1e-9) - 1e-12
                {
                    cur = cand;
                    best = s;
                    improved = true;
                    if good(&best) {
                        return Some(best);
                    }
                    break;
                }
            }
            if !improved {
                if step == 1 {
                    break;
                }
                step /= 2;
            }
        }
        Some(best)
    }

    fn coords(s: &Solution) -> Coords {
        (s.plan.b[1], s.plan.b[2] - s.plan.b[1])
    }

    /// The least lock-up node in `[lo + 1, hi]` whose best plan is `good`, by bisection; `hi`
    /// must be good (its solution given), `lo` not.
    fn bisect(
        &mut self,
        mut lo: usize,
        mut hi: (usize, Solution),
        step0: usize,
        good: &dyn Fn(&Solution) -> bool,
    ) -> (usize, Solution) {
        while hi.0 - lo > 1 {
            let mid = lo + (hi.0 - lo) / 2;
            let start = Self::coords(&hi.1);
            let near = hi.1.clone();
            match self.best_at(mid, start, Some(&near), step0, good) {
                Some(s) if good(&s) => hi = (mid, s),
                _ => lo = mid,
            }
        }
        hi
    }

    /// The least lock-up node whose best plan is `good`, searched upwards from the guess (or
    /// `from`); `None` if none is up to the run's end.
    pub fn least_node(
        &mut self,
        from: Option<(Coords, usize)>,
        step0: usize,
        good: &dyn Fn(&Solution) -> bool,
    ) -> Option<(usize, Solution)> {
        let (mut coords, mut n) = from.unwrap_or_else(|| self.guess());
        let max = self.problem.max_lockup_node();
        n = n.clamp(coords.0 + coords.1 + 1, max);
        let mut lo = self.k1_min() + self.gap_min();
        let mut near: Option<Solution> = None;
        // Upwards until good.
        let hi = loop {
            match self.best_at(n, coords, near.as_ref(), step0, good) {
                Some(s) if good(&s) => break (n, s),
                other => {
                    lo = n;
                    if let Some(s) = other {
                        coords = Self::coords(&s);
                        near = Some(s);
                    }
                    if n >= max {
                        return None;
                    }
                    n = (n + n / 4 + 1).min(max);
                }
            }
        };
        // Downwards: halve the distance to the last bad node until it is bad.
        Some(self.bisect(lo, hi, step0, good))
    }
}

/// What the minimum-time search found.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeOptimum {
    /// The least lock-up node's best plan (least RMS among its plans).
    pub solution: Solution,
    /// The effort, coarse and fine.
    pub effort: Effort,
}

/// What the minimum-ISE search found.
#[derive(Debug, Clone, PartialEq)]
pub struct IseOptimum {
    /// The best plan at the chosen duration.
    pub solution: Solution,
    /// With the duration free: the least ISE found, at the longest shift the run has room
    /// for \[N²·m²·s\].
    pub least_ise_n2m2s: f64,
    /// The effort.
    pub effort: Effort,
}

fn coarse_stride(p: &Problem) -> usize {
    ((COARSE_STEP_S / p.h + 1e-9).floor() as usize).max(1)
}

fn add(a: &mut Effort, b: Effort) {
    a.plans += b.plans;
    a.qps += b.qps;
}

/// The least lock-up node of `p` whose best plan is `good`, with that node's best plan (the
/// least objective among its plans): on a coarse grid first when `p`'s is fine, then on
/// `p`'s, bisecting just below the coarse result.
fn least(
    p: &Problem,
    bounds: &Bounds,
    weights: Weights,
    good: &dyn Fn(&Solution) -> bool,
    effort: &mut Effort,
) -> Option<Solution> {
    let stride = coarse_stride(p);
    let from = if stride > 1 {
        let cp = p.coarse(stride);
        let mut cs = Search::new(&cp, *bounds, weights);
        let found = cs.least_node(None, 4, good);
        add(effort, cs.effort);
        // Commands held for 10 ms are commands of the fine grid too: the fine optimum is at
        // most as long (up to the coarse grid's rounding of the window), so it is looked for
        // just below the coarse one.
        Some(found.map(|(n, s)| {
            let (k1, gap) = Search::coords(&s);
            ((k1 * stride, gap * stride), n * stride)
        })?)
    } else {
        None
    };
    let mut fs = Search::new(p, *bounds, weights);
    fs.scan = from.is_none();
    let step0 = if stride > 1 { stride / 2 } else { 4 };
    let found = match from {
        Some((coords, n)) => match fs.best_at(n, coords, None, step0, good) {
            Some(s) if good(&s) => {
                // Make sure the lower end of the bracket is bad.
                let mut lo = n.saturating_sub(stride);
                let mut hi = (n, s);
                while lo > fs.k1_min() + fs.gap_min() {
                    let start = Search::coords(&hi.1);
                    let near = hi.1.clone();
                    match fs.best_at(lo, start, Some(&near), step0, good) {
                        Some(s2) if good(&s2) => {
                            hi = (lo, s2);
                            lo = lo.saturating_sub(stride);
                        }
                        _ => break,
                    }
                }
                Some(fs.bisect(lo, hi, 1.max(step0 / 2), good))
            }
            _ => fs.least_node(Some((coords, n)), step0, good),
        },
        None => fs.least_node(None, step0, good),
    };
    // At the least node, the plan of least objective.
    let found = found.map(|(n, s)| {
        let coords = Search::coords(&s);
        fs.best_at(n, coords, Some(&s), 2, &|_| false)
            .filter(|b| b.objective <= s.objective && good(b))
            .unwrap_or(s)
    });
    add(effort, fs.effort);
    found
}

/// The minimum-time shift of `p`: the least lock-up node whose plan keeps `|step| <=
/// bounds.max_step_nm` and the RMS `<= max_rms_rel`; `None` if no shift within the run does.
pub fn min_time(p: &Problem, bounds: &Bounds, max_rms_rel: f64) -> Option<TimeOptimum> {
    let mut effort = Effort::default();
    let good = |s: &Solution| s.rms_rel <= max_rms_rel;
    least(p, bounds, Weights::Rms, &good, &mut effort)
        .map(|solution| TimeOptimum { solution, effort })
}

/// The minimum-ISE shift of `p` with `|step| <= bounds.max_step_nm`: at `duration_s` after the
/// request if given, else the shortest shift within [`ISE_TIE_REL`] (plus [`ISE_TIE_ABS`]) of the
/// least ISE found, which is that of the longest shift the run has room for.
pub fn min_ise(p: &Problem, bounds: &Bounds, duration_s: Option<f64>) -> Option<IseOptimum> {
    let stride = coarse_stride(p);
    let mut effort = Effort::default();
    let at = |n: usize, effort: &mut Effort| -> Option<Solution> {
        // The coarse plan at the same duration starts the fine search when the grid is fine.
        let start = if stride > 1 {
            let cp = p.coarse(stride);
            let mut cs = Search::new(&cp, *bounds, Weights::Ise);
            let (g, _) = cs.guess();
            let s = cs.best_at((n / stride).max(2), g, None, 4, &|_| false);
            add(effort, cs.effort);
            s.map(|s| {
                let (k1, gap) = Search::coords(&s);
                (k1 * stride, gap * stride)
            })
        } else {
            None
        };
        let mut fs = Search::new(p, *bounds, Weights::Ise);
        fs.scan = start.is_none();
        let g = start.unwrap_or_else(|| fs.guess().0);
        let step0 = if stride > 1 { stride / 2 } else { 4 };
        let s = fs.best_at(n, g, None, step0, &|_| false);
        add(effort, fs.effort);
        s
    };
    if let Some(d) = duration_s {
        let n = (d / p.h).round().max(2.0) as usize;
        return at(n, &mut effort).map(|solution| IseOptimum {
            least_ise_n2m2s: solution.ise_n2m2s,
            solution,
            effort,
        });
    }
    let longest = at(p.max_lockup_node(), &mut effort)?;
    let least_ise = longest.ise_n2m2s;
    let tie = least_ise * (1.0 + ISE_TIE_REL) + ISE_TIE_ABS;
    let good = |s: &Solution| s.ise_n2m2s <= tie;
    let solution = least(p, bounds, Weights::Ise, &good, &mut effort).unwrap_or(longest);
    Some(IseOptimum {
        least_ise_n2m2s: least_ise.min(solution.ise_n2m2s),
        solution,
        effort,
    })
}
