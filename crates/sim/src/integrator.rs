//! Fixed-step classical Runge–Kutta (RK4) with event location, for hybrid systems.
//!
//! Why written here rather than taken from an ODE crate: the drivetrain is piecewise smooth,
//! with a discrete mode that must stay fixed inside each step and zero crossings that must be
//! located so that event times do not depend on the step. Between events the dynamics are
//! smooth and non-stiff (the fastest time constant is the clutch actuator's 40 ms, handled in
//! closed form by the plant), so a fixed-step RK4 on a sub-step of the controller period is
//! accurate (fourth order, checked in the tests below), deterministic, allocation-free and a
//! few dozen lines long. The Rust ODE crates checked (ode_solvers, diffsol) either have no
//! event location or bring an implicit-solver stack this problem does not need.
//!
//! Event location: after each step the event indicators are compared with their values at the
//! step's start; where one has turned negative, the crossing is bracketed and found by the
//! Illinois variant of regula falsi, re-integrating from the step's start with a shorter RK4
//! step (a dense output of the same order). The integrator stops at the earliest crossing, on
//! the side where the indicator is already negative, lets the model update its mode, and goes
//! on with the rest of the step.

use powershift_plant::model::HybridSystem;

/// Width below which a bracketed event time is taken as found \[s\].
pub const EVENT_TIME_TOL_S: f64 = 1e-12;
/// Most events handled inside one integration step before the run is declared stuck.
pub const MAX_EVENTS_PER_STEP: usize = 64;
/// Most regula-falsi iterations for one event.
const MAX_ROOT_ITERATIONS: usize = 200;

/// Counters of an integration.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    /// RK4 steps taken, including re-integrations during event location.
    pub rk4_steps: u64,
    /// Events handled.
    pub events: u64,
}

/// The integration could not go on.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum IntegrationError {
    /// More than [`MAX_EVENTS_PER_STEP`] events in one step: the mode selection cannot settle.
    #[error(
        "more than {MAX_EVENTS_PER_STEP} events within one step at t = {t_s} s: the stick/slip modes do not settle"
    )]
    EventStorm {
        /// Time of the last event \[s\].
        t_s: f64,
    },
    /// A state became NaN or infinite.
    #[error("state {index} became non-finite at t = {t_s} s")]
    NonFinite {
        /// Index of the state.
        index: usize,
        /// Time \[s\].
        t_s: f64,
    },
}

