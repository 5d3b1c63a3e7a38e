//! The little dense linear algebra a six-state Kalman filter needs, on fixed-size arrays.
//!
//! Written here rather than taken from a linear-algebra crate: the filter is six states and two
//! scalar measurements, its transition matrix is the identity plus a handful of entries, and
//! the controller crate must stay `no_std`, allocation-free and panic-free. Everything here is
//! a loop over a fixed size, so the step's cost does not depend on data.

/// Number of states.
pub const N: usize = 6;

/// A state vector.
pub type Vector = [f64; N];
/// A covariance matrix (symmetric).
pub type Matrix = [[f64; N]; N];

/// A sparse transition `F = I + Σ (i, j, v)`: the few entries off the identity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transition {
    /// `(row, column, value)`, `row != column`; unused slots have value 0.
    pub entries: [(usize, usize, f64); 8],
}

impl Transition {
    /// The identity.
    pub const IDENTITY: Transition = Transition {
        entries: [(0, 1, 0.0); 8],
    };

    /// Adds `v` at `(i, j)`, `i != j`, into slot `slot`.
    pub fn set(&mut self, slot: usize, i: usize, j: usize, v: f64) {
        if let Some(e) = self.entries.get_mut(slot) {
            *e = (i, j, v);
        }
    }

    /// `P <- F P F^T`, exploiting that `F` is the identity plus a few entries.
    pub fn propagate(&self, p: &mut Matrix) {
        // F P: row i gains v P[j][.] for each entry (i, j, v).
        let mut fp = *p;
        for &(i, j, v) in &self.entries {
            if v != 0.0 {
                for c in 0..N {
                    fp[i][c] += v * p[j][c];
                }
            }
        }
        // (F P) F^T: column i gains v (F P)[.][j].
        let mut out = fp;
        for &(i, j, v) in &self.entries {
            if v != 0.0 {
                for r in 0..N {
                    out[r][i] += v * fp[r][j];
                }
            }
        }
        *p = out;
    }
}

/// One scalar measurement `y = h · x + noise` of variance `r`: the Kalman update of `x` and
/// `P` in place. Returns the innovation and its variance, or `None` if the innovation's
/// variance is not positive (then nothing is updated).
pub fn update_scalar(
    x: &mut Vector,
    p: &mut Matrix,
    h: &Vector,
    y: f64,
    r: f64,
) -> Option<(f64, f64)> {
    let mut ph = [0.0; N];
    for i in 0..N {
        for j in 0..N {
            ph[i] += p[i][j] * h[j];
        }
    }
    let mut s = r;
    let mut hx = 0.0;
    for i in 0..N {
        s += h[i] * ph[i];
        hx += h[i] * x[i];
    }
    // Not finite (NaN too) or not positive: no information.
    if !s.is_finite() || s <= 0.0 {
        return None;
    }
    let innov = y - hx;
    for i in 0..N {
        let k = ph[i] / s;
        x[i] += k * innov;
    }
    // P <- P - K h P = P - ph ph^T / s (symmetric by construction).
    for i in 0..N {
        for j in 0..N {
            p[i][j] -= ph[i] * ph[j] / s;
        }
    }
    Some((innov, s))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sparse_propagation_is_f_p_f_transposed() {
        let mut f = Transition::IDENTITY;
        f.set(0, 0, 2, 0.3);
        f.set(1, 1, 3, -2.0);
        f.set(2, 1, 5, 0.7);
        let mut p = [[0.0; N]; N];
        for i in 0..N {
            for j in 0..N {
                p[i][j] = 1.0 / (1.0 + i as f64 + j as f64);
            }
        }
        let mut dense = [[0.0; N]; N];
        for i in 0..N {
            dense[i][i] = 1.0;
        }
        dense[0][2] = 0.3;
        dense[1][3] = -2.0;
        dense[1][5] = 0.7;
        let mut expected = [[0.0; N]; N];
        for i in 0..N {
            for j in 0..N {
                for a in 0..N {
                    for b in 0..N {
                        expected[i][j] += dense[i][a] * p[a][b] * dense[j][b];
                    }
                }
            }
        }
        f.propagate(&mut p);
        for i in 0..N {
            for j in 0..N {
                assert!((p[i][j] - expected[i][j]).abs() < 1e-12, "{i} {j}");
            }
        }
    }

    #[test]
    fn a_scalar_update_is_the_weighted_mean_of_prior_and_measurement() {
        // One state of variance 4 measured with variance 1: gain 4/5.
        let mut x = [10.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let mut p = [[0.0; N]; N];
        p[0][0] = 4.0;
        let mut h = [0.0; N];
        h[0] = 1.0;
        let (innov, s) = update_scalar(&mut x, &mut p, &h, 15.0, 1.0).unwrap();
        assert_eq!((innov, s), (5.0, 5.0));
        assert!((x[0] - 14.0).abs() < 1e-12);
        assert!((p[0][0] - 0.8).abs() < 1e-12);
    }
}
