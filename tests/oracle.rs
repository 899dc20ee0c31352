//! Generated code vs the interpreted oracle (loops over the same tree, Rodrigues rotations,
//! mass matrix by RNEA columns, derivatives by dual numbers), on random states.
//! The generated code must also be warning-free in a crate that denies warnings and clippy.
#![deny(warnings, clippy::all)]

mod common;

use common::{assert_close, flat, flat_vec, Rng};
use gaitgen::{gait_model, oracle, GaitModel};

gait_model!("models/biped4.urdf");
gait_model!("models/biped4.dh.toml", name = Biped4Dh);
gait_model!("tests/models/tree3d.urdf");

const TOL: f64 = 1e-10;

fn check_against_oracle<M: GaitModel<N>, const N: usize>(model: M, seed: u64) {
    let tree = &M::TREE;
    let mut rng = Rng::new(seed);
    for case in 0..50 {
        let q: [f64; N] = rng.array(-3.0, 3.0);
        let qd: [f64; N] = rng.array(-4.0, 4.0);
        let qdd: [f64; N] = rng.array(-20.0, 20.0);
        let what = |s: &str| format!("{} case {case}: {s}", M::NAME);

        let tau = model.rnea(&q, &qd, &qdd);
        assert_close(&tau, &oracle::rnea(tree, &q, &qd, &qdd), TOL, &what("rnea"));

        let d = model.rnea_derivatives(&q, &qd, &qdd);
        let (tau_o, [dq, dqd, dqdd]) = oracle::rnea_derivatives(tree, &q, &qd, &qdd);
        assert_close(&d.tau, &tau_o, TOL, &what("rnea_derivatives.tau"));
        assert_close(&flat(&d.dtau_dq), &flat_vec(&dq), TOL, &what("dtau/dq"));
        assert_close(&flat(&d.dtau_dqd), &flat_vec(&dqd), TOL, &what("dtau/dqd"));
        assert_close(
            &flat(&d.dtau_dqdd),
            &flat_vec(&dqdd),
            TOL,
            &what("dtau/dqdd"),
        );

        let m = model.mass_matrix(&q);
        assert_close(
            &flat(&m),
            &flat_vec(&oracle::mass_matrix(tree, &q)),
            TOL,
            &what("M"),
        );

        assert_close(&model.com(&q), &oracle::com(tree, &q), TOL, &what("com"));
        assert_close(&model.gcom(&q), &oracle::gcom(tree, &q), TOL, &what("gcom"));
        for f in 0..M::FRAME_NAMES.len() {
            let name = format!("frame {}", M::FRAME_NAMES[f]);
            assert_close(
                &model.frame_position(f, &q),
                &oracle::frame_position(tree, f, &q),
                TOL,
                &what(&name),
            );
            assert_close(
                &flat(&model.frame_jacobian(f, &q)),
                &flat_vec(&oracle::frame_jacobian(tree, f, &q)),
                TOL,
                &what(&format!("{name} jacobian")),
            );
        }

        let z = model.zmp(&q, &qd, &qdd);
        assert_close(&z, &oracle::zmp(tree, &q, &qd, &qdd), TOL, &what("zmp"));
        let zd = model.zmp_derivatives(&q, &qd, &qdd);
        let (z_o, [zq, zqd, zqdd]) = oracle::zmp_derivatives(tree, &q, &qd, &qdd);
        assert_close(&zd.zmp, &z_o, TOL, &what("zmp_derivatives.zmp"));
        // The ZMP divides by the vertical ground reaction: compare its derivatives relative to
        // their own scale, which the division amplifies.
        assert_close(&flat(&zd.dzmp_dq), &flat_vec(&zq), TOL, &what("dzmp/dq"));
        assert_close(&flat(&zd.dzmp_dqd), &flat_vec(&zqd), TOL, &what("dzmp/dqd"));
        assert_close(
            &flat(&zd.dzmp_dqdd),
            &flat_vec(&zqdd),
            TOL,
            &what("dzmp/dqdd"),
        );
    }
}

#[test]
fn biped4_urdf_matches_oracle() {
    check_against_oracle(Biped4, 1);
}

#[test]
fn biped4_dh_matches_oracle() {
    check_against_oracle(Biped4Dh, 2);
}

#[test]
fn tree3d_matches_oracle() {
    check_against_oracle(Tree3d, 3);
}

#[test]
fn names_and_orders_are_as_documented() {
    assert_eq!(
        Biped4::JOINT_NAMES,
        ["stance_ankle", "stance_hip", "swing_hip", "swing_knee"]
    );
    assert_eq!(
        Biped4::FRAME_SWING_ANKLE,
        Biped4::frame_index("swing_ankle").unwrap()
    );
    assert_eq!(Biped4::JOINT_SWING_KNEE, 3);
    assert!((Biped4::TOTAL_MASS - 75.0).abs() < 1e-12);
    // Depth-first, children in file order: the left branch before the right, the neck last.
    assert_eq!(
        Tree3d::JOINT_NAMES,
        [
            "yaw",
            "left_shoulder",
            "left_slide",
            "right_shoulder",
            "right_twist",
            "neck"
        ]
    );
    // The fixed hand is merged into the prismatic lower arm, its frame kept.
    assert_eq!(Tree3d::TREE.bodies.len(), 7);
    let hand = Tree3d::frame_index("left_hand").unwrap();
    let lower = Tree3d::TREE
        .bodies
        .iter()
        .position(|b| b.name == "left_lower")
        .unwrap();
    assert_eq!(Tree3d::TREE.frames[hand].body, lower);
    assert!((Tree3d::TREE.bodies[lower].mass - 1.2).abs() < 1e-12);
}
