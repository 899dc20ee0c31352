//! Joint trajectories: one polynomial in `t` per joint on `[-T, T]` (eq 19, any degree).
//!
//! Coefficients are stored in ascending powers of `t` in seconds, as the paper writes them
//! (`theta_i(t) = sum_k c_ik t^k`). The optimiser works on the normalised time `s = t / T`
//! internally; [`Trajectory`] converts.

/// Polynomial joint trajectories of an `N`-joint model.
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory<const N: usize> {
    /// Half the step duration `T` (s): the motion spans `[-T, T]`.
    pub half_period: f64,
    /// `coefficients[i][k]`: coefficient of `t^k` (rad / s^k, or m / s^k) for joint `i`.
    pub coefficients: [Vec<f64>; N],
}

/// `t^k` and its first two derivatives.
pub fn monomial(k: usize, t: f64) -> [f64; 3] {
    let kf = k as f64;
    let p = |e: usize| t.powi(e as i32);
    [
        p(k),
        if k >= 1 { kf * p(k - 1) } else { 0.0 },
        if k >= 2 {
            kf * (kf - 1.0) * p(k - 2)
        } else {
            0.0
        },
    ]
}

impl<const N: usize> Trajectory<N> {
    /// Polynomial degree (same for all joints).
    pub fn degree(&self) -> usize {
        self.coefficients[0].len().saturating_sub(1)
    }

    /// Joint positions, velocities and accelerations at time `t`.
    pub fn state(&self, t: f64) -> ([f64; N], [f64; N], [f64; N]) {
        let mut q = [0.0; N];
        let mut qd = [0.0; N];
        let mut qdd = [0.0; N];
        for i in 0..N {
            for (k, c) in self.coefficients[i].iter().enumerate() {
                let [b, db, ddb] = monomial(k, t);
                q[i] += c * b;
                qd[i] += c * db;
                qdd[i] += c * ddb;
            }
        }
        (q, qd, qdd)
    }

    /// `n` equally spaced times on `[-T, T]`, ends included.
    pub fn grid(&self, n: usize) -> Vec<f64> {
        uniform_grid(self.half_period, n)
    }
}

/// `n` equally spaced times on `[-T, T]`, ends included (`n >= 2`; `n = 1` gives `t = 0`).
pub fn uniform_grid(half_period: f64, n: usize) -> Vec<f64> {
    if n == 1 {
        return vec![0.0];
    }
    (0..n)
        .map(|i| -half_period + 2.0 * half_period * i as f64 / (n - 1) as f64)
        .collect()
}
