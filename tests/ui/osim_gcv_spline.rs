// A transform function gaitgen does not evaluate is named, with the ones it does.
// The model file is resolved from the trybuild crate in target/tests/trybuild/gaitgen.
use gaitgen::gait_model;

gait_model!("../../../../tests/ui/models/gcv_spline.osim");

fn main() {}
