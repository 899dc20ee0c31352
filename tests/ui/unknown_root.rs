// The model file is resolved from the trybuild crate in target/tests/trybuild/gaitgen.
use gaitgen::gait_model;

gait_model!("../../../../models/biped4.urdf", root = "left_sole_link");

fn main() {}
