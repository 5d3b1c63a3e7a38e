//! The little dense linear algebra the shaft observer's design needs, on 4 × 4 arrays.
//!
//! Used once, when a controller is built (the matrix exponential of the shaft model and
//! Ackermann's formula for the observer gain); the step itself uses none of it. Every loop
//! runs over the fixed size or a bounded count, and nothing here can panic.

/// Number of states of the shaft observer.
pub const N: usize = 4;

/// A state vector.
pub type V4 = [f64; N];
/// A matrix.
pub type M4 = [[f64; N]; N];

/// The identity.
pub const IDENTITY: M4 = [
    [1.0, 0.0, 0.0, 0.0],
    [0.0, 1.0, 0.0, 0.0],
    [0.0, 0.0, 1.0, 0.0],
    [0.0, 0.0, 0.0, 1.0],
];

/// `a b`.
pub fn mul(a: &M4, b: &M4) -> M4 {
    let mut c = [[0.0; N]; N];
    for i in 0..N {
        for j in 0..N {
            let mut s = 0.0;
            for k in 0..N {
                s += a[i][k] * b[k][j];
            }
            c[i][j] = s;
        }
    }
    c
}

/// `x a` for a row vector `x`.
pub fn row_mul(x: &V4, a: &M4) -> V4 {
    let mut y = [0.0; N];
    for j in 0..N {
        for k in 0..N {
            y[j] += x[k] * a[k][j];
        }
    }
    y
}

/// `a x`.
pub fn mul_vec(a: &M4, x: &V4) -> V4 {
    let mut y = [0.0; N];
    for i in 0..N {
        for k in 0..N {
            y[i] += a[i][k] * x[k];
        }
    }
    y
}

/// `a + s b`.
pub fn add_scaled(a: &M4, s: f64, b: &M4) -> M4 {
    let mut c = *a;
    for i in 0..N {
        for j in 0..N {
            c[i][j] += s * b[i][j];
        }
    }
    c
}

/// The largest absolute row sum (the infinity norm).
fn norm_inf(a: &M4) -> f64 {
    let mut m: f64 = 0.0;
    for row in a {
        let mut s = 0.0;
        for v in row {
            s += libm::fabs(*v);
        }
        m = m.max(s);
    }
    m
}

/// `exp(a t)` by scaling and squaring: the Taylor series to the 16th power of `a t / 2^s`,
/// with `s` such that its norm is below 1/4 (relative error below `1e-16` of the truncated
/// terms), then squared `s` times. `s` is at most 60.
pub fn expm(a: &M4, t: f64) -> M4 {
    let norm = norm_inf(a) * libm::fabs(t);
    let mut s = 0u32;
    let mut scaled = norm;
    while scaled > 0.25 && s < 60 {
        scaled *= 0.5;
        s += 1;
    }
    let h = t / libm::pow(2.0, s as f64);
    let ah = add_scaled(&[[0.0; N]; N], h, a);
    let mut term = IDENTITY;
    let mut sum = IDENTITY;
    for k in 1..=16 {
        term = mul(&term, &ah);
        let f = 1.0 / k as f64;
        for row in term.iter_mut() {
            for v in row.iter_mut() {
                *v *= f;
            }
        }
        sum = add_scaled(&sum, 1.0, &term);
    }
    for _ in 0..s {
        sum = mul(&sum, &sum);
    }
    sum
}

