//! Physics tests of the shaft observer and the damping law, against the two-mass system's
//! analytic solution and against a simulation of the loop the linear analysis describes.

use super::observer::{OBSERVER_BANDWIDTH_FACTOR, ShaftConstants, ShaftInputs, ShaftObserver};
use super::{DampingDesign, RateLimit};
use crate::Gear;
use crate::estimator::{Coupling, SensorModel};
use powershift_plant::{MachineParams, ShaftGeometry, TorsionalMode};

fn machine() -> MachineParams {
    ShaftGeometry::wheel_loader_10t().apply(&MachineParams::wheel_loader_10t())
}

/// The free two-mass oscillation with clutch 1 stuck (no torque in, no load): the centre of
/// mass turns at `w_c`, the twist is `φ(t) = φ0 e^(-zeta w_n t) (cos w_d t + zeta w_n / w_d
/// sin w_d t)`, and `w_g = w_c + J_v/(J_a + J_v) φ'`, `w_v = w_c - J_a/(J_a + J_v) φ'`.
struct FreeTwoMass {
    j_a: f64,
    j_v: f64,
    w_c: f64,
    phi0: f64,
    sigma: f64,
    w_d: f64,
}

impl FreeTwoMass {
    fn of(c: &ShaftConstants, j_a: f64, w_c: f64, phi0: f64) -> Self {
        let j_eq = j_a * c.j_v / (j_a + c.j_v);
        let w_n = (c.k_s / j_eq).sqrt();
        let zeta = c.d_s / (2.0 * (c.k_s * j_eq).sqrt());
        Self {
            j_a,
            j_v: c.j_v,
            w_c,
            phi0,
            sigma: zeta * w_n,
            w_d: w_n * (1.0 - zeta * zeta).sqrt(),
        }
    }
    /// `(w_g, w_v, φ)` at `t`.
    fn at(&self, t: f64) -> (f64, f64, f64) {
        let (s, w) = (self.sigma, self.w_d);
        let e = self.phi0 * (-s * t).exp();
        let phi = e * ((w * t).cos() + s / w * (w * t).sin());
        // dφ/dt = -φ0 e^(-σ t) (σ² + w_d²)/w_d sin(w_d t)
        let rate = -e * (s * s + w * w) / w * (w * t).sin();
        let m = self.j_a + self.j_v;
        (
            self.w_c + self.j_v / m * rate,
            self.w_c - self.j_a / m * rate,
            phi,
        )
    }
}

#[test]
fn the_observer_converges_on_the_free_two_mass_oscillation() {
    let p = MachineParams {
        eta: 1.0,
        ..machine()
    };
    let c = ShaftConstants::of(&p).unwrap();
    let period = 1e-3;
    let mode = super::ShaftMode::Locked(Gear::First, true);
    let j_a = c.j_gear_side(mode);
    // 0.02 rad of twist, 2.5 kN m·rad⁻¹... about 11 kN m at the start, the shift's order.
    let truth = FreeTwoMass::of(&c, j_a, 3.0, 0.02);
    let mut obs = ShaftObserver::new(c, period, SensorModel::IDEAL).unwrap();
    let u = ShaftInputs::default();
    // The observer's slowest error pole: the Butterworth circle's `cos(3π/8)` times its radius.
    let decay =
        (3.0 * core::f64::consts::PI / 8.0).cos() * OBSERVER_BANDWIDTH_FACTOR * c.mode_rad_s(mode);
    // The largest error over two windows of 50 ms, 0.2 s apart.
    let (mut early, mut late) = (0.0_f64, 0.0_f64);
    for n in 0..=1000 {
        let t = n as f64 * period;
        let (wg, wv, phi) = truth.at(t);
        obs.step(Coupling::Locked(Gear::First), &u, Some(wg), None);
        if n == 0 {
            // Primed from the first reading: both speeds at it, no twist.
            assert_eq!(obs.twist(), 0.0);
            continue;
        }
        let err = ((obs.twist() - phi) / truth.phi0)
            .abs()
            .max(((obs.omega_v() - wv) / (truth.phi0 * truth.w_d)).abs());
        if (0.1..0.15).contains(&t) {
            early = early.max(err);
        }
        if (0.3..0.35).contains(&t) {
            late = late.max(err);
        }
    }
    // The error decays at the designed rate (within 10 %) ...
    let rate = (early / late).ln() / 0.2;
    assert!((rate / decay - 1.0).abs() < 0.1, "{rate} vs {decay}");
    // ... and after 1 s it is at the integration's level.
    let (_, _, phi) = truth.at(1.0);
    assert!(
        (obs.twist() - phi).abs() < 1e-8 * truth.phi0,
        "{}",
        obs.twist() - phi
    );
    assert!(obs.load().abs() < 1e-3, "load {}", obs.load());
}

