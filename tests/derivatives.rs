//! Exact derivatives against central finite differences, and the structure of the mass matrix.
#![allow(clippy::needless_range_loop)] // index loops mirror the [i][j] of the Jacobians

mod common;

use common::{assert_close, Rng};
use gaitgen::{gait_model, GaitModel};

gait_model!("models/biped4.urdf");
gait_model!("tests/models/tree3d.urdf");
gait_model!("tests/models/humanoid36.urdf");

/// A function of (q, qd, qdd).
type StateFn<'a, const N: usize, const K: usize> =
    &'a dyn Fn(&[f64; N], &[f64; N], &[f64; N]) -> [f64; K];

/// Central difference of `f` along coordinate `j` of input `which` (0 = q, 1 = qd, 2 = qdd).
fn central<const N: usize, const K: usize>(
    f: StateFn<'_, N, K>,
    x: [[f64; N]; 3],
    which: usize,
    j: usize,
    h: f64,
) -> [f64; K] {
    let mut p = x;
    let mut m = x;
    p[which][j] += h;
    m[which][j] -= h;
    let (fp, fm) = (f(&p[0], &p[1], &p[2]), f(&m[0], &m[1], &m[2]));
    std::array::from_fn(|k| (fp[k] - fm[k]) / (2.0 * h))
}

fn check<M: GaitModel<N>, const N: usize>(model: M, seed: u64) {
    let mut rng = Rng::new(seed);
    // Central differences have O(h^2) truncation and O(eps/h) round-off: 1e-7 relative is what
    // they can confirm; the exact derivatives themselves are checked to 1e-10 by the oracle test.
    let (h, tol) = (1e-5, 1e-7);
    for _ in 0..20 {
        let x = [
            rng.array::<N>(-2.0, 2.0),
            rng.array::<N>(-3.0, 3.0),
            rng.array::<N>(-10.0, 10.0),
        ];
        let d = model.rnea_derivatives(&x[0], &x[1], &x[2]);
        let rnea = |q: &[f64; N], qd: &[f64; N], qdd: &[f64; N]| model.rnea(q, qd, qdd);
        let jacs = [d.dtau_dq, d.dtau_dqd, d.dtau_dqdd];
        for (which, jac) in jacs.iter().enumerate() {
            for j in 0..N {
                let fd = central(&rnea, x, which, j, h);
                let exact: Vec<f64> = (0..N).map(|i| jac[i][j]).collect();
                assert_close(
                    &exact,
                    &fd,
                    tol,
                    &format!("{} dtau/d[{which}][{j}]", M::NAME),
                );
            }
        }
        // Keep the ZMP away from a vanishing vertical reaction: scale down velocities for it.
        let xz = [x[0], x[1].map(|v| 0.1 * v), x[2].map(|v| 0.1 * v)];
        let zd = model.zmp_derivatives(&xz[0], &xz[1], &xz[2]);
        let zmp = |q: &[f64; N], qd: &[f64; N], qdd: &[f64; N]| model.zmp(q, qd, qdd);
        for (which, jac) in [zd.dzmp_dq, zd.dzmp_dqd, zd.dzmp_dqdd].iter().enumerate() {
            for j in 0..N {
                let fd = central(&zmp, xz, which, j, h);
                let exact: Vec<f64> = (0..3).map(|k| jac[k][j]).collect();
                assert_close(
                    &exact,
                    &fd,
                    tol,
                    &format!("{} dzmp/d[{which}][{j}]", M::NAME),
                );
            }
        }
        for f in 0..M::FRAME_NAMES.len() {
            let pos = |q: &[f64; N], _: &[f64; N], _: &[f64; N]| model.frame_position(f, q);
            let jac = model.frame_jacobian(f, &x[0]);
            for j in 0..N {
                let fd = central(&pos, x, 0, j, h);
                let exact: Vec<f64> = (0..3).map(|k| jac[k][j]).collect();
                assert_close(&exact, &fd, tol, &format!("{} frame {f} jacobian", M::NAME));
            }
        }
    }
}

#[test]
fn biped4_derivatives_match_finite_differences() {
    check(Biped4, 21);
}

#[test]
fn tree3d_derivatives_match_finite_differences() {
    check(Tree3d, 22);
}

/// The parted bodies of a large tree (fused lanes on CPUs with AVX2 and FMA).
#[test]
fn humanoid36_derivatives_match_finite_differences() {
    check(Humanoid36, 23);
}

fn mass_matrix_structure<M: GaitModel<N>, const N: usize>(model: M, seed: u64) {
    let mut rng = Rng::new(seed);
    for _ in 0..50 {
        let q: [f64; N] = rng.array(-3.0, 3.0);
        let qd: [f64; N] = rng.array(-3.0, 3.0);
        let qdd: [f64; N] = rng.array(-10.0, 10.0);
        let m = model.mass_matrix(&q);
        let d = model.rnea_derivatives(&q, &qd, &qdd);
        // The same graph nodes; equal to round-off only, because a function too large for
        // the generic (fused) arithmetic is written in the portable one.
        let scale = m.iter().flatten().fold(1.0f64, |s, x| s.max(x.abs()));
        for i in 0..N {
            for j in 0..N {
                assert!(
                    (m[i][j] - d.dtau_dqdd[i][j]).abs() <= 1e-14 * scale,
                    "M == dtau/dqdd at [{i}][{j}]: {} vs {}",
                    m[i][j],
                    d.dtau_dqdd[i][j]
                );
                assert!(
                    (m[i][j] - m[j][i]).abs() <= 1e-12 * m[i][i].abs().max(1.0),
                    "M symmetric at [{i}][{j}]"
                );
            }
        }
        // Positive definite: Cholesky succeeds.
        let mut l = [[0.0f64; N]; N];
        for i in 0..N {
            for j in 0..=i {
                let s: f64 = (0..j).map(|k| l[i][k] * l[j][k]).sum();
                if i == j {
                    let p = m[i][i] - s;
                    assert!(p > 0.0, "{}: M not positive definite", M::NAME);
                    l[i][i] = p.sqrt();
                } else {
                    l[i][j] = (m[i][j] - s) / l[j][j];
                }
            }
        }
        // tau = M qdd + tau(q, qd, 0).
        let zero = [0.0; N];
        let bias = model.rnea(&q, &qd, &zero);
        let mq: [f64; N] =
            std::array::from_fn(|i| bias[i] + (0..N).map(|j| m[i][j] * qdd[j]).sum::<f64>());
        assert_close(&model.rnea(&q, &qd, &qdd), &mq, 1e-12, "tau = M qdd + h");
    }
}

#[test]
fn mass_matrix_is_dtau_dqdd_symmetric_positive_definite() {
    mass_matrix_structure(Biped4, 31);
    mass_matrix_structure(Tree3d, 32);
}
