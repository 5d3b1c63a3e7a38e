//! Ride figures of a shift on the compliant driveline: the shaft's oscillation after lock-up,
//! and what the driver feels over the shift (peak acceleration, jerk, vibration dose value).
//!
//! Definitions (in `summary.json` under `"shift"` → `"driveline"`, compliant runs only):
//!
//! * `oscillation_pp_nm`, `oscillation_pp_rel`: peak to peak of the shaft torque `T_s` (the
//!   torque the wheels receive) over the window from [`OSCILLATION_DELAY_S`] after the lock-up
//!   to the end of the run, in N·m and relative to the mean `|T_d*|` the controller tracks
//!   over that window.
//! * `settling_s`: time from the lock-up to the last sample at which `T_s` lies outside
//!   `±` [`SETTLING_BAND`] of the tracked demand `T_d*`; `null` when the last sample is
//!   outside (not settled within the run).
//! * `peak_accel_m_s2`: the largest `|a|` of the vehicle over the shift's window (from the
//!   command to `AFTER_LOCKUP_S` (0.5 s) after the lock-up, the shift module's window); the shift's
//!   `peak_jerk_m_s3` is the same window's jerk.
//! * `vdv_m_s175`: the vibration dose value `(∫ a_w⁴ dt)^(1/4)` of the vehicle's longitudinal
//!   acceleration over the same window, `a_w` weighted by ISO 2631-1's **Wd** (the weighting of
//!   the horizontal axes x and y of a seated person; Wk is the vertical one), implemented as the
//!   standard's filter (Annex A: band limiting 0.4 Hz to 100 Hz, acceleration-velocity
//!   transition at 2 Hz with `Q = 0.63`) and discretised by the bilinear transform with each
//!   section pre-warped at its own corner ([`WdFilter`]). The filter starts at rest on the
//!   acceleration at the window's start (the weighting's high pass removes a steady value).

use std::f64::consts::{FRAC_1_SQRT_2, PI};

/// Delay after the lock-up at which the oscillation window starts \[s\].
pub const OSCILLATION_DELAY_S: f64 = 0.2;
/// Half width of the settling band, relative to the tracked demand.
pub const SETTLING_BAND: f64 = 0.01;

/// The corners of ISO 2631-1's weighting Wd \[Hz\] and its transition's `Q`.
pub mod wd {
    /// High pass of the band limit `f1`.
    pub const F1_HZ: f64 = 0.4;
    /// Low pass of the band limit `f2`.
    pub const F2_HZ: f64 = 100.0;
    /// Acceleration-velocity transition `f3`.
    pub const F3_HZ: f64 = 2.0;
    /// Acceleration-velocity transition `f4`.
    pub const F4_HZ: f64 = 2.0;
    /// `Q4`.
    pub const Q4: f64 = 0.63;
}

/// The analog weighting Wd of ISO 2631-1 (Annex A), `|H_h H_l H_t|` at `f_hz`: band-limiting
/// high pass `s² / (s² + ω1 s / Q1 + ω1²)` and low pass `ω2² / (s² + ω2 s / Q2 + ω2²)` with
/// `Q1 = Q2 = 1/√2`, transition `(1 + s/ω3) / (1 + s/(Q4 ω4) + s²/ω4²)`.
pub fn wd_analog(f_hz: f64) -> f64 {
    let w = 2.0 * PI * f_hz;
    let (w1, w2, w3, w4) = (
        2.0 * PI * wd::F1_HZ,
        2.0 * PI * wd::F2_HZ,
        2.0 * PI * wd::F3_HZ,
        2.0 * PI * wd::F4_HZ,
    );
    let q = FRAC_1_SQRT_2;
    // |a + jb| of each factor at s = jw.
    let abs = |re: f64, im: f64| (re * re + im * im).sqrt();
    let hh = w * w / abs(w1 * w1 - w * w, w1 * w / q);
    let hl = w2 * w2 / abs(w2 * w2 - w * w, w2 * w / q);
    let ht = abs(1.0, w / w3) / abs(1.0 - w * w / (w4 * w4), w / (wd::Q4 * w4));
    hh * hl * ht
}