/// One classical RK4 step of length `h` from `(t, x)`.
#[inline]
pub fn rk4_step<const N: usize, const M: usize, S: HybridSystem<N, M>>(
    sys: &S,
    t: f64,
    x: &[f64; N],
    h: f64,
) -> [f64; N] {
    let mut k1 = [0.0; N];
    let mut k2 = [0.0; N];
    let mut k3 = [0.0; N];
    let mut k4 = [0.0; N];
    let mut tmp = [0.0; N];
    sys.derivatives(t, x, &mut k1);
    for i in 0..N {
        tmp[i] = x[i] + 0.5 * h * k1[i];
    }
    sys.derivatives(t + 0.5 * h, &tmp, &mut k2);
    for i in 0..N {
        tmp[i] = x[i] + 0.5 * h * k2[i];
    }
    sys.derivatives(t + 0.5 * h, &tmp, &mut k3);
    for i in 0..N {
        tmp[i] = x[i] + h * k3[i];
    }
    sys.derivatives(t + h, &tmp, &mut k4);
    let mut out = [0.0; N];
    for i in 0..N {
        out[i] = x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    out
}

/// Integrates `sys` from `t0` to `t1` in equal sub-steps no longer than `max_step`, handling
/// every event on the way; `on_event` is called after each event update with its time. The
/// model's inputs must be smooth on `[t0, t1]` (a controller sample), which is why the caller
/// advances one sample at a time.
pub fn advance<const N: usize, const M: usize, S: HybridSystem<N, M>>(
    sys: &mut S,
    x: &mut [f64; N],
    t0: f64,
    t1: f64,
    max_step: f64,
    stats: &mut Stats,
    on_event: &mut dyn FnMut(f64, &S, &[f64; N]),
) -> Result<(), IntegrationError> {
    let span = t1 - t0;
    if span <= 0.0 {
        return Ok(());
    }
    // The small allowance keeps a span that is an exact multiple of max_step (up to rounding)
    // at that multiple.
    let n = (span / max_step - 1e-9).ceil().max(1.0) as usize;
    for i in 0..n {
        let ta = t0 + span * (i as f64) / (n as f64);
        let tb = if i + 1 == n {
            t1
        } else {
            t0 + span * ((i + 1) as f64) / (n as f64)
        };
        step_with_events(sys, x, ta, tb, stats, on_event)?;
    }
    Ok(())
}

fn step_with_events<const N: usize, const M: usize, S: HybridSystem<N, M>>(
    sys: &mut S,
    x: &mut [f64; N],
    ta: f64,
    tb: f64,
    stats: &mut Stats,
    on_event: &mut dyn FnMut(f64, &S, &[f64; N]),
) -> Result<(), IntegrationError> {
    let mut t = ta;
    let mut events = 0;
    let mut g0 = [0.0; M];
    let mut g1 = [0.0; M];
    loop {
        let h = tb - t;
        if h <= 0.0 {
            return Ok(());
        }
        sys.event_indicators(t, x, &mut g0);
        let x1 = rk4_step(sys, t, x, h);
        stats.rk4_steps += 1;
        check_finite(&x1, tb)?;
        sys.event_indicators(tb, &x1, &mut g1);
        // Earliest crossing among the indicators that turned negative.
        let mut earliest: Option<f64> = None;
        for i in 0..M {
            if g1[i] < 0.0 {
                let tau = if g0[i] < 0.0 {
                    0.0
                } else {
                    locate(sys, x, t, h, i, g0[i], g1[i], stats)
                };
                if earliest.is_none_or(|e| tau < e) {
                    earliest = Some(tau);
                }
            }
        }
        match earliest {
            None => {
                *x = x1;
                sys.project(x);
                return Ok(());
            }
            Some(tau) => {
                if tau >= h {
                    *x = x1;
                    t = tb;
                } else if tau > 0.0 {
                    *x = rk4_step(sys, t, x, tau);
                    stats.rk4_steps += 1;
                    t += tau;
                }
                check_finite(x, t)?;
                sys.event_update(t, x);
                on_event(t, sys, x);
                stats.events += 1;
                events += 1;
                if events > MAX_EVENTS_PER_STEP {
                    return Err(IntegrationError::EventStorm { t_s: t });
                }
            }
        }
    }
}

/// Finds the crossing of indicator `i` in `(0, h]` (as an offset from `t`), returning a point
/// where the indicator is already strictly negative.
fn locate<const N: usize, const M: usize, S: HybridSystem<N, M>>(
    sys: &S,
    x: &[f64; N],
    t: f64,
    h: f64,
    i: usize,
    ga: f64,
    gb: f64,
    stats: &mut Stats,
) -> f64 {
    let (mut a, mut b) = (0.0f64, h);
    let (mut fa, mut fb) = (ga, gb);
    let mut side = 0i8;
    let mut g = [0.0; M];
    for _ in 0..MAX_ROOT_ITERATIONS {
        if b - a <= EVENT_TIME_TOL_S {
            break;
        }
        let mut c = if fa != fb {
            b - fb * (b - a) / (fb - fa)
        } else {
            0.5 * (a + b)
        };
        // Keep strictly inside the bracket so that it always shrinks.
        if !(c > a && c < b) {
            c = 0.5 * (a + b);
        }
        let xc = rk4_step(sys, t, x, c);
        stats.rk4_steps += 1;
        sys.event_indicators(t + c, &xc, &mut g);
        let fc = g[i];
        // The returned point must have the indicator strictly negative, so that the event
        // update sees the inconsistency it has to resolve; zero counts as not yet crossed.
        if fc < 0.0 {
            b = c;
            fb = fc;
            if side == -1 {
                fa *= 0.5;
            }
            side = -1;
        } else {
            a = c;
            fa = fc;
            if side == 1 {
                fb *= 0.5;
            }
            side = 1;
        }
    }
    b
}

fn check_finite<const N: usize>(x: &[f64; N], t_s: f64) -> Result<(), IntegrationError> {
    match x.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(IntegrationError::NonFinite { index, t_s }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    //! Test models with known solutions (as in diffsol): the integrator must reach fourth
    //! order on a smooth problem and locate an event independently of the step.
    use super::*;

    /// `x'' = -x` (harmonic oscillator), exact solution `cos t`; event when `x` crosses 0
    /// downward, exactly at `pi/2`.
    struct Oscillator {
        events: Vec<f64>,
    }

    impl HybridSystem<2, 1> for Oscillator {
        fn derivatives(&self, _t: f64, x: &[f64; 2], dx: &mut [f64; 2]) {
            dx[0] = x[1];
            dx[1] = -x[0];
        }
        fn event_indicators(&self, _t: f64, x: &[f64; 2], g: &mut [f64; 1]) {
            // Non-negative until the first downward crossing of x = 0.
            g[0] = if self.events.is_empty() { x[0] } else { 1.0 };
        }
        fn event_update(&mut self, t: f64, _x: &mut [f64; 2]) {
            self.events.push(t);
        }
    }

    fn run(h: f64) -> (f64, f64) {
        let mut sys = Oscillator { events: vec![] };
        let mut x = [1.0, 0.0];
        let mut st = Stats::default();
        advance(&mut sys, &mut x, 0.0, 2.0, h, &mut st, &mut |_, _, _| {}).unwrap();
        (x[0], sys.events[0])
    }

    #[test]
    fn rk4_is_fourth_order_on_the_oscillator() {
        let exact = 2.0f64.cos();
        let e1 = (run(0.02).0 - exact).abs();
        let e2 = (run(0.01).0 - exact).abs();
        let order = (e1 / e2).log2();
        assert!((3.8..4.3).contains(&order), "observed order {order}");
    }

    #[test]
    fn event_time_converges_at_fourth_order_to_pi_over_two() {
        let exact = std::f64::consts::FRAC_PI_2;
        let e1 = (run(0.04).1 - exact).abs();
        let e2 = (run(0.02).1 - exact).abs();
        assert!(e2 < 1e-7, "event error {e2}");
        let order = (e1 / e2).log2();
        assert!(order > 3.5, "observed order {order}");
    }

    /// `x' = 1` with an indicator that is negative from the start: the event is at t0.
    struct Immediate(u32);
    impl HybridSystem<1, 1> for Immediate {
        fn derivatives(&self, _t: f64, _x: &[f64; 1], dx: &mut [f64; 1]) {
            dx[0] = 1.0;
        }
        fn event_indicators(&self, _t: f64, _x: &[f64; 1], g: &mut [f64; 1]) {
            g[0] = -1.0;
        }
        fn event_update(&mut self, _t: f64, _x: &mut [f64; 1]) {
            self.0 += 1;
        }
    }

    #[test]
    fn a_mode_that_never_settles_is_an_error_not_a_hang() {
        let mut sys = Immediate(0);
        let mut x = [0.0];
        let err = advance(
            &mut sys,
            &mut x,
            0.0,
            1e-3,
            1e-3,
            &mut Stats::default(),
            &mut |_, _, _| {},
        )
        .unwrap_err();
        assert!(matches!(err, IntegrationError::EventStorm { .. }));
    }
}
