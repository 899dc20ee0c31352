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
            // `t^k`, `t^(k-1)` and `t^(k-2)` carried along k (the powers are most of the cost
            // of a state when each is computed on its own).
            let (mut p0, mut p1, mut p2) = (1.0, 0.0, 0.0);
            for (k, c) in self.coefficients[i].iter().enumerate() {
                let kf = k as f64;
                q[i] += c * p0;
                qd[i] += c * kf * p1;
                qdd[i] += c * kf * (kf - 1.0) * p2;
                (p0, p1, p2) = (p0 * t, p0, p1);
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_state_is_the_polynomial_and_its_two_derivatives() {
        let traj = Trajectory::<2> {
            half_period: 0.4,
            coefficients: [vec![0.3, -1.0, 2.0, 0.5], vec![1.0]],
        };
        for t in [-0.4, -0.1, 0.0, 0.25, 0.4] {
            let (q, qd, qdd) = traj.state(t);
            let want = [
                0.3 - t + 2.0 * t * t + 0.5 * t * t * t,
                -1.0 + 4.0 * t + 1.5 * t * t,
                4.0 + 3.0 * t,
            ];
            for (got, want) in [q[0], qd[0], qdd[0]].iter().zip(want) {
                assert!(
                    (got - want).abs() <= 1e-15 * (1.0 + want.abs()),
                    "{t}: {got} {want}"
                );
            }
            assert_eq!((q[1], qd[1], qdd[1]), (1.0, 0.0, 0.0));
        }
    }
}
