//! The slip laws shared by the controllers (project notes, section 3).
//!
//! With the motor lag `theta_m`, the slip `s` of a clutch whose motor side the motor drives
//! obeys `s'' + s'/theta_m = u` (paper eq. ddws), `u` set through the motor command. Critical
//! damping of `s'' + 2 w_n s' + w_n² (s - Ω0) = 0` with `w_n = 1/(2 theta_m)` gives
//! `u = -(s - Ω0)/(4 theta_m²)`: the motor's own lag supplies the damping, so no slip rate is
//! needed. Its exponential trajectories satisfy `s + 2 theta_m s' = Ω0`, so with
//! `Ω0 = Ω + 2 theta_m Γ` the slip passes `Ω` at the rate `Γ`.

/// Critically damped slip law toward `omega0`: `u = -(s - Ω0)/(4 theta_m²)` \[rad/s³\].
#[inline]
pub fn critically_damped(theta_m_s: f64, slip_rad_s: f64, omega0_rad_s: f64) -> f64 {
    -(slip_rad_s - omega0_rad_s) / (4.0 * theta_m_s * theta_m_s)
}

/// Critically damped slip law of natural frequency `wn` toward `omega0`, with slip-rate
/// feedback: `u = -wn² (s - Ω0) - (2 wn - 1/theta_m) ṡ`. With `wn = 1/(2 theta_m)` the rate
/// term vanishes and this is [`critically_damped`].
#[inline]
pub fn critically_damped_at(
    theta_m_s: f64,
    slip_rad_s: f64,
    rate_rad_s2: f64,
    omega0_rad_s: f64,
    wn_rad_s: f64,
) -> f64 {
    -wn_rad_s * wn_rad_s * (slip_rad_s - omega0_rad_s)
        - (2.0 * wn_rad_s - 1.0 / theta_m_s) * rate_rad_s2
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_critically_damped_slip_passes_its_target_at_the_designed_rate() {
        // Integrate s'' + s'/theta = u with the law from the fast trajectory's end: the slip
        // crosses Ω at rate Γ (notes, section 3).
        let theta = 0.08;
        let (omega, gamma) = (0.15, -10.0);
        let omega0 = omega + 2.0 * theta * gamma;
        // On the exponential trajectory s + 2 theta s' = Ω0, from s = 20.
        let (mut s, mut v) = (20.0, (omega0 - 20.0) / (2.0 * theta));
        let dt = 1e-6;
        let mut crossed = None;
        for _ in 0..2_000_000 {
            let a = critically_damped(theta, s, omega0) - v / theta;
            let s_next = s + v * dt;
            if s > omega && s_next <= omega {
                crossed = Some(v);
                break;
            }
            s = s_next;
            v += a * dt;
        }
        let rate = crossed.expect("the slip reaches its target");
        assert!((rate - gamma).abs() < 1e-3 * gamma.abs(), "{rate}");
        // With wn = 1/(2 theta) the rate feedback vanishes.
        let wn = 1.0 / (2.0 * theta);
        let (a, b) = (
            critically_damped_at(theta, 3.0, 7.0, 1.0, wn),
            critically_damped(theta, 3.0, 1.0),
        );
        assert!((a - b).abs() <= 1e-12 * b.abs(), "{a} vs {b}");
    }
}
