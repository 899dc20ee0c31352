// A FreeJoint's rotation is a quaternion: rejected with the way out.
// The model file is resolved from the trybuild crate in target/tests/trybuild/gaitgen.
use gaitgen::gait_model;

gait_model!("../../../../tests/ui/models/free_joint.osim");

fn main() {}