/// One second-order section `(b0 + b1 z⁻¹ + b2 z⁻²) / (1 + a1 z⁻¹ + a2 z⁻²)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Biquad {
    /// Numerator.
    pub b: [f64; 3],
    /// Denominator after the leading 1.
    pub a: [f64; 2],
    z: [f64; 2],
}

impl Biquad {
    /// The bilinear transform of `(n0 + n1 s + n2 s²) / (d0 + d1 s + d2 s²)` at sample period
    /// `dt`, pre-warped at `w0` rad/s (`s = c (1 - z⁻¹)/(1 + z⁻¹)`, `c = w0 / tan(w0 dt / 2)`).
    pub fn bilinear(n: [f64; 3], d: [f64; 3], w0: f64, dt: f64) -> Self {
        let c = w0 / (w0 * dt / 2.0).tan();
        let c2 = c * c;
        let nb = [
            n[0] + n[1] * c + n[2] * c2,
            2.0 * n[0] - 2.0 * n[2] * c2,
            n[0] - n[1] * c + n[2] * c2,
        ];
        let db = [
            d[0] + d[1] * c + d[2] * c2,
            2.0 * d[0] - 2.0 * d[2] * c2,
            d[0] - d[1] * c + d[2] * c2,
        ];
        Self {
            b: [nb[0] / db[0], nb[1] / db[0], nb[2] / db[0]],
            a: [db[1] / db[0], db[2] / db[0]],
            z: [0.0; 2],
        }
    }

    /// Its gain at `f_hz` for sample period `dt`.
    pub fn gain(&self, f_hz: f64, dt: f64) -> f64 {
        let th = 2.0 * PI * f_hz * dt;
        let (c1, s1, c2, s2) = (th.cos(), th.sin(), (2.0 * th).cos(), (2.0 * th).sin());
        let num = (
            self.b[0] + self.b[1] * c1 + self.b[2] * c2,
            -self.b[1] * s1 - self.b[2] * s2,
        );
        let den = (
            1.0 + self.a[0] * c1 + self.a[1] * c2,
            -self.a[0] * s1 - self.a[1] * s2,
        );
        num.0.hypot(num.1) / den.0.hypot(den.1)
    }

    /// Sets the state to the steady response to a constant input `x`.
    fn rest_at(&mut self, x: f64) {
        let y = x * (self.b[0] + self.b[1] + self.b[2]) / (1.0 + self.a[0] + self.a[1]);
        // Transposed direct form II at rest: z1 = y - b0 x, z2 = b2 x - a2 y.
        self.z = [y - self.b[0] * x, self.b[2] * x - self.a[1] * y];
    }

    /// Filters one sample (transposed direct form II).
    fn step(&mut self, x: f64) -> f64 {
        let y = self.b[0] * x + self.z[0];
        self.z[0] = self.b[1] * x - self.a[0] * y + self.z[1];
        self.z[1] = self.b[2] * x - self.a[1] * y;
        y
    }
}

/// ISO 2631-1's Wd as three bilinear sections at a fixed sample period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WdFilter {
    /// High pass, low pass, transition.
    pub sections: [Biquad; 3],
    dt: f64,
}

impl WdFilter {
    /// The filter at sample period `dt` \[s\] (the corners must lie below the Nyquist
    /// frequency: `dt < 1 / 200 s`).
    pub fn new(dt: f64) -> Self {
        let (w1, w2, w3, w4) = (
            2.0 * PI * wd::F1_HZ,
            2.0 * PI * wd::F2_HZ,
            2.0 * PI * wd::F3_HZ,
            2.0 * PI * wd::F4_HZ,
        );
        let q = FRAC_1_SQRT_2;
        Self {
            sections: [
                Biquad::bilinear([0.0, 0.0, 1.0], [w1 * w1, w1 / q, 1.0], w1, dt),
                Biquad::bilinear([w2 * w2, 0.0, 0.0], [w2 * w2, w2 / q, 1.0], w2, dt),
                Biquad::bilinear(
                    [1.0, 1.0 / w3, 0.0],
                    [1.0, 1.0 / (wd::Q4 * w4), 1.0 / (w4 * w4)],
                    w4,
                    dt,
                ),
            ],
            dt,
        }
    }

