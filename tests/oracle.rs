//! Generated code vs the interpreted oracle (loops over the same tree, Rodrigues rotations,
//! mass matrix by RNEA columns, derivatives by dual numbers), on random states.
//! The generated code must also be warning-free in a crate that denies warnings and clippy.
#![deny(warnings, clippy::all)]

mod common;

use common::check_against_oracle;
use gaitgen::{gait_model, GaitModel};

gait_model!("models/biped4.urdf");
gait_model!("models/biped4.dh.toml", name = Biped4Dh);
gait_model!("tests/models/tree3d.urdf");
gait_model!("tests/models/biped5.dh.toml");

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
fn biped5_matches_oracle() {
    // Five joints: the fused Jacobians run in two four-lane chunks.
    check_against_oracle(Biped5, 4);
}

/// `<limit>` becomes the position, effort and velocity limits of each coordinate, the same from
/// a DH table's optional columns; a continuous joint, or a bound the file omits, is unbounded.
#[test]
fn joint_limits_come_from_the_model() {
    #[allow(clippy::approx_constant)] // the URDF's own rounding of pi
    let pi = 3.14159;
    assert_eq!(
        Biped4::POSITION_LIMITS,
        [[-pi, pi], [-pi, pi], [-pi, pi], [-pi, 0.0]]
    );
    assert_eq!(Biped4::EFFORT_LIMITS, [1000.0, 2000.0, 2000.0, 2000.0]);
    assert_eq!(Biped4::VELOCITY_LIMITS, [20.0; 4]);
    assert_eq!(Biped4Dh::POSITION_LIMITS, Biped4::POSITION_LIMITS);
    assert_eq!(Biped4Dh::EFFORT_LIMITS, Biped4::EFFORT_LIMITS);
    assert_eq!(Biped4Dh::VELOCITY_LIMITS, Biped4::VELOCITY_LIMITS);
    // tree3d: `yaw` is continuous and has no <limit>; `left_slide` is prismatic.
    let yaw = Tree3d::JOINT_YAW;
    assert_eq!(
        Tree3d::POSITION_LIMITS[yaw],
        [f64::NEG_INFINITY, f64::INFINITY]
    );
    assert_eq!(Tree3d::EFFORT_LIMITS[yaw], f64::INFINITY);
    assert_eq!(Tree3d::VELOCITY_LIMITS[yaw], f64::INFINITY);
    let slide = Tree3d::JOINT_LEFT_SLIDE;
    assert_eq!(Tree3d::POSITION_LIMITS[slide], [-0.1, 0.1]);
    assert_eq!(Tree3d::EFFORT_LIMITS[slide], 100.0);
    assert_eq!(Tree3d::VELOCITY_LIMITS[slide], 1.0);
    // biped5's table gives no limits.
    assert_eq!(Biped5::EFFORT_LIMITS, [f64::INFINITY; 5]);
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
