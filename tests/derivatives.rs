//! Exact derivatives against central finite differences, and the structure of the mass matrix.
#![allow(clippy::needless_range_loop)] // index loops mirror the [i][j] of the Jacobians

mod common;

use common::{assert_close, check_by_finite_differences, Rng};
use gaitgen::{gait_model, GaitModel};

gait_model!("models/biped4.urdf");
gait_model!("tests/models/tree3d.urdf");
gait_model!("tests/models/humanoid36.urdf");

#[test]
fn biped4_derivatives_match_finite_differences() {
    check_by_finite_differences(Biped4, 21);
}

#[test]
fn tree3d_derivatives_match_finite_differences() {
    check_by_finite_differences(Tree3d, 22);
}

/// The parted bodies of a large tree (fused lanes on CPUs with AVX2 and FMA).
#[test]
fn humanoid36_derivatives_match_finite_differences() {
    check_by_finite_differences(Humanoid36, 23);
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