/// The loop of the linear analysis (module doc of `damping`), simulated in its own
/// coordinates: the two masses on the shaft, the motor a first-order lag of bandwidth `a`
/// to the damping law `T* = -c_v (w_g - w_v)`. Returns the decay rate of the twist: the
/// least-squares slope of the logarithm of its positive peaks (one per damped period, at
/// the same phase) over 1.2 s.
fn simulated_decay(m: &TorsionalMode, k_gain: f64, a: f64, c_v: f64) -> f64 {
    let (j1, j2, k, d) = (
        m.j_gear_side_kg_m2,
        m.j_vehicle_kg_m2,
        m.stiffness_nm_per_rad,
        m.damping_nm_s_per_rad,
    );
    let f = |x: [f64; 4]| {
        let [wg, wv, phi, tm] = x;
        let ts = k * phi + d * (wg - wv);
        [
            (k_gain * tm - ts) / j1,
            ts / j2,
            wg - wv,
            a * (-c_v * (wg - wv) - tm),
        ]
    };
    let h = 1e-5;
    let mut x: [f64; 4] = [0.0, 0.0, 0.01, 0.0];
    let (mut prev, mut prev2) = (x[2], x[2]);
    let (mut n_pk, mut st, mut sy, mut stt, mut sty) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for n in 0..(1.2 / h) as usize {
        let t = n as f64 * h;
        if prev > 0.0 && prev > prev2 && prev >= x[2] && t > 0.05 {
            let (tp, y) = (t - h, prev.ln());
            n_pk += 1.0;
            st += tp;
            sy += y;
            stt += tp * tp;
            sty += tp * y;
        }
        prev2 = prev;
        prev = x[2];
        let add = |x: [f64; 4], s: f64, k: [f64; 4]| core::array::from_fn(|i| x[i] + s * k[i]);
        let k1 = f(x);
        let k2 = f(add(x, h / 2.0, k1));
        let k3 = f(add(x, h / 2.0, k2));
        let k4 = f(add(x, h, k3));
        x = core::array::from_fn(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
    }
    assert!(n_pk >= 2.0);
    -(n_pk * sty - st * sy) / (n_pk * stt - st * st)
}

#[test]
fn damping_raises_the_decay_rate_to_the_designed_one() {
    let p = machine();
    let a = 4.0 / p.theta_m_s;
    for g in [Gear::First, Gear::Second] {
        let m = TorsionalMode::of(&p, g).unwrap();
        let k = p.eta * p.total_ratio(g);
        let d = DampingDesign::of(&m, k, a);
        let open = m.damping_ratio * m.omega_n_rad_s;
        let without = simulated_decay(&m, k, a, 0.0);
        let with = simulated_decay(&m, k, a, d.gain_nm_s_per_rad);
        // Without damping the shaft's own `zeta w_n`; with it the common rate `σ`.
        assert!(
            (without / open - 1.0).abs() < 0.05,
            "{g:?}: {without} vs {open}"
        );
        assert!(
            (with / d.decay_per_s - 1.0).abs() < 0.05,
            "{g:?}: {with} vs {}",
            d.decay_per_s
        );
        assert!(with > 3.0 * without, "{g:?}");
    }
}

#[test]
fn a_ramp_of_one_period_leaves_no_vibration_and_the_bound_holds() {
    // The undamped oscillator `x'' + w² x = w² u(t)` driven by the rate-limited step.
    let w = 2.0 * core::f64::consts::PI * 4.0;
    let mut rl = RateLimit::new([w, w], 1e-4);
    let demand = 1.0;
    for step in [1.0, 0.5, 0.25] {
        rl.reset();
        let (mut x, mut v, mut u) = (0.0_f64, 0.0_f64, 0.0_f64);
        let mut swing: f64 = 0.0;
        for n in 0..20_000 {
            u = rl.limit(Gear::First, 1.0, demand, u, step);
            // Semi-implicit Euler at 0.1 ms (w h = 2.5e-3).
            v += 1e-4 * w * w * (u - x);
            x += 1e-4 * v;
            if n > 10_000 {
                swing = swing.max((x - step).abs());
            }
        }
        let bound = demand / core::f64::consts::PI * (core::f64::consts::PI * step / demand).sin();
        assert!(
            swing <= bound.abs() * 1.01 + 2e-3,
            "{step}: {swing} vs {bound}"
        );
        if step == 1.0 {
            assert!(swing < 5e-3, "{swing}");
        }
    }
}
