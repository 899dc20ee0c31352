// The model file is resolved from the trybuild crate in target/tests/trybuild/gaitgen.
use gaitgen::gait_model;

gait_model!("../../../../tests/ui/models/spherical_joint.urdf");

fn main() {}
