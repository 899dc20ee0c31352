//! URDF `<mimic>`, honoured with `mimic = true`: the reduced model must be the independent one
//! restricted to `q_full = J q + offset`, with generalised forces `J^T tau` (virtual work).

mod common;

use common::{assert_close, flat, Rng};
use gaitgen::{gait_model, GaitModel};

gait_model!("tests/models/mimic.urdf", name = Free);
gait_model!("tests/models/mimic.urdf", name = Mimic, mimic = true);

/// `d q_full / d q_reduced`: j1 -> (j1, 0.5 j2, -finger), j3 -> j3. Full order: j1, j2, j3, finger.
const J: [[f64; 2]; 4] = [[1.0, 0.0], [0.5, 0.0], [0.0, 1.0], [-1.0, 0.0]];
const OFFSET: [f64; 4] = [0.0, 0.1, 0.0, 0.0];

fn full(x: &[f64; 2], offset: bool) -> [f64; 4] {
    std::array::from_fn(|i| J[i][0] * x[0] + J[i][1] * x[1] + if offset { OFFSET[i] } else { 0.0 })
}

#[test]
fn mimic_joints_follow_their_master() {
    assert_eq!(Free::JOINT_NAMES, ["j1", "j2", "j3", "finger"]);
    assert_eq!(Mimic::JOINT_NAMES, ["j1", "j3"]);
    let mut rng = Rng::new(41);
    for _ in 0..50 {
        let q: [f64; 2] = rng.array(-2.0, 2.0);
        let qd: [f64; 2] = rng.array(-3.0, 3.0);
        let qdd: [f64; 2] = rng.array(-10.0, 10.0);
        let (qf, qdf, qddf) = (full(&q, true), full(&qd, false), full(&qdd, false));
        let tau_f = Free.rnea(&qf, &qdf, &qddf);
        let expect: [f64; 2] = std::array::from_fn(|c| (0..4).map(|i| J[i][c] * tau_f[i]).sum());
        assert_close(
            &Mimic.rnea(&q, &qd, &qdd),
            &expect,
            1e-10,
            "tau = J' tau_full",
        );
        let m_f = Free.mass_matrix(&qf);
        let m_r: [[f64; 2]; 2] = std::array::from_fn(|a| {
            std::array::from_fn(|b| {
                (0..4)
                    .flat_map(|i| (0..4).map(move |j| (i, j)))
                    .map(|(i, j)| J[i][a] * m_f[i][j] * J[j][b])
                    .sum()
            })
        });
        assert_close(
            &flat(&Mimic.mass_matrix(&q)),
            &flat(&m_r),
            1e-10,
            "M = J' M_full J",
        );
        for f in 0..Mimic::FRAME_NAMES.len() {
            assert_close(
                &Mimic.frame_position(f, &q),
                &Free.frame_position(f, &qf),
                1e-12,
                "frame",
            );
        }
        assert_close(
            &Mimic.zmp(&q, &qd, &qdd),
            &Free.zmp(&qf, &qdf, &qddf),
            1e-10,
            "zmp",
        );
        assert_close(&Mimic.com(&q), &Free.com(&qf), 1e-12, "com");
    }
}

#[test]
fn mimic_model_matches_the_oracle() {
    let tree = &Mimic::TREE;
    let mut rng = Rng::new(42);
    for _ in 0..20 {
        let q: [f64; 2] = rng.array(-2.0, 2.0);
        let qd: [f64; 2] = rng.array(-3.0, 3.0);
        let qdd: [f64; 2] = rng.array(-10.0, 10.0);
        let d = Mimic.rnea_derivatives(&q, &qd, &qdd);
        let (tau, [dq, dqd, dqdd]) = gaitgen::oracle::rnea_derivatives(tree, &q, &qd, &qdd);
        assert_close(&d.tau, &tau, 1e-10, "tau");
        assert_close(&flat(&d.dtau_dq), &common::flat_vec(&dq), 1e-10, "dtau/dq");
        assert_close(
            &flat(&d.dtau_dqd),
            &common::flat_vec(&dqd),
            1e-10,
            "dtau/dqd",
        );
        assert_close(
            &flat(&d.dtau_dqdd),
            &common::flat_vec(&dqdd),
            1e-10,
            "dtau/dqdd",
        );
    }
}
