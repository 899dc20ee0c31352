// An OpenSim 3 file says how to convert it.
// The model file is resolved from the trybuild crate in target/tests/trybuild/gaitgen.
use gaitgen::gait_model;

gait_model!("../../../../tests/ui/models/opensim3.osim");

fn main() {}
