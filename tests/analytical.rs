//! The analytical derivatives (Carpentier and Mansard), asked for with
//! `derivatives = "analytical"`, on every kind of joint and tree they cover: against the
//! interpreted oracle (dual numbers), central finite differences, and the forward-mode sweeps of
//! the same model, which the compiler would otherwise emit.
#![deny(warnings, clippy::all)]
#![allow(clippy::needless_range_loop)] // index loops mirror the [i][j] of the Jacobians

mod common;

use common::{
    assert_close, check_against_oracle, check_against_oracle_on, check_by_finite_differences, flat,
    Rng, TOL,
};
use gaitgen::{gait_model, GaitModel};

gait_model!(
    "models/biped4.urdf",
    name = Biped4A,
    derivatives = "analytical"
);
gait_model!("models/biped4.urdf", name = Biped4S, derivatives = "sweeps");
// Prismatic and continuous joints, a branching tree.
gait_model!(
    "tests/models/tree3d.urdf",
    name = Tree3dA,
    derivatives = "analytical"
);
gait_model!(
    "tests/models/tree3d.urdf",
    name = Tree3dS,
    derivatives = "sweeps"
);
// Five joints: a DH table.
gait_model!(
    "tests/models/biped5.dh.toml",
    name = Biped5A,
    derivatives = "analytical"
);
// Mimic joints with their multipliers, and re-rooted through them.
gait_model!(
    "tests/models/mimic.urdf",
    name = MimicA,
    mimic = true,
    derivatives = "analytical"
);
gait_model!(
    "tests/models/mimic.urdf",
    name = MimicAtD,
    mimic = true,
    root = "d",
    derivatives = "analytical"
);
// Re-rooted at a foot.
gait_model!(
    "models/human.urdf",
    name = HumanLeftA,
    root = "left_sole",
    derivatives = "analytical"
);
gait_model!(
    "models/human.urdf",
    name = HumanLeftS,
    root = "left_sole",
    derivatives = "sweeps"
);
// A 36-joint humanoid, where the compiler picks the analytical derivatives itself.
gait_model!(
    "tests/models/humanoid36.urdf",
    name = Humanoid36S,
    derivatives = "sweeps"
);
gait_model!("tests/models/humanoid36.urdf", name = Humanoid36Auto);

#[test]
fn match_the_oracle() {
    check_against_oracle(Biped4A, 101);
    check_against_oracle(Tree3dA, 102);
    check_against_oracle(Biped5A, 103);
    check_against_oracle(MimicA, 104);
    check_against_oracle(MimicAtD, 105);
    check_against_oracle(HumanLeftA, 106);
    check_against_oracle_on(Humanoid36Auto, 107, 10);
}

#[test]
fn match_finite_differences() {
    check_by_finite_differences(Biped4A, 111);
    check_by_finite_differences(Tree3dA, 112);
    check_by_finite_differences(MimicA, 113);
    check_by_finite_differences(HumanLeftA, 114);
    check_by_finite_differences(Humanoid36Auto, 115);
}

/// The Jacobians of torques, ZMP and support force, one way against the other, relative to
/// each matrix's largest entry.
fn same_as_sweeps<A: GaitModel<N>, S: GaitModel<N>, const N: usize>(a: A, s: S, seed: u64) {
    let mut rng = Rng::new(seed);
    for case in 0..20 {
        let q: [f64; N] = rng.array(-3.0, 3.0);
        let qd: [f64; N] = rng.array(-4.0, 4.0);
        let qdd: [f64; N] = rng.array(-20.0, 20.0);
        let what = |f: &str| format!("{} case {case}: {f}", A::NAME);
        let (x, y) = (
            a.rnea_derivatives(&q, &qd, &qdd),
            s.rnea_derivatives(&q, &qd, &qdd),
        );
        assert_close(&flat(&x.dtau_dq), &flat(&y.dtau_dq), TOL, &what("dtau_dq"));
        assert_close(
            &flat(&x.dtau_dqd),
            &flat(&y.dtau_dqd),
            TOL,
            &what("dtau_dqd"),
        );
        let (x, y) = (
            a.zmp_derivatives(&q, &qd, &qdd),
            s.zmp_derivatives(&q, &qd, &qdd),
        );
        assert_close(&flat(&x.dzmp_dq), &flat(&y.dzmp_dq), TOL, &what("dzmp_dq"));
        assert_close(
            &flat(&x.dzmp_dqd),
            &flat(&y.dzmp_dqd),
            TOL,
            &what("dzmp_dqd"),
        );
        let (x, y) = (
            a.support_force_derivatives(&q, &qd, &qdd),
            s.support_force_derivatives(&q, &qd, &qdd),
        );
        assert_close(
            &flat(&x.dforce_dq),
            &flat(&y.dforce_dq),
            TOL,
            &what("dforce_dq"),
        );
        assert_close(
            &flat(&x.dforce_dqd),
            &flat(&y.dforce_dqd),
            TOL,
            &what("dforce_dqd"),
        );
    }
}

#[test]
fn match_the_sweeps() {
    same_as_sweeps(Biped4A, Biped4S, 121);
    same_as_sweeps(Tree3dA, Tree3dS, 122);
    same_as_sweeps(HumanLeftA, HumanLeftS, 123);
    same_as_sweeps(Humanoid36Auto, Humanoid36S, 124);
}