/// Solves `a x = b` by Gaussian elimination with partial pivoting; `None` if `a` is singular
/// (a pivot below `1e-300` times the largest entry).
pub fn solve(a: &M4, b: &V4) -> Option<V4> {
    let mut m = *a;
    let mut x = *b;
    let scale = norm_inf(a);
    if !(scale > 0.0 && scale.is_finite()) {
        return None;
    }
    for col in 0..N {
        let mut piv = col;
        for r in col + 1..N {
            if libm::fabs(m[r][col]) > libm::fabs(m[piv][col]) {
                piv = r;
            }
        }
        if libm::fabs(m[piv][col]) <= 1e-300 * scale {
            return None;
        }
        m.swap(col, piv);
        x.swap(col, piv);
        for r in col + 1..N {
            let f = m[r][col] / m[col][col];
            for c in col..N {
                m[r][c] -= f * m[col][c];
            }
            x[r] -= f * x[col];
        }
    }
    for col in (0..N).rev() {
        let mut s = x[col];
        for c in col + 1..N {
            s -= m[col][c] * x[c];
        }
        x[col] = s / m[col][col];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// The characteristic polynomial of `a`, `z⁴ + c[0] z³ + c[1] z² + c[2] z + c[3]`
/// (Faddeev–LeVerrier).
pub fn char_poly(a: &M4) -> [f64; N] {
    let mut c = [0.0; N];
    let mut m = IDENTITY;
    let mut am;
    for k in 1..=N {
        am = mul(a, &m);
        let tr: f64 = (0..N).map(|i| am[i][i]).sum();
        c[k - 1] = -tr / k as f64;
        m = add_scaled(&am, c[k - 1], &IDENTITY);
    }
    c
}

/// Gain `l` of the current-estimate observer `x̂ = x̄ + l (y - h x̄)` of the sampled system
/// `x⁺ = Φ x` measured by `y = h x`, such that its error `e⁺ = (Φ - l h Φ) e` has the
/// characteristic polynomial `z⁴ + c[0] z³ + c[1] z² + c[2] z + c[3]`: Ackermann's formula,
/// `l = p(Φ) O⁻¹ e_4` with `O` the rows `h Φ, h Φ², h Φ³, h Φ⁴` (Franklin, Powell and
/// Workman, *Digital Control of Dynamic Systems*, the current estimator). `None` if the
/// system is not observable.
pub fn observer_gain(phi: &M4, h: &V4, c: &[f64; N]) -> Option<V4> {
    let mut o = [[0.0; N]; N];
    let mut row = row_mul(h, phi);
    for r in o.iter_mut() {
        *r = row;
        row = row_mul(&row, phi);
    }
    // p(Φ) by Horner: ((Φ + c0) Φ + c1) Φ + c2) Φ + c3.
    let mut p = add_scaled(phi, c[0], &IDENTITY);
    for ck in &c[1..] {
        p = add_scaled(&mul(&p, phi), *ck, &IDENTITY);
    }
    let v = solve(&o, &[0.0, 0.0, 0.0, 1.0])?;
    Some(mul_vec(&p, &v))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_exponential_of_a_harmonic_oscillator_is_a_rotation() {
        let w = 3.0;
        let a = [
            [0.0, w, 0.0, 0.0],
            [-w, 0.0, 0.0, 0.0],
            [0.0, 0.0, -2.0, 0.0],
            [0.0, 0.0, 0.0, 0.0],
        ];
        let t = 0.7;
        let e = expm(&a, t);
        let (c, s) = ((w * t).cos(), (w * t).sin());
        let want = [
            [c, s, 0.0, 0.0],
            [-s, c, 0.0, 0.0],
            [0.0, 0.0, (-2.0 * t).exp(), 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ];
        for i in 0..N {
            for j in 0..N {
                assert!((e[i][j] - want[i][j]).abs() < 1e-14, "{i}{j}");
            }
        }
    }

    #[test]
    fn solve_and_char_poly_against_hand_values() {
        let a = [
            [2.0, 1.0, 0.0, 0.0],
            [1.0, 3.0, 1.0, 0.0],
            [0.0, 1.0, 4.0, 1.0],
            [0.0, 0.0, 1.0, 5.0],
        ];
        let x = [1.0, -2.0, 3.0, -4.0];
        let b = mul_vec(&a, &x);
        let y = solve(&a, &b).unwrap();
        for i in 0..N {
            assert!((x[i] - y[i]).abs() < 1e-13);
        }
        // Diagonal: the polynomial of its roots 1, 2, 3, 4: z⁴ - 10 z³ + 35 z² - 50 z + 24.
        let d = [
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 2.0, 0.0, 0.0],
            [0.0, 0.0, 3.0, 0.0],
            [0.0, 0.0, 0.0, 4.0],
        ];
        let c = char_poly(&d);
        assert_eq!(c, [-10.0, 35.0, -50.0, 24.0]);
        assert!(solve(&[[0.0; N]; N], &x).is_none());
    }
}