    /// Its gain at `f_hz`.
    pub fn gain(&self, f_hz: f64) -> f64 {
        self.sections
            .iter()
            .map(|s| s.gain(f_hz, self.dt))
            .product()
    }

    /// Sets the state to rest at a constant input `x`.
    pub fn rest_at(&mut self, x: f64) {
        let mut v = x;
        for s in &mut self.sections {
            s.rest_at(v);
            v *= (s.b[0] + s.b[1] + s.b[2]) / (1.0 + s.a[0] + s.a[1]);
        }
    }

    /// Filters one sample.
    pub fn step(&mut self, x: f64) -> f64 {
        self.sections.iter_mut().fold(x, |v, s| s.step(v))
    }
}

/// The vibration dose value `(Σ a_w⁴ dt)^(1/4)` of `accel` sampled at `dt`, Wd-weighted
/// \[m/s^1.75\].
pub fn vdv_wd(accel: &[f64], dt: f64) -> f64 {
    let Some(&first) = accel.first() else {
        return 0.0;
    };
    let mut f = WdFilter::new(dt);
    f.rest_at(first);
    let sum: f64 = accel
        .iter()
        .map(|&a| {
            let w = f.step(a);
            w * w * w * w * dt
        })
        .sum();
    sum.powf(0.25)
}

/// The ride figures of a compliant shift (see the module's definitions).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct DrivelineMetrics {
    /// First torsional mode of the new gear \[Hz\] and its damping ratio.
    pub mode_hz: f64,
    /// Damping ratio of that mode.
    pub mode_damping_ratio: f64,
    /// Peak to peak of `T_s` from 0.2 s after the lock-up to the end \[N·m\].
    pub oscillation_pp_nm: Option<f64>,
    /// The same relative to the mean tracked demand there.
    pub oscillation_pp_rel: Option<f64>,
    /// Time from the lock-up until `T_s` stays within ±1 % of the tracked demand \[s\].
    pub settling_s: Option<f64>,
    /// Largest `|a|` of the vehicle over the shift's window \[m/s²\].
    pub peak_accel_m_s2: f64,
    /// Wd-weighted vibration dose value over the shift's window \[m/s^1.75\].
    pub vdv_m_s175: f64,
}

/// One sample the ride figures need.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RideSample {
    /// Time \[s\].
    pub t_s: f64,
    /// Vehicle acceleration \[m/s²\].
    pub accel_m_s2: f64,
    /// Shaft torque \[N·m\].
    pub shaft_torque_nm: f64,
    /// Tracked demand \[N·m\].
    pub demand_nm: f64,
}

