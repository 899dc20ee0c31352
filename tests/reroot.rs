//! Re-rooted models (`gait_model!(.., root = "link")`) against the file's tree floating with the
//! new root link held at rest (`oracle::floating`, computed on the original tree without the
//! re-rooting): torques, mass matrix, ZMP, centre of mass and frame poses, coordinates matched
//! by joint name.

mod common;

use common::{assert_close, check_against_oracle, flat, flat_vec, Rng, TOL};
use gaitgen::oracle::floating::Held;
use gaitgen::{gait_model, GaitModel};

gait_model!("models/human.urdf", name = HumanPelvis);
gait_model!("models/human.urdf", name = HumanLeft, root = "left_sole");
gait_model!("tests/models/tree3d.urdf");
gait_model!(
    "tests/models/tree3d.urdf",
    name = Tree3dHand,
    root = "left_hand"
);
gait_model!("tests/models/mimic.urdf", name = MimicTree, mimic = true);
gait_model!(
    "tests/models/mimic.urdf",
    name = MimicAtC,
    mimic = true,
    root = "c"
);
gait_model!(
    "models/opensim/gait10dof18musc_subject01.osim",
    name = Gait10dof
);
gait_model!(
    "models/opensim/gait10dof18musc_subject01.osim",
    name = Gait10dofFoot,
    root = "calcn_r",
    gravity = [0.0, -9.80665, 0.0]
);
gait_model!("tests/models/biped5.dh.toml");
gait_model!(
    "tests/models/biped5.dh.toml",
    name = Biped5Tip,
    root = "swing_ankle",
    gravity = [0.0, -9.81, 0.0]
);

/// `perm[i]`: the original model's coordinate of the re-rooted model's coordinate `i`.
fn permutation<O: GaitModel<N>, R: GaitModel<N>, const N: usize>() -> [usize; N] {
    std::array::from_fn(|i| {
        O::joint_index(R::JOINT_NAMES[i])
            .unwrap_or_else(|| panic!("joint `{}` lost in re-rooting", R::JOINT_NAMES[i]))
    })
}

/// The re-rooted model `R` of the original `O`, standing on frame `held`, on random states.
fn check_rerooted<O, R, const N: usize>(model: R, held: &str, seed: u64)
where
    O: GaitModel<N>,
    R: GaitModel<N>,
{
    let perm = permutation::<O, R, N>();
    let held = Held {
        tree: &O::TREE,
        frame: O::frame_index(held).expect("held frame"),
        gravity: R::GRAVITY,
    };
    let to_original = |x: &[f64; N]| {
        let mut y = vec![0.0; N];
        for i in 0..N {
            y[perm[i]] = x[i];
        }
        y
    };
    // Joints keep their limits; the support's mass leaves the moving mass.
    for (i, &o) in perm.iter().enumerate() {
        assert_eq!(R::POSITION_LIMITS[i], O::POSITION_LIMITS[o]);
        assert_eq!(R::EFFORT_LIMITS[i], O::EFFORT_LIMITS[o]);
    }
    let held_body = O::TREE.frames[held.frame].body;
    let all: f64 = O::TREE.bodies.iter().map(|b| b.mass).sum();
    assert_close(
        &[R::TOTAL_MASS],
        &[all - O::TREE.bodies[held_body].mass],
        TOL,
        "moving mass",
    );
    let mut rng = Rng::new(seed);
    for case in 0..30 {
        let q: [f64; N] = rng.array(-1.5, 1.5);
        let qd: [f64; N] = rng.array(-3.0, 3.0);
        let qdd: [f64; N] = rng.array(-10.0, 10.0);
        let what = |s: &str| format!("{} case {case}: {s}", R::NAME);
        let (qo, qdo, qddo) = (to_original(&q), to_original(&qd), to_original(&qdd));
        let floating = held.dynamics(&qo, &qdo, &qddo);
        let tau_expected: Vec<f64> = (0..N).map(|i| floating.tau[perm[i]]).collect();
        assert_close(
            &model.rnea(&q, &qd, &qdd),
            &tau_expected,
            TOL,
            &what("rnea"),
        );
        let m = held.mass_matrix(&qo);
        let m_expected: Vec<Vec<f64>> = (0..N)
            .map(|i| (0..N).map(|j| m[perm[i]][perm[j]]).collect())
            .collect();
        assert_close(
            &flat(&model.mass_matrix(&q)),
            &flat_vec(&m_expected),
            TOL,
            &what("mass matrix"),
        );
        assert_close(&model.zmp(&q, &qd, &qdd), &floating.zmp, TOL, &what("zmp"));
        assert_close(&model.com(&q), &held.com(&qo), TOL, &what("com"));
        for (f, name) in R::FRAME_NAMES.iter().enumerate() {
            let (rot, pos) = held.frame_pose(O::frame_index(name).expect("frame kept"), &qo);
            assert_close(
                &flat(&model.frame_rotation(f, &q)),
                &flat(&rot),
                TOL,
                &what(&format!("frame {name} rotation")),
            );
            assert_close(
                &model.frame_position(f, &q),
                &pos,
                TOL,
                &what(&format!("frame {name}")),
            );
        }
    }
}

#[test]
fn human_standing_on_its_left_sole() {
    check_rerooted::<HumanPelvis, _, 15>(HumanLeft, "left_sole", 11);
    check_against_oracle(HumanLeft, 12);
    // The support is the stance foot: the pelvis is now a moving body, the left leg's joints
    // come first (depth-first from the sole), and the sole stands at the origin.
    assert_eq!(HumanLeft::JOINT_NAMES[0], "left_ankle_inversion");
    assert_eq!(
        HumanLeft.frame_position(HumanLeft::FRAME_LEFT_SOLE, &[0.0; 15]),
        [0.0; 3]
    );
}

#[test]
fn the_floating_check_agrees_with_the_file_root_held() {
    // Holding the file's own root still is the fixed-base model itself.
    check_rerooted::<HumanPelvis, _, 15>(HumanPelvis, "pelvis", 13);
}

#[test]
fn tree3d_standing_on_a_hand_through_a_slide_and_a_fixed_joint() {
    check_rerooted::<Tree3d, _, 6>(Tree3dHand, "left_hand", 14);
    check_against_oracle(Tree3dHand, 15);
}

#[test]
fn mimic_joints_reversed_keep_their_multipliers() {
    check_rerooted::<MimicTree, _, 2>(MimicAtC, "c", 16);
    check_against_oracle(MimicAtC, 17);
}

#[test]
fn dh_chain_standing_on_its_tip() {
    check_rerooted::<Biped5, _, 5>(Biped5Tip, "swing_ankle", 18);
}

/// An OpenSim model stood on its right heel: the chains of its CustomJoints (the knee's
/// translations following splines of the knee angle) and PinJoints reversed, the ground and the
/// pelvis's coordinates now beyond the pelvis.
#[test]
fn an_opensim_model_standing_on_its_heel() {
    check_rerooted::<Gait10dof, _, 10>(Gait10dofFoot, "calcn_r", 19);
    check_against_oracle(Gait10dofFoot, 20);
}
