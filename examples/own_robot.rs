//! The pattern for your own robot, in a crate of your own: compile its URDF standing on the
//! stance sole, write a gait specification naming its frames and joints, and hand the command
//! line to gaitgen. Shown on the bundled biped4 and its specification of the paper's problem:
//!
//! ```text
//! cargo run --release --example own_robot -- --spec models/biped4.gait.toml --out target/own_robot
//! cargo run --release --example own_robot    # the bundled specification, from any folder
//! ```
//!
//! For a humanoid URDF rooted at its pelvis, name the sole link:
//! `gait_model!("robots/my_robot.urdf", name = MyRobot, root = "left_sole_link");`
//! and `gaitgen::cli::run::<MyRobot, NUMBER_OF_JOINTS>()`; the compiler's error names the number
//! if it is wrong.

use gaitgen::gait_model;

gait_model!("models/biped4.urdf", name = MyRobot);

fn main() {
    // In your crate: `gaitgen::cli::run::<MyRobot, 4>()`, the specification given by `--spec`.
    // Here the bundled one is the default, found from any folder.
    let spec = concat!(env!("CARGO_MANIFEST_DIR"), "/models/biped4.gait.toml");
    gaitgen::cli::run_with::<MyRobot, 4>(gaitgen::cli::Defaults {
        spec: Some(spec.into()),
        ..gaitgen::cli::Defaults::default()
    });
}