/// The ride figures of samples `s` (equally spaced by `dt`) for a shift from `start_s` with
/// its lock-up at `lockup_s` and its window ending at `window_end_s`.
pub fn driveline_metrics(
    s: &[RideSample],
    dt: f64,
    start_s: f64,
    lockup_s: Option<f64>,
    window_end_s: f64,
    mode: Option<powershift_plant::TorsionalMode>,
) -> DrivelineMetrics {
    let window: Vec<&RideSample> = s
        .iter()
        .filter(|r| r.t_s >= start_s && r.t_s <= window_end_s)
        .collect();
    let peak_accel = window
        .iter()
        .map(|r| r.accel_m_s2.abs())
        .fold(0.0, f64::max);
    let accel: Vec<f64> = window.iter().map(|r| r.accel_m_s2).collect();
    let (mut pp, mut pp_rel, mut settling) = (None, None, None);
    if let Some(tl) = lockup_s {
        let after: Vec<&RideSample> = s
            .iter()
            .filter(|r| r.t_s >= tl + OSCILLATION_DELAY_S - 1e-12)
            .collect();
        if !after.is_empty() {
            let (lo, hi) = after
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), r| {
                    (a.min(r.shaft_torque_nm), b.max(r.shaft_torque_nm))
                });
            let mean_demand =
                after.iter().map(|r| r.demand_nm.abs()).sum::<f64>() / after.len() as f64;
            pp = Some(hi - lo);
            pp_rel = (mean_demand > 0.0).then(|| (hi - lo) / mean_demand);
        }
        let outside = |r: &RideSample| {
            (r.shaft_torque_nm - r.demand_nm).abs() > SETTLING_BAND * r.demand_nm.abs()
        };
        let since: Vec<&RideSample> = s.iter().filter(|r| r.t_s >= tl).collect();
        if let Some(last) = since.last()
            && !outside(last)
        {
            let t_out = since
                .iter()
                .rev()
                .find(|r| outside(r))
                .map_or(tl, |r| r.t_s);
            settling = Some(t_out - tl);
        }
    }
    DrivelineMetrics {
        mode_hz: mode.map_or(f64::NAN, |m| m.frequency_hz()),
        mode_damping_ratio: mode.map_or(f64::NAN, |m| m.damping_ratio),
        oscillation_pp_nm: pp,
        oscillation_pp_rel: pp_rel,
        settling_s: settling,
        peak_accel_m_s2: peak_accel,
        vdv_m_s175: vdv_wd(&accel, dt),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ISO 2631-1:1997, Table 3, Wd (weighting factor × 1000) at the one-third-octave
    /// nominal frequencies 0.1 Hz to 80 Hz.
    const TABLE_WD: [(f64, f64); 30] = [
        (0.1, 62.4),
        (0.125, 97.3),
        (0.16, 158.0),
        (0.2, 243.0),
        (0.25, 365.0),
        (0.315, 530.0),
        (0.4, 713.0),
        (0.5, 853.0),
        (0.63, 944.0),
        (0.8, 992.0),
        (1.0, 1011.0),
        (1.25, 1008.0),
        (1.6, 968.0),
        (2.0, 890.0),
        (2.5, 776.0),
        (3.15, 642.0),
        (4.0, 512.0),
        (5.0, 409.0),
        (6.3, 323.0),
        (8.0, 253.0),
        (10.0, 212.0),
        (12.5, 161.0),
        (16.0, 125.0),
        (20.0, 100.0),
        (25.0, 80.0),
        (31.5, 63.2),
        (40.0, 49.4),
        (50.0, 38.8),
        (63.0, 29.5),
        (80.0, 21.1),
    ];

    #[test]
    fn wd_matches_the_standards_table() {
        for (f, v) in TABLE_WD {
            let h = 1000.0 * wd_analog(f);
            if f == 10.0 {
                // The table's 212 at 10 Hz disagrees with the standard's own Annex A
                // formula, which gives 202 there (a known misprint of Table 3): the filter is
                // the formula.
                assert!((h - 202.0).abs() < 0.5, "10 Hz: {h}");
                continue;
            }
            // The table is rounded to 3 significant digits.
            assert!((h - v).abs() <= 0.006 * v, "{f} Hz: {h:.2} vs table {v}");
        }
    }

    #[test]
    fn digital_wd_follows_the_analog_one_at_1_khz() {
        let f = WdFilter::new(1e-3);
        for (hz, _) in TABLE_WD.iter().filter(|(hz, _)| *hz <= 31.5) {
            let (d, a) = (f.gain(*hz), wd_analog(*hz));
            assert!(
                (d - a).abs() < 0.01 * a,
                "{hz} Hz: digital {d} vs analog {a}"
            );
        }
    }

    #[test]
    fn vdv_of_a_sine_is_its_closed_form() {
        // For a_w = A sin(w t) over whole periods, ∫ a_w⁴ dt = 3 A⁴ T / 8.
        let (dt, hz, amp, t_end) = (1e-3, 1.0, 0.5, 20.0);
        let n = (t_end / dt) as usize;
        let a: Vec<f64> = (0..=n)
            .map(|i| amp * (2.0 * PI * hz * i as f64 * dt).sin())
            .collect();
        let g = WdFilter::new(dt).gain(hz);
        let expected = (3.0 * (g * amp).powi(4) * t_end / 8.0).powf(0.25);
        let v = vdv_wd(&a, dt);
        // The filter's start-up transient (its 0.4 Hz high pass) is a few per cent of 20 s.
        assert!((v - expected).abs() < 0.03 * expected, "{v} vs {expected}");
        // A steady acceleration has no dose: the weighting removes it.
        assert!(vdv_wd(&[0.7; 5000], dt) < 1e-9);
    }
}
